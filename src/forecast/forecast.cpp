#include "sabat/forecast/forecast.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/fetch/cache.hpp"
#include "sabat/io/output_file.hpp"
#include "sabat/io/pending_files.hpp"
#include "sabat/outputs/export.hpp"
#include "sabat/window/output.hpp"

namespace sabat::forecast {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The files of a forecast folder; the first two mark a folder as one (an
// existing folder is replaced only when it has them).
constexpr const char* kBriefing = "briefing.txt";
constexpr const char* kCampaignCopy = "campaign.toml";
//! Every file the folder being built may hold (the plots' log included):
//! registered for removal, with the folder, on SIGINT, SIGTERM, SIGHUP.
constexpr const char* kFolderFiles[] = {
    "window.h5",   "window.csv", "ensemble.h5", "landing.kml", "landing.geojson", "fetch.json",
    kCampaignCopy, "window.png", "landing.png", ".plots.log",  kBriefing};

const ensemble::ScalarStats* scalar(const ensemble::EnsembleStatistics& s, const char* name) {
  for (std::size_t k = 0; k < s.scalar_names.size(); ++k)
    if (s.scalar_names[k] == name && s.scalars[k].n > 0) return &s.scalars[k];
  return nullptr;
}

double scalar_mean(const ensemble::EnsembleStatistics& s, const char* name) {
  const ensemble::ScalarStats* st = scalar(s, name);
  return st ? st->mean : kNaN;
}

std::string lat_lon(double lat, double lon) {
  if (!std::isfinite(lat) || !std::isfinite(lon)) return "-";
  return fmt::format("{:.4f} {} {:.4f} {}", std::fabs(lat), lat >= 0 ? "N" : "S", std::fabs(lon),
                     lon >= 0 ? "E" : "W");
}

std::string num(double v, const char* fmt_spec) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(fmt_spec), v) : std::string("-");
}

// The folder being built: removed with everything in it unless committed.
class PartialFolder {
 public:
  explicit PartialFolder(const fs::path& target) : target_(target) {
    temp_ = target.parent_path() /
            fmt::format(".{}.partial-{}", target.filename().string(), ::getpid());
    std::error_code ec;
    fs::remove_all(temp_, ec);
    if (!fs::create_directory(temp_, ec))
      throw RunError(fmt::format("cannot create the folder {}: {}", temp_.string(),
                                 ec ? ec.message() : "it exists"));
    // A signal removes the files (their temporary names are the writers')
    // and then the folder.
    for (const char* f : kFolderFiles) slots_.push_back(io::register_pending_file(temp_ / f));
    slots_.push_back(io::register_pending_folder(temp_));
  }
  ~PartialFolder() {
    if (!committed_) {
      std::error_code ec;
      fs::remove_all(temp_, ec);
    }
    for (int s : slots_) io::release_pending_file(s);
  }
  PartialFolder(const PartialFolder&) = delete;
  PartialFolder& operator=(const PartialFolder&) = delete;

  const fs::path& path() const { return temp_; }

  //! Moves the complete folder into place: a rename, or an atomic exchange
  //! with the previous forecast folder, which is then removed.
  void commit() {
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(target_, ec))) {
      if (::rename(temp_.c_str(), target_.c_str()) != 0)
        throw RunError(fmt::format("cannot rename {} to {}: {}", temp_.string(), target_.string(),
                                   std::generic_category().message(errno)));
      committed_ = true;
      return;
    }
    if (::renameat2(AT_FDCWD, temp_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
      committed_ = true;
      fs::remove_all(temp_, ec);  // now the previous forecast
      return;
    }
    // A file system without the exchange: the old folder aside, the new in place.
    const fs::path old =
        target_.parent_path() / fmt::format(".{}.old-{}", target_.filename().string(), ::getpid());
    if (::rename(target_.c_str(), old.c_str()) != 0)
      throw RunError(fmt::format("cannot move the previous forecast {} aside: {}", target_.string(),
                                 std::generic_category().message(errno)));
    if (::rename(temp_.c_str(), target_.c_str()) != 0) {
      const int err = errno;
      ::rename(old.c_str(), target_.c_str());
      throw RunError(fmt::format("cannot rename {} to {}: {}", temp_.string(), target_.string(),
                                 std::generic_category().message(err)));
    }
    committed_ = true;
    fs::remove_all(old, ec);
  }

 private:
  fs::path target_, temp_;
  bool committed_ = false;
  std::vector<int> slots_;
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

//! The folder of the cache that the forecast's weather files are written
//! to: one per source and selection (members, region, server), so that
//! campaigns with different crops never share a file name.
fs::path weather_folder(const fetch::FetchOptions& o) {
  std::string sel = o.source + "|" + o.members + "|" + o.base_url + "|";
  if (o.region)
    sel += fmt::format("{},{},{},{}", o.region->north, o.region->west, o.region->south,
                       o.region->east);
  return o.cache_dir / "forecast" / (o.source + "-" + fetch::sha256_hex(sel).substr(0, 12));
}

