#pragma once
// Land or water at a point from the GSHHG shorelines in GMT's binned netCDF
// form (Debian gmt-gshhg-*: /usr/share/gmt-gshhg/binned_GSHHS_{c,l,i,h,f}.nc).
//
// The binned files cut every shoreline polygon into pieces per bin of
// Bin_size_in_minutes (c 20°, l 10°, i 5° in GSHHG 2.3.7); each bin stores the GSHHG level
// of its four corners (Embedded_node_levels_in_a_bin, 3 bits each: SW, SE,
// NE, NW from the high bits down) and its segments: polylines that enter and
// leave through the bin edges, or closed polygons inside the bin, each with
// its level (Embedded_npts_levels_exit_entry_for_a_segment: n_points << 9 |
// level << 6 | entry << 3 | exit) and its points as unsigned 16-bit offsets
// from the bin's south-west corner in units of bin_size / 65535.
//
// Level of a point: walk the straight line (in the bin's longitude-latitude
// plane) from a corner of known level to the point and cross the shoreline
// segments in order along it; crossing a boundary of level s moves between
// levels s - 1 and s. Vertices on the walk are put on one side (symbolic
// perturbation), so every crossing counts once. The walk is done from each
// of the four corners and the majority wins (a corner lying exactly on a
// shoreline is the only degenerate case).
//
// Levels: 0 ocean, 1 land, 2 lake, 3 island in a lake, 4 pond on such an
// island. Antarctica (levels 5 ice front, 6 grounding line in GSHHG 2.3):
// the ice front is taken as the coast (level 1), grounding-line segments are
// ignored.
//
// Accuracy: that of the resolution (GSHHG: crude ~25 km, low ~5 km,
// intermediate ~1 km tolerance of the Douglas-Peucker simplification);
// a point closer to the coast than that may be classified either way.
//
// Immutable after construction: safe to query from many threads.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace sabat::geo {

//! The default shoreline file: intermediate resolution, the best of the Debian
//! gmt-gshhg-low package.
inline constexpr const char* kDefaultGshhgFile = "/usr/share/gmt-gshhg/binned_GSHHS_i.nc";

//! The variables of a binned GSHHS file, as stored (netCDF doubles).
struct BinnedShorelineArrays {
  double bin_size_minutes = 0.0;
  double n_bins_lon = 0.0, n_bins_lat = 0.0;
  std::vector<double> node_levels;    //!< Embedded_node_levels_in_a_bin
  std::vector<double> first_segment;  //!< Id_of_first_segment_in_a_bin
  std::vector<double> n_segments;     //!< N_segments_in_a_bin
  std::vector<double> segment_info;   //!< Embedded_npts_levels_exit_entry_for_a_segment
  std::vector<double> segment_start;  //!< Id_of_first_point_in_a_segment
  std::vector<double> dx, dy;         //!< Relative_{longitude,latitude}_from_SW_corner_of_bin
};

class Shoreline {
 public:
  //! Reads the whole binned file. InputError naming the file when it cannot
  //! be read or is not a binned GSHHS file.
  explicit Shoreline(std::filesystem::path file);
  //! From the variables already read; `file` names them in messages.
  //! InputError naming it when they are inconsistent: a bin layout that does
  //! not cover 360 degrees, an index or a count that is not a whole number
  //! in range, segments or points past the end of their arrays.
  Shoreline(const BinnedShorelineArrays& a, std::filesystem::path file);

  //! GSHHG level at the point (0 ocean, 1 land, 2 lake, 3 island in a lake,
  //! 4 pond). lat in [-90, 90], any longitude.
  int level(double lat_deg, double lon_deg) const;
  bool is_land(double lat_deg, double lon_deg) const { return level(lat_deg, lon_deg) % 2 == 1; }
  //! Ocean (level 0), not a lake.
  bool is_ocean(double lat_deg, double lon_deg) const { return level(lat_deg, lon_deg) == 0; }

  const std::filesystem::path& file() const { return file_; }
  //! "c", "l", "i", "h" or "f" from the file name ("?" when not recognised).
  const std::string& resolution() const { return resolution_; }
  double bin_size_deg() const { return bin_deg_; }
  //! The file's title, source and version attributes (provenance).
  const std::string& description() const { return description_; }

  //! One shoreline piece of one bin: a polyline (closed: its last point
  //! joins its first) of (longitude, latitude) [deg], longitudes in
  //! [-180, 180], with its GSHHG level (1 coast, 2 lake shore, ...).
  struct Piece {
    int level = 0;
    bool closed = false;
    std::vector<std::array<double, 2>> lon_lat;
  };
  //! The pieces of the bins that overlap the box (south, north, west, east
  //! [deg], west <= east, longitudes in [-180, 180]), at most max_points
  //! points in all (then `truncated` is set): for drawing the coastlines.
  std::vector<Piece> pieces(double lat_min, double lat_max, double lon_min, double lon_max,
                            std::size_t max_points, bool* truncated = nullptr) const;

 private:
  struct Segment {
    std::uint32_t first_point = 0;
    std::uint32_t n = 0;
    int level = 0;
    bool closed = false;  //!< a polygon inside the bin (entry = 4): last -> first closes it
  };
  int level_from_corner(std::size_t bin, int corner, double x, double y) const;
  void build(const BinnedShorelineArrays& a);

  std::filesystem::path file_;
  std::string resolution_ = "?";
  std::string description_;
  double bin_deg_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint16_t> node_levels_;  //!< per bin
  std::vector<std::uint32_t> first_segment_;
  std::vector<std::uint32_t> n_segments_;
  std::vector<Segment> segments_;
  std::vector<std::uint16_t> x_, y_;  //!< per point, [0, 65535] across the bin
};

}  // namespace sabat::geo
