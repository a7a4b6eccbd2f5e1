// The command line: every option of every subcommand is declared here (the only translation unit that includes
// CLI11, a large header), then the chosen subcommand's Run* function is called and exceptions become exit codes.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/message_value.hpp"
#include "helitrack/io/range_option.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"

namespace helitrack::app {

namespace {
// A seed is a non-negative whole number that fits in 64 bits: "-1", "1.5", "1e3" or "99999999999999999999" are
// refused rather than wrapped, truncated or saturated.
const CLI::Validator kSeedValidator(
    [](std::string& text) -> std::string {
      const bool digits = !text.empty() && text.size() <= 20 &&
                          std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!digits || (text.size() == 20 && text > "18446744073709551615"))
        return "expected a whole number from 0 to 18446744073709551615, got '" + text + "'";
      return "";
    },
    "UINT64");

// A number with a sign rule, stated in the message with the value as the user wrote it (cut: io::CutValue), where
// CLI11's own NonNegativeNumber prints its bound, 1.8e308, with all 309 digits.
CLI::Validator SignedNumberValidator(bool positive) {
  return CLI::Validator(
      [positive](std::string& text) -> std::string {
        const std::optional<double> v = io::FiniteNumberIn(text);
        const bool ok = v && (positive ? *v > 0.0 : *v >= 0.0);
        if (ok) return "";
        return std::string("expected a ") + (positive ? "positive" : "non-negative") + " number, got '" +
               io::CutValue(text) + "'";
      },
      positive ? "POSITIVE" : "NONNEGATIVE");
}
const CLI::Validator kNonNegativeNumber = SignedNumberValidator(false);
const CLI::Validator kPositiveNumber = SignedNumberValidator(true);

// A CLI11 message with every word of more than twice a value's length cut (io::CutValue): CLI11 echoes what it
// could not use whole ("Could not convert: --samples = <1 MB>"). Twice: a value the validators above already cut
// stays as they wrote it.
std::string CutLongWords(const std::string& message) {
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    const std::size_t end = std::min(message.find(' ', i), message.size());
    const std::string_view word = std::string_view(message).substr(i, end - i);
    out += word.size() > 2 * io::kMessageValueChars ? io::CutValue(word) : io::CutValue(word, word.size());
    if (end < message.size()) out += ' ';
    i = end + 1;
  }
  return out;
}

// A message on one line whatever it quotes (a file name may hold a line break): breaks escaped, nothing cut.
std::string OneLine(const std::string& message) {
  std::string out;
  for (const char c : message) out += c == '\n' ? std::string("\\n") : c == '\r' ? std::string("\\r") : std::string(1, c);
  return out;
}

void AddAllowLargeWork(CLI::App* cmd, bool* allow) {
  cmd->add_flag("--allow-large-work", *allow,
                "Fly settings beyond the work limits (plant steps, samples, MPC horizons, study size; README)");
}

void AddStudyOptions(CLI::App* cmd, int* jobs, bool* quiet) {
  cmd->add_option("--jobs", *jobs, "Flights flown at once, one thread each (0: every core); results do not depend on it")
      ->check(kNonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--quiet", *quiet, "No progress line on stderr and nothing printed on success");
}

void AddOverrides(CLI::App* cmd, std::vector<std::string>* overrides, const char* help) {
  cmd->add_option("--set", *overrides, help)->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}
}  // namespace