struct Run {
  const Campaign* campaign = nullptr;
  fetch::FetchOptions fetch_options;
  fetch::FetchResult fetched;
  std::string cycle_reason;
  WindowOutcome window;
  std::size_t best = 0;
  EnsembleOutcome ensemble;
  std::vector<std::string> plot_lines;
};

// Long function: a table: the briefing's sections in their printed order.
std::string briefing_text(const Run& r) {
  const Campaign& c = *r.campaign;
  const window::PreparedWindow& w = r.window.prepared;
  const window::WindowResult& wr = r.window.result;
  const window::Mission& m = w.config.mission;
  const ensemble::PreparedEnsemble& p = r.ensemble.prepared;
  const ensemble::EnsembleStatistics& s = r.ensemble.statistics;
  std::string b;
  auto line = [&b](const std::string& l) { b += l + "\n"; };

  line(fmt::format("sabat forecast briefing: {}", c.name.empty() ? c.source.string() : c.name));
  line(fmt::format("site: {} at {}, {} m", c.site.name.empty() ? "-" : c.site.name,
                   lat_lon(c.site.latitude_deg, c.site.longitude_deg),
                   format_number(c.site.elevation_m)));
  line("");

  // The candidates, best first.
  std::size_t n_go = 0;
  for (const window::CandidateResult& k : wr.candidates) n_go += k.risks.go ? 1 : 0;
  line(
      fmt::format("Candidates ({} flown, {} go; {} members each; go rule \"{}\"; window.h5 "
                  "/risks), best first:",
                  wr.candidates.size(), n_go, w.config.ensemble.members,
                  m.go_rule == window::GoRule::Upper ? "upper" : "estimate"));
  line(fmt::format("  {:>4}  {:<20}  {:<5}  {:>16}  {:>15}  {}", "rank", "launch time (UTC)", "go",
                   "float altitude m", "float duration s", "deciding risk p (threshold)"));
  for (std::size_t q = 0; q < wr.ranking.size(); ++q) {
    const window::CandidateResult& k = wr.candidates[wr.ranking[q]];
    std::string deciding = "none";
    if (k.risks.deciding < window::kNumRisks) {
      const window::RiskEstimate& e = k.risks.risk[k.risks.deciding];
      deciding = fmt::format("{} {:.3f} ({})", window::kRiskNames[k.risks.deciding], e.p,
                             format_number(m.threshold[k.risks.deciding]));
    }
    line(fmt::format("  {:>4}  {:<20}  {:<5}  {:>16}  {:>16}  {}", q + 1,
                     iso8601(k.launch_time_unix), k.risks.go ? "GO" : "no-go",
                     num(scalar_mean(k.statistics, "float_altitude_m"), "{:.1f}"),
                     num(scalar_mean(k.statistics, "float_duration_s"), "{:.0f}"), deciding));
  }
  if (!w.skipped_time_unix.empty())
    line(fmt::format("  {} candidate time(s) outside the data were not flown (first {})",
                     w.skipped_time_unix.size(), iso8601(w.skipped_time_unix.front())));
  const window::CandidateResult& best = wr.candidates[r.best];
  line(
      fmt::format("best candidate: {} ({}): rank 1 of the window's ranking (go first, then the "
                  "smallest largest p/threshold, then the smallest sum of p, then the earliest)",
                  iso8601(best.launch_time_unix), best.risks.go ? "GO" : "no-go"));
  if (n_go == 0)
    line(
        "NO CANDIDATE IS GO: the ensemble below is for the least risky one; do not launch on "
        "these numbers without another reason.");
  line("");

  // The ensemble of the best candidate.
  line(fmt::format("Ensemble for {} (ensemble.h5): {} members, {} kept, {} failed",
                   iso8601(best.launch_time_unix), s.n_members, s.n_kept, s.n_failed));
  if (const ensemble::ScalarStats* fa = scalar(s, "float_altitude_m"))
    line(
        fmt::format("  float altitude    mean {:.1f} m, std {:.1f} m, min {:.1f} m, max {:.1f} m "
                    "(n {})",
                    fa->mean, fa->std, fa->min, fa->max, fa->n));
  else
    line("  float altitude    - (no member floated)");
  if (const ensemble::ScalarStats* fd = scalar(s, "float_duration_s"))
    line(
        fmt::format("  float duration    mean {:.0f} s ({:.2f} h), std {:.0f} s, min {:.0f} s, "
                    "max {:.0f} s (n {})",
                    fd->mean, fd->mean / 3600.0, fd->std, fd->min, fd->max, fd->n));
  else
    line("  float duration    - (no member floated)");
  const ensemble::LandingZone& z = s.landing;
  if (z.n > 0) {
    line(fmt::format("  landing zone      {} landings, mean point {}", z.n,
                     lat_lon(z.mean_lat_deg, z.mean_lon_deg)));
    line(
        fmt::format("  CEP50 / CEP90     {:.2f} km / {:.2f} km (half / nine in ten of the "
                    "landings within this distance of the mean point)",
                    z.cep50_km, z.cep90_km));
    for (const ensemble::Ellipse& e : z.ellipses)
      if (e.sigma == 2.0 && z.n >= 2)
        line(
            fmt::format("  2-sigma ellipse   {:.2f} km x {:.2f} km (semi-axes), major axis {:.1f} "
                        "deg from north",
                        e.semi_major_km, e.semi_minor_km, e.azimuth_deg));
    if (s.n_landings_judged > 0)
      line(fmt::format("  on land           {} of {}, at sea {} (GSHHG shorelines)",
                       s.n_landed_on_land, s.n_landings_judged, s.n_landed_at_sea));
  } else {
    line("  landing zone      - (no member on the ground at the end of the simulation)");
  }
  if (r.ensemble.status != Status::Ok) line("  RUN FAILED: " + r.ensemble.message);
  line("");

  // What the numbers rest on.
  const fetch::FetchResult& f = r.fetched;
  std::size_t from_cache = 0;
  for (const fetch::FetchedFile& x : f.files) from_cache += x.from_cache ? 1 : 0;
  line("What this rests on:");
  line(
      fmt::format("  data              {} cycle {}, steps {} h, {} file(s) ({} from the cache, "
                  "{} bytes downloaded in {} request(s)); fetch.json lists URLs and SHA-256",
                  f.source, f.cycle, r.fetch_options.steps, f.files.size(), from_cache,
                  f.bytes_downloaded, f.requests));
  line(fmt::format("  cycle             {}", r.cycle_reason));
  line(fmt::format(
      "  server            {}{}",
      r.fetch_options.base_url.empty() ? "the provider's default" : r.fetch_options.base_url,
      r.fetch_options.offline ? " (offline: the cache only)" : ""));
  const std::vector<double> valid = ensemble::grid_valid_times(w.base);
  if (!valid.empty())
    line(fmt::format(
        "  valid times       {} .. {} ({} time(s)); a launch up to {} h from them "
        "holds the nearest one",
        iso8601(valid.front()), iso8601(valid.back()), valid.size(),
        format_number(w.config.ensemble.flight.atmosphere.grid_max_time_offset_s / 3600.0)));
  line(fmt::format("  weather files     {}", weather_folder(r.fetch_options).string()));
  line(
      fmt::format("  members           {} per candidate, {} in the ensemble; seed {} (the same "
                  "in every run: member k draws the same parameters)",
                  w.config.ensemble.members, p.config.members, p.config.seed));
  line(fmt::format("  mission           cut-down at {} s, float at least {} m for {} s",
                   format_number(m.flight_time_s), format_number(m.min_float_altitude_m),
                   format_number(m.min_float_duration_s)));
  line(fmt::format("  sabat             {} ({})", kVersion, kGitDescribe));
  line(fmt::format("  campaign          {}", c.source.string()));
  for (const std::string& l : r.plot_lines) line("  plots             " + l);
  return b;
}

}  // namespace

