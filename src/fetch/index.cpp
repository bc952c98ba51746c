#include "sabat/fetch/index.hpp"

#include <eccodes.h>
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

namespace sabat::fetch {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

bool parse_u64(const std::string& s, std::uint64_t& v) {
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

//! A NOAA LEVEL "N mb" as ecCodes' (typeOfLevel, level), or nullopt.
std::optional<std::pair<std::string, long>> noaa_pressure(const std::string& level) {
  if (level.size() < 4 || level.substr(level.size() - 3) != " mb") return std::nullopt;
  const std::string num = level.substr(0, level.size() - 3);
  char* end = nullptr;
  const double hpa = std::strtod(num.c_str(), &end);
  if (end != num.c_str() + num.size() || !(hpa > 0.0)) return std::nullopt;
  const double pa = hpa * 100.0;
  if (std::fabs(hpa - std::round(hpa)) < 1e-9)
    return std::make_pair(std::string("isobaricInhPa"), std::lround(hpa));
  return std::make_pair(std::string("isobaricInPa"), std::lround(pa));
}

struct SurfaceRule {
  const char* var;
  const char* level;
  const char* short_name;
  const char* level_type;
  long level_value;
};

// The surface and radiation fields of docs/gridded-weather.md "What is
// read", by their NOAA inventory names (wgrib2) and ecCodes keys.
constexpr SurfaceRule kNoaaSurface[] = {
    {"HGT", "surface", "orog", "surface", 0},
    {"PRES", "surface", "sp", "surface", 0},
    {"TMP", "surface", "t", "surface", 0},
    {"TMP", "2 m above ground", "2t", "heightAboveGround", 2},
    {"UGRD", "10 m above ground", "10u", "heightAboveGround", 10},
    {"VGRD", "10 m above ground", "10v", "heightAboveGround", 10},
    {"ULWRF", "top of atmosphere", "ulwrf", "nominalTop", 0},
    {"USWRF", "surface", "uswrf", "surface", 0},
    {"DSWRF", "surface", "dswrf", "surface", 0},
};

const char* noaa_pressure_short(const std::string& var) {
  if (var == "HGT") return "gh";
  if (var == "TMP") return "t";
  if (var == "UGRD") return "u";
  if (var == "VGRD") return "v";
  return nullptr;
}

std::uint64_t read_be(const std::string& b, std::size_t pos, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v = (v << 8) | static_cast<unsigned char>(b[pos + static_cast<std::size_t>(i)]);
  return v;
}

std::string codes_string(codes_handle* h, const char* key) {
  char buf[256];
  size_t len = sizeof buf;
  if (codes_get_string(h, key, buf, &len) != 0) return {};
  return std::string(buf);
}

//! The entries of an index text, one a non-empty line (CR LF or LF): `entry`
//! reads the line numbered n; an index without entries is an input error
//! naming what it is (`kind`).
template <class Entry>
std::vector<IndexEntry> read_lines(const std::string& text, const std::string& url,
                                   const char* kind, Entry&& entry) {
  std::vector<IndexEntry> out;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    IndexEntry e = entry(line, n, out);
    e.line = n;
    out.push_back(std::move(e));
  }
  if (out.empty()) throw InputError(fmt::format("{}: the {} is empty", url, kind));
  return out;
}

}  // namespace

std::vector<IndexEntry> parse_noaa_idx(const std::string& text, const std::string& url) {
  std::vector<IndexEntry> out =
      read_lines(text, url, "inventory", [&](const std::string& line, int n, const auto& before) {
        const auto parts = split(line, ':');
        // N:OFFSET:d=YYYYMMDDHH:VAR:LEVEL:FORECAST[:...]
        if (parts.size() < 6)
          throw InputError(
              fmt::format("{} line {}: '{}': expected N:OFFSET:d=YYYYMMDDHH:VAR:LEVEL:"
                          "FORECAST:",
                          url, n, quote_input(line)));
        IndexEntry e;
        e.record = parts[0];
        if (!parse_u64(parts[1], e.offset))
          throw InputError(fmt::format("{} line {}: offset '{}' is not a non-negative integer", url,
                                       n, quote_input(parts[1])));
        if (parts[2].rfind("d=", 0) != 0)
          throw InputError(fmt::format("{} line {}: '{}': expected the date field d=YYYYMMDDHH",
                                       url, n, quote_input(parts[2])));
        e.var = parts[3];
        e.level = parts[4];
        e.forecast = parts[5];
        if (!before.empty() && e.offset < before.back().offset)
          throw InputError(
              fmt::format("{} line {}: offset {} is before the previous line's {}: an "
                          "inventory lists messages in file order",
                          url, n, e.offset, before.back().offset));
        return e;
      });
  // Lengths: up to the next larger offset; the last message(s) to the end.
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::size_t j = i + 1;
    while (j < out.size() && out[j].offset == out[i].offset) ++j;
    out[i].length = j < out.size() ? out[j].offset - out[i].offset : 0;
  }
  return out;
}

