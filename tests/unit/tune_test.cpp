// `helitrack tune`: the optimiser on functions whose minimum is known, the objective's algebra, the search space's
// mapping, and the command end to end (bad input refused by name, determinism across --jobs, a tuned file that
// loads, a better controller found from a detuned one, a kill that leaves the best so far).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/study/runner.hpp"
#include "helitrack/tune/optimiser.hpp"
#include "helitrack/tune/tune.hpp"
#include "helitrack/tune/tune_study.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;

using test::kCli;
using test::kPaperController;
using test::kPaperScenario;

// ---- The optimiser on known minima (the code path of RunTune: Minimise on the unit cube).

struct Recorded {
  std::vector<std::vector<double>> points;
  std::vector<tune::Stage> stages;
};

tune::OptimiserResult MinimiseRecorded(std::size_t n, const std::function<double(const std::vector<double>&)>& f,
                                       int budget, unsigned long long seed, Recorded* recorded) {
  tune::OptimiserSettings s;
  s.budget = budget;
  s.seed = seed;
  const std::vector<double> start(n, 0.5);
  return tune::Minimise(
      n, start,
      [&](const std::vector<double>& u, tune::Stage stage) {
        if (recorded) {
          recorded->points.push_back(u);
          recorded->stages.push_back(stage);
        }
        return f(u);
      },
      s);
}

TEST(TuneOptimiser, FindsTheMinimumOfAShiftedQuadratic) {
  const std::vector<double> centre = {0.2, 0.73, 0.41, 0.9};
  const auto f = [&](const std::vector<double>& u) {
    double v = 3.0;
    for (std::size_t i = 0; i < u.size(); ++i) v += (i + 1.0) * (u[i] - centre[i]) * (u[i] - centre[i]);
    return v;
  };
  Recorded r;
  const tune::OptimiserResult result = MinimiseRecorded(4, f, 200, 7, &r);
  EXPECT_LE(result.evaluations, 200);
  EXPECT_EQ(static_cast<std::size_t>(result.evaluations), r.points.size());
  EXPECT_NEAR(result.best_value, 3.0, 1e-6);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(result.best_point[i], centre[i], 1e-3) << i;
  // Both stages ran, the global one first.
  EXPECT_EQ(r.stages.front(), tune::Stage::kStart);
  EXPECT_EQ(r.stages[1], tune::Stage::kGlobal);
  EXPECT_EQ(r.stages.back(), tune::Stage::kLocal);
  EXPECT_EQ(result.global_algorithm.empty(), false);
  EXPECT_EQ(result.local_algorithm.empty(), false);
}

TEST(TuneOptimiser, FindsTheMinimumOfRosenbrocksValley) {
  // Rosenbrock on [-2, 2]^2 mapped to the unit cube: minimum 0 at (1, 1), i.e. u = (0.75, 0.75), at the end of a
  // curved valley that defeats a pure random search.
  const auto f = [](const std::vector<double>& u) {
    const double x = -2.0 + 4.0 * u[0], y = -2.0 + 4.0 * u[1];
    return 100.0 * (y - x * x) * (y - x * x) + (1.0 - x) * (1.0 - x);
  };
  const tune::OptimiserResult result = MinimiseRecorded(2, f, 300, 3, nullptr);
  EXPECT_LT(result.best_value, 1e-5);
  EXPECT_NEAR(result.best_point[0], 0.75, 2e-3);
  EXPECT_NEAR(result.best_point[1], 0.75, 4e-3);
}

TEST(TuneOptimiser, IsDeterministicForASeedAndDependsOnIt) {
  const auto f = [](const std::vector<double>& u) {
    return std::sin(7.0 * u[0]) * std::cos(5.0 * u[1]) + u[2] * u[2];
  };
  Recorded a, b, c;
  MinimiseRecorded(3, f, 60, 11, &a);
  MinimiseRecorded(3, f, 60, 11, &b);
  MinimiseRecorded(3, f, 60, 12, &c);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
}

