#include "helitrack/study/robustness.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/range_option.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/study/journal.hpp"

namespace helitrack::study {
namespace {

namespace fs = std::filesystem;

ScaledSetting ParseScale(const std::string& text) {
  const io::RangeOption range = io::ParseRangeOption(text, io::RangeOptionRules{});
  ScaledSetting s;
  s.key = range.key;
  s.low = range.low;
  s.high = range.high;
  return s;
}

// The resolved value at a dotted path, which must be a number or (`lists`) an array of numbers; messages name
// `option` (--scale, --draw).
nlohmann::json Lookup(const nlohmann::json& resolved, const std::string& key, const std::string& option = "--scale",
                      bool lists = true) {
  const nlohmann::json* node = &resolved;
  std::stringstream path(key);
  std::string part;
  while (std::getline(path, part, '.')) {
    if (!node->is_object() || !node->contains(part)) throw io::ConfigError(option + " " + key + ": no such setting");
    node = &(*node)[part];
  }
  const bool numeric_array =
      lists && node->is_array() && !node->empty() &&
      std::all_of(node->begin(), node->end(), [](const nlohmann::json& v) { return v.is_number(); });
  if (!node->is_number() && !numeric_array) {
    throw io::ConfigError(option + " " + key + (lists ? ": not a number or a list of numbers" : ": not a number") +
                          " (got " + node->dump() + ")");
  }
  return *node;
}

// A --draw option, checked against the scenario: the key is a real-number setting the scenario accepts a value of
// the range for (LOW, HIGH or the middle, after the study's overrides; a gust direction key over a vector gust is
// one, docs/conventions.md). A range only partly physical is the redraws' business; one with none of the three
// accepted is refused with the scenario's reason (an unknown key, a text setting, no physical value).
DrawnSetting ParseDraw(const std::string& text, const RobustnessSettings& o) {
  const io::RangeOption range =
      io::ParseRangeOption(text, io::RangeOptionRules{"--draw", "wind.gust.azimuth_rad=0:6.283185307179586"});
  DrawnSetting d{range.key, range.low, range.high};
  std::optional<std::string> first_error;
  for (const double value : {d.low, d.high, 0.5 * (d.low + d.high)}) {
    std::vector<std::string> overrides = o.overrides;
    overrides.push_back(d.key + "=" + io::FormatExactNumber(value));
    try {
      const io::Scenario accepted = io::LoadScenario(o.scenario_file, {overrides, ""});
      if (Lookup(accepted.resolved, d.key, "--draw", false).is_number_integer())
        throw io::ConfigError("--draw " + d.key + ": a whole-number setting (--draw draws real numbers)");
      return d;
    } catch (const io::ConfigError& e) {
      const std::string message = e.what();
      if (message.rfind("--draw ", 0) == 0) throw;
      if (!first_error) first_error = message;
    }
  }
  throw io::ConfigError("--draw " + d.key + ": " + *first_error);
}

// Draws every factor of one sample from `rng`, in the order of the --scale options, element after element, then
// every --draw value in the order of those options. A fixed range (LOW == HIGH) draws nothing from `rng`.
void DrawFactors(const std::vector<ScaledSetting>& scales, const std::vector<DrawnSetting>& draws,
                 std::mt19937_64& rng, RobustnessSample* sample) {
  sample->factors.clear();
  for (const ScaledSetting& s : scales) {
    std::uniform_real_distribution<double> factor(s.low, s.high);
    std::vector<double> drawn;
    for (std::size_t i = 0; i < s.Size(); ++i) drawn.push_back(s.low == s.high ? s.low : factor(rng));
    sample->factors.push_back(std::move(drawn));
  }
  sample->drawn.clear();
  for (const DrawnSetting& d : draws) {
    std::uniform_real_distribution<double> value(d.low, d.high);
    sample->drawn.push_back(d.low == d.high ? d.low : value(rng));
  }
}

void MakeOverrides(const std::vector<ScaledSetting>& scales, const std::vector<DrawnSetting>& draws,
                   const std::vector<std::string>& base, RobustnessSample* sample) {
  sample->overrides = base;
  for (std::size_t j = 0; j < scales.size(); ++j) {
    const ScaledSetting& s = scales[j];
    const std::vector<double>& f = sample->factors[j];
    std::string value;
    if (s.nominal.is_number()) {
      value = io::FormatExactNumber(s.nominal.get<double>() * f[0]);
    } else {
      value = "[";
      for (std::size_t i = 0; i < s.nominal.size(); ++i) {
        value += fmt::format("{}{}", i ? "," : "", io::FormatExactNumber(s.nominal[i].get<double>() * f[i]));
      }
      value += "]";
    }
    sample->overrides.push_back(s.key + "=" + value);
  }
  for (std::size_t j = 0; j < draws.size(); ++j)
    sample->overrides.push_back(draws[j].key + "=" + io::FormatExactNumber(sample->drawn[j]));
}

// The sample's own generator for redraws: a function of the study seed and the sample index alone.
std::mt19937_64 SampleStream(unsigned long long seed, std::size_t index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(static_cast<std::uint64_t>(index) >> 32),
                    0x72656472u /* "redr" */};
  return std::mt19937_64(seq);
}

// The metrics a robustness study reports, as lengths [m] (a missing peak counts as 0).
std::vector<double> StudyMetrics(const RunMetrics& m) {
  return {m.rms_pos_error_last10s_m, m.max_pos_error_after_gust_m.value_or(0.0), m.max_pos_error_m};
}

// Flies the nominal scenario of every controller at the reference step and at each candidate, and keeps the coarsest
// candidate whose metrics are all within the tolerance of the reference's.
PlantStepChoice ChoosePlantStep(const RobustnessSettings& o, const std::vector<StudyController>& controllers,
                                double reference_step_s, int jobs) {
  PlantStepChoice choice;
  choice.reference_step_s = reference_step_s;
  choice.chosen_step_s = reference_step_s;
  std::vector<double> steps = {reference_step_s};
  for (double multiple : kPlantStepCandidates) steps.push_back(multiple * reference_step_s);
  // metrics[step][controller]; empty when the step is not allowed (it does not divide a controller period).
  std::vector<std::vector<std::vector<double>>> metrics(steps.size(),
                                                        std::vector<std::vector<double>>(controllers.size()));
  std::vector<bool> allowed(steps.size(), true);
  std::mutex lock;
  ParallelFor(steps.size() * controllers.size(), jobs, [&](std::size_t job) {
    const std::size_t s = job / controllers.size(), c = job % controllers.size();
    std::vector<std::string> overrides = o.overrides;
    overrides.push_back("plant.step_s=" + io::FormatExactNumber(steps[s]));
    io::Scenario scenario;
    try {
      scenario = io::LoadScenario(o.scenario_file, {overrides, controllers[c].file});
    } catch (const io::ConfigError&) {
      if (s == 0) throw;
      const std::lock_guard<std::mutex> guard(lock);
      allowed[s] = false;
      return;
    }
    const FlightOutcome outcome = FlyFlight(Flight{scenario, controllers[c].design_vehicle}, job, false);
    metrics[s][c] = StudyMetrics(outcome.record.metrics);
  });
  for (std::size_t s = 1; s < steps.size(); ++s) {
    double worst = std::numeric_limits<double>::quiet_NaN();
    if (allowed[s]) {
      worst = 0.0;
      for (std::size_t c = 0; c < controllers.size(); ++c)
        for (std::size_t i = 0; i < metrics[0][c].size(); ++i)
          worst = std::max(worst, std::abs(metrics[s][c][i] - metrics[0][c][i]));
    }
    choice.candidates.emplace_back(steps[s], worst);
    if (allowed[s] && worst <= o.plant_step_tolerance_m && choice.chosen_step_s == reference_step_s) {
      choice.chosen_step_s = steps[s];  // candidates go from the coarsest: the first that passes
    }
  }
  return choice;
}

}  // namespace