std::vector<IndexEntry> parse_ecmwf_index(const std::string& text, const std::string& url) {
  return read_lines(text, url, "index", [&](const std::string& line, int n, const auto&) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const std::exception& ex) {
      throw InputError(fmt::format("{} line {}: not a JSON object: {}", url, n, ex.what()));
    }
    IndexEntry e;
    e.record = std::to_string(n);
    auto text_of = [&](const char* key, bool required) -> std::string {
      if (!j.contains(key)) {
        if (required)
          throw InputError(
              fmt::format("{} line {}: no key \"{}\" (expected _offset, _length, "
                          "param, levtype)",
                          url, n, key));
        return {};
      }
      const auto& v = j[key];
      if (v.is_string()) return v.get<std::string>();
      if (v.is_number_integer()) return std::to_string(v.get<long long>());
      throw InputError(
          fmt::format("{} line {}: \"{}\" is {}, expected a string", url, n, key, v.dump()));
    };
    auto number_of = [&](const char* key) -> std::uint64_t {
      if (!j.contains(key) || !j[key].is_number_unsigned())
        throw InputError(
            fmt::format("{} line {}: \"{}\" missing or not a non-negative integer", url, n, key));
      return j[key].get<std::uint64_t>();
    };
    e.offset = number_of("_offset");
    e.length = number_of("_length");
    if (e.length == 0) throw InputError(fmt::format("{} line {}: \"_length\" is 0", url, n));
    e.var = text_of("param", true);
    e.level = text_of("levtype", true);
    e.levelist = text_of("levelist", false);
    const std::string num = text_of("number", false);
    if (!num.empty()) {
      std::uint64_t v = 0;
      if (!parse_u64(num, v) || v > 1000)
        throw InputError(fmt::format("{} line {}: \"number\" '{}' is not a member number", url, n,
                                     quote_input(num)));
      e.number = static_cast<int>(v);
    }
    return e;
  });
}

std::vector<ExpectedField> select_noaa(const std::vector<IndexEntry>& entries,
                                       const std::string& url) {
  std::vector<ExpectedField> out;
  std::set<std::string> seen;
  std::set<std::uint64_t> offsets;
  std::map<std::string, int> pressure_count;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const IndexEntry& e = entries[i];
    ExpectedField f;
    bool wanted = false;
    if (const char* sn = noaa_pressure_short(e.var); sn != nullptr) {
      if (auto p = noaa_pressure(e.level)) {
        f.short_name = sn;
        f.level_type = p->first;
        f.level = p->second;
        wanted = true;
        ++pressure_count[e.var];
      }
    }
    if (!wanted) {
      for (const SurfaceRule& r : kNoaaSurface) {
        if (e.var == r.var && e.level == r.level) {
          f.short_name = r.short_name;
          f.level_type = r.level_type;
          f.level = r.level_value;
          wanted = true;
        }
      }
    }
    if (!wanted) continue;
    const std::string key = e.var + ":" + e.level;
    if (!seen.insert(key).second) continue;
    if (!offsets.insert(e.offset).second) continue;  // second field of a message already taken
    // The message's first field (N.1, or N) is what ecCodes decodes first.
    std::size_t first = i;
    while (first > 0 && entries[first - 1].offset == e.offset) --first;
    if (first != i) {
      const IndexEntry& head = entries[first];
      const char* sn = noaa_pressure_short(head.var);
      auto p = noaa_pressure(head.level);
      if (sn != nullptr && p) {
        f.short_name = sn;
        f.level_type = p->first;
        f.level = p->second;
      } else {
        f.short_name.clear();  // a message led by a field sabat does not map: keys not checked
        f.level_type.clear();
      }
    }
    f.label = fmt::format("{} (line {} of the inventory)", key, e.line);
    f.offset = e.offset;
    f.length = e.length;
    out.push_back(std::move(f));
  }
  for (const char* v : {"HGT", "TMP", "UGRD", "VGRD"})
    if (pressure_count[v] == 0)
      throw RunError(
          fmt::format("{}: no {} on pressure levels (\"N mb\") in the inventory: sabat "
                      "needs HGT, TMP, UGRD and VGRD on pressure levels",
                      url, v));
  return out;
}

