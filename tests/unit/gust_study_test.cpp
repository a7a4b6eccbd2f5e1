// `--draw KEY=LOW:HIGH` (docs/robustness.md): values drawn absolutely from the study's seeded generator after every
// sample's --scale factors. The drawn azimuths are uniform (Kolmogorov-Smirnov and chi-square on 400 draws of the
// plan, nothing flown), a study with --draw is the same for --jobs 1 and 2 and after --resume, the factors of the
// --scale options are those of the study without --draw, non-physical draws are redrawn, bad input is exit 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "helitrack/io/range_option.hpp"
#include "helitrack/math/chi_square.hpp"
#include "helitrack/sim/simulation.hpp"
#include "helitrack/study/robustness.hpp"
#include "helitrack/tune/tune.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;

constexpr double kTwoPi = 2.0 * kPi;
const std::string kAzimuth = "wind.gust.azimuth_rad=0:6.283185307179586";

study::RobustnessSettings DrawSettings(int samples) {
  study::RobustnessSettings s;
  s.scenario_file = test::kPaperScenario;
  s.draws = {kAzimuth};
  s.samples = samples;
  s.seed = 5;
  s.controller_files = {test::kPidController};
  s.overrides = {"duration_s=0.1"};
  return s;
}

// 400 draws of the plan's generator (200 in the sanitizer build): the Kolmogorov-Smirnov distance to the uniform law on [0, 2 pi) below its 1 %
// critical value 1.63 / sqrt(n), and the chi-square of 10 equal bins below its 0.999 quantile (9 degrees of
// freedom). A draw of a factor of the nominal azimuth (pi/4 * [0, 8)) is uniform too, but of another range: the
// values must also lie in [0, 2 pi) and each flight must fly its own value.
TEST(StudyDraw, DrawnAzimuthsAreUniformOverTheirRange) {
#if defined(HELITRACK_TEST_SANITIZED)
  const int draws = 200;  // each sample's check loads the scenario: fewer in the slow build
#else
  const int draws = 400;
#endif
  const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(DrawSettings(draws), 2);
  std::vector<double> u;
  for (const study::RobustnessSample& s : plan.samples) {
    ASSERT_EQ(s.drawn.size(), 1u);
    ASSERT_GE(s.drawn[0], 0.0);
    ASSERT_LT(s.drawn[0], kTwoPi);
    u.push_back(s.drawn[0] / kTwoPi);
  }
  std::sort(u.begin(), u.end());
  const double n = static_cast<double>(u.size());
  double ks = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i)
    ks = std::max({ks, (static_cast<double>(i) + 1.0) / n - u[i], u[i] - static_cast<double>(i) / n});
  EXPECT_LT(ks, 1.63 / std::sqrt(n)) << "Kolmogorov-Smirnov distance";
  std::vector<int> bins(10, 0);
  for (double v : u) ++bins[std::min(9, static_cast<int>(v * 10.0))];
  double chi2 = 0.0;
  for (int b : bins) chi2 += (b - n / 10.0) * (b - n / 10.0) / (n / 10.0);
  EXPECT_LT(chi2, ChiSquareQuantile(0.999, 9.0)) << "chi-square of 10 bins";
  // Each flight flies its sample's azimuth: the paper's 1.5 m/s and elevation, turned to it.
  for (std::size_t k = 0; k < 5; ++k) {
    const Vec3 v = plan.MakeFlight(k).scenario.simulation.gust.velocity_ned_mps;
    const Vec3 expected = GustVelocityOf(GustDirection{1.5, plan.samples[k].drawn[0], -std::asin(1.0 / 3.0)});
    EXPECT_LT((v - expected).norm(), 1e-12) << k;
  }
}

