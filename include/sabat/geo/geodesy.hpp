#pragma once
// Geodesy on the WGS84 ellipsoid for maps and exports: longitudes wrapped
// into (-180, 180], tracks and rings cut at the antimeridian, and landing
// ellipses as rings (azimuthal equidistant projection about the centre,
// exact geodesic inverse, GeographicLib). Used by outputs/export.hpp (KML,
// GeoJSON); no file format here.
//
// Limitations: an ellipse that contains a pole is not cut correctly.

#include <vector>

namespace sabat::geo {

//! [deg] longitude wrapped into (-180, 180]; NaN stays NaN.
double wrap_longitude(double lon_deg);

struct GeoVertex {
  double lon_deg = 0.0;  //!< [deg] east positive
  double lat_deg = 0.0;  //!< [deg] north positive
  double alt_m = 0.0;    //!< [m] above the WGS84 ellipsoid
};
using GeoLine = std::vector<GeoVertex>;

//! Splits a track at antimeridian crossings (see the file comment) and at
//! non-finite vertices; longitudes are wrapped first. Pieces with fewer than
//! two vertices are dropped.
std::vector<GeoLine> split_antimeridian(const GeoLine& track);

//! Cuts a closed convex ring at the antimeridian. The ring's longitudes may
//! be continuous across it (e.g. 170 .. 190); each returned ring is closed
//! and has longitudes in [-180, 180].
std::vector<GeoLine> split_ring_antimeridian(const GeoLine& ring);

//! Closed counter-clockwise ring of n vertices (+ the closing one) of the
//! ellipse about (lat, lon) with semi-axes a_km >= b_km and major-axis
//! azimuth az_deg (clockwise from north). Longitudes are continuous (not
//! wrapped): pass the result to split_ring_antimeridian.
GeoLine ellipse_ring(double lat_deg, double lon_deg, double a_km, double b_km, double az_deg,
                     int n = 72);

//! All three coordinates are finite.
bool finite(const GeoVertex& v);

}  // namespace sabat::geo
