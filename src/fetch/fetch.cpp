#include "sabat/fetch/fetch.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <ctime>
#include <nlohmann/json.hpp>
#include <set>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/fetch/cache.hpp"
#include "sabat/fetch/index.hpp"
#include "sabat/io/output_file.hpp"
#include "soundings.hpp"

namespace fs = std::filesystem;

namespace sabat::fetch {

namespace {

constexpr double kCycleStep_s = 6.0 * 3600.0;

enum class Kind { Gfs, Gfs0p50, Gefs, Ecmwf, EcmwfEns };

struct SourceInfo {
  const char* name;
  Kind kind;
  const char* default_base;
  int max_member;  //!< -1: no members
  int max_step_h;
};

// Default server roots (docs/fetch.md): NOMADS for NCEP, ECMWF's own data
// portal. Both layouts are also served by public cloud mirrors: --base-url.
constexpr SourceInfo kSources[] = {
    {"gfs", Kind::Gfs, "https://nomads.ncep.noaa.gov/pub/data/nccf/com/gfs/prod", -1, 384},
    {"gfs-0p50", Kind::Gfs0p50, "https://nomads.ncep.noaa.gov/pub/data/nccf/com/gfs/prod", -1, 384},
    {"gefs", Kind::Gefs, "https://nomads.ncep.noaa.gov/pub/data/nccf/com/gens/prod", 30, 384},
    {"ecmwf", Kind::Ecmwf, "https://data.ecmwf.int/forecasts", -1, 360},
    {"ecmwf-ens", Kind::EcmwfEns, "https://data.ecmwf.int/forecasts", 50, 360},
};

const SourceInfo& source_info(const std::string& name) {
  for (const SourceInfo& s : kSources)
    if (name == s.name) return s;
  std::string names;
  for (const SourceInfo& s : kSources) names += (names.empty() ? "" : ", ") + std::string(s.name);
  names += ", era5, wyoming, igra2";
  throw InputError(fmt::format("sabat fetch: unknown source '{}': expected one of {}",
                               quote_input(name), names));
}

//! One part of a product: a GRIB file on the server and its index.
struct Part {
  std::string url;
  std::string index_url;
};

//! One output file: the selected messages of its parts, concatenated.
struct Product {
  std::string name;
  std::vector<Part> parts;
  int step_h = 0;
  int member = 0;
};

std::string ymd(const CivilTime& c) {
  return fmt::format("{:04d}{:02d}{:02d}", c.year, c.month, c.day);
}

std::string trim_slash(std::string s) {
  while (!s.empty() && s.back() == '/') s.pop_back();
  return s;
}

std::vector<Product> products(const SourceInfo& src, const std::string& base, double cycle,
                              const std::vector<int>& steps, const std::vector<int>& members) {
  const CivilTime c = civil_time(cycle);
  const std::string d = ymd(c);
  const std::string hh = fmt::format("{:02d}", c.hour);
  std::vector<Product> out;
  for (int step : steps) {
    const std::string fff = fmt::format("{:03d}", step);
    switch (src.kind) {
      case Kind::Gfs:
      case Kind::Gfs0p50: {
        // gfs.YYYYMMDD/HH/atmos/gfs.tHHz.pgrb2.0p25.fFFF (pgrb2full.0p50)
        const std::string file = src.kind == Kind::Gfs
                                     ? fmt::format("gfs.t{}z.pgrb2.0p25.f{}", hh, fff)
                                     : fmt::format("gfs.t{}z.pgrb2full.0p50.f{}", hh, fff);
        const std::string url = fmt::format("{}/gfs.{}/{}/atmos/{}", base, d, hh, file);
        out.push_back(
            {fmt::format("gfs.{}.{}.grib2", d, file.substr(4)), {{url, url + ".idx"}}, step, 0});
        break;
      }
      case Kind::Gefs:
        for (int m : members) {
          // gefs.YYYYMMDD/HH/atmos/pgrb2ap5/gepNN.tHHz.pgrb2a.0p50.fFFF and
          // pgrb2bp5/...pgrb2b...; gec00 the control.
          const std::string who = m == 0 ? "gec00" : fmt::format("gep{:02d}", m);
          const std::string dir = fmt::format("{}/gefs.{}/{}/atmos", base, d, hh);
          const std::string a =
              fmt::format("{}/pgrb2ap5/{}.t{}z.pgrb2a.0p50.f{}", dir, who, hh, fff);
          const std::string b =
              fmt::format("{}/pgrb2bp5/{}.t{}z.pgrb2b.0p50.f{}", dir, who, hh, fff);
          out.push_back({fmt::format("gefs.{}.{}.t{}z.pgrb2.0p50.f{}.grib2", d, who, hh, fff),
                         {{a, a + ".idx"}, {b, b + ".idx"}},
                         step,
                         m});
        }
        break;
      case Kind::Ecmwf:
      case Kind::EcmwfEns: {
        // YYYYMMDD/HHz/ifs/0p25/oper/YYYYMMDDHH0000-Sh-oper-fc.grib2 (enfo, -ef)
        const bool ens = src.kind == Kind::EcmwfEns;
        const std::string stream = ens ? "enfo" : "oper";
        const std::string stem =
            fmt::format("{}{}0000-{}h-{}-{}", d, hh, step, stream, ens ? "ef" : "fc");
        const std::string dir = fmt::format("{}/{}/{}z/ifs/0p25/{}", base, d, hh, stream);
        out.push_back(
            {stem + ".grib2",
             {{fmt::format("{}/{}.grib2", dir, stem), fmt::format("{}/{}.index", dir, stem)}},
             step,
             0});
        break;
      }
    }
  }
  return out;
}

CacheRecord record(const std::string& source, const std::string& url, const std::string& cycle,
                   const std::string& fields, const std::string& name) {
  CacheRecord r;
  r.source = source;
  r.url = url;
  r.cycle = cycle;
  r.fields = fields;
  r.name = name;
  return r;
}

std::string join_labels(const std::vector<RangeRequest>& ranges) {
  std::string s;
  for (const RangeRequest& r : ranges) {
    s += fmt::format("{}-{}:", r.range.first,
                     r.range.last == kOpenEnd ? std::string("end") : std::to_string(r.range.last));
    for (const ExpectedField& f : r.fields)
      s += f.short_name + "/" + f.level_type + "/" + std::to_string(f.level) + "/" +
           std::to_string(f.number) + ",";
    s += ";";
  }
  return s;
}

class Fetcher {
 public:
  Fetcher(const FetchOptions& o, const SourceInfo& src, const Log& log)
      : o_(o),
        src_(src),
        log_(log),
        http_(o.http, [this](const std::string& line) { say(line); }),
        cache_(o.cache_dir.empty() ? default_cache_dir() : o.cache_dir,
               static_cast<std::uint64_t>(o.cache_max_gb * 1e9)) {}

