// `sabat serve` (include/sabat/serve/server.hpp; endpoints in docs/serve.md).
#include "sabat/serve/server.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/io/toml_reader.hpp"
#include "sabat/outputs/results.hpp"
#include "sabat/outputs/run_checks.hpp"
#include "sabat/sabat.hpp"
#include "sabat/serve/tawhiri.hpp"
#include "sabat/window/output.hpp"

// Last: <httplib.h> pulls in <resolv.h>, whose _res macro breaks Eigen's headers.
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>

#ifndef SABAT_SERVE_WEB_DIR
#define SABAT_SERVE_WEB_DIR ""
#endif

namespace sabat::serve {

namespace fs = std::filesystem;
using nlohmann::json;

void ServeOptions::validate() const {
  auto bad = [](const std::string& what, const std::string& value, const std::string& bound) {
    throw InputError(fmt::format("{} {}: must be {}", what, value, bound));
  };
  if (port < 0 || port > 65535) bad("--port", std::to_string(port), "in [0, 65535]");
  if (bind.empty()) bad("--bind", "''", "an address");
  std::error_code ec;
  if (!fs::is_directory(data_dir, ec)) bad("--data", data_dir.string(), "an existing folder");
  if (job_workers < 1 || job_workers > 64) bad("--jobs", std::to_string(job_workers), "in [1, 64]");
  if (job_queue < 0 || job_queue > 1000) bad("--queue", std::to_string(job_queue), "in [0, 1000]");
  if (threads_per_job < 0) bad("--threads", std::to_string(threads_per_job), ">= 0");
  if (max_members < 1) bad("--max-members", std::to_string(max_members), ">= 1");
  if (http_threads < 2) bad("--http-threads", std::to_string(http_threads), ">= 2");
  if (!(weather_max_time_offset_h >= 0.0))
    bad("weather_max_time_offset_h", fmt::format("{}", weather_max_time_offset_h), ">= 0");
}

namespace {

constexpr int kListenBacklog = 256;  // connections waiting to be accepted

double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Errors of sabat's own API: {"error": {"status", "type", "message"}}.
void send_error(httplib::Response& res, int status, const std::string& type,
                const std::string& message) {
  res.status = status;
  res.set_content(
      json{{"error", {{"status", status}, {"type", type}, {"message", message}}}}.dump(),
      "application/json");
}
void send_json(httplib::Response& res, const json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
}

// A JSON value as a TOML node; `key` names it in messages.
std::unique_ptr<toml::node> to_toml(const json& v, const std::string& key);

void merge_into(toml::table& t, const json& j, const std::string& where) {
  for (const auto& [k, v] : j.items()) {
    const std::string key = where.empty() ? k : where + "." + k;
    if (v.is_object()) {
      toml::table* sub = t[k].as_table();
      if (!sub) {
        t.insert_or_assign(k, toml::table{});
        sub = t[k].as_table();
      }
      merge_into(*sub, v, key);
    } else {
      std::unique_ptr<toml::node> n = to_toml(v, key);
      if (auto* a = n->as_array())
        t.insert_or_assign(k, std::move(*a));
      else if (auto* s = n->as_string())
        t.insert_or_assign(k, s->get());
      else if (auto* i = n->as_integer())
        t.insert_or_assign(k, i->get());
      else if (auto* d = n->as_floating_point())
        t.insert_or_assign(k, d->get());
      else if (auto* b = n->as_boolean())
        t.insert_or_assign(k, b->get());
    }
  }
}

std::unique_ptr<toml::node> to_toml(const json& v, const std::string& key) {
  switch (v.type()) {
    case json::value_t::boolean:
      return std::make_unique<toml::value<bool>>(v.get<bool>());
    case json::value_t::number_integer:
      return std::make_unique<toml::value<std::int64_t>>(v.get<std::int64_t>());
    case json::value_t::number_unsigned: {
      const auto u = v.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(INT64_MAX))
        throw InputError(fmt::format("{} = {}: an integer must be at most {}", key, u, INT64_MAX));
      return std::make_unique<toml::value<std::int64_t>>(static_cast<std::int64_t>(u));
    }
    case json::value_t::number_float:
      return std::make_unique<toml::value<double>>(v.get<double>());
    case json::value_t::string:
      return std::make_unique<toml::value<std::string>>(v.get<std::string>());
    case json::value_t::array: {
      auto a = std::make_unique<toml::array>();
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string k = fmt::format("{}[{}]", key, i);
        if (v[i].is_object()) {
          toml::table t;
          merge_into(t, v[i], k);
          a->push_back(std::move(t));
        } else {
          std::unique_ptr<toml::node> n = to_toml(v[i], k);
          if (auto* s = n->as_string())
            a->push_back(s->get());
          else if (auto* in = n->as_integer())
            a->push_back(in->get());
          else if (auto* d = n->as_floating_point())
            a->push_back(d->get());
          else if (auto* b = n->as_boolean())
            a->push_back(b->get());
          else if (auto* arr = n->as_array())
            a->push_back(std::move(*arr));
        }
      }
      return a;
    }
    default:
      throw InputError(
          fmt::format("{}: {} is not a value of a configuration key (expected a "
                      "number, a string, a boolean, an array or an object)",
                      key, v.dump()));
  }
}

// Keys whose string values are input files (flight, ensemble and window
// files): checked to lie inside the allowed folders before anything reads them.
const std::set<std::string> kPathKeys = {
    "flight",        "folder",          "path",          "file",        "files",
    "glob",          "sounding",        "sounding_file", "blend_files", "soundings",
    "recovery_area", "forbidden_zones", "gshhg"};

