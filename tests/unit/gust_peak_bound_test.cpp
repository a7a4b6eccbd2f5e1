// The lower bound on the peak position error after a gust (control/gust_peak_bound.hpp, docs/gust-bound.md):
// its analytic oracles (no lag and an instantaneous tilt: W^2 / (2 a_max); a pure delay tau adds W tau), its
// monotonicity in |W|, a brute-force search of every bang-bang history of a discretised chain that never beats it,
// and every shipped controller flown through a gust never beating it either.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "helitrack/control/gust_peak_bound.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kG = 9.81;
constexpr double kMass = 8.2;

// The ideal chain: a tilt limit reached at once (a vanishing inertia), the thrust that holds the height at that tilt,
// so the horizontal counter-acceleration is g tan(tilt) from the first instant and the vertical one zero.
GustBoundChain InstantTiltChain(double tilt_rad) {
  GustBoundChain c;
  c.mass_kg = kMass;
  c.gravity_mps2 = kG;
  c.thrust_min_n = c.thrust_max_n = kMass * kG / std::cos(tilt_rad);
  c.thrust_tilt_max_rad = tilt_rad;
  c.inertia_min_kgm2 = 1e-12;
  return c;
}

GustOnsetState GustOnly(const Vec3& gust) {
  GustOnsetState o;
  o.gust_ned_mps = gust;
  return o;
}

TEST(GustPeakBound, InstantTiltWithoutLagIsWSquaredOverTwiceTheAcceleration) {
  // a_max = g tan(0.3) = 3.04 m/s^2; W = 2 m/s north: 0.658 m, reached after W / a_max = 0.66 s.
  const double tilt = 0.3;
  const double a_max = kG * std::tan(tilt);
  for (const Vec3& gust : {Vec3(2.0, 0.0, 0.0), Vec3(0.0, -1.2, 0.0), Vec3(0.6, 0.8, 0.0)}) {
    const double w = gust.norm();
    const double exact = w * w / (2.0 * a_max);
    const GustPeakBound b = ComputeGustPeakBound(InstantTiltChain(tilt), GustOnly(gust));
    // A lower bound: never above the exact figure, within the right-endpoint sums' O(step) below it.
    EXPECT_LE(b.peak_m, exact + 1e-12) << gust.transpose();
    EXPECT_NEAR(b.peak_m, exact, 1e-3 * exact) << gust.transpose();
    EXPECT_NEAR(b.stop_time_s, w / a_max, 1e-3);
    EXPECT_GT(b.direction.dot(gust.normalized()), 0.999);  // the worst direction is the gust's
  }
}

TEST(GustPeakBound, APureDelayAddsWTimesTheDelay) {
  const double tilt = 0.3;
  const double a_max = kG * std::tan(tilt);
  for (double delay : {0.05, 0.2}) {
    GustBoundChain c = InstantTiltChain(tilt);
    c.delay_s = delay;
    const double w = 1.5;
    const double exact = w * w / (2.0 * a_max) + w * delay;
    const GustPeakBound b = ComputeGustPeakBound(c, GustOnly(Vec3(0.0, w, 0.0)));
    EXPECT_LE(b.peak_m, exact + 1e-12) << delay;
    EXPECT_NEAR(b.peak_m, exact, 1e-3 * exact) << delay;
  }
}

TEST(GustPeakBound, AnInitialErrorAndVelocityErrorEnterAsTheKinematicsSay) {
  // e0 along the gust adds e0; a velocity error along it acts as more gust: (W + dv0)^2 / (2 a_max).
  const double tilt = 0.3;
  const double a_max = kG * std::tan(tilt);
  GustOnsetState o = GustOnly(Vec3(1.0, 0.0, 0.0));
  o.position_error_ned_m = Vec3(0.1, 0.0, 0.0);
  o.velocity_error_ned_mps = Vec3(0.5, 0.0, 0.0);
  const double exact = 0.1 + 1.5 * 1.5 / (2.0 * a_max);
  EXPECT_NEAR(ComputeGustPeakBound(InstantTiltChain(tilt), o).peak_m, exact, 1e-3 * exact);
  // No gust and no error: nothing to bound.
  EXPECT_EQ(ComputeGustPeakBound(InstantTiltChain(tilt), GustOnly(Vec3::Zero())).peak_m, 0.0);
}

