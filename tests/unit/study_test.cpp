// The study runner (helitrack/study/): a study's files are a function of its command line alone, whatever the
// number of threads, and whether it ran at once or was killed and resumed; a flight that diverges is recorded and
// the study goes on; a sample that is not physical is redrawn from its own stream; a folder of other settings is
// not resumed. And the one quantile, and the journal's record format.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helitrack/math/statistics.hpp"
#include "helitrack/study/runner.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;
using test::kPaperScenario;
using test::kPidController;
using test::kTunedController;

// docs/robustness.md's ranges on short flights (the gust at 2 s, 6 s of flight): what is checked is bookkeeping.
const std::string kStudy = " robustness " + kPaperScenario +
                           " --scale vehicle.mass_kg=0.85:1.15 --scale vehicle.inertia_diag_kgm2=0.8:1.2"
                           " --scale wind.gust.velocity_ned_mps=0:2 --set duration_s=6 --set wind.gust.onset_s=2"
                           " --controllers " + kTunedController + " " + kPidController + " --quiet";

int LineCount(const fs::path& p) {
  const std::string text = test::ReadFile(p);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Quantile, IsLinearInterpolationBetweenOrderStatistics) {
  // numpy.quantile([4, 1, 3, 2], q) with its default (linear) method: 2.5, 3.7, 1, 4.
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.9), 3.7);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(Quantile({7}, 0.99), 7.0);
  EXPECT_DOUBLE_EQ(Quantile({}, 0.5), 0.0);
}

// Two controller files with the same stem (a/tuned.yaml, b/tuned.yaml) get folders of their own, in file order.
TEST(StudyNames, ARepeatedStemIsNumberedFromTwo) {
  std::set<std::string> used;
  EXPECT_EQ(study::UniqueName("tuned", &used), "tuned");
  EXPECT_EQ(study::UniqueName("tuned", &used), "tuned_2");
  EXPECT_EQ(study::UniqueName("pid", &used), "pid");
  EXPECT_EQ(study::UniqueName("tuned", &used), "tuned_3");
  EXPECT_EQ(used, (std::set<std::string>{"pid", "tuned", "tuned_2", "tuned_3"}));
}

TEST(FlightRecord, RoundTripsThroughItsJournalLineExactly) {
  study::FlightRecord r;
  r.index = 12345;
  r.metrics.rms_pos_error_m = 0.1 + 0.2;  // not a short decimal
  r.metrics.max_pos_error_m = 1.0 / 3.0;
  r.metrics.rms_pos_error_last10s_m = 2.718281828459045e-7;
  r.metrics.max_pos_error_after_gust_m = 0.7;
  r.metrics.T_M_min_N = -0.0;
  r.metrics.saturated_fraction = 0.125;
  r.metrics.inputs_within_limits = false;
  r.metrics.failed = true;
  r.metrics.controller_step_us_p99 = 12.5;
  r.failure_reason = "position error 51 m exceeds the divergence bound";
  r.metrics.thrust_tail.travel_per_s = 0.1 + 0.7;
  r.metrics.tilt_lat.on_limit_fraction = 0.34;
  EstimationMetrics e;  // a study with sensing resumes with its estimation figures
  e.position_rms_last10s_m = Vec3(2.6e-3, 1.0 / 7.0, 4.5e-3);
  e.counters.resets = 3;
  e.counters.gnss_position_rejected = 21;
  r.metrics.estimation = e;
  const std::string line = study::FlightRecordToJson(r).dump();
  const study::FlightRecord back = study::FlightRecordFromJson(nlohmann::json::parse(line));
  EXPECT_EQ(study::FlightRecordToJson(back).dump(), line);
  EXPECT_EQ(back.metrics.rms_pos_error_m, r.metrics.rms_pos_error_m);
  EXPECT_EQ(back.metrics.max_pos_error_m, r.metrics.max_pos_error_m);
  EXPECT_FALSE(back.metrics.recovery_time_s.has_value());
  EXPECT_EQ(back.index, r.index);
  EXPECT_EQ(back.metrics.thrust_tail.travel_per_s, r.metrics.thrust_tail.travel_per_s);
  EXPECT_EQ(back.metrics.tilt_lat.on_limit_fraction, 0.34);
  ASSERT_TRUE(back.metrics.estimation.has_value());
  EXPECT_EQ(back.metrics.estimation->position_rms_last10s_m.y(), 1.0 / 7.0);
  EXPECT_EQ(back.metrics.estimation->counters.resets, 3);
  EXPECT_EQ(back.metrics.estimation->counters.gnss_position_rejected, 21);
  nlohmann::json unknown = study::FlightRecordToJson(r);
  unknown["metrics"]["a_metric_this_version_does_not_read"] = 1.0;
  EXPECT_THROW(study::FlightRecordFromJson(unknown), std::runtime_error);
}

