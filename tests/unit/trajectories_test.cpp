// The trajectory library: analytic derivatives against finite differences, the minimum-snap route against an
// independent dense KKT oracle, yaw continuity across +-pi, the sampled-path spline against the curve it samples,
// and the feasibility check against the closed-form tilt of a circle.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/control/trajectories/lemniscate.hpp"
#include "helitrack/control/trajectories/orbit.hpp"
#include "helitrack/control/trajectories/pirouette.hpp"
#include "helitrack/control/trajectories/sampled_path.hpp"
#include "helitrack/control/trajectories/waypoints.hpp"
#include "helitrack/control/trajectories/yaw.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

// Central differences with h = eps^(1/3) t_scale: truncation h^2 |f'''| / 6 plus rounding eps |f| / h, both below
// 1e-9 for the magnitudes here (|f| <= 20, |f'''| <= 10); a wrong derivative is off by O(1).
constexpr double kFiniteDifferenceTolerance = 1e-6;

void ExpectDerivativesMatchFiniteDifferences(const Trajectory& trajectory, const std::vector<double>& times,
                                             const char* name) {
  const double h = test::FiniteDifferenceStep(1.0);
  for (const double t : times) {
    const ReferenceSample r = trajectory.Sample(t), plus = trajectory.Sample(t + h), minus = trajectory.Sample(t - h);
    const auto check = [&](const Vec3& analytic, const Vec3& up, const Vec3& down, const char* what) {
      const Vec3 numeric = (up - down) / (2.0 * h);
      EXPECT_LT((analytic - numeric).norm(), kFiniteDifferenceTolerance * (1.0 + analytic.norm()))
          << name << " " << what << " at t = " << t << ": analytic " << analytic.transpose() << ", numeric "
          << numeric.transpose();
    };
    check(r.velocity_ned_mps, plus.position_ned_m, minus.position_ned_m, "velocity");
    check(r.acceleration_ned_mps2, plus.velocity_ned_mps, minus.velocity_ned_mps, "acceleration");
    check(r.jerk_ned_mps3, plus.acceleration_ned_mps2, minus.acceleration_ned_mps2, "jerk");
    const double yaw_rate = (plus.yaw_rad - minus.yaw_rad) / (2.0 * h);
    EXPECT_NEAR(r.yaw_rate_radps, yaw_rate, kFiniteDifferenceTolerance * (1.0 + std::abs(yaw_rate)))
        << name << " yaw rate at t = " << t;
  }
}

std::vector<double> Times(double t0, double t1, int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(t0 + (t1 - t0) * (i + 0.5) / n);
  return t;
}

WaypointSettings SquareRoute() {
  WaypointSettings s;
  s.waypoints_ned_m = {Vec3(0, 0, -2), Vec3(6, 0, -2), Vec3(6, 6, -3), Vec3(0, 6, -3), Vec3(0, 0, -2)};
  s.cruise_speed_mps = 2.0;
  s.acceleration_mps2 = 1.0;
  return s;
}

