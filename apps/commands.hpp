#pragma once
// The helitrack command-line program: option parsing (cli.cpp, the only user of CLI11) and file handling only; the
// work is in the libraries. Each subcommand is a plain function of its parsed options.
#include <string>
#include <vector>

#include "helitrack/study/robustness.hpp"
#include "helitrack/tune/tune.hpp"

namespace helitrack::app {

/// Exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;  ///< the run went wrong (diverged, non-finite state)
inline constexpr int kExitBadInput = 2;   ///< bad command line, configuration or file

struct TrimCliOptions {
  std::string fidelity = "paper";  ///< paper | full (checked by the parser)
  std::string vehicle_file;        ///< empty: the paper's X-Cell 60 values
  bool json = false;
};

struct RunCliOptions {
  std::string scenario_file;
  std::string out_dir;
  std::vector<std::string> overrides;
  bool quiet = false;
  bool allow_large_work = false;  ///< lift the work limits of io/work_limits.hpp
  bool allow_infeasible = false;  ///< fly a reference beyond the controller's thrust/tilt limits (marked)
  bool report = false;            ///< also write report.html into the result (docs/report.md)
  bool sensor_log = false;        ///< also write DIR/sensor_log/, what the vehicle records (docs/identification.md)
};

/// `report`: the HTML page of a run result folder (docs/report.md).
struct ReportCliOptions {
  std::string result_dir;
  bool quiet = false;
};

/// `export`: a run's flight as a log file (docs/report.md).
struct ExportCliOptions {
  std::string result_dir;
  std::string format = "mcap";
  bool quiet = false;
};

struct CompareCliOptions {
  std::string scenario_file;
  std::vector<std::string> controller_files;
  std::string out_dir;
  std::vector<std::string> overrides;
  int jobs = 0;        ///< worker threads; 0: every core
  bool quiet = false;  ///< no progress line, nothing printed on success
  bool allow_large_work = false;
  bool allow_infeasible = false;
};

/// `robustness`: the library's settings, filled by the parser, and what only the command line has.
struct RobustnessCliOptions {
  study::RobustnessSettings study;
  std::string out_dir;
  std::string resume_dir;               ///< finish the study in this folder (the same command line otherwise)
  std::string plant_step = "scenario";  ///< scenario | auto (sets study.plant_step_auto)
  bool mpi = false;                     ///< fly over the MPI ranks (mpirun -np K); only in builds with MPI
  int jobs = 0;                         ///< worker threads; 0: every core
  bool quiet = false;                   ///< no progress line, nothing printed on success
  bool allow_large_work = false;
};

struct SuiteCliOptions {
  std::string suite_dir;                      ///< a folder of scenario files (*.yaml), e.g. config/suite
  std::vector<std::string> controller_files;  ///< each replaces every scenario's controller
  std::string out_dir;
  std::vector<std::string> overrides;
  bool allow_infeasible = false;
  bool allow_large_work = false;
  bool timeseries = false;  ///< also write each flight's timeseries.csv and summary.json (<scenario>/<controller>/)
  int jobs = 0;             ///< worker threads; 0: every core
  bool quiet = false;       ///< no progress line, nothing printed on success
};

/// `tune`: the library's settings, filled by the parser, and what only the command line has.
struct TuneCliOptions {
  tune::TuneSettings study;
  std::vector<std::string> weights;  ///< NAME=VALUE (parsed into study.weights)
  std::string out_dir;
  int jobs = 0;
  bool quiet = false;
  bool allow_large_work = false;
  bool mpi = false;  ///< fly each evaluation over the MPI ranks; only in builds with MPI
};

/// `analyze`: loop breaks measured on the nonlinear loop at hover trim (docs/margins.md).
struct AnalyzeCliOptions {
  std::string scenario_file;
  std::vector<std::string> breaks;  ///< injection-point names; empty: the four actuator channels
  std::vector<std::string> overrides;
  std::string out_dir;
  double from_hz = 0.05, to_hz = 20.0, sweep_s = 120.0;
  double magnitude = 0.0;  ///< 0: the default per break point
  bool bisect = false;     ///< also find the delay and effectiveness boundaries on the nonlinear flight
  double max_delay_s = 0.5, max_factor = 20.0;
  bool quiet = false;
  bool allow_large_work = false;
};

int RunAnalyze(const AnalyzeCliOptions& options);

/// `identify`: the vehicle's parameters from sensor logs (docs/identification.md).
struct IdentifyCliOptions {
  std::vector<std::string> log_dirs;
  std::string vehicle_file;
  std::string scenario_file;
  std::vector<std::string> overrides;
  std::vector<std::string> parameters;  ///< empty: identify::DefaultParameters
  std::vector<std::string> validate_dirs;  ///< logs the model is checked on in the time domain
  std::string out_dir;
  bool quiet = false;
};
int RunIdentify(const IdentifyCliOptions& options);
/// Catches SIGINT and SIGTERM from now on for `tune`, which ends cleanly on them (exit 130, its folder whole);
/// main() calls it before anything else when the command is tune, so no moment of the run is left uncaught.
void CatchStopSignals();
int RunTrim(const TrimCliOptions& options);
int RunTune(const TuneCliOptions& options);
int RunSuite(const SuiteCliOptions& options);
int RunRobustness(const RobustnessCliOptions& options);
int RunScenario(const RunCliOptions& options);
int RunCompare(const CompareCliOptions& options);
int RunReport(const ReportCliOptions& options);
int RunExport(const ExportCliOptions& options);

/// Parses argv, runs the chosen subcommand and maps exceptions to exit codes.
int RunCli(int argc, char** argv);

}  // namespace helitrack::app