GustBoundChain XCellChain() {
  PlantOptions paper;  // eq (10), no actuator dynamics: the plant of config/paper_helix.yaml
  return GustBoundChainFor(HelicopterParameters{}, paper, 0.0, FeasibilityLimits{0.0, 201.105, 0.5});
}

TEST(GustPeakBound, GrowsWithTheGustInEveryDirection) {
  // Any direction, 3-D included: a larger gust of the same direction never has a smaller bound, and the bound of a
  // gust is at least the 1-D bound along its horizontal part and along its vertical part (the peak of the norm is at
  // least each component's).
  const GustBoundChain c = XCellChain();
  for (const Vec3& direction : {Vec3(1.0, 1.0, 0.5), Vec3(0.0, 0.0, -1.0), Vec3(-0.3, 0.9, 0.2), Vec3(1.0, 0.0, 0.0)}) {
    double previous = 0.0;
    for (double size : {0.25, 0.5, 1.0, 2.0, 4.0}) {
      const Vec3 gust = size * direction.normalized();
      const double b = ComputeGustPeakBound(c, GustOnly(gust)).peak_m;
      EXPECT_GE(b, previous) << direction.transpose() << " x " << size;
      EXPECT_GT(b, 0.0);
      previous = b;
      const Vec3 horizontal(gust.x(), gust.y(), 0.0);
      if (horizontal.norm() > 0.0) {
        EXPECT_GE(b, GustPeakBoundAlong(c, GustOnly(gust), horizontal).peak_m - 1e-12);
      }
      if (gust.z() != 0.0) {
        EXPECT_GE(b, GustPeakBoundAlong(c, GustOnly(gust), Vec3(0, 0, gust.z())).peak_m - 1e-12);
      }
    }
  }
}

// ---- brute force: every bang-bang history of a discretised chain --------------------------------------------------

struct ChainCase {
  double delay_s;
  double flapping_time_constant_s;
  double thrust_tilt_max_rad;  ///< a tilt limit the histories must respect (pi: none)
  double interval_s;           ///< between switches (fine enough that some histories brake within the limit)
};

// The chain of the bound along north, integrated with explicit Euler at `dt`: the command c(t - d) in {-C, +C}
// (C = sqrt(2) L, both rotor tilts on their limits, the vehicle yawed 45 deg so the diagonal points north), the
// flapping lag, the pitch acceleration K f / I, the tilt, the counter-acceleration (T/m) sin(tilt) at the fixed
// thrust T = m g. Returns the first maximum of the north error, or -1 when the history leaves the tilt limit before
// it.
double BangBangPeak(const GustBoundChain& c, const ChainCase& k, double gust_mps, unsigned pattern, int switches,
                    double interval_s, double dt) {
  const double reach = std::sqrt(2.0) * c.rotor_tilt_max_rad;
  double flap = 0.0, rate = 0.0, tilt = 0.0, dv = 0.0, error = 0.0, peak = 0.0;
  for (double t = 0.0; t < 5.0; t += dt) {
    const double acting = t - k.delay_s;
    double command = 0.0;
    if (acting >= 0.0) {
      const int slot = std::min(switches - 1, static_cast<int>(acting / interval_s));
      command = (pattern >> slot) & 1U ? reach : -reach;
    }
    flap = k.flapping_time_constant_s > 0.0 ? flap + dt * (command - flap) / k.flapping_time_constant_s : command;
    rate += dt * c.torque_per_rotor_tilt_nm_per_rad * flap / c.inertia_min_kgm2;
    tilt += dt * rate;
    if (std::abs(tilt) > k.thrust_tilt_max_rad) return -1.0;
    dv -= dt * kG * std::sin(tilt);
    const double error_rate = gust_mps + dv;
    error += dt * error_rate;
    peak = std::max(peak, error);
    // The first maximum: where the velocity error first cancels the gust, at or after the bound's stop time (its
    // counter-velocity is the largest), so it is at least the bound; the later flight cannot lower the peak.
    if (error_rate < 0.0) break;
  }
  return peak;
}

