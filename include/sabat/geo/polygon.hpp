#pragma once
// Areas on the Earth given as GeoJSON (RFC 7946) polygons, and whether a
// point lies inside them.
//
// Geometry: positions are [longitude, latitude] in degrees (WGS84); an edge
// is the straight line between its two positions in the longitude-latitude
// plane (RFC 7946 §3.1.1: "a straight Cartesian line"). A polygon is its
// outer ring minus its holes; an area is the union of its polygons
// (Polygon, MultiPolygon, a Feature or FeatureCollection of them, or a
// GeometryCollection).
//
// Antimeridian: RFC 7946 asks writers to cut polygons at 180°, but rings
// that cross it are accepted as written, either with longitudes beyond ±180
// (170 ... 190) or jumping from 179 to -179: each ring is unwrapped (every
// longitude step taken the short way, |Δlon| < 180) and a point is tested at
// its longitude plus any multiple of 360. A ring whose unwrapped longitudes
// run once around the globe encloses a pole: the pole on the side of the
// ring's mean latitude.
//
// Point-in-ring: even-odd crossing rule. A point exactly on an edge may be
// classified either way.
//
// Reading is strict: malformed JSON, a wrong type, a ring with fewer than 4
// positions or whose first and last positions differ (not closed), a
// latitude outside [-90, 90], or an area without any polygon are InputError
// naming the file, the JSON location and the value.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sabat::geo {

//! A closed ring, unwrapped in longitude.
struct Ring {
  std::vector<double> lon_deg, lat_deg;  //!< [deg] closed (last = first) unless it encloses a pole
  double lon_min = 0.0, lon_max = 0.0;   //!< [deg] of the unwrapped longitudes
  int pole = 0;                          //!< +1 / -1 when the ring encloses the north / south pole
};

//! Builds a ring from GeoJSON-order positions (closed: first = last). Throws
//! std::invalid_argument with the reason when it has fewer than 4 positions,
//! is not closed or has a latitude outside [-90, 90].
Ring make_ring(const std::vector<std::pair<double, double>>& lon_lat_deg);

//! Even-odd test of one ring.
bool ring_contains(const Ring& ring, double lat_deg, double lon_deg);

struct Polygon {
  Ring outer;
  std::vector<Ring> holes;
  bool contains(double lat_deg, double lon_deg) const;
};

//! A union of polygons read from one GeoJSON file.
struct Area {
  std::string source;  //!< file name (messages, outputs)
  std::string name;    //!< "name" property of the first feature, else the file stem
  std::vector<Polygon> polygons;
  bool contains(double lat_deg, double lon_deg) const;
};

//! Parses GeoJSON text; source names the origin in messages.
Area parse_geojson(const std::string& text, const std::string& source);
//! Reads a GeoJSON file (InputError when it cannot be opened).
Area read_geojson_file(const std::filesystem::path& path);

}  // namespace sabat::geo