struct Job {
  std::string id, kind, source;
  std::string state = "queued";  // queued running done failed cancelled
  std::int64_t done = 0, total = 0;
  double submitted_unix = 0.0, started_unix = 0.0, finished_unix = 0.0;
  std::atomic<bool> cancel{false};
  std::string message;
  fs::path result;  // relative to the data folder
  std::optional<ensemble::EnsembleConfig> ensemble;
  std::optional<window::WindowConfig> window;
  std::int64_t members = 0;
};

bool terminal(const std::string& s) {
  return s == "done" || s == "failed" || s == "cancelled";
}

}  // namespace

struct Server::Impl {
  ServeOptions o;
  fs::path data, web;
  std::vector<fs::path> read_roots;  // folders a configuration may read from
  httplib::Server http;
  int port = 0;

  std::mutex m;
  std::condition_variable work_cv, progress_cv;
  std::deque<std::shared_ptr<Job>> queue;
  std::map<std::string, std::shared_ptr<Job>> jobs;
  std::vector<std::thread> workers;
  bool stopping = false;
  std::int64_t counter = 0;
  std::atomic<int> physical_running{0};

  std::mutex grid_m;
  std::shared_ptr<const atmosphere::GridDataset> grid;
  std::string grid_error;
  std::mutex shore_m;
  std::map<std::string, std::shared_ptr<const geo::Shoreline>> shorelines;

  explicit Impl(ServeOptions opt) : o(std::move(opt)) {
    o.validate();
    data = fs::weakly_canonical(fs::absolute(o.data_dir));
    web = o.web_dir.empty() ? fs::path(SABAT_SERVE_WEB_DIR) : o.web_dir;
    if (web.empty() || !fs::is_directory(web))
      throw InputError(fmt::format("--web {}: the page's folder does not exist", web.string()));
    web = fs::weakly_canonical(fs::absolute(web));
    const fs::path gshhg = o.gshhg_file.empty() ? fs::path(geo::kDefaultGshhgFile) : o.gshhg_file;
    read_roots = {data, gshhg.parent_path()};
    routes();
  }

  ~Impl() {
    {
      std::lock_guard<std::mutex> l(m);
      stopping = true;
      for (auto& [id, j] : jobs) j->cancel = true;
    }
    work_cv.notify_all();
    progress_cv.notify_all();
    http.stop();
    for (std::thread& t : workers)
      if (t.joinable()) t.join();
  }

  // ------------------------------------------------------------------ jobs

  json job_json(const Job& j) const {
    const double t = now_unix();
    json r = {{"id", j.id},           {"kind", j.kind},
              {"source", j.source},   {"state", j.state},
              {"done", j.done},       {"total", j.total},
              {"members", j.members}, {"submitted", iso8601(std::floor(j.submitted_unix))}};
    r["fraction"] = j.total > 0 ? static_cast<double>(j.done) / static_cast<double>(j.total)
                                : (j.state == "done" ? 1.0 : 0.0);
    if (j.started_unix > 0.0) {
      const double end = j.finished_unix > 0.0 ? j.finished_unix : t;
      const double el = end - j.started_unix;
      r["elapsed_s"] = el;
      const double rate = el > 0.0 ? static_cast<double>(j.done) / el : 0.0;
      r["rate_per_s"] = rate;
      r["eta_s"] = terminal(j.state) ? json(0.0)
                   : rate > 0.0      ? json(static_cast<double>(j.total - j.done) / rate)
                                     : json(nullptr);
      r["rate_unit"] = j.kind == "window" ? "candidates/s" : "members/s";
    }
    if (!j.message.empty()) r["message"] = j.message;
    if (!j.result.empty()) {
      const std::string base = "/api/runs/" + j.id;
      r["result"] = {{"file", j.result.string()},    {"summary", base + "/summary"},
                     {"geojson", base + "/geojson"}, {"bands", base + "/bands"},
                     {"members", base + "/members"}, {"hdf5", base + "/download"}};
    }
    return r;
  }

  void start_workers() {
    for (int i = 0; i < o.job_workers; ++i) workers.emplace_back([this] { worker(); });
  }

  void worker() {
    for (;;) {
      std::shared_ptr<Job> j;
      {
        std::unique_lock<std::mutex> l(m);
        work_cv.wait(l, [this] { return stopping || !queue.empty(); });
        if (stopping) return;
        j = queue.front();
        queue.pop_front();
        if (j->cancel) {
          j->state = "cancelled";
          j->finished_unix = now_unix();
          progress_cv.notify_all();
          continue;
        }
        j->state = "running";
        j->started_unix = now_unix();
      }
      progress_cv.notify_all();
      std::string state = "done", message;
      try {
        run_job(*j);
      } catch (const Cancelled&) {
        state = "cancelled";
        message = "cancelled on request";
      } catch (const std::exception& e) {
        state = "failed";
        message = e.what();
      }
      {
        std::lock_guard<std::mutex> l(m);
        j->state = state;
        if (!message.empty()) j->message = message;
        j->finished_unix = now_unix();
        j->ensemble.reset();
        j->window.reset();
        if (state != "done") j->result.clear();
      }
      progress_cv.notify_all();
    }
  }

  void run_job(Job& j) {
    RunSettings s;
    s.threads = o.threads_per_job;
    s.cancel = &j.cancel;
    s.progress = [this, &j](std::int64_t done, std::int64_t total) {
      {
        std::lock_guard<std::mutex> l(m);
        j.done = done;
        j.total = total;
      }
      progress_cv.notify_all();
    };
    fs::create_directories(data / "results");
    const fs::path out = data / j.result;
    if (j.ensemble) {
      EnsembleOutcome r = run_ensemble(std::move(*j.ensemble), s);
      ensemble::write_ensemble_hdf5(out, r.prepared, r.run, r.statistics);
      if (r.status != Status::Ok) {
        std::lock_guard<std::mutex> l(m);
        j.message = r.message + "; the output was written";
      }
    } else {
      WindowOutcome r = run_window(std::move(*j.window), s);
      window::write_window_hdf5(out, r.prepared, r.result);
    }
  }