// The documented order, against the generator itself: sample after sample from std::mt19937_64(seed), every
// --scale factor (element after element), then one value per --draw option; a fixed range draws nothing.
TEST(StudyDraw, EachSampleDrawsItsFactorsThenItsValuesFromTheSeededGenerator) {
  study::RobustnessSettings s = DrawSettings(6);
  s.scales = {"vehicle.mass_kg=0.85:1.15", "vehicle.inertia_diag_kgm2=0.8:1.2", "plant.step_s=1:1"};
  s.draws = {kAzimuth, "wind.gust.elevation_rad=0.1:0.1", "wind.gust.speed_mps=1:4.2"};
  const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(s, 2);
  std::mt19937_64 rng(s.seed);
  const auto uniform = [&](double low, double high) { return std::uniform_real_distribution<double>(low, high)(rng); };
  for (std::size_t k = 0; k < plan.samples.size(); ++k) {
    const study::RobustnessSample& sample = plan.samples[k];
    ASSERT_EQ(sample.redraws, 0);
    EXPECT_EQ(sample.factors[0][0], uniform(0.85, 1.15)) << k;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(sample.factors[1][i], uniform(0.8, 1.2)) << k;
    EXPECT_EQ(sample.factors[2][0], 1.0);
    EXPECT_EQ(sample.drawn[0], uniform(0.0, kTwoPi)) << k;
    EXPECT_EQ(sample.drawn[1], 0.1);
    EXPECT_EQ(sample.drawn[2], uniform(1.0, 4.2)) << k;
  }
  EXPECT_EQ(plan.Identity()["settings"]["draw"].size(), 3u);
  s.draws.clear();  // the identity of a study without --draw: as it always was
  EXPECT_FALSE(study::RobustnessPlan::Prepare(s, 1).Identity()["settings"].contains("draw"));
}

// A negative speed is not physical (wind.gust.speed_mps must be non-negative): about half of [-1, 1) is redrawn, and
// every sample flown has a speed in [0, 1).
TEST(StudyDraw, ASampleThatIsNotPhysicalIsRedrawn) {
  study::RobustnessSettings s = DrawSettings(20);
  s.draws = {"wind.gust.speed_mps=-1:1"};
  const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(s, 1);
  int redrawn = 0;
  for (const study::RobustnessSample& sample : plan.samples) {
    EXPECT_GE(sample.drawn[0], 0.0);
    if (sample.redraws > 0) {
      ++redrawn;
      EXPECT_NE(sample.rejected_reason.find("wind.gust.speed_mps must be non-negative"), std::string::npos)
          << sample.rejected_reason;
    }
  }
  EXPECT_GE(redrawn, 4);
  EXPECT_LE(redrawn, 16);
}

const std::string kDrawStudy = " robustness " + test::kPaperScenario + " --draw " + kAzimuth +
                               " --draw wind.gust.speed_mps=1:4.2 --scale vehicle.mass_kg=0.9:1.1"
                               " --set duration_s=4 --set wind.gust.onset_s=1 --samples 4 --seed 9 --controllers " +
                               test::kPidController + " --quiet";

int LineCount(const fs::path& p) {
  const std::string text = test::ReadFile(p);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// The same seed gives the same study on 1 and 2 threads, byte for byte, with the drawn values as columns; a study cut
// to its first two flights resumes to the same files; a resume with another --draw range is refused naming it.
TEST(StudyDraw, SameStudyForAnyJobsAndAfterResume) {
  const test::ScratchDir dir("study_draw");
  const fs::path one = dir.path() / "one", two = dir.path() / "two";
  const auto r1 = test::RunCommand(kCli + kDrawStudy + " --jobs 1 --out " + one.string());
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const auto r2 = test::RunCommand(kCli + kDrawStudy + " --jobs 2 --out " + two.string());
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const std::string csv = test::ReadFile(one / "robustness.csv");
  EXPECT_EQ(csv, test::ReadFile(two / "robustness.csv"));
  EXPECT_EQ(test::ReadFile(one / "robustness.json"), test::ReadFile(two / "robustness.json"));
  std::istringstream lines(csv);
  std::string header, row;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("controller,sample,vehicle.mass_kg_factor,wind.gust.azimuth_rad_drawn,"
                         "wind.gust.speed_mps_drawn,rms_pos_error_last10s_m",
                         0),
            0u)
      << header;
  std::set<double> azimuths;
  while (std::getline(lines, row)) {
    std::vector<std::string> fields;
    std::stringstream cells(row);
    for (std::string cell; std::getline(cells, cell, ',');) fields.push_back(cell);
    ASSERT_GT(fields.size(), 4u) << row;
    const double azimuth = std::stod(fields[3]);
    EXPECT_GE(azimuth, 0.0);
    EXPECT_LT(azimuth, kTwoPi);
    azimuths.insert(azimuth);
  }
  EXPECT_EQ(azimuths.size(), 4u) << csv;  // four samples, four azimuths
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(one / "robustness.json"));
  EXPECT_EQ(summary["draws"][0]["key"], "wind.gust.azimuth_rad");

  // Cut the journal to its first two flights and resume.
  const std::string journal = test::ReadFile(two / "flights.jsonl");
  std::size_t cut = 0;
  for (int i = 0; i < 2; ++i) cut = journal.find('\n', cut) + 1;
  std::ofstream(two / "flights.jsonl", std::ios::binary | std::ios::trunc) << journal.substr(0, cut);
  fs::remove(two / "robustness.csv");
  fs::remove(two / "robustness.json");
  const auto resumed = test::RunCommand(kCli + kDrawStudy + " --jobs 2 --resume " + two.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(test::ReadFile(two / "robustness.csv"), csv);
  EXPECT_EQ(LineCount(two / "flights.jsonl"), 4);
  std::string other = kDrawStudy;
  other.replace(other.find("speed_mps=1:4.2"), 15, "speed_mps=1:4.3");
  const auto refused = test::RunCommand(kCli + other + " --resume " + two.string());
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("settings.draw"), std::string::npos) << refused.output;
}