TEST(TuneOptimiser, RefusesABudgetBelowTheParametersPlusOneAndStopsWhenAsked) {
  const auto f = [](const std::vector<double>& u) { return u[0]; };
  tune::OptimiserSettings s;
  s.budget = 3;
  EXPECT_THROW(tune::Minimise(3, {0.5, 0.5, 0.5}, [&](const std::vector<double>& u, tune::Stage) { return f(u); }, s),
               std::invalid_argument);
  s.budget = 4;
  EXPECT_NO_THROW(tune::Minimise(3, {0.5, 0.5, 0.5}, [&](const std::vector<double>& u, tune::Stage) { return f(u); }, s));
  s.budget = 100;
  int calls = 0;
  const tune::OptimiserResult r = tune::Minimise(
      1, {0.5}, [&](const std::vector<double>& u, tune::Stage) { return ++calls, u[0]; }, s,
      [&] { return calls >= 5; });
  EXPECT_TRUE(r.stopped);
  EXPECT_EQ(r.evaluations, 5);
  // An exception in the objective ends the search and reaches the caller.
  EXPECT_THROW(tune::Minimise(1, {0.5}, [](const std::vector<double>&, tune::Stage) -> double {
                 throw std::runtime_error("boom");
               }, s),
               std::runtime_error);
}

TEST(TuneOptimiser, StagePlanKeepsAPopulationOfAtLeastNPlusOne) {
  tune::OptimiserSettings s;
  s.budget = 121;
  tune::StagePlan p = tune::PlanStages(3, s);
  EXPECT_EQ(p.global_evaluations + p.local_evaluations, 120);
  EXPECT_GE(p.global_population, 4);
  EXPECT_LE(3 * p.global_population, p.global_evaluations + 2);
  s.budget = 5;  // too little for BOBYQA's 2n + 2: everything global
  p = tune::PlanStages(3, s);
  EXPECT_EQ(p.local_evaluations, 0);
  EXPECT_EQ(p.global_evaluations, 4);
  EXPECT_EQ(p.global_population, 4);
}

// ---- The objective.

TEST(TuneObjective, AFlightAsGoodAsTheReferenceScoresOneAndPenaltiesAdd) {
  RunMetrics r;
  r.rms_pos_error_last10s_m = 0.02;
  r.max_pos_error_after_gust_m = 0.5;
  r.recovery_time_s = 7.0;
  r.thrust_main.travel_per_s = r.thrust_tail.travel_per_s = 3.0;
  r.tilt_lon.travel_per_s = r.tilt_lat.travel_per_s = 0.1;
  tune::ObjectiveWeights w;
  EXPECT_DOUBLE_EQ(tune::FlightScore(r, r, w, true, 25.0), 1.0);
  RunMetrics c = r;
  c.rms_pos_error_last10s_m = 0.01;  // half the error: (1 * 0.5 + 1 + 1 + 0.1) / 3.1
  EXPECT_NEAR(tune::FlightScore(c, r, w, true, 25.0), 2.6 / 3.1, 1e-12);
  c = r;
  c.recovery_time_s.reset();  // never recovered: the rest of the flight, 25 s against 7 s
  EXPECT_NEAR(tune::FlightScore(c, r, w, true, 25.0), (1.0 + 1.0 + 25.0 / 7.0 + 0.1) / 3.1, 1e-12);
  r.saturated_fraction = 0.05;
  EXPECT_DOUBLE_EQ(tune::FlightScore(r, r, w, true, 25.0), 1.0);  // saturation counts against the reference's
  c = r;
  c.saturated_fraction = 0.25;
  c.inputs_within_limits = false;
  EXPECT_NEAR(tune::FlightScore(c, r, w, true, 25.0), 1.0 + 0.20 + 1.0, 1e-12);
  c.failed = true;
  EXPECT_EQ(tune::FlightScore(c, r, w, true, 25.0), w.failure);
  // Without a gust only the tracking and the travel count.
  c = r;
  c.rms_pos_error_last10s_m = 0.04;
  EXPECT_NEAR(tune::FlightScore(c, r, w, false, 0.0), (2.0 + 0.1) / 1.1, 1e-12);
}