  // The allowed-folder check of every path-like key of a submitted table.
  void check_paths(const toml::table& t, const fs::path& base, const std::string& where) {
    for (const auto& [k, v] : t) {
      const std::string key =
          where.empty() ? std::string(k.str()) : where + "." + std::string(k.str());
      if (const toml::table* sub = v.as_table()) {
        check_paths(*sub, base, key);
        continue;
      }
      auto check_one = [&](const std::string& value) {
        fs::path p(value);
        if (p.is_relative()) p = base / p;
        // A glob: its folder must be inside.
        if (value.find_first_of("*?[") != std::string::npos) p = p.parent_path();
        for (const fs::path& root : read_roots)
          if (path_inside(p, root)) return;
        throw InputError(fmt::format("{} = \"{}\": input files must lie inside the data folder",
                                     key, quote_input(value)));
      };
      if (const toml::array* a = v.as_array()) {
        for (std::size_t i = 0; i < a->size(); ++i) {
          if (const toml::table* sub = a->get(i)->as_table())
            check_paths(*sub, base, fmt::format("{}[{}]", key, i));
          else if (kPathKeys.count(std::string(k.str())) && a->get(i)->is_string())
            check_one(a->get(i)->as_string()->get());
        }
      } else if (kPathKeys.count(std::string(k.str())) && v.is_string()) {
        check_one(v.as_string()->get());
      }
    }
  }

  // POST /api/runs
  // Long function: a linear sequence of validated request keys, then the run started.
  void submit(const httplib::Request& req, httplib::Response& res) {
    json body = json::parse(req.body, nullptr, /*allow_exceptions=*/false);
    if (body.is_discarded())
      return send_error(res, 400, "BadRequest", "the request body is not valid JSON");
    if (!body.is_object())
      return send_error(res, 400, "BadRequest", "the request body must be a JSON object");
    for (const auto& [k, v] : body.items())
      if (k != "kind" && k != "example" && k != "config")
        return send_error(
            res, 400, "BadRequest",
            fmt::format("unknown field '{}' (expected kind, example, config)", quote_input(k)));
    if (!body.contains("kind") || !body["kind"].is_string())
      return send_error(res, 400, "BadRequest", "field 'kind' must be \"ensemble\" or \"window\"");
    const std::string kind = body["kind"].get<std::string>();
    if (kind != "ensemble" && kind != "window")
      return send_error(
          res, 400, "BadRequest",
          fmt::format("kind = \"{}\": expected \"ensemble\" or \"window\"", quote_input(kind)));
    if (body.contains("example") && !body["example"].is_string())
      return send_error(res, 400, "BadRequest",
                        "field 'example' must be a string (a .toml file in the data folder)");
    if (body.contains("config") && !body["config"].is_object())
      return send_error(res, 400, "BadRequest",
                        "field 'config' must be an object of configuration keys");
    if (!body.contains("example") && !body.contains("config"))
      return send_error(res, 400, "BadRequest",
                        "give 'example' (a .toml file in the data folder), 'config' or both");

    auto job = std::make_shared<Job>();
    job->kind = kind;
    try {
      toml::table table;
      fs::path base = data;
      std::string source = "request";
      if (body.contains("example")) {
        const std::string ex = body["example"].get<std::string>();
        const fs::path p = data / ex;
        if (fs::path(ex).is_absolute() || !path_inside(p, data) || p.extension() != ".toml")
          throw InputError(fmt::format(
              "example = \"{}\": expected a .toml file inside the data folder", quote_input(ex)));
        std::error_code ec;
        if (!fs::is_regular_file(p, ec))
          throw InputError(
              fmt::format("example = \"{}\": no such file in the data folder", quote_input(ex)));
        table = io::parse_toml(io::read_input_text(p, "example"), ex);
        base = p.parent_path();
        source = ex;
      }
      if (body.contains("config")) {
        merge_into(table, body["config"], "");
        // Line numbers of messages are those of the merged configuration.
        source =
            body.contains("example") ? source + " with the request's config" : "request config";
      }
      check_paths(table, base, "");
      std::ostringstream text;
      text << table << "\n";
      io::RunInputs inputs;
      if (kind == "ensemble") {
        ensemble::EnsembleConfig cfg = ensemble::parse_ensemble_toml(text.str(), source, base);
        if (cfg.members > o.max_members)
          throw InputError(
              fmt::format("members = {}: at most {} members per run on this server (--max-members)",
                          cfg.members, o.max_members));
        io::add_inputs(inputs, cfg);
        io::check_memory(io::estimate_ensemble_memory(cfg, o.threads_per_job, false), source, 0.0,
                         cfg.flight.run.max_memory_gb);
        job->members = cfg.members;
        job->total = cfg.members;
        job->ensemble = std::move(cfg);
      } else {
        window::WindowConfig cfg = window::parse_window_toml(text.str(), source, base);
        if (cfg.ensemble.members > o.max_members)
          throw InputError(fmt::format(
              "members = {}: at most {} members per candidate on this server (--max-members)",
              cfg.ensemble.members, o.max_members));
        io::add_inputs(inputs, cfg);
        io::check_memory(io::estimate_window_memory(cfg, o.threads_per_job, false), source, 0.0,
                         cfg.ensemble.flight.run.max_memory_gb);
        job->members = cfg.ensemble.members;
        job->window = std::move(cfg);
      }
      for (const io::RunInputs::Entry& e : inputs.entries()) {
        if (e.path == source) continue;  // the configuration itself: text, not a file read
        bool ok = false;
        for (const fs::path& root : read_roots) ok = ok || path_inside(e.path, root);
        if (!ok)
          throw InputError(
              fmt::format("{} {}: input files must lie inside the data folder", e.what, e.path));
      }
      job->source = source;
    } catch (const InputError& e) {
      return send_error(res, 400, "InputError", e.what());
    } catch (const toml::parse_error& e) {
      return send_error(res, 400, "InputError", e.what());
    }
    {
      std::lock_guard<std::mutex> l(m);
      std::size_t active = queue.size();
      for (const auto& [id, j] : jobs)
        if (j->state == "running") ++active;
      if (active >= static_cast<std::size_t>(o.job_workers + o.job_queue)) {
        res.set_header("Retry-After", "10");
        return send_error(
            res, 429, "TooManyJobs",
            fmt::format("{} jobs are running or waiting, the limit is {} (--jobs + --queue)",
                        active, o.job_workers + o.job_queue));
      }
      const CivilTime c = civil_time(std::floor(now_unix()));
      job->id = fmt::format("{:04d}{:02d}{:02d}T{:02d}{:02d}{:02d}-{}", c.year, c.month, c.day,
                            c.hour, c.minute, static_cast<int>(c.second), ++counter);
      job->result = fs::path("results") / (job->id + ".h5");
      job->submitted_unix = now_unix();
      jobs[job->id] = job;
      queue.push_back(job);
    }
    work_cv.notify_one();
    res.set_header("Location", "/api/runs/" + job->id);
    std::lock_guard<std::mutex> l(m);
    send_json(res, job_json(*job), 202);
  }