TEST(Trajectories, AnalyticDerivativesMatchFiniteDifferences) {
  LemniscateSettings eight;
  eight.size_m = 4.0;
  eight.period_s = 12.0;
  eight.heading_rad = 0.7;
  eight.phase_rad = 0.3;
  ExpectDerivativesMatchFiniteDifferences(LemniscateTrajectory(eight), Times(0.0, 24.0, 37), "lemniscate");
  OrbitSettings orbit;
  orbit.angular_rate_radps = -0.4;
  orbit.phase_rad = 2.0;
  ExpectDerivativesMatchFiniteDifferences(OrbitTrajectory(orbit), Times(0.0, 40.0, 37), "orbit");
  ExpectDerivativesMatchFiniteDifferences(PirouetteTrajectory(PirouetteSettings{}), Times(0.0, 20.0, 11), "pirouette");
  const WaypointTrajectory route(SquareRoute());
  ExpectDerivativesMatchFiniteDifferences(route, Times(0.0, route.end_time_s(), 101), "waypoints");

  PathSamples samples;
  for (int i = 0; i <= 40; ++i) {
    const double t = 0.5 * i;
    samples.times_s.push_back(t);
    samples.positions_ned_m.push_back(Vec3(std::sin(0.3 * t), t * 0.1, -2.0 + std::cos(0.2 * t)));
    samples.yaws_rad.push_back(std::remainder(0.4 * t, 2.0 * kPi));  // wrapped in the file
  }
  ExpectDerivativesMatchFiniteDifferences(SampledPathTrajectory(samples), Times(0.0, 20.0, 77), "sampled path");

  YawSettings along;
  along.mode = YawMode::kAlongVelocity;
  along.unwrap_horizon_s = 30.0;
  ExpectDerivativesMatchFiniteDifferences(YawedTrajectory(std::make_unique<LemniscateTrajectory>(eight), along),
                                          Times(0.0, 24.0, 37), "lemniscate along velocity");
  YawSettings towards;
  towards.mode = YawMode::kTowardsPoint;
  towards.point_ned_m = Vec3(1.0, -2.0, 0.0);
  towards.unwrap_horizon_s = 30.0;
  ExpectDerivativesMatchFiniteDifferences(YawedTrajectory(std::make_unique<LemniscateTrajectory>(eight), towards),
                                          Times(0.0, 24.0, 37), "lemniscate towards a point");
  YawSettings schedule;
  schedule.mode = YawMode::kSchedule;
  schedule.schedule_times_s = {1.0, 4.0, 9.0};
  schedule.schedule_yaws_rad = {0.0, 3.5, -1.0};
  ExpectDerivativesMatchFiniteDifferences(YawedTrajectory(std::make_unique<PirouetteTrajectory>(PirouetteSettings{}),
                                                          schedule),
                                          Times(0.0, 10.0, 41), "schedule");
}

TEST(Waypoints, PassThroughEveryWaypointAndRestAtTheEnds) {
  const WaypointSettings settings = SquareRoute();
  const WaypointTrajectory route(settings);
  const std::vector<double>& knots = route.spline().knot_times_s();
  ASSERT_EQ(knots.size(), settings.waypoints_ned_m.size());
  for (std::size_t i = 0; i < knots.size(); ++i)
    EXPECT_LT((route.Sample(knots[i]).position_ned_m - settings.waypoints_ned_m[i]).norm(), 1e-9) << "waypoint " << i;
  const SepticSpline& spline = route.spline();
  const int last = spline.segment_count() - 1;
  const double last_duration = knots.back() - knots[static_cast<std::size_t>(last)];
  for (int order = 1; order <= 3; ++order) {
    EXPECT_LT(spline.SegmentDerivative(0, 0.0, order).norm(), 1e-9) << "start, derivative " << order;
    EXPECT_LT(spline.SegmentDerivative(last, last_duration, order).norm(), 1e-9) << "end, derivative " << order;
  }
  // Holds the last waypoint afterwards.
  const ReferenceSample after = route.Sample(knots.back() + 5.0);
  EXPECT_LT((after.position_ned_m - settings.waypoints_ned_m.back()).norm(), 1e-9);
  EXPECT_EQ(after.velocity_ned_mps.norm(), 0.0);
}

// Continuity to snap (and, by optimality, to derivative 6) at each interior knot: left and right limits agree.
TEST(Waypoints, ContinuousToTheSixthDerivativeAtInteriorKnots) {
  const WaypointTrajectory route(SquareRoute());
  const SepticSpline& spline = route.spline();
  const std::vector<double>& knots = spline.knot_times_s();
  for (int j = 1; j < spline.segment_count(); ++j) {
    const double left_duration = knots[static_cast<std::size_t>(j)] - knots[static_cast<std::size_t>(j - 1)];
    for (int order = 0; order <= 6; ++order) {
      const SplineVector left = spline.SegmentDerivative(j - 1, left_duration, order);
      const SplineVector right = spline.SegmentDerivative(j, 0.0, order);
      EXPECT_LT((left - right).norm(), 1e-7 * (1.0 + right.norm())) << "knot " << j << ", derivative " << order;
    }
    // Derivative 7 is where the minimum-snap optimum is allowed to jump (p^(8) = 0 inside each segment only).
  }
}

// The oracle: the same problem in the coefficient form of Mellinger and Kumar (ICRA 2011), solved as one dense KKT
// system: minimise sum_j c_j^T Q_j c_j (physical local time) subject to the waypoints, rest at the ends and
// continuity of p', p'', p''' at the interior knots.
struct OracleSolution {
  Eigen::VectorXd coefficients;  // 8 per segment, p_j(tau) = sum_k c_k tau^k
  Eigen::MatrixXd constraint;
  Eigen::MatrixXd cost;
};