TEST(GustPeakBound, NoBangBangHistoryOfTheDiscretisedChainBeatsIt) {
  // Every history of 2^12 switching sequences on a grid of 0.02-0.03 s, for a chain with and without the flapping
  // lag, a delay and a tilt limit; the bound along north must stay below the best of them (to the Euler integration's
  // error, 2e-3 m at 5e-4 s) and, without a tilt limit (where the greedy history is a bang-bang one), be tight.
  const double gust = 1.0;
  const int switches = 12;
#ifdef HELITRACK_TEST_SANITIZED
  const double dt = 2e-3;
  const double tolerance = 8e-3;
#else
  const double dt = 5e-4;
  const double tolerance = 2e-3;
#endif
  for (const ChainCase& k : {ChainCase{0.0, 0.0, kPi, 0.03}, ChainCase{0.03, 0.1, kPi, 0.03},
                             ChainCase{0.0, 0.1, 0.5, 0.03}, ChainCase{0.02, 0.0, 0.5, 0.03},
                             ChainCase{0.02, 0.0, 0.8, 0.02}}) {
    GustBoundChain c;  // K, L and I of the X-Cell (GustBoundChainFor), kappa 0, the thrust fixed at m g
    const GustBoundChain xcell = XCellChain();
    c.torque_per_rotor_tilt_nm_per_rad = xcell.torque_per_rotor_tilt_nm_per_rad;
    c.inertia_min_kgm2 = xcell.inertia_min_kgm2;
    c.thrust_min_n = c.thrust_max_n = kMass * kG;
    c.delay_s = k.delay_s;
    c.flapping_time_constant_s = k.flapping_time_constant_s;
    c.thrust_tilt_max_rad = k.thrust_tilt_max_rad;
    const double bound = GustPeakBoundAlong(c, GustOnly(Vec3(gust, 0.0, 0.0)), Vec3::UnitX()).peak_m;
    double best = 1e9;
    int feasible = 0;
    for (unsigned pattern = 0; pattern < (1U << switches); ++pattern) {
      const double peak = BangBangPeak(c, k, gust, pattern, switches, k.interval_s, dt);
      if (peak < 0.0) continue;
      ++feasible;
      best = std::min(best, peak);
    }
    ASSERT_GT(feasible, 0) << k.delay_s << " " << k.flapping_time_constant_s << " " << k.thrust_tilt_max_rad;
    RecordProperty(fmt::format("case_{}_{}_{}", k.delay_s, k.flapping_time_constant_s, k.thrust_tilt_max_rad),
                   fmt::format("bound {:.4f} m, best bang-bang {:.4f} m", bound, best));
    EXPECT_GE(best, bound - tolerance)
        << k.delay_s << " " << k.flapping_time_constant_s << " " << k.thrust_tilt_max_rad;
    if (k.thrust_tilt_max_rad >= kPi) {
      EXPECT_LT(best, bound + tolerance + 0.01 * bound);
    }
  }
}

// ---- flights: no shipped controller beats it ----------------------------------------------------------------------

struct Flown {
  RunMetrics metrics;
  std::string label;
};

