#pragma once
// The datasets of one flight, each described once: the trajectory's columns
// and the summary's fields. These tables drive the trajectory buffers, the
// HDF5 and CSV writers (outputs/flight_output.cpp), the generated tables of
// docs/output-flight.md (test FlightDatasets.DocsTablesAreTheGeneratedOnes)
// and, through the units and long_name attributes they write, the Python
// reader. A new column is a member of Trajectory (flight.hpp), its value in
// FlightRunner::sample (flight.cpp) and one row here.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/flight/flight.hpp"

namespace sabat::flight {

struct TrajectoryColumn {
  std::vector<double> Trajectory::*member;
  std::string_view name;           //!< dataset in /trajectory
  std::string_view csv_name;       //!< column of the CSV trajectory
  std::string_view units;          //!< UDUNITS (time: CF "seconds since <launch>" in HDF5)
  std::string_view long_name;      //!< the dataset's long_name attribute and the docs' meaning
  std::string_view standard_name;  //!< CF standard name ("" when none applies)
  std::string_view csv_format;     //!< fmt format of one CSV value
};

//! The trajectory's columns, time first, in the order of the CSV columns.
std::span<const TrajectoryColumn> trajectory_columns();

struct SummaryField {
  double FlightSummary::*member;
  std::string_view json_key;  //!< key of the --summary-json document (SI, unit in the name)
  std::string_view name;      //!< scalar dataset in /summary
  std::string_view units;
  std::string_view long_name;
};

//! The summary's numeric fields (status and message aside), in output order.
std::span<const SummaryField> summary_fields();

//! One numeric dataset of /events (dimension `event`; the event kind,
//! a string, comes first and is FlightEvent::kind through kFlightEventKinds).
struct EventField {
  double FlightEvent::*member;
  std::string_view name;       //!< dataset in /events
  std::string_view units;      //!< UDUNITS (time: CF "seconds since <launch>" in HDF5)
  std::string_view long_name;  //!< the dataset's long_name attribute and the docs' meaning
};

//! The events' numeric datasets, in output order (time first).
std::span<const EventField> event_fields();

//! The markdown tables of docs/output-flight.md: "trajectory", "summary",
//! "events" or "summary_json" (between <!-- datasets:NAME begin (generated) --> and
//! <!-- datasets:NAME end -->).
std::string datasets_markdown(std::string_view table);

}  // namespace sabat::flight
