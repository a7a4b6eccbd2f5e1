// Constrained outer-loop MPC: the subsystem QPs are checked against oracles built here from the
// prediction module's textbook path (brute-force active-set enumeration for height, a KKT check for horizontal),
// the inactive-bound case against the unconstrained closed form, warm against cold starts, and the closed loop on
// config/aggressive_helix.yaml against the paper's clip-after-solve MPC.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "helitrack/control/constrained_mpc.hpp"
#include "helitrack/control/mpc_backstepping_controller.hpp"
#include "helitrack/control/outer_loop_mpc.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kSolutionTolerance = 1e-9;    // relative, against the oracles and the closed form
constexpr double kKktTolerance = 1e-9;         // relative to the gradient's scale
constexpr double kBoundTolerance = 1e-12;      // slack on "inside the box" for commands after the sum T_r + T~
// The projected-gradient oracle after 20,000 steps (linear convergence with restarts; its own error dominates).
constexpr double kIndependentSolverTolerance = 1e-6;

// S and f of eq (24) from the textbook prediction path (PredictionModel::Update with B(k+i|k) set here), and the
// bounds from the reference inputs: independent of the scaled rebuild s^2 H0'QH0 used by the controller.
struct OracleQp {
  Eigen::MatrixXd hessian;
  Eigen::VectorXd linear, lower, upper;
};

OracleQp HeightOracle(const OuterLoopMpcSettings& s, const HelicopterParameters& p, const Eigen::Vector2d& x0,
                      double cos_theta_cos_phi, double thrust_reference_n) {
  PredictionModel model(HeightPredictionSpec(s, p));
  model.SetConstantInputGain(HeightErrorInputMatrix(s.sample_time_s, p.mass_kg, cos_theta_cos_phi));
  model.Update();
  OracleQp q{model.Hessian(), Eigen::VectorXd(model.num_moves()), Eigen::VectorXd(model.num_moves()),
             Eigen::VectorXd(model.num_moves())};
  model.LinearTerm(x0, q.linear);
  q.lower.setConstant(s.thrust_min_n - thrust_reference_n);
  q.upper.setConstant(s.thrust_max_n - thrust_reference_n);
  return q;
}

OracleQp HorizontalOracle(const OuterLoopMpcSettings& s, const HelicopterParameters& p, const Eigen::Vector4d& x0,
                          double thrust_n, const Vec2& force_reference) {
  PredictionModel model(HorizontalPredictionSpec(s, p));
  model.SetConstantInputGain(HorizontalErrorInputMatrix(s.sample_time_s, p.mass_kg, thrust_n));
  model.Update();
  OracleQp q{model.Hessian(), Eigen::VectorXd(model.num_moves()), Eigen::VectorXd(model.num_moves()),
             Eigen::VectorXd(model.num_moves())};
  model.LinearTerm(x0, q.linear);
  const double b = std::sin(s.tilt_max_rad);
  for (int j = 0; j < model.control_horizon(); ++j) {
    q.lower.segment<2>(2 * j) = Vec2(-b - force_reference.x(), -b - force_reference.y());
    q.upper.segment<2>(2 * j) = Vec2(b - force_reference.x(), b - force_reference.y());
  }
  return q;
}

double Objective(const OracleQp& q, const Eigen::VectorXd& u) { return 0.5 * u.dot(q.hessian * u) + q.linear.dot(u); }

// Every lower/upper/free assignment of the coordinates: the face minimiser of each, kept if primal feasible; the
// lowest objective among them is the QP's minimiser (the QP is strictly convex, its minimiser is on some face).
Eigen::VectorXd BruteForceMinimiser(const OracleQp& q) {
  const int n = static_cast<int>(q.linear.size());
  int combos = 1;
  for (int i = 0; i < n; ++i) combos *= 3;
  Eigen::VectorXd best;
  double best_value = std::numeric_limits<double>::infinity();
  for (int c = 0; c < combos; ++c) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
    std::vector<int> free;
    int code = c;
    for (int i = 0; i < n; ++i, code /= 3) {
      if (code % 3 == 0) free.push_back(i);
      if (code % 3 == 1) u(i) = q.lower(i);
      if (code % 3 == 2) u(i) = q.upper(i);
    }
    const int nf = static_cast<int>(free.size());
    if (nf > 0) {
      Eigen::MatrixXd hff(nf, nf);
      Eigen::VectorXd rhs(nf);
      for (int a = 0; a < nf; ++a) {
        rhs(a) = -q.linear(free[a]);
        for (int i = 0; i < n; ++i) {
          if (std::find(free.begin(), free.end(), i) == free.end()) rhs(a) -= q.hessian(free[a], i) * u(i);
        }
        for (int b = 0; b < nf; ++b) hff(a, b) = q.hessian(free[a], free[b]);
      }
      const Eigen::VectorXd uf = hff.llt().solve(rhs);
      for (int a = 0; a < nf; ++a) u(free[a]) = uf(a);
    }
    if (((u - q.lower).array() < 0.0).any() || ((q.upper - u).array() < 0.0).any()) continue;
    const double value = Objective(q, u);
    if (value < best_value) {
      best_value = value;
      best = u;
    }
  }
  return best;
}