fs::path forecast_folder(const Campaign& campaign, const ForecastSettings& settings) {
  if (!settings.output.empty()) return settings.output;
  if (!campaign.output.empty()) return campaign.output;
  return campaign.source.stem().string() + "-forecast";
}

// Long function: a linear sequence: forecast, window, ensemble of the best, folder.
ForecastOutcome run_forecast(const Campaign& campaign, const ForecastSettings& settings) {
  // One process downloads and writes the folder: under mpirun every rank would.
  if (ensemble::mpi::launched_by_mpi_launcher())
    throw InputError(
        "sabat forecast runs in one process (it downloads and writes one folder): run it "
        "without mpirun; its window and ensemble use every core through OpenMP (--threads)");
  // The folder: checked before anything runs.
  const std::string option = !settings.output.empty()   ? "-o"
                             : !campaign.output.empty() ? "forecast.output"
                                                        : "the default output";
  fs::path folder = fs::absolute(forecast_folder(campaign, settings)).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();
  {
    std::error_code ec;
    const fs::path parent = folder.parent_path();
    std::string why;
    if (!fs::is_directory(parent, ec))
      throw InputError(fmt::format("{} {}: the folder {} does not exist", option, folder.string(),
                                   parent.string()));
    if (!io::folder_is_writable(parent, &why))
      throw InputError(fmt::format("{} {}: cannot write in {}: {}", option, folder.string(),
                                   parent.string(), why));
    const fs::file_status st = fs::symlink_status(folder, ec);
    if (fs::exists(st)) {
      if (!fs::is_directory(st) || !fs::exists(folder / kBriefing) ||
          !fs::exists(folder / kCampaignCopy))
        throw InputError(fmt::format(
            "{} {}: exists and is not a forecast folder (no {} and {}): give another folder or "
            "remove it; only a previous forecast is replaced",
            option, folder.string(), kBriefing, kCampaignCopy));
    }
  }

  Run r;
  r.campaign = &campaign;
  fetch::FetchOptions& o = r.fetch_options;
  o = campaign.data;
  if (!settings.base_url.empty()) o.base_url = settings.base_url;
  if (!settings.cache.empty()) o.cache_dir = settings.cache;
  if (o.cache_dir.empty()) o.cache_dir = fetch::default_cache_dir();
  o.cache_dir = fs::absolute(o.cache_dir).lexically_normal();
  o.offline = o.offline || settings.offline;
  o.out_dir = weather_folder(o);
  {
    std::error_code ec;
    fs::create_directories(o.out_dir, ec);
    if (ec)
      throw InputError(fmt::format("data.cache {}: cannot create {}: {}", o.cache_dir.string(),
                                   o.out_dir.string(), ec.message()));
  }

  // 1. The forecast.
  const bool latest = !fetch::parse_cycle(o.cycle).has_value();
  r.fetched = fetch::run_fetch(o, [&](const std::string& l) {
    if (latest && l.rfind("cycle ", 0) == 0) r.cycle_reason = l.substr(6);
    if (settings.log) settings.log(l);
  });
  if (!latest)
    r.cycle_reason = fmt::format("{}: as given (data.cycle){}", r.fetched.cycle,
                                 o.offline ? ", from the cache" : "");
  else if (r.cycle_reason.empty())
    r.cycle_reason = r.fetched.cycle + ": the newest with every requested step";
  std::vector<fs::path> files;
  for (const fetch::FetchedFile& f : r.fetched.files) files.push_back(f.path);
  const std::string fetch_json = read_text(o.out_dir / "sabat-fetch.json");

  // 2. The window over the candidates.
  RunSettings ws;
  ws.threads = settings.threads;
  ws.members = settings.members;
  ws.warn = settings.warn;
  ws.note = settings.note;
  ws.progress = settings.window_progress;
  r.window = run_window(campaign_window(campaign, files), ws);
  const window::WindowResult& wr = r.window.result;
  if (wr.ranking.empty()) throw RunError("the window flew no candidate");
  r.best = wr.ranking.front();
  const double t_best = wr.candidates[r.best].launch_time_unix;

  // 3. The ensemble for the best candidate: the window's ensemble launched
  // at its time (the same draws as the candidate's, with more members).
  ensemble::EnsembleConfig e = r.window.prepared.config.ensemble;
  e.members = settings.ensemble_members > 0 ? settings.ensemble_members : campaign.ensemble_members;
  e.flight.launch.time_unix = t_best;
  e.weather.years.clear();
  e.weather.months.clear();
  e.weather.days.clear();
  e.weather.hours.clear();
  e.statistics.gshhg = r.window.prepared.config.mission.gshhg_file.string();
  e.statistics.tracks = true;
  RunSettings es;
  es.threads = settings.threads;
  es.warn = settings.warn;
  es.note = settings.note;
  es.progress = settings.ensemble_progress;
  r.ensemble = run_ensemble(std::move(e), es);

  // 4. The folder.
  PartialFolder out(folder);
  const fs::path& d = out.path();
  window::write_window_hdf5(d / "window.h5", r.window.prepared, wr);
  window::write_window_csv(d / "window.csv", r.window.prepared, wr);
  ensemble::write_ensemble_hdf5(d / "ensemble.h5", r.ensemble.prepared, r.ensemble.run,
                                r.ensemble.statistics);
  {
    const io::GeoExport g = io::read_geo_export(d / "ensemble.h5");
    io::write_output_text(d / "landing.kml", io::to_kml(g));
    io::write_output_text(d / "landing.geojson", io::to_geojson(g));
  }
  io::write_output_text(d / "fetch.json", fetch_json);
  io::write_output_text(d / kCampaignCopy, campaign.text);
  if (settings.plots) r.plot_lines = settings.plots(d);
  ForecastOutcome result;
  result.briefing = briefing_text(r);
  io::write_output_text(d / kBriefing, result.briefing);
  if (settings.test_signal_before_commit > 0) ::raise(settings.test_signal_before_commit);
  if (settings.test_fail_before_commit)
    throw RunError("test hook: failing before the forecast folder is moved into place");
  out.commit();
  result.folder = folder;
  result.status = r.ensemble.status;
  result.message = r.ensemble.message;
  return result;
}

}  // namespace sabat::forecast