TEST(StudyRunner, TheFilesDoNotDependOnTheNumberOfThreads) {
  const test::ScratchDir dir("study_jobs");
  for (const char* jobs : {"1", "2", "3"}) {
    const auto r = test::RunCommand(kCli + kStudy + " --samples 5 --seed 7 --jobs " + jobs + " --out " +
                                    (dir.path() / jobs).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  for (const char* file : {"robustness.csv", "robustness.json"}) {
    const std::string one = test::ReadFile(dir.path() / "1" / file);
    ASSERT_FALSE(one.empty());
    EXPECT_EQ(one, test::ReadFile(dir.path() / "2" / file)) << file;
    EXPECT_EQ(one, test::ReadFile(dir.path() / "3" / file)) << file;
  }
  EXPECT_EQ(LineCount(dir.path() / "2" / "flights.jsonl"), 10);  // one record per flight
}

// kill -9 part way, then --resume: only the missing flights are flown and the files equal an uninterrupted run's.
TEST(StudyRunner, AStudyKilledPartWayResumesToTheSameFiles) {
  const test::ScratchDir dir("study_resume");
  const fs::path whole = dir.path() / "whole", killed = dir.path() / "killed";
  const std::string args = kStudy + " --samples 6 --seed 3 --jobs 2";
  const auto r = test::RunCommand(kCli + args + " --out " + whole.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string command = "exec " + kCli + args + " --out " + killed.string() + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once some flights, not all, are in the journal.
  const fs::path journal = killed / "flights.jsonl";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (LineCount(journal) < 3 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  const int recorded = LineCount(journal);
  ASSERT_GE(recorded, 3);
  if (recorded == 12) GTEST_SKIP() << "the study finished before it could be killed";
  EXPECT_FALSE(fs::exists(killed / "robustness.csv"));
  {  // and a last line cut short, as a kill during the write would leave it
    std::ofstream(journal, std::ios::app) << "{\"flight\": 11, \"metr";
  }
  const int in_journal = LineCount(journal);
  const auto resumed = test::RunCommand(kCli + args + " --resume " + killed.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  for (const char* file : {"robustness.csv", "robustness.json"}) {
    EXPECT_EQ(test::ReadFile(whole / file), test::ReadFile(killed / file)) << file;
  }
  EXPECT_EQ(LineCount(journal), 12) << "flew " << 12 - in_journal << " missing flights, each once";
  const nlohmann::json marker = nlohmann::json::parse(test::ReadFile(killed / ".helitrack-result"));
  EXPECT_EQ(marker["state"], "complete");
}

TEST(StudyRunner, AFolderOfOtherSettingsIsNotResumed) {
  const test::ScratchDir dir("study_refuse");
  const fs::path out = dir.path() / "study";
  ASSERT_EQ(test::RunCommand(kCli + kStudy + " --samples 1 --seed 3 --out " + out.string()).exit_code, 0);
  const auto other_seed = test::RunCommand(kCli + kStudy + " --samples 1 --seed 4 --resume " + out.string());
  EXPECT_EQ(other_seed.exit_code, 2);
  EXPECT_NE(other_seed.output.find("settings.seed: was 3, now 4"), std::string::npos) << other_seed.output;
  const auto other_mass = test::RunCommand(kCli + kStudy + " --samples 1 --seed 3 --set vehicle.mass_kg=9 --resume " +
                                           out.string());
  EXPECT_EQ(other_mass.exit_code, 2);
  EXPECT_NE(other_mass.output.find("settings.set"), std::string::npos) << other_mass.output;
  const std::string not_a_study = test::ScratchDir("x").path().string();
  fs::create_directories(dir.path() / "mine");
  std::ofstream(dir.path() / "mine" / "notes.txt") << "keep me";
  const auto foreign = test::RunCommand(kCli + kStudy + " --samples 1 --out " + (dir.path() / "mine").string());
  EXPECT_EQ(foreign.exit_code, 2) << foreign.output;
  EXPECT_TRUE(fs::exists(dir.path() / "mine" / "notes.txt"));
  const auto nothing = test::RunCommand(kCli + kStudy + " --samples 1 --resume " + (dir.path() / "mine").string());
  EXPECT_EQ(nothing.exit_code, 2) << nothing.output;
  EXPECT_NE(nothing.output.find("not a study folder"), std::string::npos) << nothing.output;
  (void)not_a_study;
}

// A divergence bound scaled to 0.25 .. 1 m: the flights whose error passes it fail (the paper's start is 0.5 m off
// the reference), the others complete; every one is recorded and the study ends with exit code 1.
TEST(StudyRunner, AFlightThatDivergesIsRecordedAsFailedAndTheStudyGoesOn) {
  const test::ScratchDir dir("study_failed");
  const auto r = test::RunCommand(kCli + " robustness " + kPaperScenario +
                                  " --scale divergence_position_error_m=0.005:0.02 --set duration_s=6 --samples 8"
                                  " --seed 2 --jobs 2 --quiet --out " + (dir.path() / "s").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(dir.path() / "s" / "robustness.json"));
  const int failed = summary["controllers"][0]["failed"].get<int>();
  EXPECT_GT(failed, 0);
  EXPECT_LT(failed, 8);
  EXPECT_EQ(LineCount(dir.path() / "s" / "robustness.csv"), 1 + 8);
  EXPECT_EQ(LineCount(dir.path() / "s" / "flights.jsonl"), 8);
}

std::vector<std::vector<std::string>> CsvRows(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream text(test::ReadFile(p));
  for (std::string line; std::getline(text, line);) {
    std::vector<std::string> cells;
    std::istringstream cell_text(line);
    for (std::string cell; std::getline(cell_text, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// docs/robustness.md's ranges (20 % on each moment of inertia) can draw a diagonal that breaks the triangle
// inequality (I_xx + I_yy >= I_zz, ...); with seed 1, 100 samples do. Such a sample is redrawn from its own stream
// (seed, index): the study flies, every sample is physical, the others are the draws of the sequential stream (the
// same as in a shorter study), and the result does not depend on the number of threads.
TEST(StudySamples, ASampleThatIsNotPhysicalIsRedrawnFromItsOwnStream) {
  const test::ScratchDir dir("study_redraw");
  const std::string study = " robustness " + kPaperScenario +
                            " --scale vehicle.mass_kg=0.85:1.15 --scale vehicle.inertia_diag_kgm2=0.8:1.2"
                            " --scale wind.gust.velocity_ned_mps=0:2 --set duration_s=0.1 --seed 1 --quiet";
  for (const char* jobs : {"1", "2"}) {
    const auto r = test::RunCommand(kCli + study + " --samples 100 --jobs " + jobs + " --out " +
                                    (dir.path() / jobs).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_EQ(test::ReadFile(dir.path() / "1" / "robustness.csv"), test::ReadFile(dir.path() / "2" / "robustness.csv"));
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(dir.path() / "1" / "robustness.json"));
  ASSERT_TRUE(summary.contains("redrawn_samples"));
  const nlohmann::json& redrawn = summary["redrawn_samples"];
  ASSERT_GE(redrawn.size(), 1u);
  const nlohmann::json inertia = summary["scales"][1]["nominal"];
  const auto rows = CsvRows(dir.path() / "1" / "robustness.csv");
  ASSERT_EQ(rows.size(), 101u);
  // Columns: controller, sample, mass factor, three inertia factors, three gust factors, metrics.
  for (std::size_t k = 1; k < rows.size(); ++k) {
    double moment[3];
    for (int i = 0; i < 3; ++i) moment[i] = inertia[i].get<double>() * std::stod(rows[k][3 + i]);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(moment[i], moment[(i + 1) % 3] + moment[(i + 2) % 3]) << "sample " << k - 1;
    }
  }
  const std::size_t first = redrawn[0]["sample"].get<std::size_t>();
  EXPECT_NE(redrawn[0]["first_rejection"].get<std::string>().find("inertia"), std::string::npos);
  // The samples before the first redrawn one are those of a study that stops there; the ones after it too (a
  // redraw does not shift the sequential stream): a study of first + 2 samples shares every row, the redrawn one too.
  const auto r = test::RunCommand(kCli + study + " --samples " + std::to_string(first + 2) + " --out " +
                                  (dir.path() / "short").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto short_rows = CsvRows(dir.path() / "short" / "robustness.csv");
  for (std::size_t k = 0; k < first + 2; ++k) {
    EXPECT_EQ(short_rows[k + 1], rows[k + 1]) << "sample " << k;
  }
}

// --plant-step auto on the paper's scenario: the MPC's inner loop runs at 5 ms, so 10 ms is not allowed, and RK4 at
// 5 ms changes the metrics of the nominal flight by about 1e-9 m (docs/scale.md): 5 ms is chosen, and the samples'
// metrics stay within the tolerance of a study at the scenario's 1 ms. With a tolerance below that change, the
// scenario's step is kept.
TEST(StudyPlantStep, AutoChoosesTheCoarsestStepWithinTheToleranceOfThePilot) {
  const test::ScratchDir dir("study_step");
  const std::string study = " robustness " + kPaperScenario +
                            " --scale vehicle.mass_kg=0.9:1.1 --set duration_s=12 --set wind.gust.onset_s=4"
                            " --samples 3 --seed 5 --quiet";
  ASSERT_EQ(test::RunCommand(kCli + study + " --out " + (dir.path() / "fine").string()).exit_code, 0);
  ASSERT_EQ(test::RunCommand(kCli + study + " --plant-step auto --plant-step-tolerance 1e-6 --out " +
                             (dir.path() / "auto").string()).exit_code, 0);
  ASSERT_EQ(test::RunCommand(kCli + study + " --plant-step auto --plant-step-tolerance 1e-13 --out " +
                             (dir.path() / "tight").string()).exit_code, 0);
  const nlohmann::json chosen = nlohmann::json::parse(test::ReadFile(dir.path() / "auto" / "robustness.json"));
  ASSERT_TRUE(chosen.contains("plant_step")) << chosen.dump(2);
  EXPECT_DOUBLE_EQ(chosen["plant_step"]["chosen_step_s"].get<double>(), 0.005);
  EXPECT_TRUE(chosen["plant_step"]["candidates"][0]["max_metric_difference_m"].is_null());  // 10 ms: not allowed
  const nlohmann::json tight = nlohmann::json::parse(test::ReadFile(dir.path() / "tight" / "robustness.json"));
  EXPECT_DOUBLE_EQ(tight["plant_step"]["chosen_step_s"].get<double>(), 0.001);
  const auto fine_rows = CsvRows(dir.path() / "fine" / "robustness.csv");
  const auto auto_rows = CsvRows(dir.path() / "auto" / "robustness.csv");
  ASSERT_EQ(fine_rows.size(), auto_rows.size());
  for (std::size_t k = 1; k < fine_rows.size(); ++k) {
    for (std::size_t column = 3; column <= 5; ++column) {  // rms last 10 s, peak after gust, max error
      EXPECT_NEAR(std::stod(auto_rows[k][column]), std::stod(fine_rows[k][column]), 1e-6) << "row " << k;
    }
  }
}

}  // namespace
}  // namespace helitrack