int RunCli(int argc, char** argv) {
  CLI::App app{"helitrack: MPC + backstepping trajectory tracking for small unmanned helicopters"};
  app.set_version_flag("--version", std::string("helitrack ") + HELITRACK_VERSION);
  app.require_subcommand(1);

  TrimCliOptions trim;
  CLI::App* trim_cmd =
      app.add_subcommand("trim", "Solve the hover trim (zero velocity) and print T_M, T_T, a, b, phi, theta");
  std::vector<std::string> force_models;
  for (const auto& [name, model] : io::ForceModelNames()) force_models.push_back(name);
  trim_cmd->add_option("--fidelity", trim.fidelity, "Force model: paper (eq 10) or full (eq 9)")
      ->check(CLI::IsMember(force_models))
      ->capture_default_str();
  trim_cmd->add_option("--vehicle", trim.vehicle_file, "Vehicle YAML file (default: the paper's X-Cell 60 values)");
  trim_cmd->add_flag("--json", trim.json, "Print one JSON object with the keys T_M, T_T, a, b, phi, theta");

  RunCliOptions run;
  CLI::App* run_cmd =
      app.add_subcommand("run", "Fly one scenario in closed loop and write timeseries.csv and summary.json");
  run_cmd->add_option("scenario", run.scenario_file, "Scenario YAML file, e.g. config/paper_helix.yaml")->required();
  run_cmd->add_option("--out", run.out_dir, "Results folder (default: results/<scenario name>)");
  AddOverrides(run_cmd, &run.overrides, "Override a setting by its dotted path, KEY=VALUE (repeatable)");
  run_cmd->add_flag("--quiet", run.quiet, "Print nothing on success");
  AddAllowLargeWork(run_cmd, &run.allow_large_work);
  run_cmd->add_flag("--allow-infeasible", run.allow_infeasible,
                    "Fly a reference beyond the controller's thrust or tilt limit (marked in summary.json)");
  run_cmd->add_flag("--report", run.report, "Also write report.html, the flight's HTML page (docs/report.md)");
  run_cmd->add_flag("--sensor-log", run.sensor_log,
                    "Also write DIR/sensor_log/: the sensors, actuator commands and excitation as a vehicle records "
                    "them, for identify (docs/identification.md; needs sensors and an estimator)");

  ReportCliOptions report;
  CLI::App* report_cmd = app.add_subcommand(
      "report", "Write DIR/report.html: a run's 3D replay, time plots, metrics and scenario, one offline page");
  report_cmd->add_option("dir", report.result_dir, "Run result folder (helitrack run ... --out DIR)")->required();
  report_cmd->add_flag("--quiet", report.quiet, "Print nothing on success");

  ExportCliOptions export_options;
  CLI::App* export_cmd = app.add_subcommand(
      "export", "Write a run's flight as a log for other tools: DIR/flight.mcap (Foxglove's schemas, docs/report.md)");
  export_cmd->add_option("dir", export_options.result_dir, "Run result folder (helitrack run ... --out DIR)")->required();
  export_cmd->add_option("--format", export_options.format, "Log format: mcap")
      ->check(CLI::IsMember({"mcap"}))
      ->capture_default_str();
  export_cmd->add_flag("--quiet", export_options.quiet, "Print nothing on success");

  CompareCliOptions compare;
  CLI::App* compare_cmd =
      app.add_subcommand("compare", "Fly one scenario with several controllers and tabulate their metrics");
  compare_cmd->add_option("scenario", compare.scenario_file, "Scenario YAML file")->required();
  compare_cmd
      ->add_option("--controllers", compare.controller_files, "Controller YAML files (each replaces the scenario's)")
      ->required();
  compare_cmd->add_option("--out", compare.out_dir, "Results folder (default: results/compare_<scenario name>)");
  AddOverrides(compare_cmd, &compare.overrides, "Override a scenario setting, KEY=VALUE (repeatable)");
  AddStudyOptions(compare_cmd, &compare.jobs, &compare.quiet);
  AddAllowLargeWork(compare_cmd, &compare.allow_large_work);
  compare_cmd->add_flag("--allow-infeasible", compare.allow_infeasible,
                        "Fly a reference beyond a controller's thrust or tilt limit (marked in summary.json)");

  RobustnessCliOptions robustness;
  CLI::App* robustness_cmd = app.add_subcommand(
      "robustness", "Seeded Monte Carlo of model error and disturbance: scaled settings, the same samples per controller");
  robustness_cmd->add_option("scenario", robustness.study.scenario_file, "Scenario YAML file")->required();
  robustness_cmd
      ->add_option("--scale", robustness.study.scales,
                   "KEY=LOW:HIGH: multiply the setting (each element of a list) by a uniform factor (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  robustness_cmd
      ->add_option("--draw", robustness.study.draws,
                   "KEY=LOW:HIGH: set the number setting to a uniform value from [LOW, HIGH), e.g. "
                   "wind.gust.azimuth_rad=0:6.283185307179586 (repeatable; drawn after the --scale factors)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  robustness_cmd->add_option("--samples", robustness.study.samples, "Number of samples")->capture_default_str();
  robustness_cmd->add_option("--seed", robustness.study.seed, "Seed of the factors (std::mt19937_64)")
      ->check(kSeedValidator)
      ->capture_default_str();
  robustness_cmd->add_option("--controllers", robustness.study.controller_files,
                             "Controller YAML files (default: the scenario's)");
  robustness_cmd->add_option("--out", robustness.out_dir, "Results folder (default: results/robustness_<scenario>)");
  AddOverrides(robustness_cmd, &robustness.study.overrides, "Override a scenario setting, KEY=VALUE (repeatable)");
  robustness_cmd->add_flag("--timeseries", robustness.study.timeseries,
                           "Also write each flight's timeseries.csv and summary.json (<controller>/sample_<k>/)");
  AddStudyOptions(robustness_cmd, &robustness.jobs, &robustness.quiet);
  AddAllowLargeWork(robustness_cmd, &robustness.allow_large_work);
  robustness_cmd->add_option("--resume", robustness.resume_dir,
                             "Finish the study in this folder (written by the same command line): fly only the flights "
                             "its journal flights.jsonl lacks");
  robustness_cmd
      ->add_option("--plant-step", robustness.plant_step,
                   "RK4 step of the plant: the scenario's, or auto: the coarsest of 10, 5, 2.5, 2 x it whose metrics on "
                   "the nominal flights stay within --plant-step-tolerance of a pilot at the scenario's step")
      ->check(CLI::IsMember({"scenario", "auto"}))
      ->capture_default_str();
  robustness_cmd
      ->add_option("--plant-step-tolerance", robustness.study.plant_step_tolerance_m,
                   "With --plant-step auto: the largest change of rms last 10 s, peak after gust and max error [m]")
      ->capture_default_str();
#ifdef HELITRACK_HAVE_MPI
  robustness_cmd->add_flag("--mpi", robustness.mpi,
                           "Fly over the ranks of mpirun/srun: rank 0 hands out flights and writes (docs/scale.md)");
#endif

  SuiteCliOptions suite;
  CLI::App* suite_cmd =
      app.add_subcommand("suite", "Fly every scenario of a folder with every controller and tabulate the metrics");
  suite_cmd->add_option("suite_dir", suite.suite_dir, "Folder of scenario files, e.g. config/suite")->required();
  suite_cmd->add_option("--controllers", suite.controller_files, "Controller YAML files (each replaces the scenario's)")
      ->required();
  suite_cmd->add_option("--out", suite.out_dir, "Results folder (default: results/suite_<folder name>)");
  AddOverrides(suite_cmd, &suite.overrides, "Override a setting of every scenario, KEY=VALUE (repeatable)");
  suite_cmd->add_flag("--allow-infeasible", suite.allow_infeasible,
                      "Fly references beyond a controller's thrust or tilt limit (marked in suite.json)");
  suite_cmd->add_flag("--timeseries", suite.timeseries,
                      "Also write each flight's timeseries.csv and summary.json (<scenario>/<controller>/)");
  AddAllowLargeWork(suite_cmd, &suite.allow_large_work);
  AddStudyOptions(suite_cmd, &suite.jobs, &suite.quiet);

  TuneCliOptions tune;
  CLI::App* tune_cmd = app.add_subcommand(
      "tune", "Search controller settings that fly the training scenarios best under model error (docs/tuning.md)");
  tune_cmd->add_option("--controller", tune.study.controller_file, "Base controller YAML file (the template of tuned.yaml)")
      ->required();
  tune_cmd
      ->add_option("--search", tune.study.search,
                   "A setting of the controller file and its range, KEY=LOW:HIGH[:log]; KEY[i] or KEY[i,j] for list "
                   "elements (repeatable)")
      ->required();
  tune_cmd->add_option("--scenarios", tune.study.scenario_files, "Training scenario YAML files")->required();
  tune_cmd->add_option("--reference", tune.study.reference_file,
                       "Controller the objective is normalised by (default: the base controller)");
  tune_cmd->add_option("--scale", tune.study.scales, "Model error per sample, KEY=LOW:HIGH, as robustness --scale (repeatable)");
  tune_cmd->add_option("--draw", tune.study.draws,
                       "A setting drawn per sample from [LOW, HIGH), KEY=LOW:HIGH, as robustness --draw (repeatable)");
  tune_cmd->add_option("--samples", tune.study.samples, "Monte Carlo samples per scenario (default: 4 with --scale or --draw, else 1)")
      ->check(kPositiveNumber);
  tune_cmd->add_option("--budget", tune.study.budget, "Objective evaluations in all (each flies every scenario and sample)")
      ->capture_default_str();
  tune_cmd->add_option("--seed", tune.study.seed, "Seed of the samples and of the optimiser")
      ->check(kSeedValidator)
      ->capture_default_str();
  tune_cmd->add_option("--weight", tune.weights, "An objective weight, NAME=VALUE (docs/tuning.md; repeatable)");
  tune_cmd->add_option("--global-fraction", tune.study.global_fraction, "Share of the budget for the global stage")
      ->capture_default_str();
  tune_cmd->add_option("--min-gain-margin-db", tune.study.margins.min_gain_margin_db,
                       "Every candidate's actuator loops at hover keep this gain margin, up and down (docs/margins.md)")
      ->check(kNonNegativeNumber);
  tune_cmd->add_option("--min-phase-margin-deg", tune.study.margins.min_phase_margin_deg,
                       "... this phase margin [deg] (MIL-F-9490D: 45)")
      ->check(kNonNegativeNumber);
  tune_cmd->add_option("--min-delay-margin-s", tune.study.margins.min_delay_margin_s, "... this delay margin [s]")
      ->check(kNonNegativeNumber);
  tune_cmd->add_option("--out", tune.out_dir, "Results folder (default: results/tune_<controller file stem>)");
  AddOverrides(tune_cmd, &tune.study.overrides, "Override a setting of every scenario, KEY=VALUE (repeatable)");
  AddAllowLargeWork(tune_cmd, &tune.allow_large_work);
  AddStudyOptions(tune_cmd, &tune.jobs, &tune.quiet);
#ifdef HELITRACK_HAVE_MPI
  tune_cmd->add_flag("--mpi", tune.mpi,
                     "Fly each evaluation over the ranks of mpirun/srun; rank 0 optimises and writes (docs/tuning.md)");
#endif

  AnalyzeCliOptions analyze;
  CLI::App* analyze_cmd = app.add_subcommand(
      "analyze", "Loop breaks and stability margins at hover trim, measured on the nonlinear loop (docs/margins.md)");
  analyze_cmd->add_option("scenario", analyze.scenario_file, "Scenario YAML file")->required();
  analyze_cmd->add_option("--break", analyze.breaks,
                          "Break point (repeatable): actuator.thrust_main_n, actuator.thrust_tail_n, "
                          "actuator.tilt_lon_rad, actuator.tilt_lat_rad, command.roll_rad, command.pitch_rad, "
                          "command.yaw_rad (default: the four actuator channels)");
  analyze_cmd->add_option("--from", analyze.from_hz, "Chirp start frequency [Hz]")->capture_default_str();
  analyze_cmd->add_option("--to", analyze.to_hz, "Chirp stop frequency [Hz]")->capture_default_str();
  analyze_cmd->add_option("--sweep", analyze.sweep_s, "Chirp length [s]")->capture_default_str();
  analyze_cmd->add_option("--magnitude", analyze.magnitude, "Chirp amplitude (default: per break point)");
  analyze_cmd->add_flag("--bisect", analyze.bisect,
                        "Also find, on the nonlinear flight, the transport delay and the actuator effectiveness at "
                        "which it loses stability");
  analyze_cmd->add_option("--out", analyze.out_dir, "Results folder (default: results/analyze_<scenario name>)");
  AddOverrides(analyze_cmd, &analyze.overrides, "Override a scenario setting, KEY=VALUE (repeatable)");
  analyze_cmd->add_flag("--quiet", analyze.quiet, "Print nothing on success");
  AddAllowLargeWork(analyze_cmd, &analyze.allow_large_work);

  IdentifyCliOptions identify;
  CLI::App* identify_cmd = app.add_subcommand(
      "identify", "The vehicle's parameters from its sensor logs (run --sensor-log; docs/identification.md)");
  identify_cmd->add_option("logs", identify.log_dirs, "Sensor log folders (imu.csv, actuators.csv, ...)")->required();
  identify_cmd->add_option("--vehicle", identify.vehicle_file, "Start vehicle file (the priors)");
  identify_cmd->add_option("--scenario", identify.scenario_file,
                           "Scenario whose plant section gives the model's structure and the delay's prior (and its "
                           "vehicle the start, unless --vehicle)");
  identify_cmd->add_option("--parameters", identify.parameters,
                           "Keys to identify (default: mass, inertias, hub stiffness, rotor torque coefficient, "
                           "actuator delay, and flapping/servo numbers when on)");
  identify_cmd->add_option("--validate", identify.validate_dirs,
                           "Sensor logs of other flights to check the identified model on (Theil's coefficient)");
  identify_cmd->add_option("--out", identify.out_dir, "Results folder (default: results/identify)");
  AddOverrides(identify_cmd, &identify.overrides, "Override a setting of --scenario, KEY=VALUE (repeatable)");
  identify_cmd->add_flag("--quiet", identify.quiet, "Print nothing on success");

  const std::vector<std::pair<CLI::App*, std::function<int()>>> commands = {
      {analyze_cmd, [&] { return RunAnalyze(analyze); }},
      {identify_cmd, [&] { return RunIdentify(identify); }},
      {trim_cmd, [&] { return RunTrim(trim); }},
      {run_cmd, [&] { return RunScenario(run); }},
      {report_cmd, [&] { return RunReport(report); }},
      {export_cmd, [&] { return RunExport(export_options); }},
      {compare_cmd, [&] { return RunCompare(compare); }},
      {robustness_cmd, [&] { return RunRobustness(robustness); }},
      {suite_cmd, [&] { return RunSuite(suite); }},
      {tune_cmd, [&] { return RunTune(tune); }},
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "helitrack: error: %s (see helitrack --help)\n", CutLongWords(e.what()).c_str());
    return kExitBadInput;
  }
  try {
    for (auto& [command, action] : commands) {
      if (command->parsed()) return action();
    }
  } catch (const io::OutputError& e) {  // an output path that may not be written: nothing was flown or written
    std::fprintf(stderr, "helitrack: error: %s\n", OneLine(e.what()).c_str());
    return kExitBadInput;
  } catch (const io::ConfigError& e) {
    std::fprintf(stderr, "helitrack: error: %s\n", OneLine(e.what()).c_str());
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {  // settings a constructor rejected: still bad input
    std::fprintf(stderr, "helitrack: error: %s\n", OneLine(e.what()).c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helitrack: error: %s\n", OneLine(e.what()).c_str());
    return kExitRunFailed;
  }
  return kExitBadInput;
}

}  // namespace helitrack::app
