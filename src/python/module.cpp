// The native part of the Python package `sabat` (docs/python.md): runs a
// flight, an ensemble or a launch window through the library API
// (include/sabat/sabat.hpp) and writes the same HDF5 file as the executable,
// which the Python side (src/python/sabat/__init__.py) opens with xarray.
//
// The GIL is released while the flights run; a progress callable is called
// with the GIL held (from the thread that called the run). Errors keep the
// library's messages: InputError -> sabat.InputError (a ValueError),
// RunError and the others -> sabat.RunError (a RuntimeError).
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <cstdint>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/outputs/flight_output.hpp"
#include "sabat/outputs/run_checks.hpp"
#include "sabat/sabat.hpp"
#include "sabat/window/output.hpp"

namespace py = pybind11;

namespace {

// The overrides, checked as the executable checks its options (same bounds,
// the argument's name instead of the option's).
void check_at_least(const char* name, std::optional<long long> v, long long lo) {
  if (v && *v < lo)
    throw sabat::InputError(fmt::format("{} = {}: must be an integer >= {}", name, *v, lo));
}

struct Overrides {
  std::optional<long long> members, seed, threads;
  bool reference = false;
};

// Settings for a run from Python: overrides, the output checks the
// executable makes (the output is no input, its folder exists, ...),
// warnings collected, progress through the Python callable with the GIL.
struct PySettings {
  sabat::RunSettings settings;
  std::vector<std::string> warnings, notes;
  std::exception_ptr progress_error;  // raised after the run
};

void apply(PySettings& ps, const Overrides& o, const std::string& output,
           const std::optional<py::function>& progress) {
  check_at_least("members", o.members, 1);
  check_at_least("threads", o.threads, 1);
  check_at_least("seed", o.seed, 0);
  sabat::RunSettings& s = ps.settings;
  if (o.members) s.members = *o.members;
  if (o.seed) s.seed = static_cast<std::uint64_t>(*o.seed);
  if (o.threads) s.threads = static_cast<int>(*o.threads);
  s.reference = o.reference;
  s.checkpoint_output = output;
  s.warn = [&ps](const std::string& w) { ps.warnings.push_back(w); };
  s.note = [&ps](const std::string& n) { ps.notes.push_back(n); };
  if (progress) {
    // Called on the calling thread (OpenMP thread 0 of the run) with the
    // GIL released: take it for the call. Nothing may escape into the
    // parallel region, so an exception of the callable is kept, its
    // further calls skipped, and it is raised once the run is over.
    py::function f = *progress;
    s.progress = [&ps, f](std::int64_t done, std::int64_t total) {
      if (ps.progress_error) return;
      py::gil_scoped_acquire gil;
      try {
        f(done, total);
      } catch (...) {
        ps.progress_error = std::current_exception();
      }
    };
  }
}

void rethrow_progress_error(const PySettings& ps) {
  if (ps.progress_error) std::rethrow_exception(ps.progress_error);
}

std::string status_name(sabat::Status s) {
  return s == sabat::Status::Ok ? "ok" : "failed";
}

py::dict run_flight(const std::string& file, const std::string& output,
                    std::optional<std::string> csv) {
  sabat::FlightOutcome o;
  {
    py::gil_scoped_release nogil;
    const sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(file);
    sabat::io::RunInputs inputs;
    sabat::io::add_inputs(inputs, cfg);
    sabat::io::check_outputs({{output, "output"}, {csv.value_or(""), "csv"}}, inputs);
    sabat::io::check_memory(sabat::io::estimate_flight_memory(cfg, csv.has_value()), file, 0.0,
                            cfg.run.max_memory_gb);
    o = sabat::run_flight(cfg);
    sabat::io::write_flight_h5(output, o.config, o.result, o.atmosphere, "sabat.run_flight " + file,
                               o.soundings);
    if (csv) sabat::io::write_flight_csv(*csv, o.result);
  }
  py::dict d;
  d["output"] = output;
  d["status"] = status_name(o.status);
  d["message"] = o.result.summary.message;
  d["summary_json"] = sabat::io::summary_json(o.result.summary).dump();
  d["atmosphere"] = o.atmosphere;
  d["warnings"] = o.warnings;
  d["notes"] = std::vector<std::string>{};
  return d;
}

py::dict run_ensemble(const std::string& file, const std::string& output, const Overrides& ov,
                      std::optional<py::function> progress) {
  PySettings ps;
  apply(ps, ov, output, progress);
  ps.settings.check_ensemble = [&](const sabat::ensemble::EnsembleConfig& cfg) {
    sabat::io::RunInputs inputs;
    sabat::io::add_inputs(inputs, cfg);
    sabat::io::check_outputs({{output, "output"}}, inputs);
    sabat::io::check_memory(sabat::io::estimate_ensemble_memory(cfg, ps.settings.threads, false),
                            file, 0.0, cfg.flight.run.max_memory_gb);
  };
  sabat::EnsembleOutcome o;
  std::string report, summary;
  {
    py::gil_scoped_release nogil;
    o = sabat::run_ensemble(std::filesystem::path(file), ps.settings);
    sabat::ensemble::write_ensemble_hdf5(output, o.prepared, o.run, o.statistics);
    o.extras.outputs_written();
    report = sabat::ensemble::text_report(o.prepared, o.run, o.statistics);
    summary = sabat::ensemble::summary_json(o.prepared, o.run, o.statistics).dump();
  }
  rethrow_progress_error(ps);
  py::dict d;
  d["output"] = output;
  d["status"] = status_name(o.status);
  d["message"] = o.message;
  d["report"] = report;
  d["summary_json"] = summary;
  d["warnings"] = ps.warnings;
  d["notes"] = ps.notes;
  return d;
}

py::dict run_window(const std::string& file, const std::string& output, const Overrides& ov,
                    std::optional<std::string> csv, std::optional<py::function> progress) {
  if (ov.seed)
    throw sabat::InputError(
        "seed: a window takes no seed override (the window command has none either): every "
        "candidate uses the file's master seed (docs/window-file.md)");
  PySettings ps;
  apply(ps, ov, output, progress);
  ps.settings.check_window = [&](const sabat::window::WindowConfig& cfg) {
    sabat::io::RunInputs inputs;
    sabat::io::add_inputs(inputs, cfg);
    sabat::io::check_outputs({{output, "output"}, {csv.value_or(""), "csv"}}, inputs);
    sabat::io::check_memory(sabat::io::estimate_window_memory(cfg, ps.settings.threads, false),
                            file, 0.0, cfg.ensemble.flight.run.max_memory_gb);
  };
  sabat::WindowOutcome o;
  std::string table;
  {
    py::gil_scoped_release nogil;
    o = sabat::run_window(std::filesystem::path(file), ps.settings);
    sabat::window::write_window_hdf5(output, o.prepared, o.result);
    if (csv) sabat::window::write_window_csv(*csv, o.prepared, o.result);
    o.extras.outputs_written();
    table = sabat::window::text_table(o.prepared, o.result);
  }
  rethrow_progress_error(ps);
  py::dict d;
  d["output"] = output;
  d["status"] = status_name(o.status);
  d["message"] = std::string();
  d["report"] = table;
  d["warnings"] = ps.warnings;
  d["notes"] = ps.notes;
  return d;
}

}  // namespace