void CheckRobustnessWork(const RobustnessSettings& settings, const std::string& lift) {
  const io::Scenario nominal = io::LoadScenario(settings.scenario_file, {settings.overrides, ""});
  const std::size_t controllers = std::max<std::size_t>(1, settings.controller_files.size());
  io::CheckStudyLimits(nominal, static_cast<double>(settings.samples) * static_cast<double>(controllers),
                       fmt::format("samples {} x {} controller(s)", settings.samples, controllers), lift);
  for (const std::string& file : settings.controller_files)
    io::CheckWorkLimits(io::LoadScenario(settings.scenario_file, {settings.overrides, file}), lift);
}

RobustnessPlan RobustnessPlan::Prepare(const RobustnessSettings& o, int jobs) {
  if (o.samples < 1) throw io::ConfigError("--samples must be >= 1, got " + std::to_string(o.samples));
  if (o.scales.empty() && o.draws.empty())
    throw io::ConfigError("--scale: give at least one KEY=LOW:HIGH (or a --draw KEY=LOW:HIGH)");
  RobustnessPlan plan;
  plan.settings = o;
  // Resolve everything first: bad input is reported before anything is flown or written.
  const io::Scenario nominal = io::LoadScenario(o.scenario_file, {o.overrides, ""});
  plan.scenario_name = nominal.name;
  plan.input_files = nominal.input_files;
  std::set<std::string> seen;
  bool random = false;
  for (const std::string& text : o.scales) {
    ScaledSetting s = ParseScale(text);
    if (!seen.insert(s.key).second) throw io::ConfigError("--scale " + s.key + ": given twice");
    s.nominal = Lookup(nominal.resolved, s.key);
    random = random || s.low != s.high;
    plan.scales.push_back(std::move(s));
  }
  for (const std::string& text : o.draws) {
    DrawnSetting d = ParseDraw(text, o);
    if (!seen.insert(d.key).second) {
      const bool scaled = std::any_of(plan.scales.begin(), plan.scales.end(),
                                      [&](const ScaledSetting& s) { return s.key == d.key; });
      throw io::ConfigError("--draw " + d.key + (scaled ? ": also given to --scale (a setting is scaled or drawn, not both)"
                                                        : ": given twice"));
    }
    random = random || d.low != d.high;
    plan.draws.push_back(std::move(d));
  }
  std::vector<std::string> controller_files = o.controller_files;
  if (controller_files.empty()) controller_files.push_back("");  // the scenario's own controller
  std::set<std::string> names;
  for (const std::string& file : controller_files) {
    const io::Scenario per_controller = io::LoadScenario(o.scenario_file, {o.overrides, file});
    const std::string base = file.empty() ? per_controller.controller.TypeName() : fs::path(file).stem().string();
    const std::string name = UniqueName(base, &names);
    plan.controllers.push_back(StudyController{name, file, per_controller.design_vehicle, per_controller.resolved});
    plan.notes.insert(plan.notes.end(), per_controller.notes.begin(), per_controller.notes.end());
    plan.input_files.insert(plan.input_files.end(), per_controller.input_files.begin(),
                            per_controller.input_files.end());
  }
  if (o.plant_step_auto) {
    if (!(o.plant_step_tolerance_m > 0.0)) {
      throw io::ConfigError(fmt::format("--plant-step-tolerance must be positive, got {}", o.plant_step_tolerance_m));
    }
    plan.plant_step = ChoosePlantStep(o, plan.controllers, nominal.simulation.plant_step_s, jobs);
    // The chosen step is one more override of every flight: it shows in robustness.json and in study.json.
    plan.settings.overrides.push_back("plant.step_s=" + io::FormatExactNumber(plan.plant_step->chosen_step_s));
  }
  const std::vector<std::string>& base_overrides = plan.settings.overrides;
  // The first draw of every sample comes from one std::mt19937_64(seed), sample after sample (so a study's samples
  // are the first samples of a longer one with the same seed).
  std::mt19937_64 rng(o.seed);
  plan.samples.resize(static_cast<std::size_t>(o.samples));
  for (RobustnessSample& sample : plan.samples) DrawFactors(plan.scales, plan.draws, rng, &sample);
  // A sample is physical when the scenario accepts it with every controller. One that is not is redrawn from its own
  // stream (seed, index) until it is: the samples stay uniform over the physical part of the ranges, and each is
  // still a function of the seed and its index alone.
  std::vector<std::optional<std::string>> refused(plan.samples.size());
  ParallelFor(plan.samples.size(), jobs, [&](std::size_t k) {
    RobustnessSample& sample = plan.samples[k];
    std::optional<std::mt19937_64> own;
    for (;;) {
      MakeOverrides(plan.scales, plan.draws, base_overrides, &sample);
      std::optional<std::string> rejection;
      for (const StudyController& c : plan.controllers) {
        try {
          (void)io::LoadScenario(o.scenario_file, {sample.overrides, c.file});
        } catch (const io::ConfigError& e) {
          rejection = e.what();
          break;
        }
      }
      if (!rejection) return;
      if (sample.redraws == 0) sample.rejected_reason = *rejection;
      if (!random || sample.redraws >= kMaxRedraws) {
        refused[k] = random ? fmt::format("{}: sample {} is not physical in {} draws (last: {})",
                                          o.scales.empty() ? "--draw" : "--scale", k,
                                          sample.redraws + 1, *rejection)
                            : *rejection;
        return;
      }
      if (!own) own = SampleStream(o.seed, k);
      DrawFactors(plan.scales, plan.draws, *own, &sample);
      ++sample.redraws;
    }
  });
  for (const auto& reason : refused) {
    if (reason) throw io::ConfigError(*reason);  // the lowest such sample, whatever the thread order
  }
  return plan;
}