std::vector<ExpectedField> select_ecmwf(const std::vector<IndexEntry>& entries,
                                        const std::set<int>& members, const std::string& url) {
  static const std::set<std::string> kPl = {"gh", "t", "u", "v"};
  static const std::set<std::string> kSfc = {"sp", "2t", "10u", "10v", "skt", "z"};
  std::vector<ExpectedField> out;
  std::map<std::string, int> pl_count;
  std::set<int> numbers;
  for (const IndexEntry& e : entries) {
    numbers.insert(e.number);
    if (!members.empty() && members.count(e.number) == 0) continue;
    ExpectedField f;
    if (e.level == "pl" && kPl.count(e.var)) {
      std::uint64_t lev = 0;
      if (!parse_u64(e.levelist, lev))
        throw InputError(fmt::format("{} line {}: pressure-level field {} without a levelist", url,
                                     e.line, e.var));
      f.short_name = e.var;
      f.level_type = "isobaricInhPa";
      f.level = static_cast<long>(lev);
      ++pl_count[e.var];
    } else if (e.level == "sfc" && kSfc.count(e.var)) {
      f.short_name = e.var;
    } else {
      continue;
    }
    f.number = e.number;
    f.label = fmt::format("{} {}{}{} (line {} of the index)", e.var, e.level,
                          e.levelist.empty() ? "" : " " + e.levelist,
                          e.number ? fmt::format(" number {}", e.number) : "", e.line);
    f.offset = e.offset;
    f.length = e.length;
    out.push_back(std::move(f));
  }
  for (int m : members)
    if (numbers.count(m) == 0)
      throw InputError(fmt::format("{}: member (number) {} is not in the index (numbers {}..{})",
                                   url, m, *numbers.begin(), *numbers.rbegin()));
  for (const char* v : {"gh", "t", "u", "v"})
    if (pl_count[v] == 0)
      throw RunError(
          fmt::format("{}: no {} on pressure levels (levtype pl) in the index: sabat "
                      "needs gh, t, u and v on pressure levels",
                      url, v));
  std::sort(out.begin(), out.end(),
            [](const ExpectedField& a, const ExpectedField& b) { return a.offset < b.offset; });
  return out;
}

std::vector<RangeRequest> merge_ranges(std::vector<ExpectedField> fields,
                                       std::uint64_t max_gap_bytes) {
  std::sort(fields.begin(), fields.end(),
            [](const ExpectedField& a, const ExpectedField& b) { return a.offset < b.offset; });
  std::vector<RangeRequest> out;
  for (ExpectedField& f : fields) {
    const std::uint64_t last = f.length == 0 ? kOpenEnd : f.offset + f.length - 1;
    if (!out.empty() && out.back().range.last != kOpenEnd &&
        out.back().range.last + 1 <= f.offset &&
        f.offset - (out.back().range.last + 1) <= max_gap_bytes) {
      out.back().range.last = last;
    } else {
      out.push_back({{f.offset, last}, {}});
    }
    out.back().fields.push_back(std::move(f));
  }
  return out;
}