// KKT of min 1/2 u'Su + f'u on the box, checked from the oracle's S and f: u in the box; the gradient vanishes on
// free coordinates, is >= 0 at a lower bound and <= 0 at an upper bound. Returns the worst violation, scaled.
double KktViolation(const OracleQp& q, const Eigen::VectorXd& u) {
  const Eigen::VectorXd grad = q.hessian * u + q.linear;
  const double scale = 1.0 + q.linear.cwiseAbs().maxCoeff() + q.hessian.cwiseAbs().maxCoeff() * u.cwiseAbs().maxCoeff();
  double worst = 0.0;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    worst = std::max({worst, (q.lower(i) - u(i)) / scale, (u(i) - q.upper(i)) / scale});
    if (u(i) <= q.lower(i)) {
      worst = std::max(worst, -grad(i) / scale);
    } else if (u(i) >= q.upper(i)) {
      worst = std::max(worst, grad(i) / scale);
    } else {
      worst = std::max(worst, std::abs(grad(i)) / scale);
    }
  }
  return worst;
}

int ActiveCount(const OracleQp& q, const Eigen::VectorXd& u) {
  int k = 0;
  for (Eigen::Index i = 0; i < u.size(); ++i) k += (u(i) <= q.lower(i) || u(i) >= q.upper(i)) ? 1 : 0;
  return k;
}

OuterLoopMpcSettings ConstrainedSettings(TiltConstraint tilt = TiltConstraint::kDisk) {
  OuterLoopMpcSettings s;
  s.constrained = true;
  s.tilt_max_rad = 0.3;
  s.tilt_constraint = tilt;
  return s;
}

// KKT of min 1/2 u'Su + f'u subject to |r_j + u_j| <= rho for every move j (m = 2), from the oracle's S and f:
// feasibility; a move inside the disk has zero gradient; a move on the circle has grad_j = -lambda W_j with
// lambda >= 0 (W_j = r_j + u_j): no tangential component and a non-positive radial one. Worst violation, scaled.
double DiskKktViolation(const OracleQp& q, const Vec2& reference, double radius, const Eigen::VectorXd& u) {
  const Eigen::VectorXd grad = q.hessian * u + q.linear;
  const double scale = 1.0 + q.linear.cwiseAbs().maxCoeff() + q.hessian.cwiseAbs().maxCoeff() * u.cwiseAbs().maxCoeff();
  double worst = 0.0;
  for (Eigen::Index j = 0; j < u.size() / 2; ++j) {
    const Vec2 w = reference + u.segment<2>(2 * j);
    const Vec2 g = grad.segment<2>(2 * j);
    worst = std::max(worst, (w.norm() - radius) / radius);
    if (w.norm() < radius * (1.0 - 1e-9)) {
      worst = std::max(worst, g.cwiseAbs().maxCoeff() / scale);
    } else {
      const Vec2 radial = w / w.norm();
      worst = std::max({worst, std::abs(radial.x() * g.y() - radial.y() * g.x()) / scale, radial.dot(g) / scale});
    }
  }
  return worst;
}

// An independent solver for the disk problem: accelerated projected gradient (FISTA with adaptive restart, step
// 1/L, L the largest eigenvalue of S) with the exact projection onto each move's disk.
Eigen::VectorXd ProjectedGradientDiskMinimiser(const OracleQp& q, const Vec2& reference, double radius,
                                               int iterations) {
  const double lipschitz = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(q.hessian).eigenvalues().maxCoeff();
  const auto project = [&](Eigen::VectorXd v) {
    for (Eigen::Index j = 0; j < v.size() / 2; ++j) {
      const Vec2 w = reference + v.segment<2>(2 * j);
      if (w.norm() > radius) v.segment<2>(2 * j) = w * (radius / w.norm()) - reference;
    }
    return v;
  };
  Eigen::VectorXd x = project(Eigen::VectorXd::Zero(q.linear.size())), y = x;
  double t = 1.0;
  for (int k = 0; k < iterations; ++k) {
    const Eigen::VectorXd next = project(y - (q.hessian * y + q.linear) / lipschitz);
    if (Objective(q, next) > Objective(q, x)) {  // restart the momentum when the objective goes up
      t = 1.0;
      y = x;
      continue;
    }
    const double t_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
    y = next + ((t - 1.0) / t_next) * (next - x);
    x = next;
    t = t_next;
  }
  return x;
}