  std::shared_ptr<Job> find_job(const std::string& id) {
    std::lock_guard<std::mutex> l(m);
    const auto it = jobs.find(id);
    return it == jobs.end() ? nullptr : it->second;
  }

  // ----------------------------------------------------------- result files

  // A result file named by a path relative to the data folder: nullopt and
  // the response set (403 outside, 404 missing) when it is not one.
  std::optional<fs::path> data_file(const std::string& rel, httplib::Response& res) {
    if (rel.empty()) {
      send_error(res, 400, "BadRequest",
                 "parameter 'path' (a result file in the data folder) is missing");
      return std::nullopt;
    }
    const fs::path p = data / rel;
    if (fs::path(rel).is_absolute() || !path_inside(p, data)) {
      send_error(res, 403, "Forbidden",
                 fmt::format("path '{}' is outside the data folder", quote_input(rel)));
      return std::nullopt;
    }
    std::error_code ec;
    if (p.extension() != ".h5" || !fs::is_regular_file(p, ec)) {
      send_error(res, 404, "NotFound",
                 fmt::format("no result file '{}' in the data folder", quote_input(rel)));
      return std::nullopt;
    }
    return fs::weakly_canonical(p);
  }

  static std::optional<int> candidate_param(const httplib::Request& req) {
    if (!req.has_param("candidate")) return std::nullopt;
    const std::string v = req.get_param_value("candidate");
    char* end = nullptr;
    const long c = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || c < 0 || c > 100000)
      throw InputError(
          fmt::format("candidate = '{}': expected a candidate index >= 0", quote_input(v)));
    return static_cast<int>(c);
  }

  void result_view(const std::string& what, const fs::path& file, const httplib::Request& req,
                   httplib::Response& res) {
    try {
      if (what == "summary") return send_json(res, result_summary(file));
      if (what == "bands") return send_json(res, result_bands(file, candidate_param(req)));
      if (what == "members") return send_json(res, result_members(file, candidate_param(req)));
      if (what == "geojson") {
        res.set_content(result_geojson(file, data, candidate_param(req)).dump(),
                        "application/geo+json");
        return;
      }
      if (what == "download") {
        auto in = std::make_shared<std::ifstream>(file, std::ios::binary);
        if (!*in) return send_error(res, 404, "NotFound", "the file cannot be read");
        const auto size = static_cast<std::size_t>(fs::file_size(file));
        res.set_header("Content-Disposition",
                       "attachment; filename=\"" + file.filename().string() + "\"");
        res.set_content_provider(
            size, "application/x-hdf5",
            [in](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
              std::vector<char> buf(std::min<std::size_t>(length, 1 << 16));
              in->seekg(static_cast<std::streamoff>(offset));
              in->read(buf.data(), static_cast<std::streamsize>(buf.size()));
              const auto n = static_cast<std::size_t>(in->gcount());
              return n > 0 && sink.write(buf.data(), n);
            });
        return;
      }
      send_error(res, 404, "NotFound", "unknown view " + what);
    } catch (const InputError& e) {
      send_error(res, 422, "InputError", e.what());
    }
  }

  json list_files() {
    json out = json::array();
    for (const fs::path& dir : {data, data / "results"}) {
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) continue;
      std::vector<fs::path> files;
      for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file(ec) && e.path().extension() == ".h5") files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (const fs::path& f : files) {
        json row = {{"path", fs::relative(f, data).generic_string()},
                    {"bytes", static_cast<std::int64_t>(fs::file_size(f, ec))}};
        try {
          const json s = result_summary(f);
          row["file_type"] = s["file_type"];
          row["name"] = s.value("name", json(nullptr));
        } catch (const std::exception& e) {
          row["file_type"] = nullptr;
          row["error"] = e.what();
        }
        out.push_back(row);
      }
    }
    return out;
  }

  json list_examples() {
    json out = json::array();
    const fs::path dir = data / "ensembles";
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return out;
    std::vector<fs::path> files;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file(ec) && e.path().extension() == ".toml") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      try {
        const toml::table t = io::parse_toml(io::read_input_text(f, "example"), f.string());
        std::string kind = t.contains("candidates") ? "window"
                           : t.contains("members")  ? "ensemble"
                                                    : "";
        if (kind.empty()) continue;
        json row = {{"example", fs::relative(f, data).generic_string()},
                    {"kind", kind},
                    {"name", t["name"].value_or(std::string())},
                    {"members", t["members"].value_or(std::int64_t{0})}};
        out.push_back(row);
      } catch (const std::exception&) {
      }
    }
    return out;
  }

  // ------------------------------------------------------------ coastlines

  std::shared_ptr<const geo::Shoreline> shoreline(const std::string& res) {
    std::lock_guard<std::mutex> l(shore_m);
    auto it = shorelines.find(res);
    if (it != shorelines.end()) return it->second;
    fs::path f = o.gshhg_file.empty() ? fs::path(geo::kDefaultGshhgFile) : o.gshhg_file;
    if (res != "default") f = f.parent_path() / ("binned_GSHHS_" + res + ".nc");
    auto s = std::make_shared<const geo::Shoreline>(f);
    shorelines[res] = s;
    return s;
  }

  void coastlines(const httplib::Request& req, httplib::Response& res) {
    double b[4] = {-90, 90, -180, 180};
    if (req.has_param("bbox")) {
      const std::string v = req.get_param_value("bbox");
      if (std::sscanf(v.c_str(), "%lf,%lf,%lf,%lf", &b[0], &b[1], &b[2], &b[3]) != 4 ||
          !(b[0] >= -90 && b[1] <= 90 && b[0] < b[1] && b[2] >= -180 && b[3] <= 180 && b[2] < b[3]))
        return send_error(res, 400, "BadRequest",
                          fmt::format("bbox = '{}': expected south,north,west,east in degrees, "
                                      "south < north in [-90, 90], west < east in [-180, 180]",
                                      quote_input(v)));
    }
    std::string r = req.has_param("resolution") ? req.get_param_value("resolution") : "l";
    if (r != "c" && r != "l" && r != "i")
      return send_error(res, 400, "BadRequest",
                        fmt::format("resolution = '{}': expected c, l or i", quote_input(r)));
    std::shared_ptr<const geo::Shoreline> s;
    try {
      s = shoreline(r);
    } catch (const InputError& e) {
      return send_error(res, 503, "NoCoastlines", e.what());
    }
    bool truncated = false;
    const auto pieces = s->pieces(b[0], b[1], b[2], b[3], 400000, &truncated);
    json by_level = json::object();
    for (const geo::Shoreline::Piece& p : pieces) {
      if (p.level < 1 || p.level > 4) continue;
      json line = json::array();
      for (const auto& q : p.lon_lat) line.push_back({q[0], q[1]});
      if (p.closed && !p.lon_lat.empty()) line.push_back({p.lon_lat[0][0], p.lon_lat[0][1]});
      by_level[std::to_string(p.level)].push_back(std::move(line));
    }
    json features = json::array();
    for (auto& [lvl, lines] : by_level.items())
      features.push_back(
          {{"type", "Feature"},
           {"geometry", {{"type", "MultiLineString"}, {"coordinates", lines}}},
           {"properties", {{"level", std::stoi(lvl)}, {"kind", lvl == "1" ? "coast" : "lake"}}}});
    send_json(res, {{"type", "FeatureCollection"},
                    {"features", features},
                    {"source", s->description()},
                    {"resolution", s->resolution()},
                    {"truncated", truncated}});
  }

  // ---------------------------------------------------------------- Tawhiri

  std::shared_ptr<const atmosphere::GridDataset> weather() {
    std::lock_guard<std::mutex> l(grid_m);
    if (grid) return grid;
    const std::vector<fs::path> files = atmosphere::expand_glob((data / o.weather_glob).string());
    if (files.empty())
      throw TawhiriError(
          "InvalidDatasetException", 404,
          fmt::format("No weather data: nothing matches {} in the data folder.", o.weather_glob));
    atmosphere::GridOptions go;
    go.files = files;
    try {
      grid = atmosphere::load_grid_cached(go);
    } catch (const InputError& e) {
      throw TawhiriError("InternalException", 500,
                         fmt::format("The weather data cannot be read: {}", e.what()));
    }
    return grid;
  }

  static std::string dataset_name(const atmosphere::GridDataset& g) {
    const double t = !g.cycles_unix().empty() ? g.cycles_unix().front() : g.times_unix().front();
    return format_rfc3339(t);
  }

  void tawhiri(const httplib::Request& req, httplib::Response& res) {
    const double start = now_unix();
    try {
      std::map<std::string, std::string> params;
      for (const auto& [k, v] : req.params) params.emplace(k, v);
      TawhiriLimits limits;
      limits.max_members = std::min<std::int64_t>(200, o.max_members);
      const TawhiriRequest r = parse_tawhiri_request(params, limits);
      json out;
      if (r.profile == "sabat_zero_pressure") {
        out = zero_pressure(r);
      } else {
        auto g = weather();
        const std::string ds = dataset_name(*g);
        if (r.dataset && std::abs(parse_rfc3339(*r.dataset) - parse_rfc3339(ds)) > 0.5)
          throw TawhiriError(
              "InvalidDatasetException", 404,
              fmt::format("Dataset {} is not available; this server has {}.", *r.dataset, ds));
        const auto stages = predict_kinematic(r, g, o.weather_max_time_offset_h * 3600.0);
        out["request"] = tawhiri_request_json(r, ds);
        out["prediction"] = tawhiri_prediction_json(stages);
      }
      out["metadata"] = tawhiri_metadata_json(start, now_unix());
      send_json(res, out);
    } catch (const TawhiriError& e) {
      send_json(res, tawhiri_error_json(e, start, now_unix()), e.http_status());
    } catch (const std::exception& e) {
      send_json(
          res,
          tawhiri_error_json(TawhiriError("PredictionException", 500, e.what()), start, now_unix()),
          500);
    }
  }

  // The extension: an ensemble of zero-pressure flights from the launch of
  // the request; the mean track and the landing spread.
  // Long function: a linear sequence of validated request fields, then the ensemble, the mean track
  // and its stages.
  json zero_pressure(const TawhiriRequest& r) {
    const std::string ex =
        r.ensemble.empty() ? "ensembles/gfs-2011-01-15-ensemble.toml" : r.ensemble;
    const fs::path p = data / ex;
    std::error_code ec;
    if (fs::path(ex).is_absolute() || !path_inside(p, data) || p.extension() != ".toml" ||
        !fs::is_regular_file(p, ec))
      throw TawhiriError("RequestException", 400,
                         fmt::format("Invalid value for parameter 'ensemble': '{}' is not an "
                                     "ensemble file in the data folder.",
                                     quote_input(ex)));
    int running = physical_running.load();
    do {
      if (running >= o.job_workers)
        throw TawhiriError(
            "InternalException", 429,
            "The server is running as many zero-pressure ensembles as it may; try again later.");
    } while (!physical_running.compare_exchange_weak(running, running + 1));
    struct Release {
      std::atomic<int>& n;
      ~Release() { --n; }
    } release{physical_running};
    ensemble::EnsembleConfig cfg;
    try {
      cfg = ensemble::load_ensemble_file(p);
    } catch (const InputError& e) {
      throw TawhiriError("RequestException", 400, e.what());
    }
    cfg.members = r.members > 0 ? r.members : std::min<std::int64_t>(cfg.members, 20);
    if (cfg.members > 200)
      throw TawhiriError(
          "RequestException", 400,
          fmt::format("Invalid value {} for parameter 'members': at most 200.", cfg.members));
    cfg.flight.launch.latitude_deg = r.launch_latitude;
    cfg.flight.launch.longitude_deg =
        r.launch_longitude > 180.0 ? r.launch_longitude - 360.0 : r.launch_longitude;
    cfg.flight.launch.time_unix = r.launch_time_unix;
    if (r.launch_altitude) cfg.flight.launch.elevation_m = *r.launch_altitude;
    cfg.statistics.tracks = true;
    cfg.statistics.track_step_s = 60.0;
    RunSettings s;
    s.threads = o.threads_per_job;
    EnsembleOutcome out;
    try {
      out = run_ensemble(std::move(cfg), s);
    } catch (const InputError& e) {
      throw TawhiriError("RequestException", 400, e.what());
    }
    const ensemble::PreparedEnsemble& pe = out.prepared;
    const ensemble::EnsembleRun& run = out.run;
    // The mean track over the kept members aloft at each track time, while
    // at least half of them are.
    std::vector<TawhiriPoint> mean;
    std::vector<float> lat(run.n_track), lon(run.n_track), alt(run.n_track);
    std::vector<double> sl(run.n_track), sx(run.n_track), sy(run.n_track), sh(run.n_track);
    std::vector<int> n(run.n_track);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < run.members.size(); ++i) {
      if (!run.members[i].kept) continue;
      ++kept;
      ensemble::read_series(run, i, ensemble::Series::TrackLat, 0, run.n_track, lat.data());
      ensemble::read_series(run, i, ensemble::Series::TrackLon, 0, run.n_track, lon.data());
      ensemble::read_series(run, i, ensemble::Series::TrackAlt, 0, run.n_track, alt.data());
      for (std::size_t k = 0; k < run.n_track; ++k) {
        if (!std::isfinite(lat[k]) || !std::isfinite(lon[k]) || !std::isfinite(alt[k])) continue;
        const double la = lat[k] * std::numbers::pi / 180.0, lo = lon[k] * std::numbers::pi / 180.0;
        sl[k] += std::cos(la) * std::cos(lo);  // unit vectors: the mean across 180 deg
        sx[k] += std::cos(la) * std::sin(lo);
        sy[k] += std::sin(la);
        sh[k] += alt[k];
        ++n[k];
      }
    }
    for (std::size_t k = 0; k < run.n_track; ++k) {
      if (kept == 0 || 2 * static_cast<std::size_t>(n[k]) < kept) break;
      const double x = sl[k], y = sx[k], z = sy[k];
      double lo = std::atan2(y, x) * 180.0 / std::numbers::pi;
      if (lo < 0) lo += 360.0;
      mean.push_back({pe.config.flight.launch.time_unix + pe.track_t_s[k],
                      std::atan2(z, std::hypot(x, y)) * 180.0 / std::numbers::pi, lo,
                      sh[k] / n[k]});
    }
    // Stages: ascent until the mean first reaches 95 % of its highest
    // altitude, descent from the last point above that, float between.
    std::vector<TawhiriStage> stages;
    if (!mean.empty()) {
      double top = 0.0;
      for (const TawhiriPoint& q : mean) top = std::max(top, q.altitude);
      std::size_t a = 0, d = mean.size() - 1;
      while (a + 1 < mean.size() && mean[a].altitude < 0.95 * top) ++a;
      while (d > a && mean[d].altitude < 0.95 * top) --d;
      stages.push_back(
          {"ascent", {mean.begin(), mean.begin() + static_cast<std::ptrdiff_t>(a + 1)}});
      stages.push_back({"float",
                        {mean.begin() + static_cast<std::ptrdiff_t>(a),
                         mean.begin() + static_cast<std::ptrdiff_t>(d + 1)}});
      if (d + 1 < mean.size())
        stages.push_back({"descent", {mean.begin() + static_cast<std::ptrdiff_t>(d), mean.end()}});
    }
    const ensemble::LandingZone& z = out.statistics.landing;
    json spread = {
        {"n", z.n},
        {"members", run.members.size()},
        {"kept", kept},
        {"mean_latitude", std::isfinite(z.mean_lat_deg) ? json(z.mean_lat_deg) : json(nullptr)},
        {"mean_longitude", std::isfinite(z.mean_lon_deg) ? json(z.mean_lon_deg) : json(nullptr)},
        {"cep50_km", z.cep50_km},
        {"cep90_km", z.cep90_km}};
    json el = json::array();
    if (!z.ellipses.empty() && z.ellipses[0].sigma > 0)
      for (double pr : {0.5, 0.9}) {
        const double k = ellipse_sigma_for(pr) / z.ellipses[0].sigma;
        el.push_back({{"probability", pr},
                      {"semi_major_km", k * z.ellipses[0].semi_major_km},
                      {"semi_minor_km", k * z.ellipses[0].semi_minor_km},
                      {"azimuth_deg", z.ellipses[0].azimuth_deg}});
      }
    spread["ellipses"] = el;
    json req = tawhiri_request_json(r, "");
    req["ensemble"] = ex;
    req["members"] = run.members.size();
    req.erase("dataset");
    return {{"request", req},
            {"prediction", tawhiri_prediction_json(stages)},
            {"landing_spread", spread}};
  }

  // ------------------------------------------------------------- web files

  void static_file(const std::string& rel, httplib::Response& res) {
    const fs::path p = web / rel;
    std::error_code ec;
    if (rel.find("..") != std::string::npos || !path_inside(p, web) || !fs::is_regular_file(p, ec))
      return send_error(res, 404, "NotFound", fmt::format("no file '{}'", quote_input(rel)));
    std::ifstream in(p, std::ios::binary);
    std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    static const std::map<std::string, std::string> types = {{".html", "text/html; charset=utf-8"},
                                                             {".js", "application/javascript"},
                                                             {".css", "text/css"},
                                                             {".png", "image/png"},
                                                             {".svg", "image/svg+xml"},
                                                             {".json", "application/json"},
                                                             {".txt", "text/plain; charset=utf-8"}};
    const auto it = types.find(p.extension().string());
    res.set_content(body, it == types.end() ? "application/octet-stream" : it->second);
  }

  // ---------------------------------------------------------------- routes

  // Long function: a table: one handler per HTTP route of docs/serve.md.
  void routes() {
    http.new_task_queue = [n = o.http_threads] {
      return new httplib::ThreadPool(static_cast<std::size_t>(n));
    };
    http.set_payload_max_length(o.max_body_bytes);
    // SO_REUSEADDR only: cpp-httplib's default also sets SO_REUSEPORT, with
    // which a second server (any local process) could bind the same port
    // and take a share of the connections.
    http.set_socket_options([](socket_t sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    http.set_read_timeout(10, 0);
    http.set_write_timeout(10, 0);
    http.set_keep_alive_max_count(100);
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      const std::size_t q = req.target.find('?');
      if (q != std::string::npos && req.target.size() - q - 1 > o.max_query_bytes) {
        send_error(res, 414, "QueryTooLong",
                   fmt::format("the query string has {} bytes, the limit is {}",
                               req.target.size() - q - 1, o.max_query_bytes));
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    http.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
          std::string what = "unknown error";
          try {
            if (ep) std::rethrow_exception(ep);
          } catch (const std::exception& e) {
            what = e.what();
          } catch (...) {
          }
          send_error(res, 500, "InternalError", what);
        });
    http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (!res.body.empty()) return;
      const int s = res.status;
      send_error(res, s,
                 s == 413   ? "PayloadTooLarge"
                 : s == 404 ? "NotFound"
                            : "HttpError",
                 s == 413 ? "the request body is too large" : fmt::format("HTTP status {}", s));
    });

    http.Get("/", [this](const httplib::Request&, httplib::Response& res) {
      static_file("index.html", res);
    });
    http.Get(R"(/static/(.+))", [this](const httplib::Request& req, httplib::Response& res) {
      static_file(req.matches[1].str(), res);
    });
    http.Get("/api/health", [this](const httplib::Request&, httplib::Response& res) {
      send_json(res, {{"status", "ok"}, {"version", kGitDescribe}, {"data", data.string()}});
    });
    http.Get("/api/examples", [this](const httplib::Request&, httplib::Response& res) {
      send_json(res, {{"examples", list_examples()}});
    });
    http.Get("/api/files", [this](const httplib::Request&, httplib::Response& res) {
      send_json(res, {{"files", list_files()}});
    });
    http.Get(R"(/api/files/(summary|bands|members|geojson|download))",
             [this](const httplib::Request& req, httplib::Response& res) {
               const auto f = data_file(req.get_param_value("path"), res);
               if (f) result_view(req.matches[1].str(), *f, req, res);
             });
    http.Post("/api/runs",
              [this](const httplib::Request& req, httplib::Response& res) { submit(req, res); });
    http.Get("/api/runs", [this](const httplib::Request&, httplib::Response& res) {
      json a = json::array();
      std::lock_guard<std::mutex> l(m);
      for (const auto& [id, j] : jobs) a.push_back(job_json(*j));
      send_json(res, {{"runs", a}});
    });
    http.Get(R"(/api/runs/([A-Za-z0-9-]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
               const auto j = find_job(req.matches[1].str());
               if (!j) return send_error(res, 404, "NotFound", "no run " + req.matches[1].str());
               // ?wait=S (long polling): answer when the run changes or after S <= 10 s.
               double wait_s = 0.0;
               if (req.has_param("wait")) {
                 const std::string v = req.get_param_value("wait");
                 char* end = nullptr;
                 wait_s = std::strtod(v.c_str(), &end);
                 if (v.empty() || *end != '\0' || !(wait_s >= 0.0 && wait_s <= 10.0))
                   return send_error(
                       res, 400, "BadRequest",
                       fmt::format("wait = '{}': expected seconds in [0, 10]", quote_input(v)));
               }
               std::unique_lock<std::mutex> l(m);
               if (wait_s > 0.0 && !terminal(j->state)) {
                 const std::int64_t done0 = j->done;
                 const std::string state0 = j->state;
                 progress_cv.wait_for(l, std::chrono::duration<double>(wait_s), [&] {
                   return stopping || j->done != done0 || j->state != state0;
                 });
               }
               send_json(res, job_json(*j));
             });
    auto cancel = [this](const httplib::Request& req, httplib::Response& res) {
      const auto j = find_job(req.matches[1].str());
      if (!j) return send_error(res, 404, "NotFound", "no run " + req.matches[1].str());
      j->cancel = true;
      {
        std::lock_guard<std::mutex> l(m);
        auto it = std::find(queue.begin(), queue.end(), j);
        if (it != queue.end()) {
          queue.erase(it);
          j->state = "cancelled";
          j->finished_unix = now_unix();
          j->result.clear();
        }
      }
      progress_cv.notify_all();
      std::lock_guard<std::mutex> l(m);
      send_json(res, job_json(*j), 202);
    };
    http.Delete(R"(/api/runs/([A-Za-z0-9-]+))", cancel);
    http.Post(R"(/api/runs/([A-Za-z0-9-]+)/cancel)", cancel);
    http.Get(R"(/api/runs/([A-Za-z0-9-]+)/events)",
             [this](const httplib::Request& req, httplib::Response& res) {
               const auto j = find_job(req.matches[1].str());
               if (!j) return send_error(res, 404, "NotFound", "no run " + req.matches[1].str());
               res.set_header("Cache-Control", "no-cache");
               res.set_chunked_content_provider(
                   "text/event-stream", [this, j](std::size_t, httplib::DataSink& sink) {
                     std::string text;
                     bool end = false;
                     {
                       std::unique_lock<std::mutex> l(m);
                       progress_cv.wait_for(l, std::chrono::seconds(1));
                       end = terminal(j->state) || stopping;
                       text = fmt::format("event: {}\ndata: {}\n\n", end ? "end" : "progress",
                                          job_json(*j).dump());
                     }
                     if (!sink.write(text.data(), text.size()))
                       return false;  // the client went away
                     if (end) sink.done();
                     return true;
                   });
             });
    http.Get(R"(/api/runs/([A-Za-z0-9-]+)/(summary|bands|members|geojson|download))",
             [this](const httplib::Request& req, httplib::Response& res) {
               const auto j = find_job(req.matches[1].str());
               if (!j) return send_error(res, 404, "NotFound", "no run " + req.matches[1].str());
               fs::path f;
               {
                 std::lock_guard<std::mutex> l(m);
                 if (j->state != "done")
                   return send_error(res, 409, "NotDone",
                                     fmt::format("run {} is {}", j->id, j->state));
                 f = data / j->result;
               }
               result_view(req.matches[2].str(), f, req, res);
             });
    http.Get("/api/coastlines",
             [this](const httplib::Request& req, httplib::Response& res) { coastlines(req, res); });
    http.Get("/api/v1/",
             [this](const httplib::Request& req, httplib::Response& res) { tawhiri(req, res); });
    http.Get("/api/v1",
             [this](const httplib::Request& req, httplib::Response& res) { tawhiri(req, res); });
  }
};