TEST(TuneSearch, ParsesRangesIndicesAndRefusesBadOnes) {
  tune::SearchParameter p = tune::ParseSearch("controller.outer.horizontal.state_weight[0,2]=2:80:log");
  EXPECT_EQ(p.key, "outer.horizontal.state_weight");
  EXPECT_EQ(p.indices, (std::vector<std::size_t>{0, 2}));
  EXPECT_TRUE(p.log);
  EXPECT_EQ(p.low, 2.0);
  EXPECT_EQ(p.high, 80.0);
  const auto message = [](const std::string& text) {
    try {
      tune::ParseSearch(text);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("outer.alpha=5:1").find("LOW 5 must be below HIGH 1"), std::string::npos);
  EXPECT_NE(message("outer.alpha=0:1:log").find("log scale needs LOW > 0"), std::string::npos);
  EXPECT_NE(message("outer.alpha=a:1").find("--search outer.alpha"), std::string::npos);
  EXPECT_NE(message("outer.alpha").find("expected KEY=LOW:HIGH"), std::string::npos);
  EXPECT_NE(message("outer.alpha=1:2:lin").find("LOW:HIGH:log"), std::string::npos);
  EXPECT_NE(message("k[x]=1:2").find("not an element index"), std::string::npos);
}

tune::TuneSettings SmallSettings() {
  tune::TuneSettings s;
  s.controller_file = kPaperController;
  s.scenario_files = {kPaperScenario};
  s.search = {"outer.horizontal.input_weight=1:200:log", "outer.horizontal.state_weight[0,2]=1:50:log",
              "outer.horizontal.cost_horizon=6:16"};
  s.samples = 1;
  s.budget = 10;
  s.overrides = {"duration_s=20"};
  return s;
}

TEST(TunePlan, MapsTheBoxWritesListsWholeAndStartsAtTheBaseController) {
  const tune::TunePlan plan = tune::TunePlan::Prepare(SmallSettings(), 1);
  ASSERT_EQ(plan.Dimension(), 3u);
  EXPECT_TRUE(plan.parameters[2].integer);
  EXPECT_FALSE(plan.parameters[0].integer);
  // The base controller's values (85, 5, 10) come back exactly from the start point.
  EXPECT_EQ(plan.Values(plan.StartPoint()), (std::vector<double>{85.0, 5.0, 10.0}));
  // Log scale: the middle of the cube is the geometric mean; integers are rounded.
  const std::vector<double> mid = plan.Values({0.5, 0.5, 0.5});
  EXPECT_NEAR(mid[0], std::sqrt(200.0), 1e-4);
  EXPECT_EQ(mid[2], 11.0);
  const std::vector<std::string> overrides = plan.Overrides({12.5, 30.0, 8.0});
  ASSERT_EQ(overrides.size(), 3u);
  EXPECT_EQ(overrides[0], "controller.outer.horizontal.input_weight=12.5");
  EXPECT_EQ(overrides[1], "controller.outer.horizontal.cost_horizon=8");
  EXPECT_EQ(overrides[2], "controller.outer.horizontal.state_weight=[30, 15, 30, 15]");
  // The tuned file is the base file with the values set: it loads and resolves to them.
  const test::ScratchDir dir("tune_plan");
  const std::string tuned = dir.Write("tuned.yaml", plan.TunedControllerYaml({12.5, 30.0, 8.0}));
  const io::Scenario sc = io::LoadScenario(kPaperScenario, {{}, tuned});
  const nlohmann::json& h = sc.resolved["controller"]["outer"]["horizontal"];
  EXPECT_EQ(h["input_weight"].get<double>(), 12.5);
  EXPECT_EQ(h["cost_horizon"].get<int>(), 8);
  EXPECT_EQ(h["state_weight"], nlohmann::json::parse("[30.0, 15.0, 30.0, 15.0]"));
}

// ---- A candidate refused against a tuning that fails (the executor seam: how the MPI coordinator flies a batch).

// Flies each batch as the default executor does (study::RunFlights) and counts the batches; from batch `fail_at`
// on (1 = the reference's), it flies the batch's first flight and then throws, as the MPI coordinator rethrows a
// worker's error once the batch is drained.
struct CountingExecutor {
  int fail_at = 0;  // 0: never
  std::shared_ptr<int> batches = std::make_shared<int>(0);
  tune::BatchExecutor operator()() const {
    return [fail_at = fail_at, batches = batches](const std::string&, const study::FlightFactory& make,
                                                  const std::vector<std::size_t>& todo,
                                                  const study::RunnerOptions& options,
                                                  const std::function<void(study::FlightOutcome&&)>& on_done) {
      ++*batches;
      if (fail_at == 0 || *batches < fail_at) return study::RunFlights(make, todo, options, on_done);
      study::RunFlights(make, {todo.front()}, options, on_done);
      throw std::runtime_error("rank 1: cannot write 'flights.jsonl': No space left on device");
    };
  }
};

TEST(TuneEvaluator, ACandidateTheControllerRefusesIsARejectedRowAndFliesNothing) {
  tune::TuneSettings s = SmallSettings();
  s.search = {"outer.horizontal.control_horizon=1:20"};  // the base's 6; above the cost horizon (10) is refused
  const tune::TunePlan plan = tune::TunePlan::Prepare(s, 1);
  const CountingExecutor executor;
  study::RunnerOptions runner;
  runner.jobs = 1;
  const tune::Evaluator evaluator(plan, runner, executor());
  ASSERT_EQ(*executor.batches, 1);  // the reference's
  const tune::CandidateScore refused = evaluator.Score({15.0});
  EXPECT_NE(refused.rejected.find("control_horizon must be in [1, cost_horizon = 10], got 15"), std::string::npos)
      << refused.rejected;
  EXPECT_EQ(refused.failed_flights, static_cast<int>(plan.FlightCount()));
  // Every flight scores w_failure: mean 100 + tail weight 1 x quantile 100.
  EXPECT_EQ(refused.objective, s.weights.failure * (1.0 + s.weights.tail_weight));
  EXPECT_EQ(*executor.batches, 1) << "a refused candidate is found before its batch";
  const tune::CandidateScore flown = evaluator.Score({4.0});
  EXPECT_TRUE(flown.rejected.empty()) << flown.rejected;
  EXPECT_EQ(flown.failed_flights, 0);
  EXPECT_LT(flown.objective, 0.1 * refused.objective);
  EXPECT_EQ(*executor.batches, 2);
}

TEST(TuneStudy, AFailureWhileABatchFliesStopsTheTuningAndLeavesTheBestSoFarMarkedFailed) {
  tune::TuneSettings s = SmallSettings();
  s.search = {"outer.horizontal.input_weight=1:200:log"};
  s.scales = {"vehicle.mass_kg=0.9:1.1"};
  s.samples = 2;  // two flights a batch: the failure comes after one of them
  const tune::TunePlan plan = tune::TunePlan::Prepare(s, 1);
  const test::ScratchDir dir("tune_failed");
  CountingExecutor executor;
  executor.fail_at = 5;  // the reference, three whole evaluations, then the fourth's batch fails part way
  tune::TuneRunOptions options;
  options.runner.jobs = 1;
  options.executor = executor();
  options.out_dir = dir.path() / "t";
  std::vector<tune::HistoryRow> rows;
  options.on_evaluation = [&](const tune::HistoryRow& row) { rows.push_back(row); };
  try {
    (void)tune::RunTuneStudy(plan, options);
    ADD_FAILURE() << "the executor's error did not reach the caller";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "rank 1: cannot write 'flights.jsonl': No space left on device");
  }
  // The failed batch is no evaluation, and nothing is evaluated after it: three flown (the others cached).
  EXPECT_EQ(std::count_if(rows.begin(), rows.end(), [](const tune::HistoryRow& r) { return !r.cached; }), 3);
  for (const tune::HistoryRow& row : rows) EXPECT_TRUE(row.score.rejected.empty()) << row.score.rejected;
  const fs::path out = options.out_dir;
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out / "tune.json"));
  EXPECT_EQ(doc["status"], "failed");
  EXPECT_EQ(doc["error"], "rank 1: cannot write 'flights.jsonl': No space left on device");
  EXPECT_EQ(doc["evaluations"].get<std::size_t>(), rows.size());
  const std::optional<io::ResultMarker> marker = io::ReadResultMarker(out);
  ASSERT_TRUE(marker.has_value());
  EXPECT_EQ(marker->state, "failed");
  const std::string history = test::ReadFile(out / "history.csv");
  EXPECT_EQ(std::count(history.begin(), history.end(), '\n'), 1 + std::ssize(rows)) << history;  // header, rows
  // tuned.yaml is whole and holds the best so far, as tune.json says.
  double best = rows.front().score.objective;
  std::vector<double> best_values = rows.front().values;
  for (const tune::HistoryRow& row : rows) {
    if (row.score.objective < best) best = row.score.objective, best_values = row.values;
  }
  EXPECT_EQ(doc["best"]["objective"].get<double>(), best);
  EXPECT_EQ(doc["best"]["values"].get<std::vector<double>>(), best_values);
  const io::Scenario tuned = io::LoadScenario(kPaperScenario, {{}, (out / "tuned.yaml").string()});
  EXPECT_EQ(tuned.resolved["controller"]["outer"]["horizontal"]["input_weight"].get<double>(), best_values[0]);
  // The lock went with the call: the folder may be written again.
  EXPECT_NO_THROW(io::OutputLock{out});
}