OracleSolution MinimumSnapOracle(const std::vector<double>& durations, const std::vector<double>& values) {
  const int m = static_cast<int>(durations.size());
  const int n = 8 * m;
  const auto fall = [](int k, int d) {
    double f = 1.0;
    for (int i = 0; i < d; ++i) f *= (k - i);
    return k >= d ? f : 0.0;
  };
  const auto row = [&](double tau, int d) {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(8);
    for (int k = d; k < 8; ++k) r(k) = fall(k, d) * std::pow(tau, k - d);
    return r;
  };
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < m; ++j)
    for (int k = 4; k < 8; ++k)
      for (int l = 4; l < 8; ++l)
        q(8 * j + k, 8 * j + l) = fall(k, 4) * fall(l, 4) * std::pow(durations[j], k + l - 7) / (k + l - 7);
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  const auto add = [&](int segment, const Eigen::RowVectorXd& r, int other, const Eigen::RowVectorXd& r2, double b) {
    Eigen::RowVectorXd full = Eigen::RowVectorXd::Zero(n);
    full.segment(8 * segment, 8) += r;
    if (other >= 0) full.segment(8 * other, 8) -= r2;
    rows.push_back(full);
    rhs.push_back(b);
  };
  for (int j = 0; j < m; ++j) {
    add(j, row(0.0, 0), -1, {}, values[j]);
    add(j, row(durations[j], 0), -1, {}, values[j + 1]);
  }
  for (int d = 1; d <= 3; ++d) {
    add(0, row(0.0, d), -1, {}, 0.0);
    add(m - 1, row(durations[m - 1], d), -1, {}, 0.0);
    for (int j = 0; j + 1 < m; ++j) add(j, row(durations[j], d), j + 1, row(0.0, d), 0.0);
  }
  const int c = static_cast<int>(rows.size());
  Eigen::MatrixXd a(c, n);
  Eigen::VectorXd b(c);
  for (int i = 0; i < c; ++i) {
    a.row(i) = rows[i];
    b(i) = rhs[i];
  }
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + c, n + c);
  kkt.topLeftCorner(n, n) = 2.0 * q;
  kkt.topRightCorner(n, c) = a.transpose();
  kkt.bottomLeftCorner(c, n) = a;
  Eigen::VectorXd right = Eigen::VectorXd::Zero(n + c);
  right.tail(c) = b;
  OracleSolution solution;
  solution.coefficients = kkt.fullPivLu().solve(right).head(n);
  solution.constraint = a;
  solution.cost = q;
  return solution;
}

TEST(Waypoints, MinimumSnapMatchesADenseKktOracleAndPerturbationsCostMore) {
  WaypointSettings settings = SquareRoute();
  settings.segment_times_s = {3.0, 5.0, 2.5, 4.0};  // unequal on purpose
  const WaypointTrajectory route(settings);
  std::vector<double> knots{0.0};
  for (const double d : settings.segment_times_s) knots.push_back(knots.back() + d);
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> values;
    for (const Vec3& w : settings.waypoints_ned_m) values.push_back(w(axis));
    const OracleSolution oracle = MinimumSnapOracle(settings.segment_times_s, values);
    // Same trajectory: compare the positions and snap along the route.
    for (int j = 0; j < 4; ++j) {
      for (int i = 0; i <= 10; ++i) {
        const double tau = settings.segment_times_s[j] * i / 10.0;
        for (int d = 0; d <= 4; ++d) {
          double oracle_value = 0.0;
          for (int k = d; k < 8; ++k) {
            double f = 1.0;
            for (int r = 0; r < d; ++r) f *= (k - r);
            oracle_value += f * oracle.coefficients(8 * j + k) * std::pow(tau, k - d);
          }
          EXPECT_NEAR(route.spline().SegmentDerivative(j, tau, d)(axis), oracle_value, 1e-8 * (1.0 + std::abs(oracle_value)))
              << "axis " << axis << " segment " << j << " tau " << tau << " derivative " << d;
        }
      }
    }
    const double optimum = oracle.coefficients.dot(oracle.cost * oracle.coefficients);
    EXPECT_NEAR(route.spline().SnapIntegral(axis), optimum, 1e-9 * (1.0 + optimum));
    // Every feasible direction (null space of the constraints) costs more: J(c* + e z) - J(c*) = e^2 z'Qz > 0 at a
    // minimum, with no first-order term.
    const Eigen::MatrixXd null_space = oracle.constraint.fullPivLu().kernel();
    std::mt19937_64 rng(18 + axis);
    std::normal_distribution<double> normal;
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::VectorXd z(null_space.cols());
      for (int i = 0; i < z.size(); ++i) z(i) = normal(rng);
      const Eigen::VectorXd perturbed = oracle.coefficients + 1e-3 * null_space * z;
      const double cost = perturbed.dot(oracle.cost * perturbed);
      EXPECT_GT(cost, optimum) << "trial " << trial;
      const Eigen::VectorXd direction = null_space * z;
      EXPECT_NEAR((cost - optimum) / 1e-6, direction.dot(oracle.cost * direction),
                  1e-4 * direction.dot(oracle.cost * direction))
          << "a first-order term: not a minimum";
    }
  }
}