  void say(const std::string& line) const {
    if (log_) log_(line);
  }

  //! The index text of `url`: from the cache, else downloaded and cached.
  std::string index(const std::string& url, const std::string& cycle, bool* missing) {
    const CacheRecord rec = record(src_.name + std::string("-index"), url, cycle, "",
                                   url.substr(url.find_last_of('/') + 1));
    if (auto hit = cache_.find(rec)) return read_all(*hit);
    if (o_.offline) {
      if (missing != nullptr) {
        *missing = true;
        return {};
      }
      throw RunError(
          fmt::format("--offline: {} is not in the cache {}", url, cache_.dir().string()));
    }
    std::string text;
    try {
      text = http_.get(url, Body::Text);
    } catch (const HttpError& e) {
      if (e.status() == 404 && missing != nullptr) {
        *missing = true;
        return {};
      }
      throw;
    }
    cache_.store(rec, text);
    return text;
  }

  //! Whether the index of `url` is published (or, offline, cached).
  bool published(const std::string& index_url, const std::string& cycle) {
    if (o_.offline) {
      bool missing = false;
      index(index_url, cycle, &missing);
      return !missing;
    }
    const CacheRecord rec = record(src_.name + std::string("-index"), index_url, cycle, "",
                                   index_url.substr(index_url.find_last_of('/') + 1));
    if (cache_.find(rec)) return true;
    const long status = http_.probe(index_url);
    if (status == 200) return true;
    if (status == 404 || status == 403 || status == 410) return false;
    throw HttpError(fmt::format("{}: HTTP {} to HEAD, expected 200 or 404", index_url, status),
                    status);
  }

