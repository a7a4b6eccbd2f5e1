// Scenarios (the YAML files of config/, their settings read and overridden by dotted key, the same keys as the
// CLI's --set), the closed loop of Section V and its metrics (the keys of summary.json).
#include <Python.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "common.hpp"
#include "control_bindings.hpp"
#include "helitrack/analysis/analyze.hpp"
#include "helitrack/identify/identify_run.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/math/validation.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "helitrack/study/compare.hpp"
#include "helitrack/study/robustness.hpp"
#include "helitrack/study/suite.hpp"
#include "helitrack/tune/tune_study.hpp"

namespace helitrack::python {
using namespace pybind11::literals;
namespace {

// --- Settings values -----------------------------------------------------------------------------------------------

// A Python value as the YAML text of an override, the VALUE of --set KEY=VALUE: numbers in their shortest
// round-trip form, booleans as true/false, strings as they are (parsed as YAML, as on the command line), sequences
// and arrays as flow lists.
std::string ValueToYaml(py::handle value, const std::string& key) {
  if (PyBool_Check(value.ptr())) return value.ptr() == Py_True ? "true" : "false";
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  const py::object numpy = py::module_::import("numpy");
  // Arrays first: an ndarray also has __index__.
  if (py::isinstance<py::array>(value) && py::array::ensure(value).ndim() == 0) {
    return ValueToYaml(value.attr("item")(), key);
  }
  if (py::isinstance<py::sequence>(value) || py::isinstance<py::array>(value)) {
    const py::object object = py::reinterpret_borrow<py::object>(value);
    const py::list items = py::isinstance<py::array>(value) ? py::list(object.attr("tolist")()) : py::list(object);
    std::string text = "[";
    for (std::size_t i = 0; i < items.size(); ++i) {
      text += (i ? ", " : "") + ValueToYaml(items[i], key);
    }
    return text + "]";
  }
  if (py::isinstance(value, numpy.attr("bool_"))) return value.cast<bool>() ? "true" : "false";
  if (PyIndex_Check(value.ptr())) return std::string(py::str(py::int_(py::reinterpret_borrow<py::object>(value))));
  if (PyFloat_Check(value.ptr()) || py::isinstance(value, numpy.attr("floating"))) {
    return std::string(py::repr(py::float_(py::reinterpret_borrow<py::object>(value))));
  }
  throw io::ConfigError(key + ": cannot set a value of type " +
                        std::string(py::str(py::type::of(value).attr("__name__"))) +
                        " (expected a number, bool, string or list)");
}

// Overrides given as a dict {key: value}, a list of "KEY=VALUE" strings, or a list of (key, value) pairs.
std::vector<std::string> OverridesFrom(py::handle obj) {
  std::vector<std::string> out;
  if (obj.is_none()) return out;
  if (py::isinstance<py::dict>(obj)) {
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(obj)) {
      const std::string k = py::str(key);
      out.push_back(k + "=" + ValueToYaml(value, k));
    }
    return out;
  }
  if (py::isinstance<py::str>(obj)) throw py::type_error("overrides: expected a dict or a list, got a str");
  for (const py::handle item : py::iter(obj)) {
    if (py::isinstance<py::str>(item)) {
      out.push_back(item.cast<std::string>());
    } else {
      const py::tuple pair = py::tuple(py::reinterpret_borrow<py::object>(item));
      if (pair.size() != 2) throw py::type_error("overrides: expected \"KEY=VALUE\" strings or (key, value) pairs");
      const std::string k = py::str(pair[0]);
      out.push_back(k + "=" + ValueToYaml(pair[1], k));
    }
  }
  return out;
}

std::string KeyOf(const std::string& assignment) { return io::SplitOverride(assignment).first; }

void CollectKeys(const nlohmann::json& node, const std::string& prefix, std::vector<std::string>* keys) {
  for (const auto& [key, value] : node.items()) {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (value.is_object()) {
      CollectKeys(value, path, keys);
    } else {
      keys->push_back(path);
    }
  }
}

// --- Scenario ------------------------------------------------------------------------------------------------------

/// A resolved scenario and what it was resolved from (a file or a text, and the overrides in order), so that every
/// change re-resolves it exactly as the CLI would: `set(key, value)` is `--set key=value`.
class ScenarioHandle {
 public:
  static ScenarioHandle FromFile(std::string path, std::vector<std::string> overrides, std::string controller_file) {
    ScenarioHandle h;
    h.path_ = std::move(path);
    h.controller_file_ = std::move(controller_file);
    h.Resolve(std::move(overrides));
    return h;
  }
  static ScenarioHandle FromText(std::string text, std::string base_dir, std::string name,
                                 std::vector<std::string> overrides) {
    ScenarioHandle h;
    h.from_text_ = true;
    h.text_ = std::move(text);
    h.path_ = std::move(base_dir);
    h.name_ = std::move(name);
    h.Resolve(std::move(overrides));
    return h;
  }