// ---- The command.

struct Cli {
  test::CommandResult result;
  fs::path out;
};

std::string TuneCommand(const fs::path& out, const std::string& extra) {
  return kCli + " tune --quiet --controller " + kPaperController + " --scenarios " + kPaperScenario +
         " --set duration_s=20 --out " + out.string() + " " + extra;
}

// Starts `command` in the background, its output to `log`; the parent gets the pid (-1 when fork fails).
pid_t StartInBackground(const std::string& command, const std::string& log = "/dev/null") {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command + " >" + log + " 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits until the tuning writing `out` has more than `lines` lines in history.csv (the header, then one a row), or
// until `deadline`.
void WaitForHistoryLines(const fs::path& out, long lines, std::chrono::steady_clock::time_point deadline) {
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string history = test::ReadFile(out / "history.csv");
    if (std::count(history.begin(), history.end(), '\n') > lines) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// Whether process `pid` catches SIGINT and SIGTERM (its SigCgt mask in /proc), polled until `deadline`.
bool WaitUntilCatching(pid_t pid, std::chrono::steady_clock::time_point deadline) {
  const unsigned long long wanted = (1ull << (SIGINT - 1)) | (1ull << (SIGTERM - 1));
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("SigCgt:", 0) != 0) continue;
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      if ((mask & wanted) == wanted) return true;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

TEST(TuneCli, BadSearchesAndBudgetsAreExitTwoNamingTheKeyAndWriteNothing) {
  const test::ScratchDir dir("tune_bad");
  const fs::path out = dir.path() / "t";
  const struct {
    std::string args, expected;
  } cases[] = {
      {"--search outer.horizontal.no_such_weight=1:2", "outer.horizontal.no_such_weight"},
      {"--search outer.solver=1:2", "--search outer.solver: not a number"},
      {"--search outer.horizontal.input_weight=5:1", "LOW 5 must be below HIGH 1"},
      {"--search outer.horizontal.state_weight[7]=1:2", "index 7 beyond"},
      {"--search outer.horizontal.input_weight=1:100 --search outer.horizontal.cost_horizon=6:12 --budget 2",
       "--budget 2: searching 2 parameters needs at least 3"},
      {"--search outer.horizontal.input_weight=1:100 --weight speed=1", "--weight speed: unknown weight"},
      {"--search outer.horizontal.input_weight=1:100 --samples 3", "without --scale"},
  };
  for (const auto& c : cases) {
    const test::CommandResult r = test::RunCommand(TuneCommand(out, c.args));
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

TEST(TuneCli, TheFilesDoNotDependOnTheNumberOfThreadsAndTheTunedFileFliesItsScore) {
  const test::ScratchDir dir("tune_jobs");
  const std::string search =
      "--search outer.horizontal.input_weight=1:200:log --search outer.horizontal.cost_horizon=6:14 --budget 9 "
      "--scale vehicle.mass_kg=0.9:1.1 --samples 2";
  const std::string base = kCli + " tune --quiet --controller " + kPaperController + " --scenarios " + kPaperScenario +
                           " --set duration_s=20 " + search;
  const test::CommandResult one = test::RunCommand(base + " --jobs 1 --out " + (dir.path() / "j1").string());
  const test::CommandResult two = test::RunCommand(base + " --jobs 2 --out " + (dir.path() / "j2").string());
  ASSERT_EQ(one.exit_code, 0) << one.output;
  ASSERT_EQ(two.exit_code, 0) << two.output;
  for (const char* file : {"history.csv", "tuned.yaml", "convergence.svg"}) {
    const std::string a = test::ReadFile(dir.path() / "j1" / file);
    EXPECT_FALSE(a.empty()) << file;
    EXPECT_EQ(a, test::ReadFile(dir.path() / "j2" / file)) << file;
  }
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(dir.path() / "j1" / "tune.json"));
  EXPECT_EQ(doc["status"], "finished");
  EXPECT_EQ(doc["evaluations"].get<int>(), 9);
  // history.csv: one row per evaluation; horizons whole numbers.
  std::istringstream history(test::ReadFile(dir.path() / "j1" / "history.csv"));
  std::string line;
  std::getline(history, line);
  int rows = 0;
  while (std::getline(history, line)) {
    ++rows;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 5u);
    EXPECT_EQ(cells[3].find('.'), std::string::npos) << line;  // cost_horizon
  }
  EXPECT_EQ(rows, 9);
  // The tuned file loads as a controller and holds the best values.
  const io::Scenario sc = io::LoadScenario(kPaperScenario, {{}, (dir.path() / "j1" / "tuned.yaml").string()});
  const std::vector<double> best = doc["best"]["values"].get<std::vector<double>>();
  EXPECT_EQ(sc.resolved["controller"]["outer"]["horizontal"]["input_weight"].get<double>(), best[0]);
  EXPECT_EQ(sc.resolved["controller"]["outer"]["horizontal"]["cost_horizon"].get<double>(), best[1]);
}

TEST(TuneCli, FindsABetterControllerThanADetunedStart) {
  // The paper's controller with a very sluggish horizontal loop (R_xy 2000 instead of 85): the tuner, searching
  // R_xy over [1, 5000], must bring the objective well below the start's within 16 evaluations.
  const test::ScratchDir dir("tune_better");
  const fs::path out = dir.path() / "t";
  std::string detuned = test::ReadFile(kPaperController);
  const std::string anchor = "    input_weight: 85.0";
  ASSERT_NE(detuned.find(anchor), std::string::npos);
  detuned.replace(detuned.find(anchor), anchor.size(), "    input_weight: 2000.0");
  const std::string detuned_file = dir.Write("detuned.yaml", detuned);
  const test::CommandResult r = test::RunCommand(
      kCli + " tune --quiet --controller " + detuned_file + " --scenarios " + kPaperScenario +
      " --set duration_s=20 --out " + out.string() +
      " --search outer.horizontal.input_weight=1:5000:log --budget 16 --reference " + kPaperController);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out / "tune.json"));
  const double start = doc["start"]["objective"].get<double>();
  const double best = doc["best"]["objective"].get<double>();
  EXPECT_GT(start, 2.5) << "the detuned start should be clearly worse than the paper's controller (2)";
  EXPECT_LT(best, 0.7 * start);
  // The objective is the mean plus the tail quantile (tail weight 1).
  for (const char* which : {"start", "best"}) {
    EXPECT_DOUBLE_EQ(doc[which]["objective"].get<double>(),
                     doc[which]["mean"].get<double>() + doc[which]["tail"].get<double>()) << which;
  }
  EXPECT_LT(doc["best"]["values"][0].get<double>(), 500.0);
}

