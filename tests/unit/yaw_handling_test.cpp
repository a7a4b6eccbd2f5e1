// Every shipped controller file (every config/controllers/*.yaml: a new file is flown without a line here) holds
// position while the yaw reference steps by 90, 179 and 181 degrees (both directions, from a heading next to +-pi so
// that the steps cross it) or sweeps continuously at 1 rad/s, on both force models (eq 10 and eq 9), with every
// input inside its limits. Flights of 6 s (steps) and 8 s (pirouette).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "helitrack/control/trajectories/pirouette.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kDegree = kPi / 180.0;
constexpr double kInitialYawRad = 170.0 * kDegree;  // a step of +-(>= 10 deg) from here crosses +-pi
constexpr double kStepTimeS = 1.0;
constexpr double kYawOvershootRad = 0.15;  // overshoot allowed beyond the short-way step
const Vec3 kHoverPoint(0.0, 0.0, -1.0);

// Hover at a point; the yaw reference jumps at kStepTimeS (a true step: the worst case for the yaw loop).
class YawStep final : public Trajectory {
 public:
  YawStep(double from_rad, double to_rad) : from_(from_rad), to_(to_rad) {}
  ReferenceSample Sample(double t) const noexcept override {
    ReferenceSample r;
    r.position_ned_m = kHoverPoint;
    r.yaw_rad = t < kStepTimeS ? from_ : to_;
    return r;
  }

 private:
  double from_, to_;
};

struct Flight {
  std::vector<Vec3> positions_ned_m;
  double max_position_error_m = 0.0;
  double final_yaw_error_rad = 0.0;
  double max_error_after_start_m = 0.0;  // from 2 s on
  double max_yaw_excursion_rad = 0.0;     // max |psi(t) - psi(0)|: which way round it turned
  bool inputs_within_limits = false;
  bool failed = true;
};

io::Scenario HoverScenario(const std::string& controller, const std::string& fidelity, double duration_s) {
  return io::LoadScenario(test::SourcePath("config/paper_helix.yaml"),
                          {{"plant.fidelity=" + fidelity, "wind.gust.enabled=false",
                            "duration_s=" + std::to_string(duration_s), "initial_state.position_ned_m=[0, 0, -1]",
                            "initial_state.euler_rad=[0, 0, " + std::to_string(kInitialYawRad) + "]"},
                           test::SourcePath("config/controllers/" + controller)});
}

Flight Fly(const io::Scenario& sc, const Trajectory& reference) {
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult r = Simulate(sc.vehicle, sc.simulation, reference, *controller);
  Flight f;
  f.failed = r.failed;
  const RunMetrics m = ComputeMetrics(sc.vehicle, sc.simulation, r);
  f.inputs_within_limits = m.inputs_within_limits;
  f.max_position_error_m = m.max_pos_error_m;
  for (const SimulationSample& sample : r.samples) {
    f.positions_ned_m.push_back(sample.state.position_ned_m);
    f.max_yaw_excursion_rad = std::max(f.max_yaw_excursion_rad,
                                       std::abs(sample.state.euler_rad.z() - r.samples.front().state.euler_rad.z()));
    if (sample.time_s >= 2.0)
      f.max_error_after_start_m = std::max(
          f.max_error_after_start_m, (sample.state.position_ned_m - sample.reference.position_ned_m).norm());
  }
  if (!r.samples.empty())
    f.final_yaw_error_rad = WrapAngle(r.samples.back().state.euler_rad.z() - r.samples.back().reference.yaw_rad);
  return f;
}

// How far the yaw manoeuvre moves the vehicle: max_t |P(t) - P_hold(t)| against the same flight with a constant
// yaw reference (the full plant starts untrimmed, and the paper's controller keeps an offset there, so the absolute
// error would measure those, not the yaw handling).
double MaxDeviation(const Flight& a, const Flight& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.positions_ned_m.size(), b.positions_ned_m.size()); ++k)
    worst = std::max(worst, (a.positions_ned_m[k] - b.positions_ned_m[k]).norm());
  return worst;
}

// Bounds: measured (printed by the tests) and rounded up. On force model (10) yaw does not enter the translational
// dynamics at all, so a yaw step moves no controller (bound 1e-3 m); on eq (9) the tail-rotor side force turns with
// the nose, and a controller without integral action (the paper's) carries its steady offset round with it.
struct Bounds {
  double step_full_m;        // max deviation caused by a yaw step, full plant
  double pirouette_m;        // max position error in the pirouette (after the 2 s start transient)
  double pirouette_yaw_rad;  // |yaw error| at the end of the pirouette (a ramp: a lag without feed-forward)
};

// What every controller file must fly within: the paper's controller's figures, the loosest of the shipped files. A
// new file is held to these until its own are measured and stated below.
constexpr Bounds kEveryController = {1.0, 0.35, 0.25};