  const io::Scenario& scenario() const { return scenario_; }
  const std::vector<std::string>& overrides() const { return overrides_; }
  std::string source() const { return from_text_ ? name_ : path_; }

  py::object Get(const std::string& key) const {
    const nlohmann::json* node = &scenario_.resolved;
    std::string walked;
    std::size_t begin = 0;
    while (true) {
      const std::size_t dot = key.find('.', begin);
      const std::string part = key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
      if (!node->is_object() || !node->contains(part)) {
        std::string known;
        if (node->is_object()) {
          for (const auto& [k, v] : node->items()) known += (known.empty() ? "" : ", ") + k;
        }
        throw io::ConfigError("scenario '" + source() + "': no setting '" + key + "'" +
                              (known.empty() ? std::string() : " (" + (walked.empty() ? std::string("top level")
                                                                                      : walked) +
                                                                   " has: " + known + ")"));
      }
      node = &(*node)[part];
      walked = walked.empty() ? part : walked + "." + part;
      if (dot == std::string::npos) break;
      begin = dot + 1;
    }
    return JsonToPython(*node);
  }

  void Set(const std::string& key, py::handle value) { Update({key + "=" + ValueToYaml(value, key)}); }

  /// Applies assignments "KEY=VALUE" after the present ones (a key set again replaces its earlier value). Nothing
  /// changes when the result does not resolve.
  void Update(const std::vector<std::string>& assignments) {
    std::vector<std::string> next = overrides_;
    for (const std::string& assignment : assignments) {
      const std::string key = KeyOf(assignment);
      std::erase_if(next, [&](const std::string& a) { return KeyOf(a) == key; });
      next.push_back(assignment);
    }
    Resolve(std::move(next));
  }

 private:
  void Resolve(std::vector<std::string> overrides) {
    io::ScenarioLoadOptions options;
    options.overrides = overrides;
    options.controller_file = controller_file_;
    scenario_ = from_text_ ? io::LoadScenarioFromText(text_, path_, name_, options)
                           : io::LoadScenario(path_, options);
    overrides_ = std::move(overrides);
  }

  bool from_text_ = false;
  std::string path_;  // the file, or the base directory of a text
  std::string text_;
  std::string name_;
  std::string controller_file_;
  std::vector<std::string> overrides_;
  io::Scenario scenario_;
};

// --- Results -------------------------------------------------------------------------------------------------------

// The numeric columns of timeseries.csv, in its order (io::TimeseriesColumns); `saturated` and `status` follow.
using Column = io::TimeseriesColumn;
std::span<const Column> Columns() { return io::TimeseriesColumns(); }

/// One flight: the samples, the metrics and the summary document the CLI writes as summary.json.
struct RunResult {
  SimulationResult result;
  RunMetrics metrics;
  nlohmann::json summary;

