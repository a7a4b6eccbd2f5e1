// Yaw through any heading on a moving reference, and the yaw limits of the reference feasibility check.
//
// 1. Every shipped controller file flies the paper helix (1.05 m/s along it, climbing 1 m/s) with a fixed yaw
//    reference every 15 degrees round the circle, starting 165 degrees away from it, through the gust (onset 1 s):
//    the tilt stays below the controller's limit (with a stated overshoot), the saturated fraction small, the error
//    from 3 s on bounded (per file, below). The cascaded PID used to fall into a pitch limit cycle of +-1.1 rad here (its rate
//    feed-forward driving the rate past its limit, cascaded_pid.cpp).
// 2. The feasibility check refuses a yaw rate (and a yaw acceleration) just above the controller's limit and accepts
//    one just below.
// 3. A climbing zigzag of waypoints with the nose along the velocity: at the corner where the minimum-snap route
//    reverses with an overshoot, the heading turns the short way, within YawSettings::max_rate_radps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/control/trajectories/pirouette.hpp"
#include "helitrack/control/trajectories/waypoints.hpp"
#include "helitrack/control/trajectories/yaw.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "helitrack/study/feasibility.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kDegree = kPi / 180.0;
constexpr double kFlightS = 4.0;
constexpr double kSettledS = 3.0;
constexpr double kInitialOffsetRad = 165.0 * kDegree;
#ifdef HELITRACK_TEST_SANITIZED
constexpr int kHeadingStepDeg = 90;  // 4 headings: the sanitizer build runs the plant ~5x slower
#else
constexpr int kHeadingStepDeg = 15;  // 24 headings
#endif

struct HeadingFlight {
  double peak_tilt_rad = 0.0;
  double saturated_fraction = 0.0;
  double max_error_settled_m = 0.0;
  double final_yaw_error_rad = 0.0;
  bool failed = true;
};

io::Scenario HelixWithFixedYaw(const std::string& controller, double yaw_rad) {
  return io::LoadScenario(
      test::SourcePath("config/paper_helix.yaml"),
      {{"duration_s=" + std::to_string(kFlightS), "wind.gust.onset_s=1.0",
        "trajectory.yaw={mode: fixed, yaw_rad: " + std::to_string(yaw_rad) + "}",
        "initial_state.euler_rad=[0, 0, " + std::to_string(yaw_rad + kInitialOffsetRad) + "]"},
       test::SourcePath("config/controllers/" + controller + ".yaml")});
}

HeadingFlight Fly(const io::Scenario& sc) {
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult r = Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
  HeadingFlight f;
  f.failed = r.failed;
  f.saturated_fraction = ComputeMetrics(sc.vehicle, sc.simulation, r).saturated_fraction;
  for (const SimulationSample& s : r.samples) {
    const Vec3& e = s.state.euler_rad;
    f.peak_tilt_rad = std::max(f.peak_tilt_rad, std::acos(std::cos(e.x()) * std::cos(e.y())));
    if (s.time_s >= kSettledS)
      f.max_error_settled_m =
          std::max(f.max_error_settled_m, (s.state.position_ned_m - s.reference.position_ned_m).norm());
  }
  if (!r.samples.empty())
    f.final_yaw_error_rad = WrapAngle(r.samples.back().state.euler_rad.z() - r.samples.back().reference.yaw_rad);
  return f;
}

// Bounds per file: the measured worst heading (the test prints it) rounded up. Tilt: the vehicle's own tilt may pass
// the commanded limit by the overshoot stated (the attitude loop follows the thrust vector with an overshoot); the
// saturated fraction includes the first second, the 165-degree turn; the error from 3 s on (2 s after the gust's
// onset): the paper's controller keeps its steady offset (docs/paper-reproduction.md). A new file is held to the
// loosest until its own are measured.
struct Bounds {
  double tilt_overshoot_rad, saturated_fraction, settled_error_m;
};
const std::map<std::string, Bounds> kMeasured = {
    // measured 0.652 rad (limit 0.5), 0.155, 0.152 m; before the fix of the rate feed-forward 1.15 rad, 0.73 and
    // 0.43 m, pitch oscillating +-1.1 rad for the whole flight (docs/comparison.md)
    {"cascaded_pid", {0.2, 0.2, 0.2}},
    {"mpc_backstepping_constrained", {0.05, 0.12, 0.3}},  // measured 0.456 rad (0.5), 0.094, 0.225 m
    {"mpc_backstepping_paper", {0.05, 0.12, 0.95}},       // measured 0.431 rad (0.5), 0.094, 0.840 m
    {"mpc_backstepping_tuned", {0.15, 0.4, 0.2}},         // measured 0.621 rad (0.5), 0.356, 0.122 m
    {"mpc_backstepping_robust", {0.1, 0.4, 0.2}},         // measured 0.473 rad (0.4), 0.335, 0.114 m
};
constexpr Bounds kLoosest = {0.15, 0.4, 0.95};