class ConstrainedMpcTilt : public ::testing::TestWithParam<TiltConstraint> {};

TEST_P(ConstrainedMpcTilt, SubsystemQpsMatchOraclesAndSatisfyKktAtRandomStates) {
  const HelicopterParameters params;
  const bool disk = GetParam() == TiltConstraint::kDisk;
  const OuterLoopMpcSettings settings = ConstrainedSettings(GetParam());
  const double radius = std::sin(settings.tilt_max_rad);
  for (const bool warm : {false, true}) {
    OuterLoopMpcSettings s = settings;
    s.qp_warm_start = warm;
    OuterLoopMpc mpc(params, s);
    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double worst_height = 0.0, worst_kkt = 0.0, worst_oracle = 0.0;
    int height_active = 0, horizontal_active = 0, max_passes = 0, disk_capped = 0;
    double worst_multiplier = 0.0;
    constexpr int kStates = 300;
    constexpr int kOracleStates = 40;
    for (int k = 0; k < kStates; ++k) {
      ReferenceSample ref;
      ref.position_ned_m = test::RandomVec3(rng, -5.0, 5.0);
      ref.velocity_ned_mps = test::RandomVec3(rng, -2.0, 2.0);
      ref.acceleration_ned_mps2 = test::DrawLastFirst<Vec3>([&](int i) { return Vec3(4.0, 4.0, 8.0)[i] * u(rng); });
      ref.yaw_rad = u(rng);
      TranslationalMeasurement meas;
      // Height errors up to 15 m / 10 m/s so that T_M bounds (0 and 2.5 m g) bind in a good share of the states.
      meas.position_ned_m =
          ref.position_ned_m + test::DrawLastFirst<Vec3>([&](int i) { return Vec3(3.0, 3.0, 15.0)[i] * u(rng); });
      meas.velocity_ned_mps =
          ref.velocity_ned_mps + test::DrawLastFirst<Vec3>([&](int i) { return Vec3(3.0, 3.0, 10.0)[i] * u(rng); });
      meas.euler_rad = test::DrawLastFirst<Vec3>([&](int i) { return Vec3(0.3, 0.3, 1.0)[i] * u(rng); });
      OuterLoopCommand cmd;
      const ControlStatus status = mpc.Update(meas, ref, &cmd);
      ASSERT_TRUE(IsUsable(status)) << ToString(status);
      const ReferenceInputs ff = ComputeReferenceInputs(params, ref.acceleration_ned_mps2);
      const Vec3 dp = meas.position_ned_m - ref.position_ned_m, dv = meas.velocity_ned_mps - ref.velocity_ned_mps;

      const OracleQp hq = HeightOracle(s, params, Eigen::Vector2d(dp.z(), dv.z()),
                                       std::cos(meas.euler_rad.x()) * std::cos(meas.euler_rad.y()), ff.thrust_n);
      const Eigen::VectorXd brute = BruteForceMinimiser(hq);
      const Eigen::VectorXd& height_moves = mpc.height_qp()->moves();
      worst_height = std::max(worst_height, (height_moves - brute).norm() / (1.0 + brute.norm()));
      height_active += ActiveCount(hq, brute);
      EXPECT_NEAR(cmd.thrust_main_n, ff.thrust_n + height_moves(0), 1e-12 * params.WeightN());

      const OracleQp xq = HorizontalOracle(s, params, Eigen::Vector4d(dp.x(), dv.x(), dp.y(), dv.y()),
                                           cmd.thrust_main_n, ff.force_direction);
      const Eigen::VectorXd& xy_moves = mpc.horizontal_qp()->moves();
      if (disk) {
        worst_kkt = std::max(worst_kkt, DiskKktViolation(xq, ff.force_direction, radius, xy_moves));
        max_passes = std::max(max_passes, mpc.horizontal_qp()->disk_passes());
        disk_capped += mpc.horizontal_qp()->info().status == BoxQpStatus::kIterationLimit ? 1 : 0;
        // The reported multipliers satisfy grad_j = -lambda_j W_j (stationarity of the Lagrangian), lambda_j >= 0.
        const Eigen::VectorXd grad = xq.hessian * xy_moves + xq.linear;
        const double scale = 1.0 + xq.linear.cwiseAbs().maxCoeff();
        for (int j = 0; j < mpc.horizontal_qp()->num_moves() / 2; ++j) {
          const double lambda = mpc.horizontal_qp()->disk_multipliers()(j);
          const Vec2 w = ff.force_direction + xy_moves.segment<2>(2 * j);
          worst_multiplier = std::max(worst_multiplier, (grad.segment<2>(2 * j) + lambda * w).norm() / scale);
          EXPECT_GE(lambda, 0.0);
        }
        for (int j = 0; j < mpc.horizontal_qp()->num_moves() / 2; ++j) {
          horizontal_active += (ff.force_direction + xy_moves.segment<2>(2 * j)).norm() >= radius * (1.0 - 1e-9);
        }
        if (k < kOracleStates) {  // the independent solver is slow: a subset of the states
          const Eigen::VectorXd oracle = ProjectedGradientDiskMinimiser(xq, ff.force_direction, radius, 20000);
          worst_oracle = std::max(worst_oracle, (xy_moves - oracle).norm() / (1.0 + oracle.norm()));
        }
      } else {
        worst_kkt = std::max(worst_kkt, KktViolation(xq, xy_moves));
        horizontal_active += ActiveCount(xq, xy_moves);
      }
      // The command is the first move, then the disk limit |F| <= sin(tilt_max) of the post-solve safety.
      const Vec2 first = ff.force_direction + xy_moves.head<2>();
      EXPECT_LT((cmd.force_direction - LimitTilt(first, s.tilt_max_rad, nullptr)).norm(), 1e-12);
    }
    std::printf("[constrained_mpc] %s %s, %d random states: height vs brute force (NF = 3, 27 faces) worst %.2e, "
                "%d active bounds; horizontal KKT worst %.2e, %d active %s of %d",
                disk ? "disk" : "box", warm ? "warm" : "cold", kStates, worst_height, height_active, worst_kkt,
                horizontal_active, disk ? "moves on the circle" : "bounds",
                kStates * mpc.horizontal_qp()->num_moves() / (disk ? 2 : 1));
    if (disk) {
      std::printf("; vs projected gradient (%d states) worst %.2e; multipliers worst %.2e; passes at most %d",
                  kOracleStates, worst_oracle, worst_multiplier, max_passes);
      EXPECT_LT(worst_multiplier, kKktTolerance);
      EXPECT_LT(worst_oracle, kIndependentSolverTolerance);
      EXPECT_EQ(disk_capped, 0);  // every disk solve converged within qp_max_disk_passes
    }
    std::printf("\n");
    EXPECT_LT(worst_height, kSolutionTolerance);
    EXPECT_LT(worst_kkt, kKktTolerance);
    EXPECT_GT(height_active, kStates / 10);  // the random states do exercise the bounds
    EXPECT_GT(horizontal_active, kStates);
  }
}