TEST(TuneCli, AnInterruptedTuningLeavesTheBestSoFarWholeAndMarked) {
  const test::ScratchDir dir("tune_interrupt");
  const fs::path out = dir.path() / "t";
  const pid_t pid =
      StartInBackground(TuneCommand(out, "--search outer.horizontal.input_weight=1:200:log --budget 400"));
  ASSERT_GE(pid, 0);
  // Wait for a few evaluations, then Ctrl-C.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  WaitForHistoryLines(out, 4, deadline);
  // While it tunes, the folder is locked: a run on it is refused at once (docs/output-safety.md).
  const test::CommandResult second =
      test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set duration_s=1 --out " + out.string());
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(second.exit_code, 2) << second.output;
  EXPECT_NE(second.output.find("another helitrack run is writing '" + out.string() + "'"), std::string::npos)
      << second.output;
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out / "tune.json"));
  EXPECT_EQ(doc["status"], "interrupted");
  EXPECT_LT(doc["evaluations"].get<int>(), 400);
  EXPECT_NO_THROW(io::LoadScenario(kPaperScenario, {{}, (out / "tuned.yaml").string()}));
  // A SIGKILL part way: tuned.yaml is still a whole controller file (it is only ever replaced atomically).
  const fs::path killed = dir.path() / "k";
  const pid_t pid2 =
      StartInBackground(TuneCommand(killed, "--search outer.horizontal.input_weight=1:200:log --budget 400"));
  ASSERT_GE(pid2, 0);
  WaitForHistoryLines(killed, 3, deadline + std::chrono::seconds(60));
  kill(pid2, SIGKILL);
  waitpid(pid2, &status, 0);
  EXPECT_NO_THROW(io::LoadScenario(kPaperScenario, {{}, (killed / "tuned.yaml").string()}));
  EXPECT_NE(test::ReadFile(killed / ".helitrack-result").find("in_progress"), std::string::npos);
}