PYBIND11_MODULE(_sabat, m) {
  m.doc() = "sabat's native runs (use the package sabat: docs/python.md)";
  m.attr("version") = std::string(sabat::kVersion);
  m.attr("git_describe") = std::string(sabat::kGitDescribe);

  // Exceptions: the library's message as is (file, key, value, bound).
  static py::exception<sabat::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<sabat::RunError> run_error(m, "RunError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const sabat::InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const sabat::RunError& e) {
      PyErr_SetString(run_error.ptr(), e.what());
    } catch (const sabat::ReportedError& e) {
      PyErr_SetString(e.code() == 2 ? input_error.ptr() : run_error.ptr(), e.what());
    }
  });

  py::class_<Overrides>(m, "Overrides")
      .def(py::init<>())
      .def_readwrite("members", &Overrides::members)
      .def_readwrite("seed", &Overrides::seed)
      .def_readwrite("threads", &Overrides::threads)
      .def_readwrite("reference", &Overrides::reference);

  m.def("run_flight", &run_flight, py::arg("file"), py::arg("output"), py::arg("csv") = py::none(),
        "Flies a flight file, writes OUTPUT (HDF5, docs/output-flight.md); returns a dict.");
  m.def("run_ensemble", &run_ensemble, py::arg("file"), py::arg("output"), py::arg("overrides"),
        py::arg("progress") = py::none(),
        "Runs an ensemble file, writes OUTPUT (HDF5, docs/output-ensemble.md); returns a dict.");
  m.def("run_window", &run_window, py::arg("file"), py::arg("output"), py::arg("overrides"),
        py::arg("csv") = py::none(), py::arg("progress") = py::none(),
        "Runs a window file, writes OUTPUT (HDF5, docs/output-window.md); returns a dict.");
}