std::string verify_messages(const std::string& bytes, const RangeRequest& request,
                            const std::string& url) {
  std::string kept;
  const std::string span =
      request.range.last == kOpenEnd
          ? fmt::format("{} bytes {}-", url, request.range.first)
          : fmt::format("{} bytes {}-{}", url, request.range.first, request.range.last);
  std::size_t end_of_previous = 0;
  for (const ExpectedField& f : request.fields) {
    const std::size_t pos = static_cast<std::size_t>(f.offset - request.range.first);
    auto fail = [&](const std::string& what) {
      throw RunError(fmt::format("{}: the message at offset {} {}; the index says {} is there",
                                 span, f.offset, what, f.label));
    };
    if (pos < end_of_previous) fail("overlaps the previous message");
    if (pos + 16 > bytes.size() || bytes.compare(pos, 4, "GRIB") != 0)
      fail("does not start with 'GRIB'");
    const int edition = static_cast<unsigned char>(bytes[pos + 7]);
    std::uint64_t total = 0;
    if (edition == 2)
      total = read_be(bytes, pos + 8, 8);
    else if (edition == 1)
      total = read_be(bytes, pos + 4, 3);
    else
      fail(fmt::format("has GRIB edition {}", edition));
    if (f.length != 0 && total != f.length)
      fail(fmt::format("is {} bytes long, the index's extent is {}", total, f.length));
    if (pos + total > bytes.size() || total < 8 || bytes.compare(pos + total - 4, 4, "7777") != 0)
      fail(fmt::format("of {} bytes does not end with '7777' within the {} bytes received", total,
                       bytes.size()));
    std::unique_ptr<codes_handle, decltype(&codes_handle_delete)> h(
        codes_handle_new_from_message(nullptr, bytes.data() + pos, total), &codes_handle_delete);
    if (!h) fail("cannot be decoded by ecCodes");
    if (!f.short_name.empty()) {
      const std::string sn = codes_string(h.get(), "shortName");
      const std::string lt = codes_string(h.get(), "typeOfLevel");
      long lev = 0;
      codes_get_long(h.get(), "level", &lev);
      if (sn != f.short_name || (!f.level_type.empty() && (lt != f.level_type || lev != f.level)))
        fail(fmt::format("decodes as {} {} {}, expected {} {} {}", sn, lt, lev, f.short_name,
                         f.level_type, f.level));
    }
    if (f.number >= 0) {
      long num = 0;
      if (codes_get_long(h.get(), "number", &num) != 0) num = 0;
      if (num != f.number) fail(fmt::format("is ensemble member {}, expected {}", num, f.number));
    }
    end_of_previous = pos + static_cast<std::size_t>(total);
    kept.append(bytes, pos, static_cast<std::size_t>(total));
  }
  if (end_of_previous != bytes.size())
    throw RunError(fmt::format("{}: {} bytes received, the messages of the index end at byte {}",
                               span, bytes.size(), end_of_previous));
  return kept;
}

}  // namespace sabat::fetch