TEST(TuneCli, AWriteThatFailsPartWayEndsTheTuningWithOneLineAndExitOneAndMarksTheFolderFailed) {
  // history.csv turned into a folder while the tuning runs: its next replacement fails (an I/O error part way,
  // not a candidate's fault). The command stops with one line naming the file, and the folder says it failed.
  const test::ScratchDir dir("tune_write_fails");
  const fs::path out = dir.path() / "t";
  const fs::path log = dir.path() / "log";
  const pid_t pid = StartInBackground(
      TuneCommand(out, "--search outer.horizontal.input_weight=1:200:log --budget 400"), log.string());
  ASSERT_GE(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  WaitForHistoryLines(out, 3, deadline);
  for (bool blocked = false; !blocked && std::chrono::steady_clock::now() < deadline;) {
    std::error_code ec;
    fs::remove(out / "history.csv", ec);  // the tuning may put a new one back in between: try again
    blocked = fs::create_directories(out / "history.csv" / "blocked", ec);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string output = test::ReadFile(log);
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
  EXPECT_EQ(output.rfind("helitrack: error: cannot write '" + (out / "history.csv").string() + "'", 0), 0u) << output;
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out / "tune.json"));
  EXPECT_EQ(doc["status"], "failed");
  EXPECT_NE(doc["error"].get<std::string>().find("history.csv"), std::string::npos) << doc["error"];
  EXPECT_LT(doc["evaluations"].get<int>(), 400);
  EXPECT_NO_THROW(io::LoadScenario(kPaperScenario, {{}, (out / "tuned.yaml").string()}));
  EXPECT_EQ(io::ReadResultMarker(out)->state, "failed");
}