  //! The first index of the cycle's products that is not published, or "".
  std::string first_missing(double cycle, const std::vector<int>& steps,
                            const std::vector<int>& members) {
    const std::vector<Product> ps = products(src_, base(), cycle, steps, members);
    // Every step of the first member; the last step of the other members
    // (the steps of one member appear in order).
    const int first_member = ps.front().member;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const bool last_step = ps[i].step_h == steps.back();
      if (ps[i].member != first_member && !last_step) continue;
      for (const Part& part : ps[i].parts)
        if (!published(part.index_url, cycle_name(cycle))) return part.index_url;
    }
    return {};
  }

  double choose_cycle(const std::vector<int>& steps, const std::vector<int>& members) {
    const std::optional<double> given = parse_cycle(o_.cycle);
    double start = 0.0;
    if (given) {
      start = *given;
    } else {
      const double now = o_.now_unix ? *o_.now_unix : static_cast<double>(std::time(nullptr));
      start = std::floor(now / kCycleStep_s) * kCycleStep_s;
    }
    std::vector<std::string> skipped;
    for (double c = start; c >= start - o_.lookback_h * 3600.0 - 1.0; c -= kCycleStep_s) {
      const std::string missing = first_missing(c, steps, members);
      if (missing.empty()) {
        if (given && c != start)
          throw RunError(fmt::format(
              "cycle {} is not {}: {}; the newest cycle with all {} requested step(s) is {} "
              "(--cycle {})",
              cycle_name(start), o_.offline ? "in the cache (--offline)" : "published yet",
              skipped.front(), steps.size(), cycle_name(c), cycle_name(c)));
        if (!given) {
          std::string why;
          for (const std::string& s : skipped) why += "; skipped " + s;
          say(fmt::format("cycle {}: the newest with all {} requested step(s){}", cycle_name(c),
                          steps.size(), why));
        }
        return c;
      }
      skipped.push_back(fmt::format("{} ({} {})", cycle_name(c), missing,
                                    o_.offline ? "not in the cache" : "not published, HTTP 404"));
    }
    const char* where = o_.offline ? "in the cache (--offline)" : "published";
    if (given)
      throw RunError(
          fmt::format("cycle {} is not {}: {}; no cycle up to {:g} h older has all {} "
                      "requested step(s) either",
                      cycle_name(start), o_.offline ? "in the cache (--offline)" : "published yet",
                      skipped.front(), o_.lookback_h, steps.size()));
    if (skipped.size() > 3) {
      const std::size_t more = skipped.size() - 3;
      skipped.resize(3);
      skipped.push_back(fmt::format("and {} older", more));
    }
    throw RunError(fmt::format(
        "no {} cycle from {} back {:g} h has all {} requested step(s) {}: {}", src_.name,
        cycle_name(start), o_.lookback_h, steps.size(), where, fmt::join(skipped, "; ")));
  }

  std::string base() const {
    return trim_slash(o_.base_url.empty() ? std::string(src_.default_base) : o_.base_url);
  }

  static std::string read_all(const fs::path& p) {
    std::FILE* f = std::fopen(p.c_str(), "rb");
    if (f == nullptr) throw RunError(fmt::format("cannot read '{}'", p.string()));
    std::string s;
    char buf[1 << 16];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
    std::fclose(f);
    return s;
  }

