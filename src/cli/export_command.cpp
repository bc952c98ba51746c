// `sabat export FILE.h5 [--kml OUT.kml] [--geojson OUT.geojson] [--csv OUT.csv]
//                       [--members IDS] [--max-tracks N] [--no-events]`
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/io/output_file.hpp"
#include "sabat/outputs/export.hpp"
#include "sabat/outputs/flight_output.hpp"

namespace sabat::cli {

namespace {

struct ExportArgs {
  std::string file, kml, geojson, csv;
  std::vector<std::int64_t> members;
  long long max_tracks = 20;
  bool no_events = false;
};

}  // namespace

void register_export(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "export",
      "Export a flight, ensemble or window file as KML (Google Earth), GeoJSON (GIS) or CSV");
  auto a = std::make_shared<ExportArgs>();
  cmd->add_option("FILE", a->file, "sabat output (flight, ensemble or window HDF5 file)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--kml", a->kml, "write tracks, points and landing ellipses as KML");
  cmd->add_option("--geojson", a->geojson, "write them as GeoJSON (RFC 7946)");
  cmd->add_option(
      "--csv", a->csv,
      "write the table (flight: trajectory; ensemble: members; window: candidates) as CSV");
  cmd->add_option("--members", a->members, "ensemble: ids of the members whose tracks to export")
      ->delimiter(',');
  cmd->add_option("--max-tracks", a->max_tracks,
                  "ensemble: without --members, export the tracks of the first N kept members")
      ->capture_default_str()
      ->check(CLI::Range(0LL, 1000000LL));
  cmd->add_flag("--no-events", a->no_events, "flight: do not export the events as points");
  cmd->callback([a, &action]() {
    action = [a]() {
      if (a->kml.empty() && a->geojson.empty() && a->csv.empty())
        throw InputError("sabat export: nothing to do: give --kml, --geojson and/or --csv");
      io::RunInputs inputs;
      inputs.add_file(a->file, "the file being exported");
      io::check_outputs({{a->kml, "--kml"}, {a->geojson, "--geojson"}, {a->csv, "--csv"}}, inputs);
      io::ExportOptions opt;
      opt.members = a->members;
      opt.max_tracks = static_cast<std::size_t>(a->max_tracks);
      opt.events = !a->no_events;
      if (!a->kml.empty() || !a->geojson.empty()) {
        const io::GeoExport e = io::read_geo_export(a->file, opt);
        if (e.skipped_points > 0)
          std::fprintf(stderr,
                       "sabat export: warning: %s: %zu point(s) without finite coordinates were "
                       "left out\n",
                       a->file.c_str(), e.skipped_points);
        if (!a->kml.empty()) {
          io::write_output_text(a->kml, io::to_kml(e));
          std::printf("sabat export: wrote %s\n", a->kml.c_str());
        }
        if (!a->geojson.empty()) {
          io::write_output_text(a->geojson, io::to_geojson(e));
          std::printf("sabat export: wrote %s\n", a->geojson.c_str());
        }
      }
      if (!a->csv.empty()) {
        io::write_output_text(a->csv, io::table_csv(a->file));
        std::printf("sabat export: wrote %s\n", a->csv.c_str());
      }
      return 0;
    };
  });
}

}  // namespace sabat::cli