namespace sabat::fetch {

namespace {

double wrap360(double x) {
  x = std::fmod(x, 360.0);
  return x < 0.0 ? x + 360.0 : x;
}

}  // namespace

// Long function: one pass over the messages, each field cropped and repacked with ecCodes keys in
// order.
std::string crop_grib(const std::string& grib, double north, double west, double south, double east,
                      const std::string& what) {
  std::FILE* f = fmemopen(const_cast<char*>(grib.data()), grib.size(), "rb");
  if (f == nullptr) throw RunError(fmt::format("{}: cannot read the GRIB bytes (fmemopen)", what));
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(f, &std::fclose);
  // Every field of a multi-field message (GFS u/v) becomes one message.
  codes_grib_multi_support_on(nullptr);
  std::string out;
  int err = 0;
  int n = 0;
  while (true) {
    codes_handle* raw = codes_handle_new_from_file(nullptr, f, PRODUCT_GRIB, &err);
    if (raw == nullptr) break;
    std::unique_ptr<codes_handle, decltype(&codes_handle_delete)> h(raw, &codes_handle_delete);
    ++n;
    const std::string grid = codes_string(h.get(), "gridType");
    const std::string label =
        fmt::format("{} field {} ({} {})", what, n, codes_string(h.get(), "shortName"),
                    codes_string(h.get(), "typeOfLevel"));
    if (grid != "regular_ll")
      throw RunError(
          fmt::format("{}: grid type '{}', --region crops regular_ll grids only", label, grid));
    long ni = 0, nj = 0, ineg = 0, jcons = 0;
    double lat0 = 0, lat1 = 0, lon0 = 0, lon1 = 0;
    codes_get_long(h.get(), "Ni", &ni);
    codes_get_long(h.get(), "Nj", &nj);
    codes_get_long(h.get(), "iScansNegatively", &ineg);
    codes_get_long(h.get(), "jPointsAreConsecutive", &jcons);
    codes_get_double(h.get(), "latitudeOfFirstGridPointInDegrees", &lat0);
    codes_get_double(h.get(), "latitudeOfLastGridPointInDegrees", &lat1);
    codes_get_double(h.get(), "longitudeOfFirstGridPointInDegrees", &lon0);
    codes_get_double(h.get(), "longitudeOfLastGridPointInDegrees", &lon1);
    if (ineg != 0 || jcons != 0 || ni < 2 || nj < 2)
      throw RunError(
          fmt::format("{}: a scanning mode or size --region does not crop (Ni {}, Nj "
                      "{}, iScansNegatively {}, jPointsAreConsecutive {})",
                      label, ni, nj, ineg, jcons));
    const double dlat = (lat1 - lat0) / static_cast<double>(nj - 1);
    const double tol = std::fabs(dlat) * (1.0 - 1e-6);
    std::vector<long> rows;
    for (long j = 0; j < nj; ++j) {
      const double lat = lat0 + dlat * static_cast<double>(j);
      if (lat >= south - tol && lat <= north + tol) rows.push_back(j);
    }
    double span = wrap360(lon1 - lon0);
    if (span < 1e-9) span = 360.0;
    const double dlon = span / static_cast<double>(ni - 1);
    const bool periodic = std::fabs(dlon * static_cast<double>(ni) - 360.0) < 1e-3;
    double width = east - west;
    if (width <= 0.0) width += 360.0;
    long i0 = static_cast<long>(std::floor(wrap360(west - lon0) / dlon + 1e-9));
    long i1 = static_cast<long>(std::ceil((wrap360(west - lon0) + width) / dlon - 1e-9));
    if (periodic && i1 - i0 + 1 >= ni) {
      i0 = 0;
      i1 = ni - 1;
    }
    if (!periodic) {
      i1 = std::min(i1, ni - 1);
      if (i0 > ni - 1) i0 = ni;  // misses
    }
    if (rows.empty() || i0 > i1)
      throw RunError(
          fmt::format("{}: the box N {} W {} S {} E {} misses the grid (latitudes {} .. "
                      "{}, longitudes {} .. {})",
                      label, north, west, south, east, lat0, lat1, lon0, lon1));
    size_t count = 0;
    codes_get_size(h.get(), "values", &count);
    std::vector<double> v(count);
    if (count != static_cast<size_t>(ni * nj) ||
        codes_get_double_array(h.get(), "values", v.data(), &count) != 0)
      throw RunError(fmt::format("{}: cannot decode {} values", label, ni * nj));
    const long nc = i1 - i0 + 1;
    std::vector<double> w;
    w.reserve(rows.size() * static_cast<std::size_t>(nc));
    for (long j : rows)
      for (long i = i0; i <= i1; ++i) w.push_back(v[static_cast<std::size_t>(j * ni + (i % ni))]);
    std::unique_ptr<codes_handle, decltype(&codes_handle_delete)> c(codes_handle_clone(h.get()),
                                                                    &codes_handle_delete);
    if (!c) throw RunError(fmt::format("{}: cannot copy the message", label));
    const double first_lon = wrap360(lon0 + static_cast<double>(i0) * dlon);
    const double last_lon = wrap360(lon0 + static_cast<double>(i1) * dlon);
    int e = 0;
    e |= codes_set_long(c.get(), "Ni", nc);
    e |= codes_set_long(c.get(), "Nj", static_cast<long>(rows.size()));
    e |= codes_set_double(c.get(), "latitudeOfFirstGridPointInDegrees",
                          lat0 + dlat * static_cast<double>(rows.front()));
    e |= codes_set_double(c.get(), "latitudeOfLastGridPointInDegrees",
                          lat0 + dlat * static_cast<double>(rows.back()));
    e |= codes_set_double(c.get(), "longitudeOfFirstGridPointInDegrees", first_lon);
    e |= codes_set_double(c.get(), "longitudeOfLastGridPointInDegrees", last_lon);
    // Simple packing with the field's decimal scale and 32 bits per value:
    // the decoded values (integers times 10^-D) are stored exactly (ecCodes'
    // repacking of complex spatial differencing changed some GFS fields).
    size_t plen = std::strlen("grid_simple");
    e |= codes_set_string(c.get(), "packingType", "grid_simple", &plen);
    e |= codes_set_long(c.get(), "bitsPerValue", 32);
    e |= codes_set_double_array(c.get(), "values", w.data(), w.size());
    const void* msg = nullptr;
    size_t len = 0;
    if (e != 0 || codes_get_message(c.get(), &msg, &len) != 0)
      throw RunError(fmt::format("{}: ecCodes could not write the cropped message", label));
    out.append(static_cast<const char*>(msg), len);
  }
  if (err != 0 || n == 0)
    throw RunError(fmt::format("{}: cannot read its GRIB messages for --region ({})", what,
                               codes_get_error_message(err)));
  return out;
}

}  // namespace sabat::fetch