  FetchedFile fetch_product(const Product& p, const std::string& cycle,
                            const std::set<int>& ecmwf_members) {
    // The selection, from the index(es).
    struct Plan {
      const Part* part;
      std::vector<RangeRequest> ranges;
    };
    std::vector<Plan> plans;
    std::set<std::string> taken;  // GEFS: a (VAR, LEVEL) in a and b is taken from a
    std::string fields;
    std::string urls;
    for (const Part& part : p.parts) {
      const std::string text = index(part.index_url, cycle, nullptr);
      std::vector<ExpectedField> sel;
      if (src_.kind == Kind::Ecmwf || src_.kind == Kind::EcmwfEns) {
        sel = select_ecmwf(parse_ecmwf_index(text, part.index_url), ecmwf_members, part.index_url);
      } else if (&part != &p.parts.front()) {
        // GEFS b file: more pressure levels and fields; HGT/TMP/UGRD/VGRD are
        // required of the a file, not of each part.
        try {
          sel = select_noaa(parse_noaa_idx(text, part.index_url), part.index_url);
        } catch (const RunError&) {
          sel.clear();
        }
      } else {
        sel = select_noaa(parse_noaa_idx(text, part.index_url), part.index_url);
      }
      std::vector<ExpectedField> kept;
      for (ExpectedField& f : sel) {
        const std::string key = f.short_name + "/" + f.level_type + "/" + std::to_string(f.level) +
                                "/" + std::to_string(f.number);
        if (taken.insert(key).second) kept.push_back(std::move(f));
      }
      plans.push_back({&part, merge_ranges(std::move(kept),
                                           static_cast<std::uint64_t>(o_.merge_gap_kb * 1024.0))});
      fields += join_labels(plans.back().ranges) + "|";
      urls += (urls.empty() ? "" : " ") + part.url;
    }
    CacheRecord rec = record(src_.name, urls, cycle, fields, p.name);
    if (o_.region)
      rec.region = fmt::format("{:g},{:g},{:g},{:g}", o_.region->north, o_.region->west,
                               o_.region->south, o_.region->east);
    FetchedFile out;
    out.path = o_.out_dir / p.name;
    out.url = urls;
    out.step_h = p.step_h;
    out.member = p.member;
    std::string data;
    if (auto hit = cache_.find(rec)) {
      data = read_all(*hit);
      out.from_cache = true;
    } else {
      if (o_.offline)
        throw RunError(
            fmt::format("--offline: {} (the selected fields of {}) is not in the cache "
                        "{}",
                        p.name, urls, cache_.dir().string()));
      for (const Plan& plan : plans) {
        for (const RangeRequest& r : plan.ranges) {
          const std::string bytes = http_.get(plan.part->url, Body::Binary, r.range);
          data += verify_messages(bytes, r, plan.part->url);
        }
      }
      if (data.empty())
        throw RunError(fmt::format("{}: none of the fields sabat reads is in its index", urls));
      if (o_.region)
        data = crop_grib(data, o_.region->north, o_.region->west, o_.region->south, o_.region->east,
                         urls);
      cache_.store(rec, data);
    }
    io::write_output_text(out.path, data);
    out.bytes = data.size();
    return out;
  }

  FetchResult run() {
    const std::vector<int> steps = parse_steps(o_.steps);
    for (int s : steps)
      if (s > src_.max_step_h)
        throw InputError(
            fmt::format("--steps: step {} h is beyond {}'s {} h", s, src_.name, src_.max_step_h));
    std::vector<int> members{0};
    std::set<int> ecmwf_members;
    if (src_.max_member >= 0) {
      members = parse_members(o_.members, src_.max_member);
      if (src_.kind == Kind::EcmwfEns) {
        ecmwf_members.insert(members.begin(), members.end());
        members = {0};  // one file holds every member
      }
    } else if (!o_.members.empty()) {
      throw InputError(fmt::format("--members {}: {} is not an ensemble (gefs and ecmwf-ens are)",
                                   quote_input(o_.members), src_.name));
    }
    const double cycle = choose_cycle(steps, members);
    FetchResult result;
    result.source = src_.name;
    result.cycle_unix = cycle;
    result.cycle = cycle_name(cycle);
    for (const Product& p : products(src_, base(), cycle, steps, members)) {
      result.files.push_back(fetch_product(p, result.cycle, ecmwf_members));
      const FetchedFile& f = result.files.back();
      say(fmt::format("{} {} ({} bytes{})", f.from_cache ? "cached" : "fetched", f.path.string(),
                      f.bytes, f.from_cache ? ", no download" : ""));
    }
    // The list of what was written, for `files` and for the record.
    nlohmann::json j;
    j["source"] = src_.name;
    j["cycle"] = result.cycle;
    j["base_url"] = base();
    j["steps_h"] = steps;
    j["files"] = nlohmann::json::array();
    for (const FetchedFile& f : result.files)
      j["files"].push_back({{"file", f.path.filename().string()},
                            {"url", f.url},
                            {"bytes", f.bytes},
                            {"step_h", f.step_h},
                            {"member", f.member},
                            {"sha256", sha256_file(f.path)}});
    io::write_output_text(o_.out_dir / "sabat-fetch.json", j.dump(1) + "\n");
    result.bytes_downloaded = http_.bytes_received();
    result.requests = http_.requests();
    return result;
  }

