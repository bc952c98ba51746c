#pragma once
// `sabat serve`: a local HTTP server with sabat's JSON API (runs as jobs,
// results as JSON and GeoJSON, the data folder's result files), a
// Tawhiri-compatible prediction endpoint (tawhiri.hpp) and the web map.
// docs/serve.md documents every endpoint; docs/openapi.yaml describes them.
//
// Security model: binds to 127.0.0.1 unless told otherwise; serves files
// only from the data folder (result files) and the web folder (the page),
// each request path resolved and checked to lie inside; a submitted
// configuration may name input files only inside the data folder (or the
// GSHHG folder); request bodies, query strings, member counts and the job
// queue are bounded (413, 414, 400, 429). No authentication: do not bind
// to a public address on an untrusted network.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace sabat::serve {

struct ServeOptions {
  int port = 8080;                       //!< 0: any free port (the chosen one is reported)
  std::string bind = "127.0.0.1";        //!< address to listen on
  std::filesystem::path data_dir = ".";  //!< examples, weather, result files (results/)
  //! The web page's folder; empty: the source tree's src/serve/web (compiled in).
  std::filesystem::path web_dir;
  //! Gridded weather for /api/v1/ (Tawhiri), relative to data_dir: a glob.
  std::string weather_glob = "weather/gfs/*.grib2";
  //! [h] how far a Tawhiri launch may lie from the data's valid times (a
  //! one-time dataset is held constant within it; atmosphere.max_time_offset_h).
  double weather_max_time_offset_h = 6.0;
  std::filesystem::path gshhg_file;   //!< coastlines; empty: geo::kDefaultGshhgFile
  int job_workers = 1;                //!< jobs run at the same time
  int job_queue = 4;                  //!< jobs waiting beyond those (then 429)
  int threads_per_job = 0;            //!< OpenMP threads of a job; 0: all cores
  std::int64_t max_members = 5000;    //!< members of a submitted run (ensemble or per candidate)
  std::int64_t max_candidates = 400;  //!< candidates of a submitted window
  std::size_t max_body_bytes = 256 * 1024;  //!< request body (413 beyond)
  std::size_t max_query_bytes = 4096;       //!< query string (414 beyond)
  int http_threads = 8;                     //!< connections served at the same time
  //! Throws InputError naming the option and the bound.
  void validate() const;
};

class Server {
 public:
  explicit Server(ServeOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  //! Binds (InputError when the address or port cannot be bound) and
  //! returns the port.
  int bind();
  //! Serves until stop() (from another thread or a signal handler's thread).
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sabat::serve