INSTANTIATE_TEST_SUITE_P(BoxAndDisk, ConstrainedMpcTilt,
                         ::testing::Values(TiltConstraint::kBox, TiltConstraint::kDisk),
                         [](const ::testing::TestParamInfo<TiltConstraint>& info) {
                           return info.param == TiltConstraint::kDisk ? std::string("Disk") : std::string("Box");
                         });

TEST(ConstrainedMpc, WithoutActiveBoundsEqualsTheUnconstrainedClosedForm) {
  const HelicopterParameters params;
  const HelixTrajectory helix(HelixSettings{});
  for (const InputGainSource source : {InputGainSource::kCurrentMeasurement, InputGainSource::kReference}) {
    OuterLoopMpcSettings base;
    base.input_gain_source = source;
    base.solver = source == InputGainSource::kReference ? OuterLoopSolver::kTextbook : OuterLoopSolver::kScaledGain;
    OuterLoopMpcSettings constrained = base;
    constrained.constrained = true;
    OuterLoopMpc closed_form(params, base), qp(params, constrained);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    double worst = 0.0;
    for (int k = 0; k < 200; ++k) {
      const ReferenceSample ref = helix.Sample(0.1 * k);
      TranslationalMeasurement meas;
      meas.position_ned_m = ref.position_ned_m + Vec3(u(rng), u(rng), u(rng));
      meas.velocity_ned_mps = ref.velocity_ned_mps + Vec3(u(rng), u(rng), u(rng));
      meas.euler_rad = Vec3(0.1 * u(rng), 0.1 * u(rng), u(rng));
      OuterLoopCommand a, b;
      closed_form.Update(meas, ref, &a);
      ASSERT_EQ(qp.Update(meas, ref, &b), ControlStatus::kOk);
      ASSERT_EQ(qp.height_qp()->info().active_set_size, 0);
      ASSERT_EQ(qp.horizontal_qp()->info().active_set_size, 0);
      worst = std::max({worst, std::abs(a.thrust_main_n - b.thrust_main_n) / params.WeightN(),
                        (a.force_direction - b.force_direction).norm(),
                        (a.euler_desired_rad - b.euler_desired_rad).norm()});
    }
    std::printf("[constrained_mpc] no active bound (%s): worst difference to the closed form %.2e\n",
                source == InputGainSource::kReference ? "reference gains" : "current measurement", worst);
    EXPECT_LT(worst, kSolutionTolerance);
  }
}