// An interrupt at any moment, from before the folder exists through the reference's flights to the first
// evaluations, with and without a slow writer: exit 130, no lock left behind, and either no folder or one whose
// tune.json says what it holds (interrupted, with as many evaluations as history.csv has rows; none is an answer).
TEST(TuneCli, AnInterruptAtAnyMomentExitsOneThirtyAndLeavesAFolderThatSaysWhatItHolds) {
  const test::ScratchDir dir("tune_interrupt_any");
  int index = 0;
  for (const char* writer : {"", "env HELITRACK_TEST_SLOW_WRITER_MS=20 "}) {
    // Measured from the moment the program catches the signals (its SigCgt in /proc shows SIGINT and SIGTERM:
    // main() installs them before anything else), so that a slow start (the sanitizer build's) is not a moment
    // of the tuning: 0 ms is the option parsing, later ones the plan, the folder, the reference's flights and the
    // first evaluations (the window was 0.05-0.3 s after start).
    for (const int delay_ms : {0, 20, 50, 100, 200, 300, 600}) {
      for (const int signal : {SIGINT, SIGTERM}) {
        std::string name = "t";  // appended, not "t" + ...: GCC 12 warns falsely (-Wrestrict) on a literal + a temporary
        name += std::to_string(index++);
        const fs::path out = dir.path() / name;
        std::string command = writer;
        command += kCli;
        command += " tune --quiet --controller " + test::kPidController;
        command += " --search 'position_p[0,1]=0.3:3:log' --scenarios " + kPaperScenario + " ";
        command += test::SourcePath("config/suite/orbit.yaml");
        command += " --scale vehicle.mass_kg=0.9:1.1 --samples 4 --budget 20 --jobs 1 --set duration_s=16 --out ";
        command += out.string();
        const pid_t pid = StartInBackground(command);
        ASSERT_GE(pid, 0);
        ASSERT_TRUE(WaitUntilCatching(pid, std::chrono::steady_clock::now() + std::chrono::seconds(30)));
        std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
        kill(pid, signal);
        int status = 0;
        waitpid(pid, &status, 0);
        std::string at = writer;
        at += "signal " + std::to_string(signal) + " after " + std::to_string(delay_ms) + " ms";
        ASSERT_TRUE(WIFEXITED(status)) << at << ": killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
        const int code = WEXITSTATUS(status);
        // 0 only if the whole tuning finished before the signal (not with these settings).
        EXPECT_EQ(code, 130) << at;
        EXPECT_FALSE(fs::exists(out.parent_path() / ("." + out.filename().string() + ".helitrack-lock"))) << at;
        if (!fs::exists(out)) continue;  // interrupted before the folder was made: nothing written
        const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out / "tune.json"));
        EXPECT_EQ(doc["status"], "interrupted") << at;
        EXPECT_EQ(test::ReadFile(out / ".helitrack-result").find("in_progress"), std::string::npos) << at;
        const std::string history = test::ReadFile(out / "history.csv");
        const long rows = history.empty() ? 0 : std::count(history.begin(), history.end(), '\n') - 1;
        EXPECT_EQ(doc["evaluations"].get<long>(), rows) << at;
        EXPECT_EQ(fs::exists(out / "tuned.yaml"), rows > 0) << at;
      }
    }
  }
}

}  // namespace
}  // namespace helitrack

