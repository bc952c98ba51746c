// `sabat fetch era5`: ERA5 through the Copernicus Climate Data Store API
// (docs/fetch.md "ERA5"): one job per dataset (pressure levels, single
// levels), each POSTed, polled until it is done, and its result downloaded.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/fetch/cache.hpp"
#include "sabat/io/output_file.hpp"
#include "soundings.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace sabat::fetch {

namespace {

struct CdsCredentials {
  std::string url;
  std::string key;
  std::string from;  //!< where they were read
};

//! $CDSAPI_URL / $CDSAPI_KEY, else ~/.cdsapirc ("url: ..." and "key: ..."
//! lines), as ECMWF's cdsapi client reads them.
CdsCredentials cds_credentials(const std::string& base_url) {
  CdsCredentials c;
  const char* env_url = std::getenv("CDSAPI_URL");
  const char* env_key = std::getenv("CDSAPI_KEY");
  if (env_url != nullptr && env_key != nullptr && *env_key != '\0') {
    c = {env_url, env_key, "$CDSAPI_URL and $CDSAPI_KEY"};
  } else {
    const char* home = std::getenv("HOME");
    const fs::path rc = fs::path(home != nullptr ? home : "") / ".cdsapirc";
    std::ifstream in(rc);
    if (!in)
      throw InputError(
          fmt::format("sabat fetch era5: no CDS API key: {} cannot be read and "
                      "$CDSAPI_URL/$CDSAPI_KEY are not set (expected lines 'url: "
                      "https://cds.climate.copernicus.eu/api' and 'key: TOKEN')",
                      rc.string()));
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::string k = line.substr(0, colon), v = line.substr(colon + 1);
      auto trim = [](std::string s) {
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
        std::size_t i = 0;
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        return s.substr(i);
      };
      k = trim(k);
      v = trim(v);
      if (k == "url") c.url = v;
      if (k == "key") c.key = v;
    }
    c.from = rc.string();
    if (c.key.empty())
      throw InputError(
          fmt::format("{}: no 'key: TOKEN' line (the CDS personal access token)", rc.string()));
    if (c.url.empty()) c.url = "https://cds.climate.copernicus.eu/api";
  }
  if (!base_url.empty()) c.url = base_url;
  while (!c.url.empty() && c.url.back() == '/') c.url.pop_back();
  return c;
}

json parse_reply(const std::string& body, const std::string& url) {
  try {
    return json::parse(body);
  } catch (const std::exception& e) {
    throw RunError(
        fmt::format("{}: the answer is not JSON ({}): {}", url, e.what(), quote_input(body)));
  }
}

//! The GRIB messages of `bytes` chain from the first byte to the last.
std::size_t check_grib(const std::string& bytes, const std::string& url) {
  std::size_t pos = 0, n = 0;
  while (pos < bytes.size()) {
    if (pos + 16 > bytes.size() || bytes.compare(pos, 4, "GRIB") != 0)
      throw RunError(
          fmt::format("{}: byte {} of {} does not start a GRIB message", url, pos, bytes.size()));
    std::uint64_t len = 0;
    const int ed = static_cast<unsigned char>(bytes[pos + 7]);
    const int nb = ed == 2 ? 8 : 3;
    for (int i = 0; i < nb; ++i)
      len = (len << 8) | static_cast<unsigned char>(
                             bytes[pos + (ed == 2 ? 8 : 4) + static_cast<std::size_t>(i)]);
    if (len < 8 || pos + len > bytes.size() || bytes.compare(pos + len - 4, 4, "7777") != 0)
      throw RunError(fmt::format("{}: the GRIB message at byte {} (length {}) is cut or damaged",
                                 url, pos, len));
    pos += static_cast<std::size_t>(len);
    ++n;
  }
  if (n == 0) throw RunError(fmt::format("{}: no GRIB message", url));
  return n;
}

}  // namespace