// The tuner's samples are the robustness study's: with --draw alone it samples (4 by default), and each sample's
// overrides end with the study's drawn azimuth.
TEST(StudyDraw, TheTunerDrawsAsTheStudyDraws) {
  tune::TuneSettings t;
  t.controller_file = test::kPidController;
  t.search = {"max_speed_mps=3:6"};
  t.scenario_files = {test::kPaperScenario};
  t.draws = {kAzimuth};
  t.seed = 5;
  t.budget = 2;
  t.overrides = {"duration_s=0.1"};
  const tune::TunePlan plan = tune::TunePlan::Prepare(t, 1);
  ASSERT_EQ(plan.samples_per_scenario, 4u);
  study::RobustnessSettings r = DrawSettings(4);
  const study::RobustnessPlan study = study::RobustnessPlan::Prepare(r, 1);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(plan.scenarios[0].sample_overrides[k].back(), study.samples[k].overrides.back()) << k;
    EXPECT_EQ(study.samples[k].overrides.back(), "wind.gust.azimuth_rad=" + io::FormatExactNumber(study.samples[k].drawn[0]));
  }
  EXPECT_EQ(plan.Identity()["draws"][0], kAzimuth);
}

TEST(StudyDraw, BadDrawExitsTwoNamingTheOption) {
  const test::ScratchDir dir("study_draw_bad");
  const std::string base = kCli + " robustness " + test::kPaperScenario + " --samples 2 --set duration_s=0.1 --quiet";
  struct Case {
    std::string arguments, expected;
  };
  const Case cases[] = {
      {" --draw wind.gust.azimuth_rad=2:1", "--draw wind.gust.azimuth_rad: LOW 2 must not exceed HIGH 1"},
      {" --draw wind.gust.azimuth_rad=a:1", "--draw wind.gust.azimuth_rad: 'a' is not a finite number"},
      {" --draw wind.gust.azimuth_rad", "--draw 'wind.gust.azimuth_rad': expected KEY=LOW:HIGH"},
      {" --draw plant.fidelity=0:1", "--draw plant.fidelity: "},
      {" --draw vehicle.inertia_diag_kgm2=0:1", "--draw vehicle.inertia_diag_kgm2: "},
      {" --draw wind.gust.azimuth_rad=0:1 --draw wind.gust.azimuth_rad=0:2", "--draw wind.gust.azimuth_rad: given twice"},
      {" --scale vehicle.mass_kg=0.9:1.1 --draw vehicle.mass_kg=8:9",
       "--draw vehicle.mass_kg: also given to --scale"},
      {" --draw wind.gust.no_such_key=0:1", "--draw wind.gust.no_such_key: "},
      {" --draw wind.gust.speed_mps=-2:-1", "--draw wind.gust.speed_mps: wind.gust.speed_mps must be non-negative"},
      {" --draw wind.turbulence.seed=0:9", "--draw wind.turbulence.seed: a whole-number setting"},
  };
  for (const Case& c : cases) {
    const fs::path out = dir.path() / "out";
    const auto r = test::RunCommand(base + c.arguments + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << c.arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.arguments << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.arguments << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.arguments;
  }
}

}  // namespace
}  // namespace helitrack
