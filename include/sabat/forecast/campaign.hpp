#pragma once
// A campaign file (docs/forecast.md): a window file (docs/window-file.md:
// flight, members per candidate, seed, [candidates], [mission],
// [statistics], [[uncertain]], [weather]) plus three tables of its own:
//   [site]      the launch point (replaces the flight file's [launch] position),
//   [data]      what `sabat fetch` downloads (the fetch command's options as keys),
//   [forecast]  the output folder and the final ensemble's member count.
// The flight's [atmosphere] is replaced by the fetched gridded weather.
//
// Reading is strict, as every sabat input: an unknown key, a wrong type or
// a value out of range is an InputError "FILE:LINE: key = value: what",
// raised before any download (the window part is read once with no weather
// files to check it, and again on the fetched files).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sabat/fetch/fetch.hpp"
#include "sabat/window/config.hpp"

namespace sabat::forecast {

//! The sources `sabat forecast` takes: gridded forecasts.
inline constexpr const char* kForecastSources[] = {"gfs", "gfs-0p50", "gefs", "ecmwf", "ecmwf-ens"};

struct Site {
  std::string name;            //!< for the briefing ("" : the campaign's name)
  double latitude_deg = 0.0;   //!< [deg] WGS84
  double longitude_deg = 0.0;  //!< [deg] WGS84, east positive
  double elevation_m = 0.0;    //!< [m] above mean sea level
};

struct Campaign {
  std::filesystem::path source;  //!< the campaign file
  std::string text;              //!< its full text
  std::string name;
  Site site;
  //! What to download (out_dir is chosen by the forecast: a folder of the cache).
  fetch::FetchOptions data;
  std::filesystem::path output;         //!< [forecast] output (relative: to the working folder)
  std::int64_t ensemble_members = 200;  //!< the final ensemble for the best candidate
  //! The window file part: the text with [site], [data] and [forecast]
  //! blanked line by line (line numbers are the campaign's).
  std::string window_text;
  //! The window as read with no weather files (the checks before any download).
  window::WindowConfig checked;
};

//! Reads and checks a campaign file. InputError naming file, line, key,
//! value and what was expected.
Campaign load_campaign_file(const std::filesystem::path& path);
//! The same from the file's text (`path` names it in messages; relative
//! paths in it, such as `flight`, are taken from its folder).
Campaign parse_campaign(const std::string& text, const std::filesystem::path& path);

//! The window of the campaign through the fetched files: the flight's
//! [atmosphere] replaced by model = "grid" on `grid_files` (its grid keys
//! region, max_time_offset_h, radiation kept), its launch position by
//! [site]; the config text is the campaign's.
window::WindowConfig campaign_window(const Campaign& c,
                                     const std::vector<std::filesystem::path>& grid_files);

}  // namespace sabat::forecast
