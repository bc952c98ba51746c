#include "harness.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include <unistd.h>

#include <fstream>

#include "sabat/atmosphere/grid.hpp"
#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/core/error.hpp"
#include "sabat/ensemble/checkpoint.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/run_buffer.hpp"
#include "sabat/fetch/index.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/forecast/campaign.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/geo/polygon.hpp"
#include "sabat/track/telemetry.hpp"
#include "sabat/window/config.hpp"

namespace sabat::fuzz {

namespace {

[[noreturn]] void property_failed(const std::string& what) {
  std::fprintf(stderr, "sabat fuzz: property violated: %s\n", printable(what).c_str());
  std::abort();
}

std::string as_string(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

//! Reads the bytes as one sounding layout (forced, so that each reader is
//! fuzzed on its own, not only the one detection would pick) and builds a
//! profile from every sounding. Properties: a profile that builds has a
//! finite, positive T, p and rho and a finite wind at every altitude from
//! 1 km below its bottom to 20 km above its top; inside the data T stays
//! within the readers' bounds (100-400 K).
void sounding(const std::uint8_t* data, std::size_t size,
              std::optional<atmosphere::SoundingFormat> format) {
  std::vector<atmosphere::Sounding> all;
  try {
    all = atmosphere::parse_sounding_bytes(as_string(data, size), "fuzz.txt", format);
  } catch (const InputError&) {
    return;
  }
  if (all.empty()) property_failed("a sounding file was accepted with no sounding");
  for (const auto& s : all) {
    if (s.levels.empty()) property_failed("a sounding was accepted with no level");
    try {
      const atmosphere::SoundingProfile p(s);
      const double lo = p.bottom_m() - 1000.0, hi = p.top_m() + 20000.0;
      for (int k = 0; k <= 64; ++k) {
        const double h = lo + (hi - lo) * k / 64.0;
        const atmosphere::AirState a = p.at(h, 0.0, 0.0, 0.0);
        if (!(std::isfinite(a.T) && a.T > 0.0 && std::isfinite(a.p) && a.p > 0.0 &&
              std::isfinite(a.rho) && a.rho > 0.0 && std::isfinite(a.wind_e) &&
              std::isfinite(a.wind_n)))
          property_failed("profile gives a non-physical state at h = " + std::to_string(h));
        if (h >= p.bottom_m() && h <= p.top_m() && !(a.T >= 100.0 && a.T <= 400.0))
          property_failed("profile temperature outside the data bounds at h = " +
                          std::to_string(h));
      }
    } catch (const InputError&) {
    }
  }
}

void wyoming_list(const std::uint8_t* d, std::size_t n) {
  sounding(d, n, atmosphere::SoundingFormat::WyomingList);
}
void wyoming_csv(const std::uint8_t* d, std::size_t n) {
  sounding(d, n, atmosphere::SoundingFormat::WyomingCsv);
}
void wyoming_derived_csv(const std::uint8_t* d, std::size_t n) {
  sounding(d, n, atmosphere::SoundingFormat::WyomingDerivedCsv);
}
void igra2(const std::uint8_t* d, std::size_t n) {
  sounding(d, n, atmosphere::SoundingFormat::Igra2);
}
//! Layout detection, gzip and BOM handling included (as a file is read).
void sounding_any(const std::uint8_t* d, std::size_t n) {
  sounding(d, n, std::nullopt);
}

//! gzip: the decompressed data of an accepted stream recompress... is not
//! checked (zlib is trusted); what is checked is that a stream accepted once
//! is accepted again with the same result, and that any cut of it is refused.
void gzip(const std::uint8_t* d, std::size_t n) {
  const std::string_view in(reinterpret_cast<const char*>(d), n);
  std::string out;
  try {
    out = atmosphere::gunzip(in, "fuzz.gz");
  } catch (const InputError&) {
    return;
  }
  if (atmosphere::gunzip(in, "fuzz.gz") != out) property_failed("gunzip is not deterministic");
  // Every accepted stream ends with an 8-byte trailer: without it, refused.
  if (n < 18) property_failed("an accepted gzip stream is shorter than header + trailer");
  try {
    atmosphere::gunzip(in.substr(0, n - 1), "fuzz.gz");
    property_failed("a gzip stream cut by one byte was accepted");
  } catch (const InputError&) {
  }
}

void toml_flight(const std::uint8_t* d, std::size_t n) {
  flight::FlightConfig c;
  try {
    c = flight::parse_flight_toml(as_string(d, n), "fuzz.toml", "/nonexistent");
  } catch (const InputError&) {
    return;
  }
  // The echo of an accepted configuration reads back to itself.
  const std::string echo = flight::to_toml(c);
  try {
    const flight::FlightConfig again = flight::parse_flight_toml(echo, "echo.toml", "/nonexistent");
    if (flight::to_toml(again) != echo) property_failed("flight echo does not read back to itself");
  } catch (const InputError& e) {
    property_failed(std::string("flight echo is refused: ") + e.what());
  }
}

void toml_ensemble(const std::uint8_t* d, std::size_t n) {
  try {
    (void)ensemble::parse_ensemble_toml(as_string(d, n), "fuzz.toml", "/nonexistent");
  } catch (const InputError&) {
  }
}

void toml_window(const std::uint8_t* d, std::size_t n) {
  try {
    (void)window::parse_window_toml(as_string(d, n), "fuzz.toml", "/nonexistent");
  } catch (const InputError&) {
  }
}

//! A campaign file (sabat forecast): its own tables, then the window part.
void toml_campaign(const std::uint8_t* d, std::size_t n) {
  try {
    (void)forecast::parse_campaign(as_string(d, n), "/nonexistent/fuzz.toml");
  } catch (const InputError&) {
  }
}

//! GeoJSON: an accepted area answers contains() for points around the
//! globe, poles and antimeridian included, without failing.
void geojson(const std::uint8_t* d, std::size_t n) {
  geo::Area a;
  try {
    a = geo::parse_geojson(as_string(d, n), "fuzz.geojson");
  } catch (const InputError&) {
    return;
  }
  if (a.polygons.empty()) property_failed("an area was accepted without a polygon");
  for (double lat = -90.0; lat <= 90.0; lat += 22.5)
    for (double lon = -540.0; lon <= 540.0; lon += 45.0) (void)a.contains(lat, lon);
}

//! Structured input for the shoreline: the bytes are decoded into the
//! variables of a binned GSHHS file (a small bin grid; counts, indices and
//! coordinates taken from the bytes, sometimes out of range on purpose), then
//! level() is asked at points taken from the bytes. Reading the netCDF
//! container itself is libhdf5's job and is not fuzzed here.
class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::uint8_t u8() { return i_ < n_ ? d_[i_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16()) | (std::uint32_t{u16()} << 16); }
  bool more() const { return i_ < n_; }

 private:
  const std::uint8_t* d_;
  std::size_t n_, i_ = 0;
};

double maybe_wild(Bytes& b, double v) {
  // One value in 32 is replaced by one a corrupt file could hold.
  static const double kWild[] = {-1.0, 0.5, 1e300, -1e300, NAN, INFINITY, 4294967296.0, -32769.0};
  const std::uint8_t r = b.u8();
  return r < 8 ? kWild[r] : v;
}

void gshhg(const std::uint8_t* d, std::size_t n) {
  Bytes b(d, n);
  geo::BinnedShorelineArrays a;
  const int nx = 2 * (1 + b.u8() % 4);  // 2..8 bins around the globe
  a.n_bins_lon = maybe_wild(b, nx);
  a.n_bins_lat = maybe_wild(b, nx / 2);
  a.bin_size_minutes = maybe_wild(b, 21600.0 / nx);
  const int n_bins = nx * (nx / 2);
  const int n_points = b.u8() % 64;
  const int n_seg = b.u8() % 16;
  for (int i = 0; i < n_points; ++i) {
    a.dx.push_back(maybe_wild(b, static_cast<std::int16_t>(b.u16())));
    a.dy.push_back(maybe_wild(b, static_cast<std::int16_t>(b.u16())));
  }
  for (int s = 0; s < n_seg; ++s) {
    const std::uint32_t npts = b.u8() % 8, level = b.u8() % 8, entry = b.u8() % 5,
                        exit = b.u8() % 5;
    a.segment_info.push_back(maybe_wild(b, (npts << 9) | (level << 6) | (entry << 3) | exit));
    a.segment_start.push_back(maybe_wild(b, n_points ? b.u8() % n_points : 0));
  }
  int next = 0;
  for (int k = 0; k < n_bins; ++k) {
    a.node_levels.push_back(maybe_wild(b, b.u16() & 0x0FFF));
    const int count = n_seg ? b.u8() % (n_seg - next + 1) : 0;
    a.first_segment.push_back(maybe_wild(b, next));
    a.n_segments.push_back(maybe_wild(b, count));
    next = std::min(n_seg, next + count);
  }
  try {
    const geo::Shoreline s(a, "fuzz.nc");
    while (b.more()) {
      const double lat = -90.0 + 180.0 * b.u16() / 65535.0;
      const double lon = -360.0 + 720.0 * b.u16() / 65535.0;
      const int level = s.level(lat, lon);
      if (level < 0 || level > 7) property_failed("shoreline level out of 0..7");
    }
  } catch (const InputError&) {
  }
}

//! The bytes as a weather file on disk (the readers take a path: ecCodes
//! reads a FILE*, netcdf-c opens the file itself), in the temporary folder,
//! one file per process, rewritten for every input.
std::string weather_file(const std::uint8_t* d, std::size_t n) {
  static const std::string path = [] {
    const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return std::string(dir) + "/sabat-fuzz-weather-" + std::to_string(::getpid());
  }();
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(d), static_cast<std::streamsize>(n));
  return path;
}

//! A gridded dataset that loads gives, for its first member and valid time
//! at the middle of its grid, a finite positive T, p and rho and a finite
//! wind from 1 km below sea level to 60 km, T within the grid readers'
//! bounds (100-400 K) between the lowest and the highest level; a NaN
//! position is a NumericalError, not a crash.
void grid(const std::uint8_t* d, std::size_t n) {
  atmosphere::GridOptions o;
  o.files = {weather_file(d, n)};
  o.grib_decoder_process = false;  // ecCodes in this process: its crashes are findings
  std::shared_ptr<const atmosphere::GridDataset> ds;
  try {
    ds = atmosphere::GridDataset::load(o);
  } catch (const InputError&) {
    return;
  }
  if (ds->members().empty() || ds->times_unix().empty() || ds->pressures_Pa().size() < 2)
    property_failed("a grid was accepted without a member, a time or two levels");
  const atmosphere::GridGeometry& g = ds->geometry();
  const double lat = g.lat0 + 0.5 * (g.nlat - 1) * g.dlat;
  const double lon = g.lon0 + 0.5 * (g.nlon - 1) * g.dlon;
  const double t = ds->times_unix().front();
  try {
    const atmosphere::GridAtmosphere a(ds, ds->members().front(), lat, lon, t, 0.0);
    constexpr double kD2R = 0.017453292519943295;
    for (int k = 0; k <= 61; ++k) {
      const double h = -1000.0 + 1000.0 * k;
      const atmosphere::AirState s = a.at(h, lat * kD2R, lon * kD2R, t);
      if (!(std::isfinite(s.T) && s.T > 0.0 && std::isfinite(s.p) && s.p > 0.0 &&
            std::isfinite(s.rho) && s.rho >= 0.0 && std::isfinite(s.wind_e) &&
            std::isfinite(s.wind_n)))
        property_failed("grid gives a non-physical state at h = " + std::to_string(h));
      if (!s.extrapolated && !(s.T >= 100.0 && s.T <= 400.0))
        property_failed("grid temperature outside 100-400 K inside the data at h = " +
                        std::to_string(h));
    }
    try {
      (void)a.at(1000.0, NAN, lon * kD2R, t);
      property_failed("a NaN latitude was accepted by the grid");
    } catch (const NumericalError&) {
    }
  } catch (const InputError&) {
  }
}

//! GRIB: the bytes as a GRIB file (inputs that start as a NetCDF file are
//! the netcdf target's).
void grib(const std::uint8_t* d, std::size_t n) {
  const std::string_view head(reinterpret_cast<const char*>(d), std::min<std::size_t>(n, 4));
  if (head.substr(0, 3) == "CDF" || head == "\x89HDF") return;
  grid(d, n);
}

//! NetCDF classic (CDF1, CDF2, CDF5: netcdf-c's own parser). The netCDF-4
//! container (HDF5) is libhdf5's and is not fuzzed here.
void netcdf(const std::uint8_t* d, std::size_t n) {
  if (n < 4 || std::string_view(reinterpret_cast<const char*>(d), 3) != "CDF") return;
  grid(d, n);
}

//! Checkpoints. First byte even: the bytes are a checkpoint file as read
//! back (scan_checkpoint). Odd: they are made into a valid header and
//! records with correct checksums (the fuzzer cannot forge FNV-1a), each
//! payload then read as a member image for grids and tracks whose sizes
//! come from the bytes, so that the member-image reader (run_buffer) is
//! reached. Properties: the scan keeps a prefix of the file; every record
//! with a correct checksum is kept; a record refused is a RunError.
void checkpoint(const std::uint8_t* d, std::size_t n) {
  if (n == 0) return;
  Bytes b(d + 1, n - 1);
  std::vector<std::byte> file;
  std::size_t made = 0;
  std::size_t n_grid = 0, n_track = 0;
  if ((d[0] & 1) == 0) {
    file.assign(reinterpret_cast<const std::byte*>(d + 1),
                reinterpret_cast<const std::byte*>(d + n));
  } else {
    n_grid = b.u8();
    n_track = b.u8() % 64;
    file = ensemble::checkpoint_header({0x1234, "fuzz"});
    while (b.more()) {
      const std::uint64_t key = b.u8() % 3;
      std::size_t len = b.u16();
      std::vector<std::byte> payload;
      while (len-- > 0 && b.more()) payload.push_back(static_cast<std::byte>(b.u8()));
      const std::vector<std::byte> rec = ensemble::checkpoint_record(key, payload);
      file.insert(file.end(), rec.begin(), rec.end());
      ++made;
    }
  }
  const ensemble::CheckpointScan s = ensemble::scan_checkpoint(file);
  if (s.good > file.size() || s.dropped_bytes != (s.header ? file.size() - s.good : 0))
    property_failed("checkpoint scan keeps more than the file");
  std::size_t listed = 0;
  for (const auto& [key, images] : s.records) listed += images.size();
  if (listed != s.count || (!s.header && s.count != 0))
    property_failed("checkpoint scan counts records it does not hold");
  if ((d[0] & 1) != 0 && (!s.header || s.count != made || s.dropped_bytes != 0))
    property_failed("a checkpoint of valid records was not read back whole");
  for (const auto& [key, images] : s.records)
    for (const std::vector<std::byte>& image : images) {
      ensemble::EnsembleRun r;
      r.n_grid = n_grid;
      r.n_track = n_track;
      try {
        ensemble::append_packed_members(image, r);
      } catch (const RunError&) {
        continue;
      }
      if (r.altitude_m.size() != r.members.size() * n_grid ||
          r.track_lat_deg.size() != r.members.size() * n_track)
        property_failed("a member image gives arrays of the wrong size");
    }
}

//! Telemetry (CSV, NMEA, APRS; the format detected, or forced by the first
//! byte). A date is given so that undated NMEA and APRS rows are read too.
//! Properties: every accepted fix has a finite time, a latitude in
//! [-90, 90], a finite longitude and altitude and a source line within the
//! text; the fixes are strictly increasing in time; every line read is
//! accepted or rejected at most once.
void telemetry(const std::uint8_t* d, std::size_t n) {
  if (n == 0) return;
  static const track::TelemetryFormat formats[] = {
      track::TelemetryFormat::Auto, track::TelemetryFormat::Csv, track::TelemetryFormat::Nmea,
      track::TelemetryFormat::Aprs};
  track::TelemetryOptions o;
  o.format = formats[d[0] % 4];
  o.date_unix = 1575158400.0;  // 2019-12-01 00:00 UTC
  track::Telemetry t;
  try {
    t = track::parse_telemetry(as_string(d + 1, n - 1), "fuzz.csv", o);
  } catch (const InputError&) {
    return;
  }
  double last = -std::numeric_limits<double>::infinity();
  for (const track::Fix& f : t.fixes) {
    if (!std::isfinite(f.time_unix) || !(f.lat_deg >= -90.0 && f.lat_deg <= 90.0) ||
        !std::isfinite(f.lon_deg) || !std::isfinite(f.altitude_m))
      property_failed("telemetry: a fix with a non-finite or impossible position was accepted");
    if (!(f.time_unix > last)) property_failed("telemetry: fixes not increasing in time");
    if (f.line == 0 || f.line > t.lines) property_failed("telemetry: a fix from no line");
    last = f.time_unix;
  }
  if (t.fixes.size() + t.rejected.size() > t.lines)
    property_failed("telemetry: more rows accepted and rejected than lines read");
}

//! The index files of `sabat fetch` (first byte even: a NOAA .idx, odd: an
//! ECMWF .index). Properties: the entries come in the order of their
//! lines, NOAA offsets do not decrease and every NOAA length reaches the
//! next larger offset exactly (0, to the end of the file, for the last).
void fetch_index(const std::uint8_t* d, std::size_t n) {
  if (n == 0) return;
  const bool noaa = (d[0] & 1) == 0;
  std::vector<fetch::IndexEntry> e;
  try {
    e = noaa ? fetch::parse_noaa_idx(as_string(d + 1, n - 1), "fuzz.idx")
             : fetch::parse_ecmwf_index(as_string(d + 1, n - 1), "fuzz.index");
  } catch (const InputError&) {
    return;
  }
  for (std::size_t k = 1; k < e.size(); ++k) {
    if (e[k].line <= e[k - 1].line) property_failed("index: entries out of line order");
    if (noaa && e[k].offset < e[k - 1].offset) property_failed("index: NOAA offsets decrease");
  }
  if (!noaa) return;
  // Sub-messages ("3", "3.2") share their offset: a length reaches the next
  // larger offset, or is 0 (to the end of the file) for the last message.
  for (std::size_t k = 0; k < e.size(); ++k) {
    std::size_t j = k + 1;
    while (j < e.size() && e[j].offset == e[k].offset) ++j;
    const std::uint64_t want = j < e.size() ? e[j].offset - e[k].offset : 0;
    if (e[k].length != want)
      property_failed("index: a NOAA length does not reach the next message");
  }
}

}  // namespace

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {{"wyoming_list", wyoming_list},
                                        {"wyoming_csv", wyoming_csv},
                                        {"wyoming_derived_csv", wyoming_derived_csv},
                                        {"igra2", igra2},
                                        {"sounding_any", sounding_any},
                                        {"gzip", gzip},
                                        {"toml_flight", toml_flight},
                                        {"toml_ensemble", toml_ensemble},
                                        {"toml_window", toml_window},
                                        {"toml_campaign", toml_campaign},
                                        {"geojson", geojson},
                                        {"gshhg", gshhg},
                                        {"grib", grib},
                                        {"netcdf", netcdf},
                                        {"checkpoint", checkpoint},
                                        {"telemetry", telemetry},
                                        {"fetch_index", fetch_index}};
  return t;
}

Harness find(const std::string& name) {
  for (const Target& t : targets())
    if (name == t.name) return t.run;
  return nullptr;
}

}  // namespace sabat::fuzz