 private:
  const FetchOptions& o_;
  const SourceInfo& src_;
  const Log& log_;
  HttpClient http_;
  Cache cache_;
};

int parse_int(const std::string& s, const char* option, const std::string& whole) {
  if (s.empty() || s.size() > 6 ||
      !std::all_of(s.begin(), s.end(), [](unsigned char ch) { return std::isdigit(ch); }))
    throw InputError(fmt::format("{} {}: '{}' is not a non-negative integer", option,
                                 quote_input(whole), quote_input(s)));
  return std::stoi(s);
}

}  // namespace

std::vector<int> parse_steps(const std::string& text) {
  std::vector<int> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(parse_int(item, "--steps", text));
    } else {
      const std::size_t slash = item.find('/');
      const int a = parse_int(item.substr(0, dash), "--steps", text);
      const int b = parse_int(
          item.substr(dash + 1, slash == std::string::npos ? std::string::npos : slash - dash - 1),
          "--steps", text);
      const int by =
          slash == std::string::npos ? 1 : parse_int(item.substr(slash + 1), "--steps", text);
      if (b < a || by < 1)
        throw InputError(
            fmt::format("--steps {}: '{}': expected FIRST-LAST/EVERY with FIRST <= "
                        "LAST and EVERY >= 1",
                        quote_input(text), quote_input(item)));
      for (int s = a; s <= b; s += by) out.push_back(s);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (out.size() > 1000)
    throw InputError(
        fmt::format("--steps {}: {} steps, at most 1000", quote_input(text), out.size()));
  return out;
}

std::vector<int> parse_members(const std::string& text, int max) {
  std::vector<int> out;
  if (text.empty() || text == "all") {
    for (int m = 0; m <= max; ++m) out.push_back(m);
    return out;
  }
  out = parse_steps(text);
  for (int m : out)
    if (m > max)
      throw InputError(
          fmt::format("--members {}: member {} is beyond the ensemble's {} (0 is the "
                      "control)",
                      quote_input(text), m, max));
  return out;
}

Region parse_region(const std::string& text) {
  Region r;
  double v[4];
  int n = 0;
  std::size_t start = 0;
  for (; n < 4; ++n) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    v[n] = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v[n]))
      throw InputError(
          fmt::format("--region {}: '{}' is not a number; expected N,W,S,E in "
                      "degrees",
                      quote_input(text), quote_input(item)));
    if (comma == std::string::npos) {
      ++n;
      break;
    }
    start = comma + 1;
  }
  if (n != 4 || text.find(',', start) != std::string::npos)
    throw InputError(fmt::format("--region {}: expected four numbers N,W,S,E", quote_input(text)));
  r.north = v[0];
  r.west = v[1];
  r.south = v[2];
  r.east = v[3];
  if (!(r.north <= 90.0 && r.south >= -90.0 && r.south < r.north))
    throw InputError(fmt::format("--region {}: expected -90 <= S < N <= 90", quote_input(text)));
  if (!(r.west >= -180.0 && r.west <= 360.0 && r.east >= -180.0 && r.east <= 360.0))
    throw InputError(fmt::format("--region {}: W and E must lie in -180..360", quote_input(text)));
  return r;
}

