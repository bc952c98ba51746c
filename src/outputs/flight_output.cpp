#include "sabat/outputs/flight_output.hpp"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/schema.hpp"
#include "sabat/flight/datasets.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/io/output_file.hpp"

namespace sabat::io {

namespace {
nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json summary_json(const flight::FlightSummary& s) {
  nlohmann::json j;
  j["status"] = std::string(flight::to_string(s.status));
  j["message"] = s.message;
  for (const flight::SummaryField& f : flight::summary_fields())
    j[std::string(f.json_key)] = num(s.*f.member);
  return j;
}

// Long function: a table: the flight file's attributes and groups in the order of
// docs/output-flight.md.
void write_flight_h5(const std::filesystem::path& path, const flight::FlightConfig& cfg,
                     const flight::FlightResult& r, const std::string& atmosphere_description,
                     const std::string& command_line,
                     const std::vector<atmosphere::SoundingUse>& soundings) {
  H5OutputFile f(path);
  f.attribute("file_type", std::string(kFlightFileType));
  f.attribute("format_version", kFlightFormatVersion);
  f.attribute("sabat_version", std::string(kVersion));
  f.attribute("git_describe", std::string(kGitDescribe));
  f.attribute("command_line", command_line);
  f.attribute("name", cfg.name);
  f.attribute("atmosphere", atmosphere_description);
  f.attribute("launch_time", iso8601(cfg.launch.time_unix));
  f.attribute("Conventions", std::string(kConventions));
  f.attribute("config_file", cfg.source.string());
  f.attribute("config_toml", flight::to_toml(cfg));
  if (cfg.atmosphere.model == flight::AtmosphereModel::Sounding)
    f.attribute("sounding_file", cfg.atmosphere.sounding_file.string());
  {
    H5Group g = f.group("launch_site");
    write_launch_site(g, cfg);
  }
  if (!soundings.empty()) {
    H5Group g = f.group("soundings");
    std::vector<std::string> files;
    std::vector<double> times, w;
    for (const atmosphere::SoundingUse& u : soundings) {
      files.push_back(u.file);
      times.push_back(u.time_unix);
    }
    // Weights at launch: linear in time between consecutive nominal times.
    for (std::size_t k = 0; k < soundings.size(); ++k) {
      const double t = cfg.launch.time_unix;
      double x = 0.0;
      if (soundings.size() == 1 || (k == 0 && t <= times[0]) ||
          (k + 1 == soundings.size() && t >= times[k]))
        x = 1.0;
      else if (k + 1 < soundings.size() && t >= times[k] && t < times[k + 1])
        x = (times[k + 1] - t) / (times[k + 1] - times[k]);
      else if (k > 0 && t > times[k - 1] && t < times[k])
        x = (t - times[k - 1]) / (times[k] - times[k - 1]);
      w.push_back(x);
    }
    g.attribute("description", std::string(cfg.atmosphere.blend_in_time
                                               ? "the soundings the flight blended linearly in time"
                                               : "the sounding the flight used"));
    g.write("file", files, "sounding file", {"sounding"});
    g.write("time_unix", times, "seconds since 1970-01-01T00:00:00Z",
            "nominal time (UTC) of each sounding", {"sounding"});
    g.write("weight_at_launch", w, "1",
            "weight of each sounding at the launch (linear in time along the flight)",
            {"sounding"});
  }

  const flight::Trajectory& t = r.trajectory;
  // CF time: seconds since the launch (xarray decodes it to dates).
  const std::string time_units = std::isfinite(cfg.launch.time_unix)
                                     ? "seconds since " + iso8601(cfg.launch.time_unix)
                                     : std::string("s");
  {
    H5Group g = f.group("trajectory");
    g.attribute(
        "description",
        std::string(
            "flight state sampled every integrator.output_interval_s, plus the final point"));
    const Dims time{"time"};
    for (const flight::TrajectoryColumn& c : flight::trajectory_columns()) {
      const std::string name(c.name);
      if (c.member == &flight::Trajectory::t_s) {
        g.write_coordinate(name, t.t_s, time_units, std::string(c.long_name));
        g.attribute_of(name, "axis", "T");
      } else {
        g.write(name, t.*c.member, std::string(c.units), std::string(c.long_name), time);
      }
      if (!c.standard_name.empty())
        g.attribute_of(name, "standard_name", std::string(c.standard_name));
    }
  }
  {
    H5Group g = f.group("events");
    std::vector<std::string> kind;
    for (const auto& e : r.events) kind.push_back(std::string(flight::to_string(e.kind)));
    const Dims event{"event"};
    std::string kinds;
    for (const auto& k : flight::kFlightEventKinds)
      kinds += (kinds.empty() ? "" : ", ") + std::string(k.name);
    g.write("kind", kind, "event kind (" + kinds + ")", event);
    for (const flight::EventField& ef : flight::event_fields()) {
      std::vector<double> v;
      v.reserve(r.events.size());
      for (const auto& e : r.events) v.push_back(e.*ef.member);
      const bool time = ef.member == &flight::FlightEvent::t_s;
      g.write(std::string(ef.name), v, time ? time_units : std::string(ef.units),
              std::string(ef.long_name), event);
    }
  }
  {
    H5Group g = f.group("summary");
    const nlohmann::json j = summary_json(r.summary);
    g.attribute("status", std::string(flight::to_string(r.summary.status)));
    g.attribute("message", r.summary.message);
    g.attribute("json", j.dump(2));
    for (const flight::SummaryField& sf : flight::summary_fields()) {
      const double v = r.summary.*sf.member;
      g.write_scalar(std::string(sf.name), std::isfinite(v) ? v : std::nan(""),
                     std::string(sf.units), std::string(sf.long_name));
    }
  }
  f.commit();
}

void write_flight_csv(const std::filesystem::path& path, const flight::FlightResult& r) {
  const flight::Trajectory& t = r.trajectory;
  const auto columns = flight::trajectory_columns();
  std::string out;
  for (const flight::TrajectoryColumn& c : columns) {
    if (!out.empty()) out += ',';
    out += c.csv_name;
  }
  out += '\n';
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if (k > 0) out += ',';
      fmt::format_to(std::back_inserter(out), fmt::runtime(columns[k].csv_format),
                     (t.*columns[k].member)[i]);
    }
    out += '\n';
  }
  write_output_text(path, out);
}

}  // namespace sabat::io