// The shipped files' own figures (measured; the test prints them).
const std::map<std::string, Bounds> kMeasured = {
    // measured: 0.876 m; 0.083 (paper) / 0.275 (full) m; 0.200 rad (the ramp lag of the backstepping without the
    // eta_d_dot feed-forward, docs/inner-loop.md). The deviation is twice its steady offset (0.46 m) turned round.
    {"mpc_backstepping_paper", {1.0, 0.35, 0.25}},
    // measured: 0.139 m; 0.017 / 0.085 m; 0.0000 rad
    {"mpc_backstepping_tuned", {0.18, 0.11, 0.01}},
    // measured: 0.212 m; 0.031 / 0.151 m; 0.0005 rad
    {"cascaded_pid", {0.26, 0.19, 0.01}},
    // the paper's with the input constraints in the MPC: measured 0.470 m; 0.049 / 0.189 m; 0.200 rad (the paper's
    // inner loop: the same ramp lag)
    {"mpc_backstepping_constrained", {0.55, 0.23, 0.25}},
    // measured: 0.137 m; 0.018 / 0.078 m; 0.0000 rad
    {"mpc_backstepping_robust", {0.18, 0.11, 0.01}},
};

Bounds BoundsOf(const std::string& name) {
  const auto found = kMeasured.find(name);
  return found == kMeasured.end() ? kEveryController : found->second;
}

class YawHandling : public ::testing::TestWithParam<std::string> {};

TEST_P(YawHandling, HoldsPositionThroughYawStepsAcrossPi) {
  const std::string file = GetParam() + ".yaml";
  const Bounds bounds = BoundsOf(GetParam());
  for (const char* fidelity : {"paper", "full"}) {
    const io::Scenario sc = HoverScenario(file, fidelity, 6.0);
    const Flight hold = Fly(sc, YawStep(kInitialYawRad, kInitialYawRad));
    ASSERT_FALSE(hold.failed) << file << " " << fidelity << " hold";
    const double bound = std::string(fidelity) == "paper" ? 1e-3 : bounds.step_full_m;
    double worst = 0.0;
    for (const double step_deg : {90.0, -90.0, 179.0, -179.0, 181.0, -181.0}) {
      // The target as a user writes it, in (-pi, pi]: 170 + 181 = -9 degrees. The controller must turn the short
      // way (-179 degrees), never the 181 or 270 degrees an unwrapped yaw error asks for.
      const YawStep step(kInitialYawRad, WrapAngle(kInitialYawRad + step_deg * kDegree));
      const Flight f = Fly(sc, step);
      ASSERT_FALSE(f.failed) << file << " " << fidelity << " step " << step_deg;
      EXPECT_TRUE(f.inputs_within_limits) << file << " " << fidelity << " step " << step_deg;
      const double deviation = MaxDeviation(f, hold);
      EXPECT_LT(deviation, bound) << file << " " << fidelity << " step " << step_deg;
      EXPECT_LT(std::abs(f.final_yaw_error_rad), 0.02) << file << " " << fidelity << " step " << step_deg;
      EXPECT_LT(f.max_yaw_excursion_rad, std::abs(WrapAngle(step_deg * kDegree)) + kYawOvershootRad)
          << file << " " << fidelity << " step " << step_deg << ": turned the long way";
      worst = std::max(worst, deviation);
    }
    std::printf("[ measured ] %s %s: yaw steps move the vehicle by at most %.4f m (bound %.4g m; hold flight: max "
                "error %.4f m)\n",
                file.c_str(), fidelity, worst, bound, hold.max_position_error_m);
  }
}

TEST_P(YawHandling, FliesAPirouetteAtOneRadianPerSecond) {
  const std::string file = GetParam() + ".yaml";
  const Bounds bounds = BoundsOf(GetParam());
  for (const char* fidelity : {"paper", "full"}) {
    const io::Scenario sc = HoverScenario(file, fidelity, 8.0);
    double worst = 0.0, worst_yaw = 0.0;
    for (const double rate : {1.0, -1.0}) {
      PirouetteSettings p;
      p.start_ned_m = kHoverPoint;
      p.velocity_ned_mps = Vec3(0.5, 0.0, 0.0);
      p.initial_yaw_rad = kInitialYawRad;
      p.yaw_rate_radps = rate;
      const Flight f = Fly(sc, PirouetteTrajectory(p));
      ASSERT_FALSE(f.failed) << file << " " << fidelity << " rate " << rate;
      EXPECT_TRUE(f.inputs_within_limits) << file << " " << fidelity << " rate " << rate;
      EXPECT_LT(f.max_error_after_start_m, bounds.pirouette_m) << file << " " << fidelity << " rate " << rate;
      EXPECT_LT(std::abs(f.final_yaw_error_rad), bounds.pirouette_yaw_rad) << file << " " << fidelity << " rate " << rate;
      worst = std::max(worst, f.max_error_after_start_m);
      worst_yaw = std::max(worst_yaw, std::abs(f.final_yaw_error_rad));
    }
    std::printf("[ measured ] %s %s: pirouette max position error after 2 s %.4f m (bound %.4g m), final yaw error "
                "%.4f rad (bound %.4g rad)\n",
                file.c_str(), fidelity, worst, bounds.pirouette_m, worst_yaw, bounds.pirouette_yaw_rad);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryControllerFile, YawHandling,
                         ::testing::ValuesIn(test::YamlStemsIn("config/controllers")),
                         [](const auto& info) { return info.param; });

// The folder is the list: the files the issue names are among those flown.
TEST(YawHandlingFiles, EveryShippedControllerIsFlown) {
  const std::vector<std::string> files = test::YamlStemsIn("config/controllers");
  EXPECT_GE(files.size(), 5u);
  for (const auto& [name, bounds] : kMeasured)
    EXPECT_NE(std::find(files.begin(), files.end(), name), files.end()) << name << " has figures but no file";
}

}  // namespace
}  // namespace helitrack