Flight RobustnessPlan::MakeFlight(std::size_t flight) const {
  const StudyController& c = controllers[ControllerOf(flight)];
  const RobustnessSample& sample = samples[SampleOf(flight)];
  // The controller is designed for the nominal vehicle; the plant is the perturbed one.
  return Flight{io::LoadScenario(settings.scenario_file, {sample.overrides, c.file}), c.design_vehicle};
}

nlohmann::json RobustnessPlan::Identity() const {
  const RobustnessSettings& o = settings;
  nlohmann::json resolved = nlohmann::json::object();
  nlohmann::json files = nlohmann::json::array();
  for (const StudyController& c : controllers) {
    resolved[c.name] = c.resolved;
    files.push_back(c.file);
  }
  // The bytes of every file read: the resolved scenarios hold the settings, not e.g. a path CSV's samples.
  nlohmann::json inputs = nlohmann::json::object();
  for (const std::string& file : input_files) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    inputs[file] = in ? ContentHash(bytes) : std::string("unreadable");
  }
  nlohmann::json identity = {{"version", StudyVersion()},
          {"kind", "robustness"},
          {"settings",
           {{"scenario_file", o.scenario_file},
            {"scale", o.scales},
            {"samples", o.samples},
            {"seed", o.seed},
            {"plant_step", o.plant_step_auto ? nlohmann::json(o.plant_step_tolerance_m) : nlohmann::json("scenario")},
            {"controllers", files},
            {"set", o.overrides},
            {"timeseries", o.timeseries}}},
          {"resolved", resolved},
          {"inputs", inputs}};
  // Present only with --draw: a study without it keeps the identity (and config hash) it always had.
  if (!o.draws.empty()) identity["settings"]["draw"] = o.draws;
  return identity;
}