// A short flight of config/paper_helix.yaml's vehicle and plant with `controller_file`: on the hover or the helix
// (started on the reference, so the error at the onset is the controller's own), a gust at 2 s, 1.5 s after it.
Flown FlyGust(const std::string& controller_file, bool helix, const Vec3& gust) {
  const std::string trajectory =
      helix ? "trajectory: {type: helix, radius_m: 2.0, angular_rate_radps: 0.3333333333333333, climb_rate_mps: 1.0, "
              "center_ned_m: [0.0, 0.0, -1.0]}\n"
              "initial_state: {position_ned_m: [2.0, 0.0, -1.0], velocity_ned_mps: [0.0, 0.6666666666666666, -1.0]}\n"
            : "trajectory: {type: hover, point_ned_m: [0.0, 0.0, -1.0], yaw_rad: 0.0}\n"
              "initial_state: {position_ned_m: [0.0, 0.0, -1.0]}\n";
  const std::string text = fmt::format(
      "name: gust_bound\nduration_s: 3.5\nvehicle: {{file: vehicles/xcell60.yaml}}\n"
      "plant: {{fidelity: paper, step_s: 0.001}}\n{}"
      "wind: {{gust: {{enabled: true, velocity_ned_mps: [{}, {}, {}], onset_s: 2.0}}}}\n"
      "controller: {{file: controllers/{}}}\n",
      trajectory, gust.x(), gust.y(), gust.z(), controller_file);
  const io::Scenario sc = io::LoadScenarioFromText(text, test::SourcePath("config"), "gust_bound.yaml");
  const SimulationResult r = io::FlyScenario(sc, {});
  return {ComputeMetrics(sc.vehicle, sc.simulation, r, sc.controller.ReferenceLimits()),
          fmt::format("{} {} gust ({}, {}, {})", controller_file, helix ? "helix" : "hover", gust.x(), gust.y(),
                      gust.z())};
}

TEST(GustPeakBound, NoShippedControllerFliesBelowIt) {
  // Every config/controllers/*.yaml on the hover and the helix through the paper's gust and three times it. Measured
  // (release): peak / bound between 1.40 and 3.09 (docs/gust-bound.md has the 40 s flights' figures).
  std::vector<std::string> controllers = {"mpc_backstepping_paper.yaml", "mpc_backstepping_tuned.yaml",
                                          "mpc_backstepping_robust.yaml", "mpc_backstepping_constrained.yaml",
                                          "cascaded_pid.yaml"};
  std::vector<Vec3> gusts = {Vec3(1.0, 1.0, 0.5), Vec3(3.0, 3.0, 1.5)};
  std::vector<bool> trajectories = {false, true};
#ifdef HELITRACK_TEST_SANITIZED
  gusts = {Vec3(3.0, 3.0, 1.5)};  // ~5x slower: the larger gust on the helix alone
  trajectories = {true};
#endif
  for (const std::string& controller : controllers) {
    for (bool helix : trajectories) {
      for (const Vec3& gust : gusts) {
        const Flown f = FlyGust(controller, helix, gust);
        const RunMetrics& m = f.metrics;
        ASSERT_FALSE(m.failed) << f.label;
        ASSERT_TRUE(m.max_pos_error_after_gust_m && m.gust_peak_bound_m && m.gust_peak_ratio) << f.label;
        RecordProperty(f.label, fmt::format("peak {:.4f} m bound {:.4f} m ratio {:.3f}", *m.max_pos_error_after_gust_m,
                                            *m.gust_peak_bound_m, *m.gust_peak_ratio));
        EXPECT_GE(*m.max_pos_error_after_gust_m, *m.gust_peak_bound_m) << f.label;
        EXPECT_DOUBLE_EQ(*m.gust_peak_ratio, *m.max_pos_error_after_gust_m / *m.gust_peak_bound_m);
        // Not a vacuous bound: within a factor 5 of what the controllers fly.
        EXPECT_LT(*m.gust_peak_ratio, 5.0) << f.label;
        // summary.json carries both, and its reader reads them back.
        const RunMetrics back = io::MetricsFromJson(io::MetricsToJson(m));
        EXPECT_EQ(back.gust_peak_bound_m, m.gust_peak_bound_m);
        EXPECT_EQ(back.gust_peak_ratio, m.gust_peak_ratio);
      }
    }
  }
}

}  // namespace
}  // namespace helitrack
