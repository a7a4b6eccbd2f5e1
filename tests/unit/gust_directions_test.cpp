// Every shipped controller file (config/controllers/*.yaml) in hover through a 3 m/s horizontal gust from eight
// directions (every 45 deg; four in the sanitizer build), against bounds the physics of the kinematic gust gives
// (docs/conventions.md, erratum 7, and "Gust direction").
//
// The bound. At the onset the ground velocity jumps by the wind, s = 3 m/s, and the vehicle drifts until its
// air-relative velocity is -W. With the weight held, a thrust vector tilted at most theta_max (the controller's own
// tilt limit) accelerates it horizontally at most a = g tan(theta_max); so no controller drifts less than
// s^2 / (2 a) (an ideal one, at full tilt from the first instant), and a loop that needs a time lag before the
// tilt is built drifts s * lag more. A working controller, which does not fly bang-bang at the limit, stays below
//     peak <= k * s^2 / (2 g tan(theta_max)) + s * lag,
// and the same for every direction up to the difference of the roll and pitch axes (anisotropy: max / min peak over
// the directions). k = 1 and a lag per controller (kExpectations) were set from the measured peaks (printed:
// --gtest_filter='GustDirections.*') with 20-35 % margin on the lag, which puts each bound 8-10 % above the worst
// peak. Recovery: the error stays below 0.1 m (RunMetrics::recovery_time_s) within the stated time after the onset,
// about 20 % above the measured worst; the paper's controller (no integral action, its weights make it slow,
// docs/suite.md) does not within the 6 s, so its error at the end is bounded against its peak. Breakages tried: the sign of
// the y velocity error in the PID and of the y position error in the outer MPC flipped (that axis diverges: the
// peak, recovery and anisotropy checks fail), and the PID's integrator dropped (not caught, and it need not be: a
// kinematic gust asks no steady force, the recovery grows from 2.19 s to 2.52 s, within its 2.6 s).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/study/runner.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;

constexpr double kGustSpeedMps = 3.0, kOnsetS = 2.0, kDurationS = 8.0;

std::string HoverThroughGust(const std::string& controller_file, double azimuth_rad) {
  return "name: hover_gust\nduration_s: " + std::to_string(kDurationS) + "\nvehicle: {file: " +
         test::SourcePath("config/vehicles/xcell60.yaml") +
         "}\ninitial_state: {position_ned_m: [0, 0, -5]}\ntrajectory: {type: hover, point_ned_m: [0, 0, -5]}\n"
         "wind: {gust: {enabled: true, speed_mps: " + std::to_string(kGustSpeedMps) + ", azimuth_rad: " +
         std::to_string(azimuth_rad) + ", onset_s: " + std::to_string(kOnsetS) + "}}\ncontroller: {file: " +
         controller_file + "}\n";
}

// The controller's limit on the tilt of the thrust vector: the MPC's outer.tilt_max_rad or the PID's tilt_max_rad.
double TiltLimit(const nlohmann::json& controller) {
  if (controller.contains("outer")) return controller["outer"]["tilt_max_rad"].get<double>();
  return controller["tilt_max_rad"].get<double>();
}

struct Flown {
  double peak_m = 0.0;
  std::optional<double> recovery_s;
  double final_error_m = 0.0;
  bool failed = false;
};

Flown Fly(const std::string& file) {
  const io::Scenario sc = io::LoadScenario(file);
  const study::FlightOutcome outcome = study::FlyFlight(study::Flight{sc, sc.design_vehicle}, 0, true);
  Flown f;
  f.failed = outcome.record.metrics.failed;
  f.peak_m = outcome.record.metrics.max_pos_error_after_gust_m.value_or(0.0);
  f.recovery_s = outcome.record.metrics.recovery_time_s;
  const SimulationSample& last = outcome.result->samples.back();
  f.final_error_m = (last.state.position_ned_m - last.reference.position_ned_m).norm();
  return f;
}