  py::array_t<double> Column(const helitrack::python::Column& column) const {
    py::array_t<double> out(static_cast<py::ssize_t>(result.samples.size()));
    auto a = out.mutable_unchecked<1>();
    for (std::size_t i = 0; i < result.samples.size(); ++i) a(static_cast<py::ssize_t>(i)) = column.value(result.samples[i]);
    return out;
  }
  py::array_t<std::int64_t> Saturated() const {
    py::array_t<std::int64_t> out(static_cast<py::ssize_t>(result.samples.size()));
    auto a = out.mutable_unchecked<1>();
    for (std::size_t i = 0; i < result.samples.size(); ++i) a(static_cast<py::ssize_t>(i)) = result.samples[i].output.saturated ? 1 : 0;
    return out;
  }
  py::array Status() const {
    py::list names;
    for (const SimulationSample& s : result.samples) names.append(py::str(ToString(s.output.status)));
    return py::module_::import("numpy").attr("array")(names, "dtype"_a = "U");
  }
  py::object Get(const std::string& name) const {
    for (const auto& column : Columns())
      if (name == column.name) return Column(column);
    if (name == "saturated") return Saturated();
    if (name == "status") return Status();
    throw py::key_error("no column '" + name + "' (see SimulationResult.columns)");
  }
};

std::vector<std::string> ColumnNames() {
  std::vector<std::string> names;
  for (const auto& column : Columns()) names.emplace_back(column.name);
  names.emplace_back("saturated");
  names.emplace_back("status");
  return names;
}

RunResult Fly(const ScenarioHandle& handle, TrackingController* custom, const py::object& on_sample, long every) {
  // A copy: while the GIL is released, another thread or the Python controller itself may change the scenario.
  const io::Scenario sc = handle.scenario();
  if (custom != nullptr) {
    const double period = custom->SamplePeriod();
    if (!(period > 0.0) || IntegerPeriodRatio(period, sc.simulation.plant_step_s) == 0) {
      throw io::ConfigError(FieldError("controller.sample_period()",
                                       "a whole multiple of plant.step_s (" + FormatNumber(sc.simulation.plant_step_s) +
                                           " s)",
                                       period));
    }
  }
  if (every < 1) throw py::value_error("every must be at least 1, got " + std::to_string(every));
  // A Python sink of the closed loop: every `every`-th logged sample as a dict of the timeseries columns, called
  // with the GIL taken back; the first exception it raises is raised after the flight (later calls are skipped).
  SimulateOptions sinks;
  std::optional<py::error_already_set> sink_error;
  long count = 0;
  if (!on_sample.is_none()) {
    sinks.on_sample = [&](const SimulationSample& sample) {
      if (count++ % every != 0) return;
      py::gil_scoped_acquire gil;
      if (sink_error) return;
      try {
        py::dict row;
        for (const auto& column : Columns()) row[column.name] = column.value(sample);
        row["saturated"] = sample.output.saturated;
        row["status"] = std::string(ToString(sample.output.status));
        on_sample(row);
      } catch (py::error_already_set& e) {
        sink_error.emplace(std::move(e));
      }
    };
  }
  RunResult run;
  {
    py::gil_scoped_release release;  // a Python controller takes it back at each step
    io::ScenarioFlightOptions options;
    options.controller = custom;
    run.result = io::FlyScenario(sc, sinks, options);
  }
  if (sink_error) throw std::move(*sink_error);
  if (custom != nullptr) RethrowControllerError(*custom);
  run.metrics = ComputeMetrics(sc.vehicle, sc.simulation, run.result, sc.controller.ReferenceLimits());
  run.summary = io::MakeSummary(sc.resolved, run.metrics, run.result);
  if (custom != nullptr) {
    // The scenario's controller section did not fly: say which controller did.
    run.summary["scenario"]["controller"] = {{"type", "python"},
                                             {"class", std::string(py::str(py::type::of(py::cast(custom)).attr("__qualname__")))}};
  }
  return run;
}

// The result folder of a study called from Python: the one given, or else a new temporary folder (a library call
// does not write into the working folder unasked; the folder is returned as 'out_dir').
std::string StudyFolder(const std::string& out_dir, const std::string& kind) {
  if (!out_dir.empty()) return out_dir;
  std::string pattern = (std::filesystem::temp_directory_path() / ("helitrack_" + kind + "_XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot make a temporary folder for " + kind);
  return pattern;
}

// The worker threads a study may use: 0 (every core) or a positive number.
int CheckedJobs(int jobs) {
  if (jobs < 0) throw py::value_error("jobs must be 0 (every core) or positive, got " + std::to_string(jobs));
  return jobs;
}

// The Scenario class and its loaders.
void BindScenario(py::module_& m) {
  py::class_<ScenarioHandle>(
      m, "Scenario",
      "A resolved scenario (vehicle, plant, initial state, trajectory, wind, controller). Read a setting with\n"
      "scenario['vehicle.mass_kg'] or get(); change one with scenario['vehicle.mass_kg'] = 9.0 or set(), the\n"
      "same dotted keys as the CLI's --set. Every change re-resolves and re-validates the whole scenario; a bad\n"
      "key or value raises ConfigError naming it and leaves the scenario unchanged.")
      .def("get", &ScenarioHandle::Get, py::arg("key"),
           "The resolved value of a setting by dotted key (numbers, bools, strings, lists; a group as a dict).")
      .def("__getitem__", &ScenarioHandle::Get, py::arg("key"))
      .def("set", &ScenarioHandle::Set, py::arg("key"), py::arg("value"),
           "Sets one setting by dotted key, as --set KEY=VALUE (values: numbers [SI units], bools, strings, lists).")
      .def("__setitem__", &ScenarioHandle::Set, py::arg("key"), py::arg("value"))
      .def(
          "update", [](ScenarioHandle& h, py::handle overrides) { h.Update(OverridesFrom(overrides)); },
          py::arg("overrides"), "Sets several settings at once: a dict {key: value} or a list of \"KEY=VALUE\".")
      .def(
          "copy", [](const ScenarioHandle& h) { return h; }, "An independent copy.")
      .def("__copy__", [](const ScenarioHandle& h) { return h; })
      .def("__deepcopy__", [](const ScenarioHandle& h, py::dict) { return h; })
      .def(
          "estimator_settings",
          [](const ScenarioHandle& h) -> py::object {
            const auto* ekf = std::get_if<ErrorStateEkfSettings>(&h.scenario().estimator.settings);
            return ekf != nullptr ? py::cast(*ekf) : py::none();
          },
          "The error-state EKF's settings this scenario flies with (its sensors' datasheet numbers and its\n"
          "estimator: section), for an ErrorStateEkf of your own; None when its estimator is another kind\n"
          "(estimator.type perfect).")
      .def(
          "to_dict", [](const ScenarioHandle& h) { return JsonToPython(h.scenario().resolved); },
          "Every setting used, as resolved (defaults included): the 'scenario' object of summary.json.")
      .def(
          "keys",
          [](const ScenarioHandle& h) {
            std::vector<std::string> keys;
            CollectKeys(h.scenario().resolved, "", &keys);
            return keys;
          },
          "Every dotted key of the resolved scenario.")
      .def_property_readonly("overrides", &ScenarioHandle::overrides, "The KEY=VALUE overrides applied, in order.")
      .def_property_readonly("source", &ScenarioHandle::source, "The scenario file (or the name of a dict).")
      .def_property_readonly("notes", [](const ScenarioHandle& h) { return h.scenario().notes; },
                             "How the files and options combined (e.g. settings of a replaced controller), one "
                             "line each, as the CLI prints them.")
      .def_property_readonly("name", [](const ScenarioHandle& h) { return h.scenario().name; })
      .def_property_readonly("duration_s", [](const ScenarioHandle& h) { return h.scenario().simulation.duration_s; },
                             "Flight duration [s].")
      .def_property_readonly("vehicle", [](const ScenarioHandle& h) { return h.scenario().vehicle; },
                             "A copy of the vehicle's HelicopterParameters.")
      .def_property_readonly("plant_options", [](const ScenarioHandle& h) { return h.scenario().simulation.plant; },
                             "A copy of the PlantOptions.")
      .def_property_readonly("plant_step_s", [](const ScenarioHandle& h) { return h.scenario().simulation.plant_step_s; },
                             "RK4 step of the plant [s].")
      .def_property_readonly("initial_state",
                             [](const ScenarioHandle& h) { return h.scenario().simulation.initial_state; },
                             "A copy of the initial PlantState.")
      .def(
          "disturbance_at",
          [](const ScenarioHandle& h, double time_s) { return WindAt(h.scenario().simulation, time_s); },
          py::arg("time_s"), "The gust and constant external force at time_s [s] (without turbulence).")
      .def(
          "make_controller",
          [](const ScenarioHandle& h) { return io::MakeController(h.scenario().design_vehicle, h.scenario().controller); },
          "A fresh instance of the scenario's controller, to step from Python.")
      .def(
          "make_trajectory", [](const ScenarioHandle& h) { return io::MakeTrajectory(h.scenario().trajectory); },
          "The scenario's reference trajectory.")
      .def("__repr__", [](const ScenarioHandle& h) {
        return "<helitrack.Scenario '" + h.scenario().name + "' from '" + h.source() + "', " +
               std::to_string(h.overrides().size()) + " override(s)>";
      });

  m.def(
      "load_scenario",
      [](const std::string& path, py::handle overrides, const std::string& controller_file) {
        return ScenarioHandle::FromFile(path, OverridesFrom(overrides), controller_file);
      },
      py::arg("path"), py::arg("overrides") = py::none(), py::arg("controller_file") = "",
      "Loads, resolves and validates a scenario file (config/*.yaml). overrides: a dict {key: value} or a list of\n"
      "\"KEY=VALUE\" strings, the keys of --set; controller_file replaces the controller section (as compare's\n"
      "--controllers). Raises ConfigError with one line naming the key or file.");
  m.def(
      "_scenario_from_text",
      [](const std::string& text, const std::string& base_dir, const std::string& name, py::handle overrides) {
        return ScenarioHandle::FromText(text, base_dir, name, OverridesFrom(overrides));
      },
      py::arg("text"), py::arg("base_dir"), py::arg("name"), py::arg("overrides") = py::none());

}

// One flight: simulate and its result.
void BindFlight(py::module_& m) {
  py::class_<RunResult>(
      m, "SimulationResult",
      "One flight. result['x_m'] (or result.timeseries) gives the columns of timeseries.csv as NumPy arrays, one\n"
      "row per controller sample, at full double precision; metrics and timing are the objects of summary.json.")
      .def_property_readonly_static("columns", [](py::object) { return ColumnNames(); },
                                    "The column names, those of timeseries.csv, each with its unit.")
      .def("__getitem__", &RunResult::Get, py::arg("column"))
      .def("__len__", [](const RunResult& r) { return r.result.samples.size(); })
      .def_property_readonly(
          "timeseries",
          [](const RunResult& r) {
            py::dict d;
            for (const std::string& name : ColumnNames()) d[py::str(name)] = r.Get(name);
            return d;
          },
          "Every column as a dict {name: array}.")
      .def_property_readonly("metrics", [](const RunResult& r) { return JsonToPython(r.summary["metrics"]); },
                             "The 'metrics' of summary.json (SI units; None where undefined).")
      .def_property_readonly("timing", [](const RunResult& r) { return JsonToPython(r.summary["timing"]); },
                             "The 'timing' of summary.json: controller step p50/p99 [us], wall_s [s], realtime_factor.")
      .def_property_readonly("summary", [](const RunResult& r) { return JsonToPython(r.summary); },
                             "The document the CLI writes as summary.json.")
      .def_property_readonly("failed", [](const RunResult& r) { return r.metrics.failed; })
      .def_property_readonly("failure_reason", [](const RunResult& r) { return r.result.failure_reason; })
      .def_property_readonly(
          "controller_step_us",
          [](const RunResult& r) {
            return py::array_t<double>(static_cast<py::ssize_t>(r.result.controller_step_us.size()),
                                       r.result.controller_step_us.data());
          },
          "Wall time of each controller step [us].")
      .def(
          "states",
          [](const RunResult& r) {
            constexpr int kWidth = 22;
            py::array_t<double> out({static_cast<py::ssize_t>(r.result.samples.size()), py::ssize_t{kWidth}});
            auto a = out.mutable_unchecked<2>();
            for (std::size_t i = 0; i < r.result.samples.size(); ++i) {
              const PlantState& x = r.result.samples[i].state;
              const auto row = static_cast<py::ssize_t>(i);
              int col = 0;
              const auto put = [&](const auto& v) {
                for (int k = 0; k < v.size(); ++k) a(row, col++) = v[k];
              };
              put(x.position_ned_m);
              put(x.velocity_ned_mps);
              put(x.euler_rad);
              put(x.omega_body_radps);
              put(x.flap_rad);
              put(x.servo_position);
              put(x.servo_rate);
            }
            return out;
          },
          "The plant states at the samples, shape (samples, 22), the layout of PlantState.to_array().")
      .def("__repr__", [](const RunResult& r) {
        return "<helitrack.SimulationResult: " + std::to_string(r.result.samples.size()) + " samples" +
               (r.metrics.failed ? ", failed: " + r.result.failure_reason : std::string()) + ">";
      });

  m.def(
      "simulate",
      [](const ScenarioHandle& scenario, TrackingController* controller, bool allow_large_work,
         const py::object& on_sample, long every) {
        if (!allow_large_work) io::CheckWorkLimits(scenario.scenario(), io::kAllowLargeWorkArgument);
        return Fly(scenario, controller, on_sample, every);
      },
      py::arg("scenario"), py::arg("controller") = nullptr, py::arg("allow_large_work") = false,
      py::arg("on_sample") = py::none(), py::arg("every") = 1,
      "Flies the scenario's closed loop (RK4 plant, the controller at its own period, zero-order holds), as\n"
      "`helitrack run` does, with the GIL released. controller: a TrackingController (e.g. a Python subclass)\n"
      "instead of the scenario's; its period must be an integer multiple of plant.step_s. Beyond the CLI's work\n"
      "limits (README; duration_s / plant.step_s <= 5e7 ...) it raises ConfigError unless allow_large_work.\n"
      "on_sample: a callable given every `every`-th sample as it is flown, a dict of the timeseries columns (a sink\n"
      "of the closed loop, docs/closed-loop.md); an exception it raises is raised after the flight.");
}

// The studies, each as its command does: compare, robustness, suite, tune.
namespace {

// compare and robustness.
void BindCompareAndRobustness(py::module_& m) {
  m.def(
      "compare",
      [](const std::string& scenario_file, const std::vector<std::string>& controller_files, py::handle overrides,
         const std::string& out_dir, int jobs, bool allow_large_work) {
        CheckedJobs(jobs);
        study::CompareSettings settings;
        settings.scenario_file = scenario_file;
        settings.controller_files = controller_files;
        settings.overrides = OverridesFrom(overrides);
        if (!allow_large_work) study::CheckCompareWork(settings, io::kAllowLargeWorkArgument);
        const std::string folder = StudyFolder(out_dir, "compare");
        study::RunnerOptions runner;
        runner.jobs = CheckedJobs(jobs);
        study::CompareReport report;
        {
          py::gil_scoped_release release;
          report = study::RunCompareStudy(settings, runner, folder);
        }
        py::dict metrics;
        for (const study::CompareEntry& entry : report.entries) {
          metrics[py::str(entry.name)] = JsonToPython(entry.outcome.summary["metrics"]);
        }
        py::dict out;
        out["comparison"] = JsonToPython(report.comparison);
        out["metrics"] = metrics;
        out["out_dir"] = report.out_dir.string();
        out["any_failed"] = report.any_failed;
        out["notes"] = report.notes;
        return out;
      },
      py::arg("scenario_file"), py::arg("controller_files"), py::arg("overrides") = py::none(),
      py::arg("out_dir") = "", py::arg("jobs") = 0, py::arg("allow_large_work") = false,
      "`helitrack compare`: the scenario flown by each controller file (each replaces the scenario's controller\n"
      "section), on `jobs` threads (0: every core), the GIL released. Writes out_dir (empty: a new temporary folder)\n"
      "as the CLI does and returns {'comparison': comparison.json, 'metrics': {controller: summary.json metrics},\n"
      "'out_dir', 'any_failed', 'notes'}.");
  m.def(
      "robustness",
      [](const std::string& scenario_file, const std::vector<std::string>& scales, int samples,
         unsigned long long seed, const std::vector<std::string>& controller_files, py::handle overrides,
         const std::string& out_dir, int jobs, bool timeseries, bool allow_large_work,
         const std::vector<std::string>& draws) {
        if (samples < 1) throw io::ConfigError("samples must be >= 1, got " + std::to_string(samples));
        study::RobustnessSettings settings;
        settings.scenario_file = scenario_file;
        settings.scales = scales;
        settings.draws = draws;
        settings.samples = samples;
        settings.seed = seed;
        settings.controller_files = controller_files;
        settings.overrides = OverridesFrom(overrides);
        settings.timeseries = timeseries;
        if (!allow_large_work) study::CheckRobustnessWork(settings, io::kAllowLargeWorkArgument);
        study::RobustnessRunOptions options;
        options.runner.jobs = CheckedJobs(jobs);
        options.out_dir = StudyFolder(out_dir, "robustness");
        study::RobustnessRun run;
        {
          py::gil_scoped_release release;
          const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(settings, jobs);
          run = study::RunRobustnessStudy(plan, options);
        }
        py::dict out;
        out["summary"] = JsonToPython(run.report.summary);
        out["csv"] = run.report.csv;
        out["out_dir"] = run.out_dir.string();
        out["any_failed"] = run.report.any_failed;
        return out;
      },
      py::arg("scenario_file"), py::arg("scales"), py::arg("samples") = 20, py::arg("seed") = 1,
      py::arg("controller_files") = std::vector<std::string>{}, py::arg("overrides") = py::none(),
      py::arg("out_dir") = "", py::arg("jobs") = 0, py::arg("timeseries") = false, py::arg("allow_large_work") = false,
      py::arg("draws") = std::vector<std::string>{},
      "`helitrack robustness`: seeded Monte Carlo of model error (docs/robustness.md). scales: [\"KEY=LOW:HIGH\"],\n"
      "factors drawn per sample; draws: [\"KEY=LOW:HIGH\"], values drawn per sample (--draw); every controller on the same samples, designed for the nominal vehicle; `jobs`\n"
      "threads, the GIL released. Writes out_dir (empty: a new temporary folder) as the CLI does and returns\n"
      "{'summary': robustness.json, 'csv': robustness.csv, 'out_dir', 'any_failed'}.");

}

// suite and tune.
void BindSuiteAndTune(py::module_& m) {
  m.def(
      "suite",
      [](const std::string& suite_dir, const std::vector<std::string>& controller_files, py::handle overrides,
         const std::string& out_dir, int jobs, bool allow_infeasible, bool timeseries, bool allow_large_work) {
        study::SuiteSettings settings;
        settings.suite_dir = suite_dir;
        settings.controller_files = controller_files;
        settings.overrides = OverridesFrom(overrides);
        settings.allow_infeasible = allow_infeasible;
        settings.timeseries = timeseries;
        settings.check_work_limits = !allow_large_work;
        study::SuiteRunOptions options;
        options.runner.jobs = CheckedJobs(jobs);
        options.out_dir = StudyFolder(out_dir, "suite");
        options.command = "helitrack.suite (Python)";
        study::SuiteRun run;
        {
          py::gil_scoped_release release;
          run = study::RunSuiteStudy(study::SuitePlan::Prepare(settings), options);
        }
        py::dict out;
        out["suite"] = JsonToPython(run.suite);
        out["markdown"] = run.markdown;
        out["out_dir"] = run.out_dir.string();
        out["any_failed"] = run.any_failed;
        return out;
      },
      py::arg("suite_dir"), py::arg("controller_files"), py::arg("overrides") = py::none(), py::arg("out_dir") = "",
      py::arg("jobs") = 0, py::arg("allow_infeasible") = false, py::arg("timeseries") = false,
      py::arg("allow_large_work") = false,
      "`helitrack suite` (docs/suite.md): every scenario file of suite_dir flown with every controller file, on\n"
      "`jobs` threads with the GIL released. Writes out_dir (empty: a new temporary folder) as the CLI does and\n"
      "returns {'suite': suite.json, 'markdown': suite.md, 'out_dir', 'any_failed'}.");

  m.def(
      "tune",
      [](const std::string& controller_file, const std::vector<std::string>& search,
         const std::vector<std::string>& scenario_files, const std::string& reference_file,
         const std::vector<std::string>& scales, int samples, int budget, unsigned long long seed,
         const std::vector<std::string>& weights, py::handle overrides, const std::string& out_dir, int jobs,
         bool allow_large_work, const std::vector<std::string>& draws) {
        tune::TuneSettings settings;
        settings.controller_file = controller_file;
        settings.reference_file = reference_file;
        settings.search = search;
        settings.scenario_files = scenario_files;
        settings.scales = scales;
        settings.draws = draws;
        settings.samples = samples;
        settings.budget = budget;
        settings.seed = seed;
        settings.overrides = OverridesFrom(overrides);
        for (const std::string& w : weights) tune::SetWeight(w, &settings.weights);
        tune::TuneRunOptions options;
        options.runner.jobs = CheckedJobs(jobs);
        options.command = "helitrack.tune (Python)";
        tune::TuneRun run;
        {
          py::gil_scoped_release release;
          const tune::TunePlan plan = tune::TunePlan::Prepare(settings, study::ResolveJobs(jobs));
          if (!allow_large_work) tune::CheckTuneWork(plan, io::kAllowLargeWorkArgument);
          options.out_dir = StudyFolder(out_dir, "tune");
          run = tune::RunTuneStudy(plan, options);
        }
        py::dict out;
        out["tune"] = JsonToPython(run.document);
        out["out_dir"] = run.out_dir.string();
        out["best_values"] = run.result.best_values;
        out["best_objective"] = run.result.best_score.objective;
        return out;
      },
      py::arg("controller_file"), py::arg("search"), py::arg("scenario_files"), py::arg("reference_file") = "",
      py::arg("scales") = std::vector<std::string>{}, py::arg("samples") = 0, py::arg("budget") = 100,
      py::arg("seed") = 1, py::arg("weights") = std::vector<std::string>{}, py::arg("overrides") = py::none(),
      py::arg("out_dir") = "", py::arg("jobs") = 0, py::arg("allow_large_work") = false,
      py::arg("draws") = std::vector<std::string>{},
      "`helitrack tune` (docs/tuning.md): searches the controller file's settings (search: [\"KEY=LOW:HIGH[:log]\"])\n"
      "with NLopt (CRS2-LM, then BOBYQA) for the lowest robust objective over the training scenarios and samples;\n"
      "`jobs` threads, the GIL released. Writes out_dir (empty: a new temporary folder) as the CLI does\n"
      "(tuned.yaml, history.csv, convergence.svg, tune.json) and returns {'tune': tune.json, 'out_dir',\n"
      "'best_values', 'best_objective'}. Bad input raises ConfigError naming the key.");

}

}  // namespace

// analyze: the margins at hover trim (docs/margins.md).
void BindAnalyze(py::module_& m) {
  m.def(
      "analyze",
      [](const std::string& scenario_file, py::handle overrides, const std::vector<std::string>& breaks, bool bisect,
         double from_hz, double to_hz, double sweep_s, double magnitude, const std::string& out_dir,
         bool allow_large_work) {
        const io::Scenario scenario = io::LoadScenario(scenario_file, {OverridesFrom(overrides), ""});
        analysis::AnalyzeSettings settings;
        settings.breaks = analysis::BreakPointsNamed(breaks);
        settings.bisect = bisect;
        settings.from_hz = from_hz;
        settings.to_hz = to_hz;
        settings.sweep_s = sweep_s;
        settings.magnitude = magnitude;
        if (!allow_large_work) {
          io::CheckWorkLimits(analysis::AnalysisFlight(scenario, settings), io::kAllowLargeWorkArgument);
        }
        const std::string folder = StudyFolder(out_dir, "analyze");
        io::StagedResultDirectory staged(folder, "analyze", scenario.input_files);
        nlohmann::json doc;
        {
          py::gil_scoped_release release;
          doc = analysis::Analyze(scenario, settings);
        }
        io::WriteTextFile(staged.path() / "analysis.json", doc.dump(2) + "\n");
        staged.Commit();
        py::dict out = JsonToPython(doc).cast<py::dict>();
        out["out_dir"] = folder;
        return out;
      },
      py::arg("scenario_file"), py::arg("overrides") = py::none(), py::arg("breaks") = std::vector<std::string>{},
      py::arg("bisect") = false, py::arg("from_hz") = 0.05, py::arg("to_hz") = 20.0, py::arg("sweep_s") = 120.0,
      py::arg("magnitude") = 0.0, py::arg("out_dir") = "", py::arg("allow_large_work") = false,
      "`helitrack analyze`: at hover trim, each break point's loop measured by a sweep of the nonlinear loop and the\n"
      "linear model's margins and poles beside it (and with bisect the nonlinear flight's stability boundaries).\n"
      "breaks: injection-point names (empty: the four actuator channels). Writes out_dir/analysis.json (empty: a\n"
      "new temporary folder) and returns its content as a dict, with 'out_dir'.");
}

// identify: the vehicle's parameters from sensor logs (docs/identification.md).
void BindIdentify(py::module_& m) {
  m.def(
      "identify",
      [](const std::vector<std::string>& log_dirs, const std::string& vehicle_file, const std::string& scenario_file,
         py::handle overrides, const std::vector<std::string>& parameters,
         const std::vector<std::string>& validate_dirs, const std::string& out_dir) {
        identify::IdentifyRequest request;
        request.log_dirs = log_dirs;
        request.vehicle_file = vehicle_file;
        request.scenario_file = scenario_file;
        request.overrides = OverridesFrom(overrides);
        request.parameters = parameters;
        request.validate_dirs = validate_dirs;
        request.out_dir = StudyFolder(out_dir, "identify");
        identify::IdentifyRun run;
        {
          py::gil_scoped_release release;
          run = identify::RunIdentification(request);
        }
        py::dict out = JsonToPython(run.document).cast<py::dict>();
        out["out_dir"] = request.out_dir.string();
        return out;
      },
      py::arg("log_dirs"), py::arg("vehicle_file") = "", py::arg("scenario_file") = "",
      py::arg("overrides") = py::none(), py::arg("parameters") = std::vector<std::string>{},
      py::arg("validate_dirs") = std::vector<std::string>{}, py::arg("out_dir") = "",
      "`helitrack identify` (docs/identification.md): the start vehicle's parameters (vehicle_file, or the\n"
      "scenario's vehicle; the scenario's plant section gives the model's structure) identified from the sensor\n"
      "logs (`run --sensor-log` folders), each validated log checked in the time domain. Writes out_dir (empty: a\n"
      "new temporary folder: identify.json, vehicle.yaml, plant.yaml) and returns identify.json as a dict, with\n"
      "'out_dir'. Bad input raises ConfigError naming it.");
}

void BindStudies(py::module_& m) {
  BindCompareAndRobustness(m);
  BindSuiteAndTune(m);
  BindAnalyze(m);
  BindIdentify(m);
}

}  // namespace

void BindSimulation(py::module_& m) {
  BindScenario(m);
  BindFlight(m);
  BindStudies(m);
}

}  // namespace helitrack::python