TEST(Waypoints, AllocatedTimesFollowTheTrapezoidalProfile) {
  // 6 m at 2 m/s with 1 m/s^2: d >= v^2/a = 4 m, so T = 6/2 + 2/1 = 5 s; 1 m: 2 sqrt(1) = 2 s.
  const std::vector<double> times = AllocateSegmentTimes({Vec3(0, 0, 0), Vec3(6, 0, 0), Vec3(6, 1, 0)}, 2.0, 1.0);
  ASSERT_EQ(times.size(), 2u);
  EXPECT_DOUBLE_EQ(times[0], 5.0);
  EXPECT_DOUBLE_EQ(times[1], 2.0);
  WaypointSettings bad = SquareRoute();
  bad.waypoints_ned_m[2] = bad.waypoints_ned_m[1];
  EXPECT_THROW(WaypointTrajectory{bad}, std::invalid_argument);
  bad = SquareRoute();
  bad.segment_times_s = {1.0, 2.0};
  EXPECT_THROW(WaypointTrajectory{bad}, std::invalid_argument);
}

// Yaw through +-pi: sampled at 10 ms, consecutive reference yaws differ by the rate times the step (no 2 pi jumps),
// and the yaw is the wrapped heading it stands for.
void ExpectContinuousYaw(const Trajectory& trajectory, double t1, double max_rate, double* total_turn,
                         const std::function<double(const ReferenceSample&)>& heading) {
  constexpr double kStep = 0.01;
  double previous = trajectory.Sample(0.0).yaw_rad;
  const double first = previous;
  for (double t = kStep; t <= t1; t += kStep) {
    const ReferenceSample r = trajectory.Sample(t);
    EXPECT_LT(std::abs(r.yaw_rad - previous), max_rate * kStep * 1.01 + 1e-9) << "jump at t = " << t;
    EXPECT_NEAR(std::remainder(r.yaw_rad - heading(r), 2.0 * kPi), 0.0, 1e-9) << "t = " << t;
    previous = r.yaw_rad;
  }
  *total_turn = previous - first;
}

