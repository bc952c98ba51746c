// `sabat serve [--port 8080] [--bind 127.0.0.1] [--data DIR] ...`: the
// arguments; the server is sabat::serve::Server (docs/serve.md).
#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "sabat/serve/server.hpp"

namespace sabat::cli {

void register_serve(CLI::App& app, Action& action) {
  auto o = std::make_shared<serve::ServeOptions>();
  auto data = std::make_shared<std::string>(".");
  auto web = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand(
      "serve", "Serve the web map and the HTTP API (sabat's own and Tawhiri's /api/v1/)");
  cmd->add_option("--port", o->port, "TCP port (0: any free port; default 8080)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", o->bind, "address to listen on (default 127.0.0.1: this machine only)");
  cmd->add_option("--data", *data,
                  "data folder: ensembles/ (examples), weather/, result files and results/ "
                  "(default: the working folder)");
  cmd->add_option("--web", *web,
                  "folder of the web page (default: the source tree's src/serve/web)");
  cmd->add_option(
      "--weather", o->weather_glob,
      "gridded weather of /api/v1/, a glob inside --data (default weather/gfs/*.grib2)");
  cmd->add_option("--jobs", o->job_workers, "runs at the same time (default 1)")
      ->check(integer_at_least(1));
  cmd->add_option("--queue", o->job_queue, "runs waiting beyond those, then 429 (default 4)")
      ->check(integer_at_least(0));
  cmd->add_option("--threads", o->threads_per_job, "OpenMP threads per run (default: all cores)")
      ->check(integer_at_least(1));
  cmd->add_option("--max-members", o->max_members, "members of a submitted run (default 5000)")
      ->check(integer_at_least(1));
  action = [o, data, web]() {
    o->data_dir = *data;
    o->web_dir = *web;
    serve::Server server(*o);
    const int port = server.bind();
    std::printf("sabat serve: listening on http://%s:%d/ (data %s)\n",
                o->bind.find(':') != std::string::npos ? fmt::format("[{}]", o->bind).c_str()
                                                       : o->bind.c_str(),
                port, o->data_dir.string().c_str());
    std::fflush(stdout);
    server.run();
    return 0;
  };
}

}  // namespace sabat::cli