TEST(ConstrainedMpc, ReferenceInputOutsideTheBoxKeepsTheShiftedBoxNonEmpty) {
  const HelicopterParameters params;
  OuterLoopMpcSettings s = ConstrainedSettings();
  OuterLoopMpc mpc(params, s);
  ReferenceSample ref;
  ref.acceleration_ned_mps2 = Vec3(12.0, -12.0, -20.0);  // T_Mr = 3.5 m g > T_max, |F_xr|, |F_yr| = 0.35 > sin(0.3)
  const ReferenceInputs ff = ComputeReferenceInputs(params, ref.acceleration_ned_mps2);
  ASSERT_GT(ff.thrust_n, s.thrust_max_n);
  ASSERT_GT(ff.force_direction.cwiseAbs().minCoeff(), std::sin(s.tilt_max_rad));
  TranslationalMeasurement meas;
  OuterLoopCommand cmd;
  EXPECT_EQ(mpc.Update(meas, ref, &cmd), ControlStatus::kSaturated);
  EXPECT_EQ(mpc.height_qp()->info().status, BoxQpStatus::kOptimal);
  EXPECT_EQ(mpc.horizontal_qp()->info().status, BoxQpStatus::kOptimal);
  EXPECT_DOUBLE_EQ(cmd.thrust_main_n, s.thrust_max_n);  // the whole plan pinned at T_max
  EXPECT_LE(cmd.force_direction.norm(), std::sin(s.tilt_max_rad) + kBoundTolerance);
}

TEST(ConstrainedMpc, IterationCapGivesTheFeasibleIterateAndItsStatus) {
  const HelicopterParameters params;
  // Caps: one active-set iteration per box QP (box and disk), or one tangent pass of the disk solver.
  for (const auto& [tilt, iterations, passes] :
       {std::tuple{TiltConstraint::kBox, 1, 20}, std::tuple{TiltConstraint::kDisk, 1, 20},
        std::tuple{TiltConstraint::kDisk, 100, 1}}) {
    OuterLoopMpcSettings s = ConstrainedSettings(tilt);
    s.qp_max_iterations = iterations;
    s.qp_max_disk_passes = passes;
    s.qp_warm_start = false;
    OuterLoopMpc mpc(params, s);
    ReferenceSample ref;
    TranslationalMeasurement meas;
    meas.position_ned_m = Vec3(8.0, -8.0, 6.0);  // far off: several bounds active, more than one iteration needed
    OuterLoopCommand cmd;
    EXPECT_EQ(mpc.Update(meas, ref, &cmd), ControlStatus::kSolverIterationLimit) << iterations << " " << passes;
    EXPECT_GE(cmd.thrust_main_n, s.thrust_min_n);
    EXPECT_LE(cmd.thrust_main_n, s.thrust_max_n);
    EXPECT_LE(cmd.force_direction.norm(), std::sin(s.tilt_max_rad) + kBoundTolerance);
    if (tilt == TiltConstraint::kDisk) {  // the capped plan is scaled onto the disk: every move feasible
      const Eigen::VectorXd& moves = mpc.horizontal_qp()->moves();
      for (Eigen::Index j = 0; j < moves.size() / 2; ++j) {
        EXPECT_LE(moves.segment<2>(2 * j).norm(), std::sin(s.tilt_max_rad) * (1.0 + kBoundTolerance));
      }
    }
  }
}

