#pragma once
// `sabat forecast CAMPAIGN.toml` (docs/forecast.md): fetch the campaign's
// forecast (or take it from the cache), run the launch-window study over
// the candidates through it, pick the best candidate by the window's own
// ranking, run the ensemble for it and write one folder: window.h5,
// window.csv, ensemble.h5, landing.kml, landing.geojson, briefing.txt,
// fetch.json, campaign.toml (and the plots the caller draws).
//
// The folder is built in a temporary sibling (".NAME.partial-PID") and
// renamed into place when complete; a failure removes it, so that nothing
// half-written is ever under the folder's name (SIGINT, SIGTERM and SIGHUP
// remove it through io/pending_files.hpp). An existing folder is
// replaced only when it is a forecast folder (it holds briefing.txt and
// campaign.toml), atomically (renameat2 RENAME_EXCHANGE).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sabat/forecast/campaign.hpp"
#include "sabat/sabat.hpp"

namespace sabat::forecast {

struct ForecastSettings {
  std::filesystem::path output;       //!< replaces [forecast] output when not empty
  std::string base_url;               //!< replaces [data] base_url when not empty
  std::filesystem::path cache;        //!< replaces [data] cache when not empty
  bool offline = false;               //!< the cache only, no request
  int threads = 0;                    //!< OpenMP threads; 0: all cores
  std::int64_t members = 0;           //!< > 0: replaces the members per candidate
  std::int64_t ensemble_members = 0;  //!< > 0: replaces [forecast] ensemble_members
  //! Lines of the fetch ("cycle ...: the newest ..."), warnings and notes.
  std::function<void(const std::string&)> log, warn, note;
  //! Progress of the window (candidates) and of the ensemble (members).
  Progress window_progress, ensemble_progress;
  //! Draws pictures into the folder being built (its path, the window and
  //! ensemble files in it); returns the lines the briefing says about them.
  std::function<std::vector<std::string>(const std::filesystem::path& folder)> plots;
  //! Test hook: fail (RunError) just before the folder is moved into place.
  bool test_fail_before_commit = false;
  //! Test hook: raise this signal just before the folder is moved into place.
  int test_signal_before_commit = 0;
};

struct ForecastOutcome {
  std::filesystem::path folder;  //!< the folder written
  std::string briefing;          //!< the text of briefing.txt
  Status status = Status::Ok;    //!< Failed: the final ensemble failed too many members
  std::string message;           //!< why
};

//! Runs the campaign. InputError for a bad campaign (before any download),
//! RunError / HttpError for what the network did not deliver or a run that
//! could not complete; in every such case no folder is written.
ForecastOutcome run_forecast(const Campaign& campaign, const ForecastSettings& settings);

//! The folder the forecast writes: settings.output, else [forecast] output,
//! else "<campaign file stem>-forecast" in the working folder.
std::filesystem::path forecast_folder(const Campaign& campaign, const ForecastSettings& settings);

}  // namespace sabat::forecast