// Per controller file: the lag of the bound and the recovery bound, from the measured figures (8 directions, 3 m/s:
// worst effective lag (peak - ideal) / s, worst recovery) with 20-35 % margin on the lag. A file not listed (a new one)
// gets the default row; the paper's controller (no integral action, slow on purpose: the paper's weights) does not
// recover to 0.1 m within 6 s, so its recovery is bounded by the error at the end against its peak.
struct Expectation {
  const char* controller;
  double lag_s;       ///< the bound's lag [s]
  double recovery_s;  ///< RunMetrics::recovery_time_s at most [s]; 0: the end error below end_fraction * peak
  double end_fraction;
};
constexpr Expectation kExpectations[] = {
    {"cascaded_pid", 0.12, 2.6, 0.0},                  // measured: lag 0.089 s, recovery 2.19 s
    {"mpc_backstepping_constrained", 0.26, 6.0, 0.0},  // 0.213 s, 5.39 s
    {"mpc_backstepping_paper", 0.26, 0.0, 0.6},        // 0.217 s, never; end / peak 0.50
    {"mpc_backstepping_robust", 0.15, 3.3, 0.0},       // 0.113 s, 2.72 s
    {"mpc_backstepping_tuned", 0.19, 3.2, 0.0},        // 0.153 s, 2.68 s
    {"", 0.26, 6.0, 0.0},                              // any other file: the widest
};
constexpr double kMaxAnisotropy = 1.35;  // measured: at most 1.24 (the tuned MPC: pitch and roll axes differ)

const Expectation& ExpectationOf(const std::string& name) {
  for (const Expectation& e : kExpectations)
    if (name == e.controller || e.controller[0] == '\0') return e;
  return kExpectations[0];
}

TEST(GustDirections, EveryControllerHoldsAHoverThroughAGustFromEverySide) {
#if defined(HELITRACK_TEST_SANITIZED)
  const int directions = 4;  // every 90 deg: both signs of both horizontal axes
#else
  const int directions = 8;
#endif
  const test::ScratchDir dir("gust_directions");
  std::vector<fs::path> controllers;
  for (const auto& entry : fs::directory_iterator(test::SourcePath("config/controllers")))
    if (entry.path().extension() == ".yaml") controllers.push_back(entry.path());
  std::sort(controllers.begin(), controllers.end());
  ASSERT_GE(controllers.size(), 5u);
  for (const fs::path& controller : controllers) {
    const std::string name = controller.stem().string();
    const Expectation& expected = ExpectationOf(name);
    double low = 1e9, high = 0.0;
    for (int i = 0; i < directions; ++i) {
      const double azimuth = 2.0 * kPi * i / directions;
      const std::string file =
          dir.Write(name + std::to_string(i) + ".yaml", HoverThroughGust(controller.string(), azimuth));
      const io::Scenario sc = io::LoadScenario(file);
      const double theta = TiltLimit(sc.resolved["controller"]);
      const double ideal = kGustSpeedMps * kGustSpeedMps / (2.0 * sc.vehicle.gravity_mps2 * std::tan(theta));
      const double bound = ideal + kGustSpeedMps * expected.lag_s;
      const Flown f = Fly(file);
      const std::string what = name + " gust toward " + std::to_string(azimuth * 180.0 / kPi) + " deg";
      std::printf("%-30s az %5.1f deg: peak %.4f m (ideal %.4f, bound %.4f), recovery %s s, end error %.4f m\n",
                  name.c_str(), azimuth * 180.0 / kPi, f.peak_m, ideal, bound,
                  f.recovery_s ? std::to_string(*f.recovery_s).c_str() : "never", f.final_error_m);
      ASSERT_FALSE(f.failed) << what;
      EXPECT_GE(f.peak_m, ideal) << what << ": below what full tilt from the first instant allows";
      EXPECT_LE(f.peak_m, bound) << what;
      if (expected.recovery_s > 0.0) {
        EXPECT_TRUE(f.recovery_s.has_value() && *f.recovery_s <= expected.recovery_s)
            << what << ": recovery " << (f.recovery_s ? std::to_string(*f.recovery_s) : "never");
      } else {
        EXPECT_LE(f.final_error_m, expected.end_fraction * f.peak_m) << what;
      }
      low = std::min(low, f.peak_m);
      high = std::max(high, f.peak_m);
    }
    std::printf("%-30s anisotropy (max / min peak) %.3f\n", name.c_str(), high / low);
    EXPECT_LE(high / low, kMaxAnisotropy) << name;
  }
}

}  // namespace
}  // namespace helitrack