// Long function: a linear sequence: the CDS API's submit, poll, locate and download.
FetchResult fetch_era5(const FetchOptions& o, HttpClient& http, Cache& cache, const Log& log) {
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  const std::optional<double> t = parse_cycle(o.cycle);
  if (!t)
    throw InputError(
        "--cycle latest: give the ERA5 time, YYYY-MM-DDTHHZ (--years repeats its "
        "month, day and hour over years)");
  const CivilTime c = civil_time(*t);
  std::vector<int> years = {c.year};
  if (!o.years.empty()) years = parse_steps(o.years);
  for (int y : years)
    if (y < 1940 || y > 2100)
      throw InputError(
          fmt::format("--years {}: year {} is outside ERA5 (1940 on)", quote_input(o.years), y));
  const CdsCredentials cred = cds_credentials(o.base_url);
  json year_list = json::array();
  for (int y : years) year_list.push_back(fmt::format("{:04d}", y));
  auto common = [&](json& in) {
    in["product_type"] = json::array({"reanalysis"});
    in["year"] = year_list;
    in["month"] = json::array({fmt::format("{:02d}", c.month)});
    in["day"] = json::array({fmt::format("{:02d}", c.day)});
    in["time"] = json::array({fmt::format("{:02d}:00", c.hour)});
    in["data_format"] = "grib";
    in["download_format"] = "unarchived";
    if (o.region)
      in["area"] = json::array({o.region->north, o.region->west, o.region->south, o.region->east});
  };
  // ERA5's 37 pressure levels (hPa), to its 1 hPa top.
  json levels = json::array();
  for (int p : {1,   2,   3,   5,   7,   10,  20,  30,  50,  70,  100, 125, 150,
                175, 200, 225, 250, 300, 350, 400, 450, 500, 550, 600, 650, 700,
                750, 775, 800, 825, 850, 875, 900, 925, 950, 975, 1000})
    levels.push_back(std::to_string(p));
  json pl, sl;
  common(pl);
  pl["variable"] =
      json::array({"geopotential", "temperature", "u_component_of_wind", "v_component_of_wind"});
  pl["pressure_level"] = levels;
  common(sl);
  sl["variable"] =
      json::array({"geopotential", "surface_pressure", "2m_temperature", "skin_temperature",
                   "10m_u_component_of_wind", "10m_v_component_of_wind"});
  const std::vector<std::pair<std::string, json>> jobs = {{"reanalysis-era5-pressure-levels", pl},
                                                          {"reanalysis-era5-single-levels", sl}};

  FetchResult result;
  result.source = "era5";
  result.cycle_unix = *t;
  result.cycle = cycle_name(*t);
  const std::string name =
      years.size() == 1
          ? fmt::format("era5.{:04d}{:02d}{:02d}{:02d}.grib", c.year, c.month, c.day, c.hour)
          : fmt::format("era5.{:04d}-{:04d}.{:02d}{:02d}{:02d}.grib", years.front(), years.back(),
                        c.month, c.day, c.hour);
  const std::string header = "PRIVATE-TOKEN: " + cred.key;
  std::string data;
  std::string urls;
  bool all_cached = true;
  for (const auto& [dataset, inputs] : jobs) {
    const std::string submit =
        fmt::format("{}/retrieve/v1/processes/{}/execute", cred.url, dataset);
    CacheRecord rec;
    rec.source = "era5";
    rec.url = submit;
    rec.cycle = result.cycle;
    rec.fields = inputs.dump();
    rec.name = dataset + "-" + name;
    urls += (urls.empty() ? "" : " ") + submit;
    if (auto hit = cache.find(rec)) {
      std::ifstream in(*hit, std::ios::binary);
      data += std::string(std::istreambuf_iterator<char>(in), {});
      continue;
    }
    all_cached = false;
    if (o.offline)
      throw RunError(fmt::format("--offline: {} with {} is not in the cache {}", submit,
                                 inputs.dump(), cache.dir().string()));
    // 1. submit
    json job = parse_reply(http.post(submit, json{{"inputs", inputs}}.dump(),
                                     {header, "Content-Type: application/json", "Expect:"}),
                           submit);
    if (!job.contains("jobID") || !job["jobID"].is_string())
      throw RunError(
          fmt::format("{}: the answer has no jobID: {}", submit, quote_input(job.dump())));
    const std::string id = job["jobID"].get<std::string>();
    const std::string monitor = fmt::format("{}/retrieve/v1/jobs/{}", cred.url, id);
    say(fmt::format("{}: job {} {}", dataset, id, job.value("status", "?")));
    // 2. poll
    const auto t0 = std::chrono::steady_clock::now();
    std::string status = job.value("status", "accepted");
    std::string last_status = status;
    while (status == "accepted" || status == "running") {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
          o.cds_max_wait_h * 3600.0)
        throw RunError(
            fmt::format("{}: job {} still '{}' after {:g} h (--cds-max-wait-h); it "
                        "stays queued at the CDS",
                        monitor, id, status, o.cds_max_wait_h));
      std::this_thread::sleep_for(std::chrono::duration<double>(o.cds_poll_s));
      job = parse_reply(http.get_with_headers(monitor, {header}), monitor);
      status = job.value("status", "");
      if (status != last_status) say(fmt::format("{}: job {} {}", dataset, id, status));
      last_status = status;
    }
    if (status != "successful") {
      std::string why;
      if (job.contains("metadata")) why = " " + job["metadata"].dump();
      throw RunError(fmt::format("{}: job {} ended '{}', expected 'successful'{}", monitor, id,
                                 status, quote_input(why, 400)));
    }
    // 3. the result's location, 4. the download
    const std::string results_url = monitor + "/results";
    const json res = parse_reply(http.get_with_headers(results_url, {header}), results_url);
    const json* value = nullptr;
    if (res.contains("asset") && res["asset"].contains("value")) value = &res["asset"]["value"];
    if (value == nullptr || !value->contains("href") || !(*value)["href"].is_string())
      throw RunError(
          fmt::format("{}: no asset.value.href in {}", results_url, quote_input(res.dump(), 300)));
    const std::string href = (*value)["href"].get<std::string>();
    const std::string bytes = http.get(href, Body::Binary);
    if (value->contains("file:size") && (*value)["file:size"].is_number_unsigned() &&
        (*value)["file:size"].get<std::uint64_t>() != bytes.size())
      throw RunError(fmt::format("{}: {} bytes, the job's result says file:size {}", href,
                                 bytes.size(), (*value)["file:size"].get<std::uint64_t>()));
    const std::size_t n = check_grib(bytes, href);
    say(fmt::format("{}: {} GRIB messages, {} bytes", dataset, n, bytes.size()));
    cache.store(rec, bytes);
    data += bytes;
  }
  FetchedFile out;
  out.path = o.out_dir / name;
  out.url = urls;
  out.from_cache = all_cached;
  out.bytes = data.size();
  io::write_output_text(out.path, data);
  say(fmt::format("{} {} ({} bytes; key from {})", all_cached ? "cached" : "fetched",
                  out.path.string(), out.bytes, cred.from));
  result.files.push_back(out);
  result.bytes_downloaded = http.bytes_received();
  result.requests = http.requests();
  return result;
}

}  // namespace sabat::fetch