class YawOnMovingReference : public ::testing::TestWithParam<std::string> {};

TEST_P(YawOnMovingReference, HoldsTheHelixWithAFixedYawAtEveryHeadingFrom165DegreesAway) {
  double worst_tilt = 0.0, worst_saturated = 0.0, worst_error = 0.0;
  double tilt_limit = 0.0;
  const auto found = kMeasured.find(GetParam());
  const Bounds bounds = found == kMeasured.end() ? kLoosest : found->second;
  for (int deg = -180; deg < 180; deg += kHeadingStepDeg) {
    const io::Scenario sc = HelixWithFixedYaw(GetParam(), deg * kDegree);
    tilt_limit = sc.controller.ReferenceLimits().tilt_max_rad;
    const HeadingFlight f = Fly(sc);
    const std::string what = GetParam() + " at " + std::to_string(deg) + " deg";
    ASSERT_FALSE(f.failed) << what;
    EXPECT_LT(f.peak_tilt_rad, tilt_limit + bounds.tilt_overshoot_rad) << what;
    EXPECT_LT(f.saturated_fraction, bounds.saturated_fraction) << what;
    EXPECT_LT(f.max_error_settled_m, bounds.settled_error_m) << what;
    EXPECT_LT(std::abs(f.final_yaw_error_rad), 0.05) << what;
    worst_tilt = std::max(worst_tilt, f.peak_tilt_rad);
    worst_saturated = std::max(worst_saturated, f.saturated_fraction);
    worst_error = std::max(worst_error, f.max_error_settled_m);
  }
  std::printf("[ measured ] %s: worst heading: peak tilt %.3f rad (limit %.3f), saturated %.3f, error from %.0f s "
              "%.3f m\n",
              GetParam().c_str(), worst_tilt, tilt_limit, worst_saturated, kSettledS, worst_error);
}

INSTANTIATE_TEST_SUITE_P(EveryControllerFile, YawOnMovingReference,
                         ::testing::ValuesIn(test::YamlStemsIn("config/controllers")),
                         [](const auto& info) { return info.param; });

// A pirouette (constant yaw rate) is refused just above the limit and accepted just below; a yaw schedule (quintic,
// peak acceleration 5.77 D / T^2) the same against the tail rotor's yaw-acceleration limit.
TEST(YawFeasibility, RefusesAYawRateOrAccelerationJustAboveTheLimitAndAcceptsOneJustBelow) {
  const HelicopterParameters vehicle;
  FeasibilityLimits limits;
  limits.yaw_rate_max_radps = 2.0;
  limits.thrust_tail_max_n = vehicle.thrust_tail_max_n;
  PirouetteSettings p;
  p.start_ned_m = Vec3(0.0, 0.0, -1.0);
  for (const double factor : {0.99, 1.01}) {
    p.yaw_rate_radps = -factor * limits.yaw_rate_max_radps;
    const FeasibilityReport r = CheckFeasibility(PirouetteTrajectory(p), vehicle, limits, 0.0, 5.0);
    EXPECT_EQ(r.feasible, factor < 1.0) << factor;
    EXPECT_NEAR(r.peak_yaw_rate_radps, factor * 2.0, 1e-9);
    if (!r.feasible) {
      EXPECT_EQ(r.violated_limit, "yaw_rate_max_radps");
      EXPECT_DOUBLE_EQ(r.limit_value, 2.0);
    }
  }
  // X-Cell 60: 0.5 * 0.91 m * (27 - 4.2224) N / 0.28 kg m^2.
  const double acceleration_limit = ReferenceYawAccelerationLimit(vehicle, vehicle.thrust_tail_max_n);
  EXPECT_NEAR(acceleration_limit, 0.5 * 0.91 * (27.0 - 4.2224) / 0.28, 1e-3);
  // A quintic yaw blend of D over T peaks at 10 sqrt(3) / 3 D / T^2 in acceleration (at u = 1/2 -+ sqrt(3)/6).
  const double duration = 0.5, peak_per_turn = 10.0 * std::sqrt(3.0) / 3.0 / (duration * duration);
  limits.yaw_rate_max_radps = 100.0;
  for (const double factor : {0.99, 1.01}) {
    YawSettings y;
    y.mode = YawMode::kSchedule;
    y.schedule_times_s = {1.0, 1.0 + duration};
    y.schedule_yaws_rad = {0.0, factor * acceleration_limit / peak_per_turn};
    const YawedTrajectory turn(std::make_unique<HoverTrajectory>(p.start_ned_m, 0.0), y);
    const FeasibilityReport r = CheckFeasibility(turn, vehicle, limits, 0.0, 3.0, 1e-3);
    EXPECT_EQ(r.feasible, factor < 1.0) << factor << ": peak " << r.peak_yaw_acceleration_radps2;
    EXPECT_NEAR(r.peak_yaw_acceleration_radps2, factor * acceleration_limit, 2e-3 * acceleration_limit);
    if (!r.feasible) {
      EXPECT_EQ(r.violated_limit, "yaw_acceleration_max_radps2");
    }
  }
}

