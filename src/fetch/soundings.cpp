// `sabat fetch wyoming|igra2`: radiosonde pages and station archives into
// the files sabat's sounding readers take (docs/fetch.md, docs/sounding-formats.md).
#include "soundings.hpp"

#include <fmt/format.h>
#include <zip.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>

#include "sabat/atmosphere/readers.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/fetch/cache.hpp"
#include "sabat/io/output_file.hpp"

namespace fs = std::filesystem;

namespace sabat::fetch {

namespace {

//! The one member `name` of a zip archive held in memory (libzip).
std::string unzip_member(const std::string& zip_bytes, const std::string& name,
                         const std::string& url) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(zip_bytes.data(), zip_bytes.size(), 0, &err);
  if (src == nullptr)
    throw RunError(
        fmt::format("{}: cannot read the zip archive: {}", url, zip_error_strerror(&err)));
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY | ZIP_CHECKCONS, &err);
  if (za == nullptr) {
    zip_source_free(src);
    const std::string why = zip_error_strerror(&err);
    zip_error_fini(&err);
    throw RunError(
        fmt::format("{}: not a valid zip archive ({}, {} bytes)", url, why, zip_bytes.size()));
  }
  std::unique_ptr<zip_t, decltype(&zip_discard)> archive(za, &zip_discard);
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(za, name.c_str(), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE))
    throw RunError(fmt::format("{}: the archive has no member '{}' ({} members)", url, name,
                               zip_get_num_entries(za, 0)));
  if (st.size > (std::uint64_t{1} << 32))
    throw RunError(fmt::format("{}: member '{}' is {} bytes, more than 4 GiB", url, name, st.size));
  std::unique_ptr<zip_file_t, decltype(&zip_fclose)> f(zip_fopen(za, name.c_str(), 0), &zip_fclose);
  if (!f) throw RunError(fmt::format("{}: cannot open member '{}'", url, name));
  std::string out(static_cast<std::size_t>(st.size), '\0');
  const zip_int64_t n = zip_fread(f.get(), out.data(), st.size);
  if (n < 0 || static_cast<std::uint64_t>(n) != st.size)
    throw RunError(
        fmt::format("{}: member '{}' is damaged (read {} of {} bytes; CRC checked by "
                    "libzip)",
                    url, name, n, st.size));
  return out;
}

bool digits(const std::string& s, std::size_t n) {
  return s.size() == n &&
         std::all_of(s.begin(), s.end(), [](unsigned char ch) { return std::isdigit(ch) != 0; });
}

}  // namespace

// Long function: a linear sequence per archive (request, parse check, atomic write).
FetchResult fetch_sounding(const FetchOptions& o, HttpClient& http, Cache& cache, const Log& log) {
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  FetchResult result;
  result.source = o.source;
  std::string url, name, cycle, text;
  CacheRecord rec;
  if (o.source == "wyoming") {
    if (!digits(o.station, 5))
      throw InputError(
          fmt::format("--station {}: a Wyoming station is a 5-digit WMO number "
                      "(01004 Ny-Alesund)",
                      quote_input(o.station)));
    const std::optional<double> t = parse_cycle(o.cycle);
    if (!t) throw InputError("--cycle latest: give the sounding time for wyoming, YYYY-MM-DDTHHZ");
    const CivilTime c = civil_time(*t);
    const std::string base = o.base_url.empty() ? "http://weather.uwyo.edu" : o.base_url;
    url = fmt::format(
        "{}/cgi-bin/sounding?region=naconf&TYPE=TEXT%3ALIST&YEAR={:04d}&MONTH={:02d}"
        "&FROM={:02d}{:02d}&TO={:02d}{:02d}&STNM={}",
        base, c.year, c.month, c.day, c.hour, c.day, c.hour, o.station);
    cycle = cycle_name(*t);
    name = fmt::format("{}_{:04d}-{:02d}-{:02d}_{:02d}Z.html", o.station, c.year, c.month, c.day,
                       c.hour);
    result.cycle_unix = *t;
  } else {  // igra2
    if (o.station.size() != 11)
      throw InputError(
          fmt::format("--station {}: an IGRA2 station is an 11-character identifier "
                      "(SVM00001004 Ny-Alesund)",
                      quote_input(o.station)));
    if (o.cycle != "latest")
      throw InputError(
          fmt::format("--cycle {}: igra2 fetches a station's whole period of record "
                      "(data-por); leave --cycle out and choose dates in the "
                      "ensemble's [soundings]",
                      quote_input(o.cycle)));
    const std::string base =
        o.base_url.empty() ? "https://www.ncei.noaa.gov/data/integrated-global-radiosonde-archive/"
                             "access"
                           : o.base_url;
    url = fmt::format("{}/data-por/{}-data.txt.zip", base, o.station);
    name = o.station + "-data.txt";
    cycle = "por";
  }
  result.cycle = cycle;
  rec.source = o.source;
  rec.url = url;
  rec.cycle = cycle;
  rec.name = name;
  FetchedFile out;
  out.path = o.out_dir / name;
  out.url = url;
  if (auto hit = cache.find(rec)) {
    std::FILE* f = std::fopen(hit->c_str(), "rb");
    char buf[1 << 16];
    std::size_t n;
    while (f != nullptr && (n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    if (f != nullptr) std::fclose(f);
    out.from_cache = true;
  } else {
    if (o.offline)
      throw RunError(
          fmt::format("--offline: {} is not in the cache {}", url, cache.dir().string()));
    if (o.source == "wyoming") {
      text = http.get(url, Body::Html);
    } else {
      text = unzip_member(http.get(url, Body::Binary), name, url);
    }
    // Only what sabat's readers take is kept: the page or file must parse
    // and hold a sounding (a Wyoming answer "Can't get ..." holds none).
    std::vector<atmosphere::Sounding> s;
    try {
      s = atmosphere::parse_sounding_bytes(text, url);
    } catch (const InputError& e) {
      throw RunError(
          fmt::format("{}: the answer is not a sounding sabat reads: {}", url, e.what()));
    }
    if (o.source == "wyoming") {
      if (s.size() != 1 || !(std::fabs(s[0].time_unix - result.cycle_unix) < 1.0))
        throw RunError(
            fmt::format("{}: expected the sounding of {}, the page holds {} sounding(s){}", url,
                        cycle, s.size(), s.empty() ? "" : " of " + iso8601(s[0].time_unix)));
    }
    say(fmt::format("{}: {} sounding(s), {} to {}", url, s.size(), iso8601(s.front().time_unix),
                    iso8601(s.back().time_unix)));
    cache.store(rec, text);
  }
  io::write_output_text(out.path, text);
  out.bytes = text.size();
  say(fmt::format("{} {} ({} bytes)", out.from_cache ? "cached" : "fetched", out.path.string(),
                  out.bytes));
  result.files.push_back(out);
  result.bytes_downloaded = http.bytes_received();
  result.requests = http.requests();
  return result;
}

}  // namespace sabat::fetch