TEST(Yaw, ContinuousAndUnwrappedAcrossPlusMinusPi) {
  double turn = 0.0;
  OrbitSettings orbit;
  orbit.angular_rate_radps = -0.5;
  const OrbitTrajectory circle(orbit);
  ExpectContinuousYaw(circle, 40.0, 0.5, &turn, [&](const ReferenceSample& r) {
    const Vec3 to_centre = orbit.center_ned_m - r.position_ned_m;
    return std::atan2(to_centre.y(), to_centre.x());
  });
  EXPECT_NEAR(turn, -0.5 * 40.0, 0.02);  // about three turns, through +-pi six times

  HelixSettings helix;
  YawSettings along;
  along.mode = YawMode::kAlongVelocity;
  along.unwrap_horizon_s = 60.0;
  const YawedTrajectory helix_along(std::make_unique<HelixTrajectory>(helix), along);
  ExpectContinuousYaw(helix_along, 60.0, 1.0 / 3.0, &turn, [](const ReferenceSample& r) {
    return std::atan2(r.velocity_ned_mps.y(), r.velocity_ned_mps.x());
  });
  EXPECT_NEAR(turn, 60.0 / 3.0, 0.02);
  PirouetteSettings pirouette;
  pirouette.initial_yaw_rad = 3.0;
  pirouette.yaw_rate_radps = 1.0;
  ExpectContinuousYaw(PirouetteTrajectory(pirouette), 20.0, 1.0, &turn,
                      [](const ReferenceSample& r) { return r.yaw_rad; });
  EXPECT_NEAR(turn, 20.0, 0.02);

  YawSettings towards;
  towards.mode = YawMode::kTowardsPoint;
  towards.point_ned_m = Vec3(0.0, 0.0, 0.0);  // the centre of the paper helix: the nose on it
  towards.unwrap_horizon_s = 60.0;
  const YawedTrajectory helix_towards(std::make_unique<HelixTrajectory>(helix), towards);
  ExpectContinuousYaw(helix_towards, 60.0, 1.0 / 3.0, &turn, [](const ReferenceSample& r) {
    return std::atan2(-r.position_ned_m.y(), -r.position_ned_m.x());
  });
  EXPECT_NEAR(turn, 20.0, 0.02);
}

TEST(Yaw, ScheduleBlendsWithZeroRateAtTheKnotsAndHoldsOutside) {
  YawSettings schedule;
  schedule.mode = YawMode::kSchedule;
  schedule.schedule_times_s = {2.0, 6.0};
  schedule.schedule_yaws_rad = {3.0, -3.0};  // literally: turning -6 rad, not the short way
  const YawedTrajectory t(std::make_unique<HoverTrajectory>(Vec3(0, 0, -1), 0.0), schedule);
  EXPECT_DOUBLE_EQ(t.Sample(0.0).yaw_rad, 3.0);
  EXPECT_DOUBLE_EQ(t.Sample(4.0).yaw_rad, 0.0);
  EXPECT_DOUBLE_EQ(t.Sample(9.0).yaw_rad, -3.0);
  // s'(1/2) = 30/16: peak rate -6 rad * 1.875 / 4 s
  EXPECT_NEAR(t.Sample(4.0).yaw_rate_radps, -6.0 * 1.875 / 4.0, 1e-12);
  EXPECT_NEAR(t.Sample(2.0 + 1e-7).yaw_rate_radps, 0.0, 1e-9);
  EXPECT_NEAR(t.Sample(6.0 - 1e-7).yaw_rate_radps, 0.0, 1e-9);
  schedule.schedule_times_s = {2.0, 2.0};
  EXPECT_THROW(YawedTrajectory(std::make_unique<HoverTrajectory>(Vec3(0, 0, -1), 0.0), schedule),
               std::invalid_argument);
}

// A helix sampled at 10 Hz is reproduced by the natural septic spline: inside (2 s from the ends) to 1e-7 m in
// position and 1e-5 m/s^3 in jerk (interpolation error O(h^8) for position, O(h^5) for jerk); at the ends the
// natural conditions (p^(4..6) = 0, wrong for a helix) cost accuracy, still below 1e-3 m.
TEST(SampledPath, ReproducesTheAnalyticCurveItSamples) {
  HelixSettings settings;
  settings.angular_rate_radps = 0.5;
  const HelixTrajectory helix(settings);
  PathSamples samples;
  for (int i = 0; i <= 200; ++i) {
    const ReferenceSample r = helix.Sample(0.1 * i);
    samples.times_s.push_back(0.1 * i);
    samples.positions_ned_m.push_back(r.position_ned_m);
  }
  const SampledPathTrajectory path(samples);
  double interior_p = 0.0, interior_v = 0.0, interior_a = 0.0, interior_j = 0.0, ends_p = 0.0;
  for (double t = 0.0; t <= 20.0; t += 0.013) {
    const ReferenceSample a = path.Sample(t), b = helix.Sample(t);
    const double e = (a.position_ned_m - b.position_ned_m).norm();
    if (t > 2.0 && t < 18.0) {
      interior_p = std::max(interior_p, e);
      interior_v = std::max(interior_v, (a.velocity_ned_mps - b.velocity_ned_mps).norm());
      interior_a = std::max(interior_a, (a.acceleration_ned_mps2 - b.acceleration_ned_mps2).norm());
      interior_j = std::max(interior_j, (a.jerk_ned_mps3 - b.jerk_ned_mps3).norm());
    } else {
      ends_p = std::max(ends_p, e);
    }
  }
  EXPECT_LT(interior_p, 1e-7);
  EXPECT_LT(interior_v, 1e-6);
  EXPECT_LT(interior_a, 1e-5);
  EXPECT_LT(interior_j, 1e-4);
  EXPECT_LT(ends_p, 1e-3);
  for (std::size_t i = 0; i < samples.times_s.size(); ++i)
    EXPECT_LT((path.Sample(samples.times_s[i]).position_ned_m - samples.positions_ned_m[i]).norm(), 1e-9);
}

