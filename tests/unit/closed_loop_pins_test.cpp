// Regression pins: every shipped scenario (config/*.yaml) flown by every shipped controller
// (config/controllers/*.yaml), for the first kPinDurationS seconds (the gust's onset at 15 s and 5 s of its
// rejection), through the loader and factory the CLI uses. Each run's figures of merit must equal the pinned ones
// in tests/pins/closed_loop.json to kPinRelTol: nothing in the plant, the controllers, the simulator or the loader
// may move a figure by accident. A scenario or controller file without a pin fails the test.
//
// After an intended change, regenerate the pins and review the diff (docs/testing.md):
//   HELITRACK_UPDATE_PINS=1 build/bin/helitrack_tests --gtest_filter='ClosedLoopPins.*'
//   git diff tests/pins/closed_loop.json
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;

// The runs are deterministic (seeded turbulence, fixed steps): the pins hold to rounding. 1e-6 relative leaves
// room for a different compiler or optimisation level (the sanitizer build) and nothing for a changed model.
constexpr double kPinRelTol = 1e-6;
constexpr double kPinAbsTol = 1e-12;
constexpr double kPinDurationS = 20.0;

const char* const kPinFile = "tests/pins/closed_loop.json";

nlohmann::json Figures(const RunMetrics& m) {
  const auto optional = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  return {{"rms_pos_error_m", m.rms_pos_error_m},
          {"max_pos_error_m", m.max_pos_error_m},
          {"rms_pos_error_last10s_m", m.rms_pos_error_last10s_m},
          {"max_pos_error_after_gust_m", optional(m.max_pos_error_after_gust_m)},
          {"recovery_time_s", optional(m.recovery_time_s)},
          {"max_abs_a_rad", m.max_abs_a_rad},
          {"max_abs_b_rad", m.max_abs_b_rad},
          {"T_M_min_N", m.T_M_min_N},
          {"T_M_max_N", m.T_M_max_N},
          {"T_T_min_N", m.T_T_min_N},
          {"T_T_max_N", m.T_T_max_N},
          {"saturated_fraction", m.saturated_fraction},
          {"inputs_within_limits", m.inputs_within_limits},
          {"failed", m.failed}};
}

nlohmann::json Fly(const std::string& scenario, const std::string& controller) {
  io::ScenarioLoadOptions options;
  options.overrides = {"duration_s=" + std::to_string(kPinDurationS)};
  options.controller_file = test::SourcePath("config/controllers/" + controller + ".yaml");
  const io::Scenario sc = io::LoadScenario(test::SourcePath("config/" + scenario + ".yaml"), options);
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto flight_controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult r = Simulate(sc.vehicle, sc.simulation, *trajectory, *flight_controller);
  return Figures(ComputeMetrics(sc.vehicle, sc.simulation, r));
}

void ExpectPinned(const std::string& run, const nlohmann::json& actual, const nlohmann::json& pinned) {
  for (auto it = pinned.begin(); it != pinned.end(); ++it) {
    ASSERT_TRUE(actual.contains(it.key())) << run << ": figure " << it.key() << " no longer computed";
    const nlohmann::json& a = actual[it.key()];
    const nlohmann::json& e = it.value();
    if (e.is_number() && a.is_number()) {
      const double x = a.get<double>(), y = e.get<double>();
      EXPECT_LE(std::abs(x - y), kPinRelTol * std::max(std::abs(x), std::abs(y)) + kPinAbsTol)
          << run << ": " << it.key() << " = " << x << ", pinned " << y << " (relative change " << (x - y) / y
          << "); if intended, regenerate the pins (docs/testing.md)";
    } else {
      EXPECT_EQ(a, e) << run << ": " << it.key() << "; if intended, regenerate the pins (docs/testing.md)";
    }
  }
}

TEST(ClosedLoopPins, EveryShippedScenarioAndControllerMatchesItsPin) {
  const std::vector<std::string> scenarios = test::YamlStemsIn("config");
  const std::vector<std::string> controllers = test::YamlStemsIn("config/controllers");
  ASSERT_GE(scenarios.size(), 3u);
  ASSERT_GE(controllers.size(), 5u);
  const bool update = std::getenv("HELITRACK_UPDATE_PINS") != nullptr;
  nlohmann::json pins;
  if (!update) {
    std::ifstream in(test::SourcePath(kPinFile));
    ASSERT_TRUE(in) << "missing " << kPinFile << ": HELITRACK_UPDATE_PINS=1 writes it";
    pins = nlohmann::json::parse(in);
    ASSERT_EQ(pins["duration_s"].get<double>(), kPinDurationS);
  }
  nlohmann::json runs = nlohmann::json::object();
  for (const std::string& scenario : scenarios) {
    for (const std::string& controller : controllers) {
      const std::string run = scenario + " / " + controller;
      const nlohmann::json figures = Fly(scenario, controller);
      runs[run] = figures;
      if (!update) {
        ASSERT_TRUE(pins["runs"].contains(run)) << "no pin for " << run << ": regenerate the pins (docs/testing.md)";
        ExpectPinned(run, figures, pins["runs"][run]);
      }
    }
  }
  if (update) {
    const nlohmann::json out = {
        {"about", "Figures of merit of every shipped scenario x controller over the first duration_s seconds; "
                  "regenerate with HELITRACK_UPDATE_PINS=1 build/bin/helitrack_tests --gtest_filter='ClosedLoopPins.*'"},
        {"duration_s", kPinDurationS},
        {"runs", runs}};
    fs::create_directories(fs::path(test::SourcePath(kPinFile)).parent_path());
    std::ofstream(test::SourcePath(kPinFile)) << out.dump(2) << "\n";
    std::printf("[   pins   ] wrote %zu runs to %s\n", runs.size(), test::SourcePath(kPinFile).c_str());
  } else {
    EXPECT_EQ(pins["runs"].size(), runs.size()) << "pins of scenarios or controllers that no longer exist";
  }
}

}  // namespace
}  // namespace helitrack