// The mechanism behind the terminal weight, without plant or inner-loop mismatch: the horizontal error model of
// eqs (22)-(23) itself as the plant (the commanded force direction acts at once, T_M at its reference), from 3.5 m
// and 3.5 m/s of error on a turn that needs |F_r| = 0.24 of the 0.296 available. The closed-loop cost is the sum
// of the stage costs of eq (24) over 10 s. With the paper's 1 s horizon alone the plan is myopic: constraining it
// buys nothing. With the LQR cost-to-go on the last state, or with a horizon longer than the saturation (3 s), the
// constrained MPC is the better controller.
TEST(ConstrainedMpc, OnTheErrorModelTheTerminalWeightMakesTheConstrainedMpcBeatClipping) {
  const HelicopterParameters params;
  ReferenceSample ref;
  ref.acceleration_ned_mps2 = Vec3(-2.45, 0.0, 0.0);  // the aggressive helix's centripetal acceleration
  const ReferenceInputs ff = ComputeReferenceInputs(params, ref.acceleration_ned_mps2);
  const auto closed_loop_cost = [&](TerminalWeight terminal, bool constrained, int horizon = 10) {
    OuterLoopMpcSettings s = ConstrainedSettings(TiltConstraint::kDisk);
    s.constrained = constrained;
    s.terminal_weight = terminal;
    s.horizontal.cost_horizon = horizon;
    s.horizontal.control_horizon = horizon * 6 / 10;
    OuterLoopMpc mpc(params, s);
    Eigen::Vector4d e(-3.5, 0.0, 0.0, -3.5);  // (x, u, y, v) errors
    const Eigen::Matrix4d a = HorizontalErrorStateMatrix(s.sample_time_s);
    const Eigen::Matrix<double, 4, 2> b = HorizontalErrorInputMatrix(s.sample_time_s, params.mass_kg, ff.thrust_n);
    double cost = 0.0;
    for (int k = 0; k < 100; ++k) {
      TranslationalMeasurement meas;
      meas.position_ned_m = Vec3(e(0), e(2), 0.0);
      meas.velocity_ned_mps = Vec3(e(1), e(3), 0.0);
      OuterLoopCommand cmd;
      EXPECT_TRUE(IsUsable(mpc.Update(meas, ref, &cmd)));
      EXPECT_LE(cmd.force_direction.norm(), std::sin(s.tilt_max_rad) + kBoundTolerance);
      const Vec2 deviation = cmd.force_direction - ff.force_direction;
      cost += e.dot(s.horizontal.state_weight.cwiseProduct(e)) + s.horizontal.input_weight * deviation.squaredNorm();
      e = a * e + b * deviation;
    }
    return cost;
  };
  const double none_clip = closed_loop_cost(TerminalWeight::kNone, false);
  const double none_qp = closed_loop_cost(TerminalWeight::kNone, true);
  const double lqr_clip = closed_loop_cost(TerminalWeight::kLqr, false);
  const double lqr_qp = closed_loop_cost(TerminalWeight::kLqr, true);
  const double long_clip = closed_loop_cost(TerminalWeight::kNone, false, 30);
  const double long_qp = closed_loop_cost(TerminalWeight::kNone, true, 30);
  std::printf("[constrained_mpc] error model as the plant, closed-loop cost over 10 s: paper (N2 = 10, NF = 6): clip "
              "%.1f, constrained %.1f; with the LQR terminal weight: clip %.1f, constrained %.1f; N2 = 30, NF = 18: "
              "clip %.1f, constrained %.1f\n", none_clip, none_qp, lqr_clip, lqr_qp, long_clip, long_qp);
  EXPECT_LT(lqr_qp, lqr_clip);
  EXPECT_LT(lqr_qp, none_qp);
  EXPECT_LT(long_qp, long_clip);
}

// A closed-loop run with the outer command of every controller step recorded.
class RecordingController final : public TrackingController {
 public:
  RecordingController(const HelicopterParameters& p, const MpcBacksteppingSettings& s) : controller_(p, s) {}
  double SamplePeriod() const override { return controller_.SamplePeriod(); }
  void Reset() noexcept override {
    controller_.Reset();
    log.clear();
  }
  ControlStatus Step(const Measurement& m, const ReferenceSample& r, ControllerOutput* out) noexcept override {
    const ControlStatus status = controller_.Step(m, r, out);
    log.push_back(controller_.last_outer_command());
    return status;
  }
  std::vector<OuterLoopCommand> log;

 private:
  MpcBacksteppingController controller_;
};

struct RunSummary {
  double stage_cost = 0.0;  // sum over MPC samples of e'Qe + u~'R u~ (paper weights)
  double max_error_after_10s_m = 0.0;
  double rms_error_last_10s_m = 0.0;
  int saturated_samples = 0;  // MPC samples with a thrust or tilt limit active
  int thrust_at_limit = 0, tilt_at_limit = 0;
  double worst_bound_excess = 0.0;  // max over MPC samples of how far a command lies outside its box
  std::vector<TranslationalMeasurement> measurements;  // at the MPC samples, for the warm/cold replay
  std::vector<ReferenceSample> references;
};

// config/aggressive_helix.yaml (LQR terminal weight, tilt 0.3) with the given overrides of controller.outer.
io::Scenario AggressiveHelix(const std::vector<std::string>& outer_overrides) {
  std::vector<std::string> sets;
  for (const std::string& o : outer_overrides) sets.push_back("controller.outer." + o);
  return io::LoadScenario(test::SourcePath("config/aggressive_helix.yaml"), {sets, ""});
}