TEST(SampledPath, RejectsTooFewNonMonotoneAndNonFiniteSamples) {
  PathSamples s;
  s.times_s = {0.0, 1.0, 2.0};
  s.positions_ned_m = {Vec3::Zero(), Vec3::Ones(), Vec3::Zero()};
  EXPECT_THROW(SampledPathTrajectory{s}, std::invalid_argument);
  s.times_s = {0.0, 1.0, 1.0, 2.0};
  s.positions_ned_m.push_back(Vec3::Ones());
  EXPECT_THROW(SampledPathTrajectory{s}, std::invalid_argument);
  s.times_s = {0.0, 1.0, 1.5, 2.0};
  s.positions_ned_m[2].y() = std::nan("");
  EXPECT_THROW(SampledPathTrajectory{s}, std::invalid_argument);
}

// A circle of radius r at rate w needs a tilt atan(r w^2 / g) and a thrust m sqrt(g^2 + r^2 w^4).
TEST(Feasibility, CircleTiltAndThrustMatchTheClosedFormAndTheFirstViolationIsNamed) {
  const HelicopterParameters vehicle;
  OrbitSettings orbit;
  orbit.radius_m = 5.0;
  orbit.angular_rate_radps = 1.0;
  const OrbitTrajectory circle(orbit);
  const double g = vehicle.gravity_mps2, a = orbit.radius_m;
  const double tilt = std::atan(a / g), thrust = vehicle.mass_kg * std::hypot(g, a);
  FeasibilityLimits limits;
  limits.tilt_max_rad = 0.5;
  FeasibilityReport report = CheckFeasibility(circle, vehicle, limits, 0.0, 10.0);
  EXPECT_TRUE(report.feasible);
  EXPECT_NEAR(report.peak_tilt_rad, tilt, 1e-12);
  EXPECT_NEAR(report.peak_thrust_n, thrust, 1e-9);
  EXPECT_NEAR(report.peak_acceleration_mps2, a, 1e-12);
  limits.tilt_max_rad = tilt - 1e-3;
  report = CheckFeasibility(circle, vehicle, limits, 0.0, 10.0);
  EXPECT_FALSE(report.feasible);
  EXPECT_EQ(report.violated_limit, "tilt_max_rad");
  EXPECT_DOUBLE_EQ(report.violation_time_s, 0.0);
  limits.tilt_max_rad = 0.5;
  limits.thrust_max_n = thrust - 0.1;
  report = CheckFeasibility(circle, vehicle, limits, 0.0, 10.0);
  EXPECT_EQ(report.violated_limit, "thrust_max_n");
  EXPECT_NEAR(report.violation_value, thrust, 1e-9);

  // A route violates only inside: the time reported is where its acceleration first exceeds g tan(tilt).
  const WaypointTrajectory route(SquareRoute());
  limits = FeasibilityLimits{};
  limits.tilt_max_rad = 0.1;
  report = CheckFeasibility(route, vehicle, limits, 0.0, route.end_time_s());
  ASSERT_FALSE(report.feasible);
  const ReferenceSample at = route.Sample(report.violation_time_s);
  const ReferenceSample before = route.Sample(report.violation_time_s - 0.01);
  const auto tilt_of = [g](const ReferenceSample& r) {
    const Vec3 f = Vec3(0, 0, g) - r.acceleration_ned_mps2;
    return std::acos(f.z() / f.norm());
  };
  EXPECT_GT(tilt_of(at), 0.1);
  EXPECT_LE(tilt_of(before), 0.1);
}

}  // namespace
}  // namespace helitrack