Server::Server(ServeOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Server::~Server() = default;

int Server::bind() {
  Impl& s = *impl_;
  if (s.o.port == 0) {
    s.port = s.http.bind_to_any_port(s.o.bind);
  } else {
    s.port = s.http.bind_to_port(s.o.bind, s.o.port) ? s.o.port : -1;
  }
  if (s.port <= 0)
    throw InputError(fmt::format(
        "--bind {} --port {}: cannot listen there (in use, or not an address of this machine)",
        s.o.bind, s.o.port));
  // cpp-httplib 0.11 listens with a backlog of 5 (CPPHTTPLIB_LISTEN_BACKLOG,
  // fixed in Debian's compiled library): a burst of connections beyond it
  // waits for the client's SYN retransmission (1 s). listen() again on the
  // listening socket raises the backlog (Linux updates it in place); the
  // socket is found by its port among this process's descriptors.
  for (int fd = 3; fd < 4096; ++fd) {
    int listening = 0;
    socklen_t len = sizeof listening;
    if (::getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &listening, &len) != 0 || !listening) continue;
    sockaddr_storage addr{};
    socklen_t alen = sizeof addr;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &alen) != 0) continue;
    int port = -1;
    if (addr.ss_family == AF_INET) port = ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
    if (addr.ss_family == AF_INET6) port = ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port);
    if (port == s.port) ::listen(fd, kListenBacklog);
  }
  return s.port;
}

void Server::run() {
  impl_->start_workers();
  impl_->http.listen_after_bind();
}

void Server::stop() {
  impl_->http.stop();
}

}  // namespace sabat::serve