namespace helitrack::tune {
namespace {

// Margin requirements (docs/margins.md): the tuned MPC + backstepping has 34.5 deg of phase margin on its tilt
// loops at hover (the paper force model), the paper's 72 deg; against 45 deg the first falls short by
// (45 - 34.5) / 45, the second not at all.
TEST(TuneMargins, ACandidateBelowThePhaseMarginRequirementFallsShortByItsRelativeDeficit) {
  const MarginRequirements requirements{0.0, 45.0, 0.0};
  CandidateScore tuned, paper;
  MeasureCandidateMargins(io::LoadScenario(test::kPaperScenario, {{}, test::kTunedController}), requirements, &tuned);
  MeasureCandidateMargins(io::LoadScenario(test::kPaperScenario, {{}, test::kPaperController}), requirements, &paper);
  ASSERT_TRUE(tuned.phase_margin_deg && paper.phase_margin_deg);
  EXPECT_NEAR(*tuned.phase_margin_deg, 34.5, 2.0);
  EXPECT_GT(*paper.phase_margin_deg, 60.0);
  EXPECT_NEAR(tuned.margin_shortfall, (45.0 - *tuned.phase_margin_deg) / 45.0, 1e-12);
  EXPECT_EQ(paper.margin_shortfall, 0.0);
  // A gain-margin requirement reads the smaller of up and down: the tilt loops' gain reduction (about 6 dB).
  CandidateScore gm;
  MeasureCandidateMargins(io::LoadScenario(test::kPaperScenario, {{}, test::kTunedController}),
                          MarginRequirements{12.0, 0.0, 0.0}, &gm);
  ASSERT_TRUE(gm.gain_margin_db.has_value());
  EXPECT_NEAR(*gm.gain_margin_db, 6.3, 1.5);
  EXPECT_NEAR(gm.margin_shortfall, (12.0 - *gm.gain_margin_db) / 12.0, 1e-12);
}

// Enforced on every candidate: the objective carries failure x shortfall, and history.csv records the margins.
TEST(TuneMargins, TheTunerAddsTheShortfallToEveryCandidatesObjectiveAndRecordsTheMargins) {
  const test::ScratchDir dir("tune_margins");
  const fs::path out = dir.path() / "t";
  const test::CommandResult r = test::RunCommand(
      test::kCli + " tune --quiet --controller " + test::kTunedController + " --scenarios " + test::kPaperScenario +
      " --set duration_s=16 --search outer.horizontal.input_weight=1:200:log --budget 3 --jobs 1"
      " --min-phase-margin-deg 45 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream history(test::ReadFile(out / "history.csv"));
  std::string header;
  std::getline(history, header);
  EXPECT_NE(header.find(",gain_margin_db,phase_margin_deg,delay_margin_s,margin_shortfall"), std::string::npos);
  std::string line;
  int rows = 0;
  while (std::getline(history, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 13u) << line;
    const double objective = std::stod(cells[3]), mean = std::stod(cells[4]), tail = std::stod(cells[5]);
    const double shortfall = std::stod(cells.back());
    EXPECT_NEAR(objective, mean + tail + 100.0 * shortfall, 1e-9) << line;
    if (rows == 0) {
      EXPECT_GT(shortfall, 0.1) << "the tuned controller's start is below 45 deg";
    }
    ++rows;
  }
  EXPECT_EQ(rows, 3);
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(out / "tune.json"));
  EXPECT_EQ(doc["problem"]["margin_requirements"]["min_phase_margin_deg"].get<double>(), 45.0);
  EXPECT_TRUE(doc["best"]["margins"]["phase_margin_deg"].is_number());
}

}  // namespace
}  // namespace helitrack::tune
