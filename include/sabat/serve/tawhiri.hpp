#pragma once
// A Tawhiri-compatible prediction (the CUSF/SondeHub predictor's API,
// version 1 as documented in cuspaceflight/tawhiri docs/api.rst): the
// request's parameters, a kinematic flight through a gridded atmosphere
// and the response's JSON (request echo, prediction stages, metadata,
// errors). docs/serve.md describes what is computed and how it differs
// from Tawhiri's own solver.
//
// The kinematic model (Tawhiri's standard and float profiles): the balloon
// rises at ascent_rate, falls at descent_rate * sqrt(rho0 / rho(h)) with
// rho0 = 1.225 kg/m^3 (a parachute at terminal velocity, the sea-level
// descent rate scaled by the air density: Tawhiri's drag descent model),
// floats at float_altitude until stop_datetime, and drifts with the
// grid's horizontal wind at its position, height and time:
//   dlat/dt = v / (R + h), dlon/dt = u / ((R + h) cos lat), R = 6371009 m
// (the mean radius Tawhiri uses). Fourth-order Runge-Kutta with a fixed
// step of 60 s (Tawhiri's), the last step of each stage cut to land exactly
// on its end (burst or float altitude, the ground, stop time). The ground
// is the grid's orography where the grid has it, else sea level.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sabat/atmosphere/grid.hpp"

namespace sabat::serve {

//! An error as Tawhiri reports it: type (RequestException 400,
//! InvalidDatasetException 404, PredictionException 500,
//! InternalException 500, NotYetImplementedException 501) and description.
class TawhiriError : public std::runtime_error {
 public:
  TawhiriError(std::string type, int http_status, const std::string& description)
      : std::runtime_error(description), type_(std::move(type)), status_(http_status) {}
  const std::string& type() const { return type_; }
  int http_status() const { return status_; }

 private:
  std::string type_;
  int status_;
};

struct TawhiriRequest {
  std::string profile =
      "standard_profile";              //!< standard_profile | float_profile | sabat_zero_pressure
  std::optional<std::string> dataset;  //!< RFC 3339, as given
  double launch_latitude = 0.0;        //!< [deg] -90..90
  double launch_longitude = 0.0;       //!< [deg] 0..360 (as Tawhiri; -180..0 accepted too)
  double launch_time_unix = 0.0;       //!< [s]
  std::optional<double> launch_altitude;  //!< [m]; empty: the ground of the grid
  double ascent_rate = 0.0;               //!< [m/s] > 0
  double burst_altitude = 0.0;            //!< [m] standard_profile
  double descent_rate = 0.0;              //!< [m/s] standard_profile, sea level
  double float_altitude = 0.0;            //!< [m] float_profile
  double stop_time_unix = 0.0;            //!< [s] float_profile
  // sabat_zero_pressure (an extension): an ensemble of zero-pressure flights.
  std::string ensemble;      //!< ensemble file, relative to the data folder
  std::int64_t members = 0;  //!< members (0: the file's)
};

//! Limits of a request (the server's protection, not Tawhiri's).
struct TawhiriLimits {
  double max_duration_s = 5.0 * 86400.0;  //!< of a prediction (float stop - launch)
  std::int64_t max_members = 200;         //!< sabat_zero_pressure
};

//! Reads the query parameters (name -> value). Throws TawhiriError
//! RequestException naming the parameter: missing, not a number, out of
//! range, unknown profile, a parameter that is not Tawhiri's or sabat's.
TawhiriRequest parse_tawhiri_request(const std::map<std::string, std::string>& params,
                                     const TawhiriLimits& limits = {});

//! RFC 3339 date-time ("2014-08-19T23:00:00Z", "...+01:00", fractional
//! seconds) to POSIX seconds. std::invalid_argument when malformed.
double parse_rfc3339(const std::string& text);
//! POSIX seconds as RFC 3339 UTC with microseconds when fractional
//! ("2014-08-20T00:39:59.53125Z").
std::string format_rfc3339(double t_unix);

struct TawhiriPoint {
  double t_unix = 0.0, latitude = 0.0, longitude = 0.0, altitude = 0.0;  //!< [s] [deg] [deg] [m]
};
struct TawhiriStage {
  std::string stage;  //!< ascent, descent, float
  std::vector<TawhiriPoint> trajectory;
};

//! The kinematic prediction of a standard or float profile through member
//! `member_number` of the grid. Longitudes of the result are in [0, 360)
//! as Tawhiri's. Throws TawhiriError (RequestException when the launch is
//! not covered by the data: the grid's message).
std::vector<TawhiriStage> predict_kinematic(const TawhiriRequest& r,
                                            std::shared_ptr<const atmosphere::GridDataset> grid,
                                            double max_time_offset_s, int member_number = 0);

//! The request fragment: every parameter with the defaults filled in, the
//! dataset and "version": 1.
nlohmann::json tawhiri_request_json(const TawhiriRequest& r, const std::string& dataset);
//! The prediction fragment.
nlohmann::json tawhiri_prediction_json(const std::vector<TawhiriStage>& stages);
//! {"error": {"type", "description"}, "metadata": {...}}.
nlohmann::json tawhiri_error_json(const TawhiriError& e, double start_unix, double complete_unix);
nlohmann::json tawhiri_metadata_json(double start_unix, double complete_unix);

}  // namespace sabat::serve