RobustnessReport Summarise(const RobustnessPlan& plan, const std::vector<FlightRecord>& records) {
  const RobustnessSettings& o = plan.settings;
  RobustnessReport report;
  std::string& csv = report.csv;
  csv = "controller,sample";
  for (const ScaledSetting& s : plan.scales) {
    const std::size_t n = s.Size();
    for (std::size_t i = 0; i < n; ++i) {
      csv += n > 1 ? fmt::format(",{}[{}]_factor", s.key, i) : fmt::format(",{}_factor", s.key);
    }
  }
  for (const DrawnSetting& d : plan.draws) csv += fmt::format(",{}_drawn", d.key);
  csv += ",rms_pos_error_last10s_m,max_pos_error_after_gust_m,max_pos_error_m,saturated_fraction,"
         "inputs_within_limits,failed,recovery_time_s,gust_peak_bound_m,gust_peak_ratio\n";
  nlohmann::json& summary = report.summary;
  summary = {{"scenario", plan.scenario_name}, {"scenario_file", o.scenario_file}, {"seed", o.seed},
             {"samples", o.samples},           {"overrides", o.overrides},       {"scales", nlohmann::json::array()},
             {"controllers", nlohmann::json::array()}};
  for (const ScaledSetting& s : plan.scales) {
    summary["scales"].push_back({{"key", s.key}, {"low", s.low}, {"high", s.high}, {"nominal", s.nominal}});
  }
  if (!plan.draws.empty()) {  // present only with --draw
    summary["draws"] = nlohmann::json::array();
    for (const DrawnSetting& d : plan.draws) summary["draws"].push_back({{"key", d.key}, {"low", d.low}, {"high", d.high}});
  }
  const std::size_t n_samples = plan.samples.size();
  for (std::size_t c = 0; c < plan.controllers.size(); ++c) {
    ControllerSummary cs;
    cs.name = plan.controllers[c].name;
    cs.file = plan.controllers[c].file;
    std::vector<double> rms, peak, recovery, ratio;
    for (std::size_t k = 0; k < n_samples; ++k) {
      const RunMetrics& m = records.at(c * n_samples + k).metrics;
      csv += cs.name + "," + std::to_string(k);
      for (const std::vector<double>& f : plan.samples[k].factors)
        for (double v : f) csv += fmt::format(",{}", io::FormatExactNumber(v));
      for (double v : plan.samples[k].drawn) csv += fmt::format(",{}", io::FormatExactNumber(v));
      // recovery_time_s: empty without a gust, inf when the error never stayed below 0.1 m within the run.
      const std::string recovery_cell = !m.max_pos_error_after_gust_m ? ""
                                        : m.recovery_time_s           ? io::FormatExactNumber(*m.recovery_time_s)
                                                                      : "inf";
      const auto optional_cell = [](const std::optional<double>& v) {
        return v ? io::FormatExactNumber(*v) : std::string();
      };
      csv += fmt::format(",{},{},{},{},{},{},{},{},{}\n", io::FormatExactNumber(m.rms_pos_error_last10s_m),
                         optional_cell(m.max_pos_error_after_gust_m), io::FormatExactNumber(m.max_pos_error_m),
                         io::FormatExactNumber(m.saturated_fraction), m.inputs_within_limits ? 1 : 0,
                         m.failed ? 1 : 0, recovery_cell, optional_cell(m.gust_peak_bound_m),
                         optional_cell(m.gust_peak_ratio));
      cs.failed += m.failed ? 1 : 0;
      cs.inputs_outside_limits += m.inputs_within_limits ? 0 : 1;
      if (m.failed) continue;  // the distributions are of the flights that completed
      rms.push_back(m.rms_pos_error_last10s_m);
      if (m.max_pos_error_after_gust_m) peak.push_back(*m.max_pos_error_after_gust_m);
      if (m.max_pos_error_after_gust_m && !m.recovery_time_s) ++cs.not_recovered;
      if (m.recovery_time_s) recovery.push_back(*m.recovery_time_s);
      if (m.gust_peak_ratio) ratio.push_back(*m.gust_peak_ratio);
    }
    cs.rms_pos_error_last10s_m = Distribution(rms);
    cs.max_pos_error_after_gust_m = Distribution(peak);
    cs.recovery_time_s = Distribution(recovery);
    cs.gust_peak_ratio = Distribution(ratio);
    summary["controllers"].push_back({{"name", cs.name},
                                      {"file", cs.file},
                                      {"failed", cs.failed},
                                      {"inputs_outside_limits", cs.inputs_outside_limits},
                                      {"rms_pos_error_last10s_m", cs.rms_pos_error_last10s_m},
                                      {"max_pos_error_after_gust_m", cs.max_pos_error_after_gust_m},
                                      {"recovery_time_s", cs.recovery_time_s},
                                      {"not_recovered", cs.not_recovered},
                                      {"gust_peak_ratio", cs.gust_peak_ratio}});
    report.any_failed = report.any_failed || cs.failed > 0;
    report.controllers.push_back(std::move(cs));
  }
  // Present only when a sample had to be redrawn (docs/robustness.md, "Samples that are not physical").
  nlohmann::json redrawn = nlohmann::json::array();
  for (std::size_t k = 0; k < n_samples; ++k) {
    const RobustnessSample& s = plan.samples[k];
    if (s.redraws > 0) redrawn.push_back({{"sample", k}, {"redraws", s.redraws}, {"first_rejection", s.rejected_reason}});
  }
  if (!redrawn.empty()) summary["redrawn_samples"] = redrawn;
  if (plan.plant_step) {  // present only with --plant-step auto
    nlohmann::json tried = nlohmann::json::array();
    for (const auto& [step, difference] : plan.plant_step->candidates) {
      tried.push_back({{"step_s", step}, {"max_metric_difference_m", std::isnan(difference) ? nlohmann::json() : nlohmann::json(difference)}});
    }
    summary["plant_step"] = {{"reference_step_s", plan.plant_step->reference_step_s},
                             {"tolerance_m", o.plant_step_tolerance_m},
                             {"chosen_step_s", plan.plant_step->chosen_step_s},
                             {"candidates", tried}};
  }
  return report;
}