RunSummary RunAggressiveHelix(const std::vector<std::string>& outer_overrides) {
  const io::Scenario sc = AggressiveHelix(outer_overrides);
  const MpcBacksteppingSettings& ms = sc.controller.Get<MpcBacksteppingSettings>();
  const OuterLoopMpcSettings& o = ms.outer;
  RecordingController controller(sc.vehicle, ms);
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const SimulationResult result = Simulate(sc.vehicle, sc.simulation, *trajectory, controller);
  EXPECT_FALSE(result.failed) << result.failure_reason;
  EXPECT_EQ(result.samples.size(), controller.log.size());
  const std::size_t count = std::min(result.samples.size(), controller.log.size());
  const int per_outer = static_cast<int>(std::lround(o.sample_time_s / ms.inner_sample_time_s));
  const double sin_tilt = std::sin(o.tilt_max_rad);
  RunSummary r;
  double sum_sq = 0.0;
  int n_last = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const SimulationSample& smp = result.samples[k];
    const Vec3 ep = smp.state.position_ned_m - smp.reference.position_ned_m;
    if (smp.time_s >= 10.0) r.max_error_after_10s_m = std::max(r.max_error_after_10s_m, ep.norm());
    if (smp.time_s >= sc.simulation.duration_s - 10.0) {
      sum_sq += ep.squaredNorm();
      ++n_last;
    }
    if (k % static_cast<std::size_t>(per_outer) != 0) continue;  // the MPC samples
    const OuterLoopCommand& c = controller.log[k];
    const Vec3 ev = smp.ground_velocity_ned_mps - smp.reference.velocity_ned_mps;
    const double dt = c.thrust_main_n - c.thrust_reference_n;
    const Vec2 df = c.force_direction - c.force_direction_reference;
    r.stage_cost += o.height.state_weight(0) * ep.z() * ep.z() + o.height.state_weight(1) * ev.z() * ev.z() +
                    o.height.input_weight * dt * dt + o.horizontal.state_weight(0) * ep.x() * ep.x() +
                    o.horizontal.state_weight(1) * ev.x() * ev.x() + o.horizontal.state_weight(2) * ep.y() * ep.y() +
                    o.horizontal.state_weight(3) * ev.y() * ev.y() + o.horizontal.input_weight * df.squaredNorm();
    r.thrust_at_limit += c.thrust_saturated ? 1 : 0;
    r.tilt_at_limit += c.tilt_saturated ? 1 : 0;
    r.saturated_samples += (c.thrust_saturated || c.tilt_saturated) ? 1 : 0;
    r.worst_bound_excess =
        std::max({r.worst_bound_excess, c.thrust_main_n - o.thrust_max_n, o.thrust_min_n - c.thrust_main_n,
                  c.force_direction.cwiseAbs().maxCoeff() - sin_tilt, c.force_direction.norm() - sin_tilt});
    r.measurements.push_back({smp.state.position_ned_m, smp.ground_velocity_ned_mps, smp.state.euler_rad});
    r.references.push_back(smp.reference);
  }
  r.rms_error_last_10s_m = std::sqrt(sum_sq / std::max(1, n_last));
  return r;
}

TEST(ConstrainedMpc, AggressiveHelixStaysInsideTheBoundsAndCostsLessThanClipAfterSolve) {
  struct Variant {
    const char* name;
    std::vector<std::string> overrides;
  };
  const std::vector<Variant> variants = {
      {"clip-after-solve", {"constrained=false"}},
      {"constrained, tilt disk", {"constrained=true", "tilt_constraint=disk"}},
      {"constrained, tilt box", {"constrained=true", "tilt_constraint=box"}},
      {"paper weights (no terminal), clip-after-solve", {"constrained=false", "terminal_weight=none"}},
      {"paper weights (no terminal), constrained disk", {"constrained=true", "terminal_weight=none"}},
  };
  std::vector<RunSummary> runs;
  for (const Variant& v : variants) {
    runs.push_back(RunAggressiveHelix(v.overrides));
    const RunSummary& r = runs.back();
    std::printf("[constrained_mpc] aggressive_helix %s: stage cost %.1f, saturated MPC samples %d (thrust %d, tilt "
                "%d), max |e| after 10 s %.3f m, rms |e| last 10 s %.4f m, worst bound excess %.1e\n",
                v.name, r.stage_cost, r.saturated_samples, r.thrust_at_limit, r.tilt_at_limit, r.max_error_after_10s_m,
                r.rms_error_last_10s_m, r.worst_bound_excess);
  }
  const RunSummary &clip = runs[0], &disk = runs[1], &box = runs[2];
  EXPECT_GT(clip.saturated_samples, 10);  // the scenario does drive the paper's MPC into its limits
  for (const RunSummary* r : {&disk, &box}) {
    EXPECT_LE(r->worst_bound_excess, kBoundTolerance);
    EXPECT_LT(r->max_error_after_10s_m, 1.0);
    EXPECT_LT(r->rms_error_last_10s_m, 0.25);
  }
  // The criterion of docs/constrained-mpc.md, with the same MPC (weights, horizons, terminal weight) in both runs.
  EXPECT_LT(disk.stage_cost, clip.stage_cost);
  // The exact tilt constraint is worth having: the circumscribed box is worse than the disk.
  EXPECT_LT(disk.stage_cost, box.stage_cost);
}

