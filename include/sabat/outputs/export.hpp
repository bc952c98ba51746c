#pragma once
// Exports of sabat outputs for other tools: KML (Google Earth), GeoJSON
// (RFC 7946, GIS tools) and CSV tables.
//
// What is exported:
//   * flight file (file_type "sabat-flight"): the track, the launch site,
//     every event as a point, the landing point when the flight ended on the
//     ground; CSV: the trajectory table.
//   * ensemble file ("sabat-ensemble"): the launch site, the landing point of
//     each member on the ground, the mean landing point, the 1/2/3-sigma
//     landing ellipses as polygons and, when the file stores tracks, the
//     tracks of a subset of members; CSV: the per-member table with the
//     sampled parameters as columns.
//   * window file ("sabat-window"): the launch site and, per candidate, the
//     landing point of each member on the ground, the mean landing point and
//     the 2-sigma landing ellipse, named by the launch time and described by
//     go / no-go, deciding risk and mean float altitude; CSV: the candidate
//     table (/risks: launch time, rank, go, deciding risk, members, each
//     risk's k, p and 95 % interval, float and landing statistics).
//
// Coordinates: longitude, latitude [deg] (WGS84), altitude [m] above the
// ellipsoid, in that order (KML and GeoJSON both put longitude first).
// Longitudes of data points are wrapped into (-180, 180]. A line that crosses
// the antimeridian is split into pieces that end and start on it (RFC 7946
// section 3.1.9): the end on the eastern side is written as +180, the start
// on the western side as -180, latitude and altitude interpolated linearly
// in longitude. Ellipse polygons are cut at the antimeridian likewise.
//
// Ellipses: the k-sigma ellipse given in the file (semi-axes [km], azimuth of
// the major axis clockwise from north) is drawn in the azimuthal equidistant
// frame about the mean landing point and mapped back to latitude/longitude by
// the exact geodesic inverse of that projection (GeographicLib). Exterior
// rings are counter-clockwise (GeoJSON right-hand rule) and closed.
//
// Limitations: an ellipse that contains a pole is not cut correctly.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/geo/geodesy.hpp"

namespace sabat::io {

class H5InputFile;

//! The newest format version read (formats 1 and 2 are read too: the datasets
//! an export uses kept their names; format 1 files have no /launch_site, so an
//! ensemble of format 1 exports without its launch site; window files of
//! formats 1-2 keep their members per candidate in /candidates/NNNN).
inline constexpr std::int64_t kExportFlightFormatVersion = 3;
inline constexpr std::int64_t kExportEnsembleFormatVersion = 3;
inline constexpr std::int64_t kExportWindowFormatVersion = 3;
inline constexpr std::int64_t kExportOldestFormatVersion = 1;

// The geodesy of the exports (geo/geodesy.hpp), under their former names.
using geo::ellipse_ring;
using geo::GeoLine;
using geo::GeoVertex;
using geo::split_antimeridian;
using geo::split_ring_antimeridian;
using geo::wrap_longitude;

struct GeoTrack {
  std::string name, description;
  GeoLine points;
  //! [s since 1970, UTC] the time of each point (as many as points), or empty
  //! when the file does not say: KML then draws a gx:Track with <when>s
  //! (Google Earth's time slider) instead of a LineString.
  std::vector<double> time_unix;
};
struct GeoPlace {
  std::string name, kind, description;  //!< kind: launch, landing, mean_landing, event
  GeoVertex where;
  double time_unix = std::numeric_limits<double>::quiet_NaN();  //!< [s] KML TimeStamp; NaN: none
};
struct GeoArea {
  std::string name, description;
  double sigma = 0.0;  //!< k of the k-sigma ellipse
  GeoLine ring;        //!< closed, longitudes continuous (cut on output)
};

//! Everything a map export shows.
struct GeoExport {
  std::string title, description, file_type;
  std::vector<GeoTrack> tracks;
  std::vector<GeoPlace> places;
  std::vector<GeoArea> areas;
  //! Points and track vertices of the file without finite coordinates: not
  //! exported (a track is split where one was).
  std::size_t skipped_points = 0;
};

struct ExportOptions {
  //! Ensemble: ids of the members whose tracks to export; empty: the first
  //! max_tracks kept members.
  std::vector<std::int64_t> members;
  std::size_t max_tracks = 20;  //!< ensemble tracks when `members` is empty
  bool events = true;           //!< flight: export the events as points
  int ellipse_vertices = 72;    //!< vertices per ellipse ring
};

//! Opens `file`, checks file_type and format_version and returns its
//! type ("sabat-flight", "sabat-ensemble" or "sabat-window"). Throws InputError saying what
//! was found and what was expected.
std::string check_export_input(const H5InputFile& file);

//! Reads what to draw from a flight or ensemble file; points without finite
//! coordinates are dropped and counted in skipped_points. Throws InputError.
GeoExport read_geo_export(const std::filesystem::path& file, const ExportOptions& options = {});

//! KML 2.2 document (styles, folders for tracks, places, ellipses).
std::string to_kml(const GeoExport& e);
//! GeoJSON FeatureCollection (RFC 7946); every feature has properties
//! name, kind, description.
std::string to_geojson(const GeoExport& e);

//! CSV table: the trajectory of a flight, the member table of an ensemble, the candidate
//! table of a window (launch-time order).
//! The header names carry the units ("altitude_m"). Throws InputError, also
//! for a column whose length is not the table's (the first column's).
std::string table_csv(const std::filesystem::path& file);

//! Text with &, <, >, ", ' replaced by XML entities; control characters other
//! than tab, newline and carriage return (not allowed in XML 1.0) dropped.
std::string xml_escape(std::string_view text);
//! A CSV field, quoted when it holds a comma, quote or line break.
std::string csv_field(std::string_view text);

}  // namespace sabat::io