std::optional<double> parse_cycle(const std::string& text) {
  if (text == "latest") return std::nullopt;
  // YYYY-MM-DDTHHZ
  int y = 0, mo = 0, d = 0, h = 0;
  char z = 0;
  if (text.size() != 14 ||
      std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d%c", &y, &mo, &d, &h, &z) != 5 || z != 'Z' ||
      !valid_date(y, mo, d) || h < 0 || h > 23 || h % 6 != 0)
    throw InputError(
        fmt::format("--cycle {}: expected latest or YYYY-MM-DDTHHZ with HH 00, 06, "
                    "12 or 18",
                    quote_input(text)));
  return unix_time(y, mo, d, h);
}

std::string cycle_name(double t) {
  const CivilTime c = civil_time(t);
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}Z", c.year, c.month, c.day, c.hour);
}

void FetchOptions::validate() const {
  const bool sounding = source == "wyoming" || source == "igra2";
  const bool era5 = source == "era5";
  if (!sounding && !era5) source_info(source);
  if (era5 && !members.empty())
    throw InputError("--members: sabat fetch era5 fetches the reanalysis (no ensemble members)");
  if (!era5 && !years.empty())
    throw InputError(fmt::format("--years: only for era5, not {}", source));
  if (!(cds_poll_s > 0.0 && cds_poll_s <= 3600.0))
    throw InputError(fmt::format("--cds-poll-s {}: must be in (0, 3600]", cds_poll_s));
  if (!(cds_max_wait_h > 0.0 && cds_max_wait_h <= 24.0 * 30))
    throw InputError(fmt::format("--cds-max-wait-h {}: must be in (0, 720]", cds_max_wait_h));
  parse_cycle(cycle);
  parse_steps(steps);
  if (sounding && !members.empty())
    throw InputError(fmt::format("--members: {} soundings have no members", source));
  if (!sounding && !station.empty())
    throw InputError(
        fmt::format("--station: {} is a gridded source, --station is for wyoming "
                    "and igra2",
                    source));
  if (sounding && station.empty())
    throw InputError(fmt::format("sabat fetch {}: --station is required", source));
  if (out_dir.empty()) throw InputError("sabat fetch: -o DIR is required");
  if (!(cache_max_gb >= 0.0) || !std::isfinite(cache_max_gb))
    throw InputError(fmt::format("--cache-max-gb {}: must be >= 0", cache_max_gb));
  if (!(merge_gap_kb >= 0.0 && merge_gap_kb <= 1e6))
    throw InputError(fmt::format("--merge-gap-kb {}: must be in 0..1000000", merge_gap_kb));
  if (!(lookback_h >= 0.0 && lookback_h <= 24.0 * 30))
    throw InputError(fmt::format("--lookback-h {}: must be in 0..720", lookback_h));
  if (region && sounding)
    throw InputError(fmt::format("--region: {} soundings are not gridded", source));
  http.validate();
}

FetchResult run_fetch(const FetchOptions& options, const Log& log) {
  options.validate();
  std::error_code ec;
  if (!fs::is_directory(options.out_dir, ec))
    throw InputError(
        fmt::format("-o {}: not a folder (create it first)", options.out_dir.string()));
  std::string why;
  if (!io::folder_is_writable(options.out_dir, &why))
    throw InputError(fmt::format("-o {}: cannot write there: {}", options.out_dir.string(), why));
  if (options.source == "wyoming" || options.source == "igra2" || options.source == "era5") {
    HttpClient http(options.http, log);
    Cache cache(options.cache_dir.empty() ? default_cache_dir() : options.cache_dir,
                static_cast<std::uint64_t>(options.cache_max_gb * 1e9));
    if (options.source == "era5") return fetch_era5(options, http, cache, log);
    return fetch_sounding(options, http, cache, log);
  }
  Fetcher f(options, source_info(options.source), log);
  return f.run();
}

}  // namespace sabat::fetch