TEST_P(ConstrainedMpcTilt, WarmStartGivesTheSameAnswersInFewerIterations) {
  const bool disk = GetParam() == TiltConstraint::kDisk;
  const std::string tilt = std::string("tilt_constraint=") + (disk ? "disk" : "box");
  const RunSummary run = RunAggressiveHelix({"constrained=true", tilt});
  const HelicopterParameters params = io::LoadScenario(test::SourcePath("config/aggressive_helix.yaml")).vehicle;
  OuterLoopMpcSettings s = AggressiveHelix({"constrained=true", tilt}).controller.Get<MpcBacksteppingSettings>().outer;
  OuterLoopMpcSettings cold_settings = s;
  cold_settings.qp_warm_start = false;
  OuterLoopMpc warm(params, s), cold(params, cold_settings);
  long warm_iterations = 0, cold_iterations = 0, warm_passes = 0, cold_passes = 0;
  double worst = 0.0;
  int active_samples = 0;
  double predicted_qp = 0.0, predicted_clip = 0.0;
  const double radius = std::sin(s.tilt_max_rad);
  for (std::size_t k = 0; k < run.measurements.size(); ++k) {
    OuterLoopCommand a, b;
    warm.Update(run.measurements[k], run.references[k], &a);
    cold.Update(run.measurements[k], run.references[k], &b);
    worst = std::max({worst, std::abs(a.thrust_main_n - b.thrust_main_n) / params.WeightN(),
                      (a.force_direction - b.force_direction).norm()});
    warm_iterations += warm.height_qp()->info().iterations + warm.horizontal_qp()->info().iterations;
    cold_iterations += cold.height_qp()->info().iterations + cold.horizontal_qp()->info().iterations;
    warm_passes += warm.horizontal_qp()->disk_passes();
    cold_passes += cold.horizontal_qp()->disk_passes();
    active_samples += (cold.height_qp()->FirstMoveAtBound() || cold.horizontal_qp()->FirstMoveAtBound()) ? 1 : 0;
    // The paper's answer to the same QP: the unconstrained minimiser -S^-1 f clipped into the feasible set (the box,
    // or each move's total scaled onto the disk). It is feasible, so the exact constrained minimiser's objective
    // must not exceed it (and is lower whenever the clip binds).
    for (const ConstrainedSubsystemMpc* q : {cold.height_qp(), cold.horizontal_qp()}) {
      const Eigen::VectorXd unconstrained = q->hessian().llt().solve(-q->linear_term());
      Eigen::VectorXd clipped = unconstrained.cwiseMax(q->lower()).cwiseMin(q->upper());
      if (disk && q == cold.horizontal_qp()) {
        const Vec2 reference = ComputeReferenceInputs(params, run.references[k].acceleration_ned_mps2).force_direction;
        for (Eigen::Index j = 0; j < unconstrained.size() / 2; ++j) {
          const Vec2 w = reference + unconstrained.segment<2>(2 * j);
          clipped.segment<2>(2 * j) = w.norm() > radius ? Vec2(w * (radius / w.norm()) - reference)
                                                        : Vec2(unconstrained.segment<2>(2 * j));
        }
      }
      const OracleQp oq{q->hessian(), q->linear_term(), q->lower(), q->upper()};
      const double j_qp = Objective(oq, q->moves()), j_clip = Objective(oq, clipped);
      EXPECT_LE(j_qp, j_clip + 1e-12 * (1.0 + std::abs(j_clip)));
      predicted_qp += j_qp;
      predicted_clip += j_clip;
    }
  }
  std::printf("[constrained_mpc] %s: predicted cost (1/2 U'SU + f'U) summed over the samples: exact QP %.3f, "
              "clipped unconstrained plan %.3f\n", disk ? "disk" : "box", predicted_qp, predicted_clip);
  EXPECT_LT(predicted_qp, predicted_clip);
  std::printf("[constrained_mpc] %s: warm vs cold over %zu MPC samples of aggressive_helix (%d with a limit on the "
              "first move): box-QP iterations warm %ld, cold %ld; tangent passes warm %ld, cold %ld; worst difference "
              "%.2e\n", disk ? "disk" : "box", run.measurements.size(), active_samples, warm_iterations,
              cold_iterations, warm_passes, cold_passes, worst);
  EXPECT_LT(worst, kSolutionTolerance);
  EXPECT_LT(warm_iterations, cold_iterations);
  if (disk) {
    EXPECT_LT(warm_passes, cold_passes);
  }
  EXPECT_GT(active_samples, 10);
}

}  // namespace
}  // namespace helitrack