// The run refuses it with exit 2's message: the time, the value and the controller's key. A quintic yaw schedule of
// 4 rad in 1 s peaks at 1.875 * 4 = 7.5 rad/s; first above the PID's 2 rad/s on the 10 ms grid at 1.16 s (2.168 rad/s).
TEST(YawFeasibility, TheScenarioCheckNamesTheTimeAndTheControllersKey) {
  const io::Scenario sc =
      io::LoadScenario(test::SourcePath("config/paper_helix.yaml"),
                       {{"trajectory.yaw={mode: schedule, times_s: [1, 2], yaws_rad: [0, 4]}"},
                        test::SourcePath("config/controllers/cascaded_pid.yaml")});
  try {
    study::CheckScenarioFeasibility(sc, false);
    ADD_FAILURE() << "a 7.5 rad/s yaw turn was accepted against the PID's 2 rad/s";
  } catch (const io::ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("infeasible at t = 1.16 s: the yaw rate it needs [rad/s] (2.168)"), std::string::npos)
        << message;
    EXPECT_NE(message.find("breaks controller.rate_max_radps[2] = 2 (--allow-infeasible"), std::string::npos)
        << message;
  }
  const FeasibilityReport flown = study::CheckScenarioFeasibility(sc, true);
  EXPECT_FALSE(flown.feasible);
  EXPECT_NEAR(flown.peak_yaw_rate_radps, 7.5, 1e-6);
}

// The climbing zigzag of docs/trajectories.md: the second corner (0, 2) reverses the route from heading pi to the
// third leg's atan2(1, 4) = 0.245 rad, and the minimum-snap spline overshoots it laterally (v_y < 0 before the turn),
// so the raw velocity heading turns +pi + 0.245 (the long way, through a 10 ms hold and a 3 rad jump where the
// speed passes zero). The heading must turn the short way, -2.90 rad, no faster than max_rate_radps, and stay
// continuous.
WaypointSettings ClimbingZigzag() {
  WaypointSettings w;
  w.waypoints_ned_m = {Vec3(0, 0, -2), Vec3(4, 1, -3), Vec3(0, 2, -4), Vec3(4, 3, -5), Vec3(0, 4, -6)};
  w.cruise_speed_mps = 2.0;
  w.acceleration_mps2 = 1.0;
  return w;
}

TEST(YawAlongVelocity, TurnsTheShortWayAtABoundedRateThroughAnOvershootingCorner) {
  YawSettings y;
  y.mode = YawMode::kAlongVelocity;
  y.unwrap_horizon_s = 30.0;
  const YawedTrajectory route(std::make_unique<WaypointTrajectory>(ClimbingZigzag()), y);
  const double dt = 0.005;
  double peak_rate = 0.0, peak_step_rate = 0.0, previous = route.Sample(0.0).yaw_rad;
  double lowest = previous, highest = previous, travel = 0.0;
  for (double t = dt; t <= 25.0; t += dt) {
    const ReferenceSample r = route.Sample(t);
    peak_rate = std::max(peak_rate, std::abs(r.yaw_rate_radps));
    peak_step_rate = std::max(peak_step_rate, std::abs(r.yaw_rad - previous) / dt);
    travel += std::abs(r.yaw_rad - previous);
    previous = r.yaw_rad;
    lowest = std::min(lowest, r.yaw_rad);
    highest = std::max(highest, r.yaw_rad);
  }
  // The legs run at atan2(1, 4) = 0.245 and atan2(1, -4) = 2.897 rad; turning the short way at each corner
  // (+2.65, -2.65, +2.65) the heading stays between them (the curved legs: within 0.25 rad) and ends on the last
  // leg's; the long way at (0, 2) ends a turn further on (the raw heading's 9.23 rad = 2.95 + 2 pi).
  const double leg_a = std::atan2(1.0, 4.0), leg_b = std::atan2(1.0, -4.0);
  EXPECT_GT(lowest, leg_a - 0.25);
  EXPECT_LT(highest, leg_b + 0.25);
  EXPECT_NEAR(previous, leg_b, 0.2) << "ends " << previous << " rad";
  EXPECT_LE(peak_rate, y.max_rate_radps + 1e-9);
  EXPECT_LE(peak_step_rate, y.max_rate_radps + 0.01);
  const double turn = previous - route.Sample(0.0).yaw_rad;
  std::printf("[ measured ] zigzag: heading from %.3f to %.3f rad (net %.3f), within [%.3f, %.3f], travel %.3f rad, "
              "peak yaw rate %.3f rad/s (limit %.2f), %.3f from the 5 ms steps\n",
              route.Sample(0.0).yaw_rad, previous, turn, lowest, highest, travel, peak_rate, y.max_rate_radps,
              peak_step_rate);
}

}  // namespace
}  // namespace helitrack