fs::path StudyDirectory(const RobustnessPlan& plan, const fs::path& out_dir) {
  return out_dir.empty() ? fs::path("results") / ("robustness_" + plan.scenario_name) : out_dir;
}

std::function<void(const FlightOutcome&)> TimeseriesWriter(const RobustnessPlan& plan, const fs::path& dir) {
  if (!plan.settings.timeseries) return {};
  // Each flight as `helitrack run` writes it, written and dropped by the worker that flew it: memory stays flat.
  return [&plan, dir](const FlightOutcome& outcome) {
    const std::size_t i = outcome.record.index;
    WriteFlightFiles(dir / plan.controllers[plan.ControllerOf(i)].name / ("sample_" + std::to_string(plan.SampleOf(i))),
                     outcome);
  };
}

RobustnessRun RunRobustnessStudy(const RobustnessPlan& plan, const RobustnessRunOptions& options) {
  RobustnessRun run;
  run.out_dir = StudyDirectory(plan, options.out_dir);
  const nlohmann::json identity = plan.Identity();
  // The folder's checks and its lock (docs/output-safety.md): held by the journal until the study is written.
  StudyJournal journal = options.resume
                             ? StudyJournal::Resume(run.out_dir, "robustness", identity, plan.input_files)
                             : StudyJournal::Create(run.out_dir, "robustness", identity, plan.input_files);
  std::vector<FlightRecord> records(plan.FlightCount());
  std::vector<bool> have(plan.FlightCount(), false);
  for (const FlightRecord& r : journal.Recorded()) {
    if (r.index >= records.size()) {
      throw StudyFolderError("--resume " + run.out_dir.string() + ": flights.jsonl holds flight " +
                             std::to_string(r.index) + " of a study of " + std::to_string(records.size()));
    }
    records[r.index] = r;
    have[r.index] = true;
  }
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!have[i]) todo.push_back(i);
  }
  RunnerOptions runner = options.runner;
  runner.keep_results = false;
  runner.after_flight = TimeseriesWriter(plan, run.out_dir);
  const auto on_done = [&](FlightOutcome&& outcome) {
    journal.Append(outcome.record);  // before anything else: a kill from here on loses nothing
    records[outcome.record.index] = std::move(outcome.record);
    ++run.flown;
  };
  const auto make = [&](std::size_t i) { return plan.MakeFlight(i); };
  if (options.executor) {
    options.executor(make, todo, runner, on_done);
  } else {
    RunFlights(make, todo, runner, on_done);
  }
  run.report = Summarise(plan, records);
  journal.WriteFinal("robustness.csv", run.report.csv);
  journal.WriteFinal("robustness.json", run.report.summary.dump(2) + "\n");
  journal.Complete();
  return run;
}

}  // namespace helitrack::study
