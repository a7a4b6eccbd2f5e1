// The outer loop of Section III (docs/outer-loop.md): prediction matrices (25), the optimal move (26)/(28), the fast
// scaled-gain path, the attitude extraction, the feed-forward, limits and invalid input. Every check is against
// something computed independently in the test: a step-by-step rollout, central differences of a rollout cost, the
// Riccati equation, eq (16) written out, and the plant's translational equations.
#include "helitrack/control/outer_loop_mpc.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "helitrack/control/prediction_model.hpp"
#include "helitrack/control/reference.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/model/helicopter.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

// Rollout vs P, H: the same sums in a different order, so only rounding of O(|X|) numbers separates them.
constexpr double kRolloutTol = 1e-12;
// Gradient at the minimiser relative to the gradient at U = 0 (LDLT solve of a well-conditioned S).
constexpr double kGradientTol = 1e-9;
// MPC gain with N2 = NF = 300 vs the converged DARE gain (truncation ~ rho_lqr^(2N) << this, checked below).
constexpr double kLqrGainTol = 1e-6;
// Fast (eigen-decomposition) path vs textbook LDLT path: both O(eps cond(S)) from the exact minimiser.
constexpr double kFastPathTol = 1e-9;
constexpr double kAngleTol = 1e-9;         // attitude round trip [rad]
constexpr double kAccelerationTol = 1e-9;  // feed-forward consistency [m/s^2]
constexpr double kThrustTol = 1e-9;        // [N]

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Inputs applied at predicted step i for the stacked moves U, per BeyondControlHorizon (conventions.md erratum 5).
VectorXd InputAtStep(const VectorXd& moves, int step, int num_inputs, int control_horizon,
                     BeyondControlHorizon beyond) {
  if (step < control_horizon) return moves.segment(step * num_inputs, num_inputs);
  if (beyond == BeyondControlHorizon::kHoldLastMove)
    return moves.segment((control_horizon - 1) * num_inputs, num_inputs);
  return VectorXd::Zero(num_inputs);
}

// x(k+i+1) = A x(k+i) + B_i u(k+i), stacked (x(k+1), ..., x(k+N2)): the model written step by step.
VectorXd Rollout(const MatrixXd& a, const std::vector<MatrixXd>& gains, const VectorXd& x0, const VectorXd& moves,
                 int control_horizon, BeyondControlHorizon beyond) {
  const int n = static_cast<int>(a.rows()), n2 = static_cast<int>(gains.size());
  const int m = static_cast<int>(gains[0].cols());
  VectorXd stacked(n2 * n);
  VectorXd x = x0;
  for (int i = 0; i < n2; ++i) {
    x = (a * x + gains[i] * InputAtStep(moves, i, m, control_horizon, beyond)).eval();
    stacked.segment(i * n, n) = x;
  }
  return stacked;
}

// J of eq (24) by rollout, independent of P and H.
double RolloutCost(const PredictionModelSpec& spec, const std::vector<MatrixXd>& gains, const VectorXd& x0,
                   const VectorXd& moves, const VectorXd& xr, const VectorXd& ur) {
  const VectorXd x = Rollout(spec.state_matrix, gains, x0, moves, spec.control_horizon, spec.beyond_control_horizon);
  const VectorXd q = spec.state_weight.replicate(spec.cost_horizon, 1);
  const VectorXd e = x - xr;
  return e.dot(q.cwiseProduct(e)) + spec.input_weight * (moves - ur).squaredNorm();
}

using test::RandomMatrix;

VectorXd RandomVector(std::mt19937_64& rng, int size, double lo, double hi) {
  return RandomMatrix(rng, size, 1, lo, hi);
}

// Per-step input gains of the error models with a random c_theta c_phi or T_M at every predicted step.
std::vector<MatrixXd> RandomErrorModelGains(std::mt19937_64& rng, bool height, const OuterLoopMpcSettings& s,
                                            const HelicopterParameters& p) {
  const int n2 = height ? s.height.cost_horizon : s.horizontal.cost_horizon;
  std::uniform_real_distribution<double> tilt_cos(0.8, 1.0), thrust(0.5 * p.WeightN(), 2.0 * p.WeightN());
  std::vector<MatrixXd> gains;
  for (int i = 0; i < n2; ++i) {
    if (height)
      gains.emplace_back(HeightErrorInputMatrix(s.sample_time_s, p.mass_kg, tilt_cos(rng)));
    else
      gains.emplace_back(HorizontalErrorInputMatrix(s.sample_time_s, p.mass_kg, thrust(rng)));
  }
  return gains;
}

void LoadGains(PredictionModel* model, const std::vector<MatrixXd>& gains) {
  for (int i = 0; i < static_cast<int>(gains.size()); ++i) model->SetInputGain(i, gains[i]);
  model->Update();
}

double InfNorm(const VectorXd& v) { return v.lpNorm<Eigen::Infinity>(); }

// ---------------------------------------------------------------------------------------------------------------
// P and H of eq (25)

TEST(PredictionModel, PAndHReproduceAStepByStepRolloutOfTheErrorModels) {
  const HelicopterParameters p;
  std::mt19937_64 rng(301);
  for (const BeyondControlHorizon beyond :
       {BeyondControlHorizon::kHoldLastMove, BeyondControlHorizon::kZeroDeviation}) {
    OuterLoopMpcSettings s;
    s.beyond_control_horizon = beyond;
    for (const bool height : {true, false}) {
      const PredictionModelSpec spec = height ? HeightPredictionSpec(s, p) : HorizontalPredictionSpec(s, p);
      PredictionModel model(spec);
      for (int trial = 0; trial < 50; ++trial) {
        const std::vector<MatrixXd> gains = RandomErrorModelGains(rng, height, s, p);
        LoadGains(&model, gains);
        // Thrust deviations of tens of newtons for height, direction deviations of ~0.3 for horizontal.
        const double scale = height ? 30.0 : 0.3;
        const VectorXd x0 = RandomVector(rng, model.num_states(), -2.0, 2.0);
        const VectorXd moves = RandomVector(rng, model.num_moves(), -scale, scale);
        const VectorXd expected = Rollout(spec.state_matrix, gains, x0, moves, spec.control_horizon, beyond);
        const VectorXd predicted = model.P() * x0 + model.H() * moves;
        EXPECT_LE(InfNorm(predicted - expected), kRolloutTol * std::max(1.0, InfNorm(expected)))
            << "height=" << height << " beyond=" << static_cast<int>(beyond);
      }
    }
  }
}

// A generic non-commuting A and full B_i: catches an A^i B ordering error the triangular double integrator hides.
TEST(PredictionModel, PAndHReproduceARolloutOfAGenericTimeVaryingSystem) {
  std::mt19937_64 rng(302);
  for (const BeyondControlHorizon beyond :
       {BeyondControlHorizon::kHoldLastMove, BeyondControlHorizon::kZeroDeviation}) {
    PredictionModelSpec spec;
    spec.state_matrix = MatrixXd::Identity(3, 3) + RandomMatrix(rng, 3, 3, -0.2, 0.2);
    spec.num_inputs = 2;
    spec.cost_horizon = 9;
    spec.control_horizon = 4;
    spec.beyond_control_horizon = beyond;
    spec.state_weight = VectorXd::Ones(3);
    spec.input_weight = 1.0;
    PredictionModel model(spec);
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<MatrixXd> gains;
      for (int i = 0; i < spec.cost_horizon; ++i) gains.push_back(RandomMatrix(rng, 3, 2, -1.0, 1.0));
      LoadGains(&model, gains);
      const VectorXd x0 = RandomVector(rng, 3, -1.0, 1.0), moves = RandomVector(rng, model.num_moves(), -1.0, 1.0);
      const VectorXd expected = Rollout(spec.state_matrix, gains, x0, moves, spec.control_horizon, beyond);
      EXPECT_LE(InfNorm(model.P() * x0 + model.H() * moves - expected), kRolloutTol * std::max(1.0, InfNorm(expected)));
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The optimal move of eqs (26), (28)

TEST(PredictionModel, TextbookSolveIsTheMinimiserOfTheRolloutCost) {
  const HelicopterParameters p;
  std::mt19937_64 rng(303);
  for (const BeyondControlHorizon beyond :
       {BeyondControlHorizon::kHoldLastMove, BeyondControlHorizon::kZeroDeviation}) {
    OuterLoopMpcSettings s;
    s.beyond_control_horizon = beyond;
    for (const bool height : {true, false}) {
      const PredictionModelSpec spec = height ? HeightPredictionSpec(s, p) : HorizontalPredictionSpec(s, p);
      PredictionModel model(spec);
      for (int trial = 0; trial < 20; ++trial) {
        const std::vector<MatrixXd> gains = RandomErrorModelGains(rng, height, s, p);
        LoadGains(&model, gains);
        const int nx = model.cost_horizon() * model.num_states(), nu = model.num_moves();
        const VectorXd x0 = RandomVector(rng, model.num_states(), -2.0, 2.0);
        // Nonzero references exercise the general textbook form (the per-sample path has Xr = Ur = 0).
        const VectorXd xr = RandomVector(rng, nx, -0.5, 0.5), ur = RandomVector(rng, nu, -0.1, 0.1);
        VectorXd best(nu);
        model.Solve(x0, xr, ur, best);
        const auto cost = [&](const VectorXd& u) { return RolloutCost(spec, gains, x0, u, xr, ur); };
        // J is quadratic in U, so the central difference is exact for any step; a unit step keeps rounding at
        // eps |J|, far below the tolerance.
        const auto gradient = [&](const VectorXd& u) {
          VectorXd g(nu);
          for (int i = 0; i < nu; ++i) {
            VectorXd up = u, down = u;
            up(i) += 1.0;
            down(i) -= 1.0;
            g(i) = 0.5 * (cost(up) - cost(down));
          }
          return g;
        };
        const double gradient_scale = std::max(1.0, InfNorm(gradient(VectorXd::Zero(nu))));
        EXPECT_LE(InfNorm(gradient(best)), kGradientTol * gradient_scale);
        const double j_best = cost(best);
        for (int k = 0; k < 20; ++k) {
          const double size = std::pow(10.0, -3.0 + 3.0 * (k % 4) / 3.0) * (height ? 10.0 : 0.1);
          const VectorXd delta = size * RandomVector(rng, nu, -1.0, 1.0);
          EXPECT_GT(cost(best + delta), j_best) << "perturbation " << k;
        }
        // The class's own cost and the QP form J = U'SU + 2f'U + const agree with the rollout.
        EXPECT_NEAR(model.Cost(x0, best, xr, ur), j_best, 1e-12 * std::max(1.0, j_best));
        VectorXd f(nu);
        model.LinearTerm(x0, xr, ur, f);
        const VectorXd u1 = RandomVector(rng, nu, -1.0, 1.0);
        const double quadratic_difference = u1.dot(model.Hessian() * u1) + 2.0 * f.dot(u1);  // J(u1) - J(0)
        EXPECT_NEAR(quadratic_difference, cost(u1) - cost(VectorXd::Zero(nu)),
                    1e-10 * std::max(1.0, std::abs(cost(u1))));
      }
    }
  }
}

// The LQR gain K of u = K x from the value-iteration solution of the DARE (test_util).
MatrixXd DiscreteLqrGain(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r) {
  const MatrixXd p = test::DareByValueIteration(a, b, q, r);
  return -(r + b.transpose() * p * b).ldlt().solve(b.transpose() * p * a);
}

TEST(PredictionModel, LongHorizonFirstMoveGainEqualsDiscreteLqrGain) {
  const HelicopterParameters p;
  constexpr int kHorizon = 300;
  OuterLoopMpcSettings s;
  s.height.cost_horizon = s.height.control_horizon = kHorizon;
  s.horizontal.cost_horizon = s.horizontal.control_horizon = kHorizon;
  for (const bool height : {true, false}) {
    const PredictionModelSpec spec = height ? HeightPredictionSpec(s, p) : HorizontalPredictionSpec(s, p);
    const MatrixXd b = height ? MatrixXd(HeightErrorInputMatrix(s.sample_time_s, p.mass_kg, 1.0))
                              : MatrixXd(HorizontalErrorInputMatrix(s.sample_time_s, p.mass_kg, p.WeightN()));
    PredictionModel model(spec);
    model.SetConstantInputGain(b);
    model.Update();
    const int n = model.num_states(), m = model.num_inputs();
    MatrixXd mpc_gain(m, n);
    VectorXd moves(model.num_moves());
    for (int j = 0; j < n; ++j) {
      model.Solve(VectorXd::Unit(n, j), moves);
      mpc_gain.col(j) = moves.head(m);
    }
    const MatrixXd lqr_gain = DiscreteLqrGain(spec.state_matrix, b, MatrixXd(spec.state_weight.asDiagonal()),
                                              spec.input_weight * MatrixXd::Identity(m, m));
    // The finite-horizon gain approaches the LQR gain like rho^(2N): make sure N = 300 is long enough for the
    // comparison to mean something at this Delta t.
    const double rho = test::SpectralRadius(spec.state_matrix + b * lqr_gain);
    ASSERT_LT(std::pow(rho, 2 * kHorizon), 1e-3 * kLqrGainTol) << "rho = " << rho;
    EXPECT_LE((mpc_gain - lqr_gain).norm(), kLqrGainTol * lqr_gain.norm()) << "MPC\n"
                                                                           << mpc_gain << "\nLQR\n"
                                                                           << lqr_gain;

    if (height) {  // the scaled-gain fast path converges to the same gain (B = s B0, s = 1)
      PredictionModel unit(spec);
      unit.SetConstantInputGain(HeightErrorInputMatrix(s.sample_time_s, p.mass_kg, 1.0));
      unit.Update();
      const ScaledGainMpc fast(unit);
      Eigen::RowVector2d fast_gain;
      for (int j = 0; j < 2; ++j) {
        const Eigen::Vector2d e = Eigen::Vector2d::Unit(j);
        fast.FirstMove(e.data(), 1.0, &fast_gain(j));
      }
      EXPECT_LE((fast_gain - lqr_gain).norm(), kLqrGainTol * lqr_gain.norm());
    }
  }
}

// Dynamic programming: with the LQR cost-to-go P on the last predicted state and NF = N2, the finite-horizon
// problem is the infinite-horizon one, so its first move is the LQR law for every horizon, even N2 = 1 (the
// hold/zero choice beyond NF does not arise). Checked on the textbook path, the scaled-gain fast path and the
// constrained path with no active bound, against the value-iteration gain above.
TEST(PredictionModel, LqrTerminalWeightGivesTheLqrGainAtEveryHorizon) {
  const HelicopterParameters p;
  for (const int horizon : {1, 3, 7}) {
    OuterLoopMpcSettings s;
    s.terminal_weight = TerminalWeight::kLqr;
    s.height.cost_horizon = s.height.control_horizon = horizon;
    s.horizontal.cost_horizon = s.horizontal.control_horizon = horizon;
    for (const bool height : {true, false}) {
      const PredictionModelSpec spec = height ? HeightPredictionSpec(s, p) : HorizontalPredictionSpec(s, p);
      ASSERT_EQ(spec.terminal_state_weight.rows(), spec.state_matrix.rows());
      const MatrixXd b = height ? MatrixXd(HeightErrorInputMatrix(s.sample_time_s, p.mass_kg, 1.0))
                                : MatrixXd(HorizontalErrorInputMatrix(s.sample_time_s, p.mass_kg, p.WeightN()));
      const int n = static_cast<int>(b.rows()), m = static_cast<int>(b.cols());
      const MatrixXd lqr_gain = DiscreteLqrGain(spec.state_matrix, b, MatrixXd(spec.state_weight.asDiagonal()),
                                                spec.input_weight * MatrixXd::Identity(m, m));
      PredictionModel model(spec);
      model.SetConstantInputGain(b);
      model.Update();
      MatrixXd textbook_gain(m, n);
      VectorXd moves(model.num_moves());
      for (int j = 0; j < n; ++j) {
        model.Solve(VectorXd::Unit(n, j), moves);
        textbook_gain.col(j) = moves.head(m);
      }
      EXPECT_LE((textbook_gain - lqr_gain).norm(), 1e-9 * lqr_gain.norm()) << "N = " << horizon << "\n"
                                                                            << textbook_gain << "\n" << lqr_gain;
      // The same through OuterLoopMpc: fast path, and constrained (far from every bound) with the disk.
      for (const bool constrained : {false, true}) {
        OuterLoopMpcSettings so = s;
        so.constrained = constrained;
        OuterLoopMpc mpc(p, so);
        ReferenceSample ref;
        TranslationalMeasurement meas;
        const double e = 1e-3;  // small errors: no bound active; the response is the gain times e
        MatrixXd gain(m, n);
        for (int j = 0; j < n; ++j) {
          meas = TranslationalMeasurement{};
          const int axis = height ? 2 : j / 2;  // (x, u, y, v) or (z, w)
          (j % 2 == 0 ? meas.position_ned_m : meas.velocity_ned_mps)(axis) = e;
          OuterLoopCommand cmd;
          ASSERT_EQ(mpc.Update(meas, ref, &cmd), ControlStatus::kOk);
          if (height) {
            gain(0, j) = (cmd.thrust_main_n - cmd.thrust_reference_n) / e;
          } else {
            gain.col(j) = cmd.force_direction / e;
          }
        }
        EXPECT_LE((gain - lqr_gain).norm(), 1e-9 * lqr_gain.norm())
            << (constrained ? "constrained" : "fast path") << " N = " << horizon << "\n" << gain << "\n" << lqr_gain;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The fast path: H = s H0, first move from the eigen-decomposition of H0'QH0

TEST(ScaledGainMpc, FirstMoveEqualsTextbookSolveAtRandomStatesAndScales) {
  std::mt19937_64 rng(304);
  std::uniform_real_distribution<double> log_scale(-2.0, 2.0);
  for (const BeyondControlHorizon beyond :
       {BeyondControlHorizon::kHoldLastMove, BeyondControlHorizon::kZeroDeviation}) {
    for (const int inputs : {1, 2}) {
      PredictionModelSpec spec;
      spec.state_matrix = MatrixXd::Identity(3, 3) + RandomMatrix(rng, 3, 3, -0.1, 0.1);
      spec.num_inputs = inputs;
      spec.cost_horizon = 8;
      spec.control_horizon = 5;
      spec.beyond_control_horizon = beyond;
      spec.state_weight = RandomVector(rng, 3, 0.5, 20.0);
      spec.input_weight = 3.0;
      const MatrixXd b0 = RandomMatrix(rng, 3, inputs, -1.0, 1.0);
      PredictionModel unit(spec), scaled(spec);
      unit.SetConstantInputGain(b0);
      unit.Update();
      const ScaledGainMpc fast(unit);
      for (int trial = 0; trial < 200; ++trial) {
        const double s = std::pow(10.0, log_scale(rng)) * (trial % 2 == 0 ? 1.0 : -1.0);
        const VectorXd x0 = RandomVector(rng, 3, -5.0, 5.0);
        scaled.SetConstantInputGain(s * b0);
        scaled.Update();
        VectorXd textbook(scaled.num_moves());
        scaled.Solve(x0, textbook);
        VectorXd first(inputs);
        fast.FirstMove(x0.data(), s, first.data());
        EXPECT_LE(InfNorm(first - textbook.head(inputs)), kFastPathTol * std::max(1.0, InfNorm(textbook)));
      }
    }
  }
}

// Random measurements and references through the whole Update: kScaledGain (per-channel, 2 states) and
// kTextbook (the paper's 4-state horizontal subsystem) give the same command.
TEST(OuterLoopMpc, ScaledGainPathEqualsTextbookPathThroughUpdate) {
  const HelicopterParameters p;
  std::mt19937_64 rng(305);
  // The paper's equal x and y weights (one factorisation, FirstMovePair) and unequal ones (two factorisations).
  const Eigen::Vector4d weights[] = {OuterLoopMpcSettings{}.horizontal.state_weight,
                                     Eigen::Vector4d(5.0, 15.0, 7.0, 11.0)};
  for (const BeyondControlHorizon beyond :
       {BeyondControlHorizon::kHoldLastMove, BeyondControlHorizon::kZeroDeviation}) {
    for (const Eigen::Vector4d& weight : weights) {
      OuterLoopMpcSettings fast_settings;
      fast_settings.beyond_control_horizon = beyond;
      fast_settings.horizontal.state_weight = weight;
      OuterLoopMpcSettings textbook_settings = fast_settings;
      textbook_settings.solver = OuterLoopSolver::kTextbook;
      OuterLoopMpc fast(p, fast_settings), textbook(p, textbook_settings);
      std::uniform_real_distribution<double> angle(-0.3, 0.3), yaw(-kPi, kPi);
      for (int trial = 0; trial < 500; ++trial) {
        TranslationalMeasurement meas;
        meas.position_ned_m = test::RandomVec3(rng, -3.0, 3.0);
        meas.velocity_ned_mps = test::RandomVec3(rng, -2.0, 2.0);
        meas.euler_rad = test::DrawLastFirst<Vec3>([&](int i) { return i < 2 ? angle(rng) : yaw(rng); });
        ReferenceSample ref;
        ref.position_ned_m = test::RandomVec3(rng, -3.0, 3.0);
        ref.velocity_ned_mps = test::RandomVec3(rng, -2.0, 2.0);
        ref.acceleration_ned_mps2 = test::RandomVec3(rng, -2.0, 2.0);
        ref.yaw_rad = yaw(rng);
        OuterLoopCommand a, b;
        fast.Update(meas, ref, &a);
        textbook.Update(meas, ref, &b);
        EXPECT_EQ(a.status, b.status);
        EXPECT_NEAR(a.thrust_main_n, b.thrust_main_n, kFastPathTol * p.WeightN());
        EXPECT_LE((a.force_direction - b.force_direction).lpNorm<Eigen::Infinity>(), kFastPathTol);
        EXPECT_LE((a.euler_desired_rad - b.euler_desired_rad).lpNorm<Eigen::Infinity>(), kFastPathTol);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Attitude extraction (erratum 2 of docs/conventions.md)

// Eq (16) written out: (F_x, F_y) of an attitude.
Vec2 ForceDirectionOfEq16(double phi, double theta, double psi) {
  const double cph = std::cos(phi), sph = std::sin(phi), sth = std::sin(theta);
  const double cps = std::cos(psi), sps = std::sin(psi);
  return Vec2(cps * sth * cph + sps * sph, sps * sth * cph - cps * sph);
}

TEST(DesiredAttitude, RoundTripThroughEq16RecoversRollAndPitchForEveryYaw) {
  const OuterLoopMpcSettings s;
  std::mt19937_64 rng(306);
  std::uniform_real_distribution<double> tilt_angle(-s.tilt_max_rad, s.tilt_max_rad), yaw(-kPi, kPi);
  const double special_yaws[] = {kPi / 2.0, -kPi / 2.0, 0.0, kPi, -kPi};
  int tested = 0;
  while (tested < 10000) {
    const double phi = tilt_angle(rng), theta = tilt_angle(rng);
    // Within the tilt limit: the angle between body z and NED z, cos(tilt) = c_theta c_phi.
    if (std::cos(phi) * std::cos(theta) < std::cos(s.tilt_max_rad)) continue;
    // Half of the samples sit exactly at psi = +-pi/2, 0, +-pi, where a division by cos(psi) would fail.
    const double psi = tested % 10 < 5 ? special_yaws[tested % 5] : yaw(rng);
    const Vec2 f = ForceDirectionOfEq16(phi, theta, psi);
    bool saturated = true;
    const Vec2 limited = LimitTilt(f, s.tilt_max_rad, &saturated);
    EXPECT_FALSE(saturated);
    const Vec2 roll_pitch = DesiredRollPitch(limited, psi);
    EXPECT_NEAR(roll_pitch.x(), phi, kAngleTol) << "psi = " << psi;
    EXPECT_NEAR(roll_pitch.y(), theta, kAngleTol) << "psi = " << psi;
    ++tested;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Feed-forward consistency on the helix

// The reference attitude built independently of the outer loop: body z axis along m (g e3 - a_r) / T_Mr and body x
// axis perpendicular to the yaw frame's y axis (ZYX yaw), then eq (5) inverted.
Vec3 ReferenceAttitude(const HelicopterParameters& p, const ReferenceSample& ref) {
  const Vec3 b3 = (Vec3(0.0, 0.0, p.gravity_mps2) - ref.acceleration_ned_mps2).normalized();
  const Vec3 yaw_y(-std::sin(ref.yaw_rad), std::cos(ref.yaw_rad), 0.0);
  const Vec3 b1 = yaw_y.cross(b3).normalized();
  Mat3 r;
  r.col(0) = b1;
  r.col(1) = b3.cross(b1);
  r.col(2) = b3;
  return EulerFromRotation(r);
}

TEST(OuterLoopMpc, ZeroErrorOnTheHelixCommandsTheReferenceThrustVector) {
  const HelicopterParameters p;
  const HelixTrajectory helix(HelixSettings{});
  for (const OuterLoopSolver solver : {OuterLoopSolver::kScaledGain, OuterLoopSolver::kTextbook}) {
    for (const InputGainSource source : {InputGainSource::kCurrentMeasurement, InputGainSource::kReference}) {
      OuterLoopMpcSettings s;
      s.solver = solver;
      s.input_gain_source = source;
      OuterLoopMpc mpc(p, s);
      for (double t = 0.0; t < 40.0; t += 0.37) {
        const ReferenceSample ref = helix.Sample(t);
        const Vec3 attitude = ReferenceAttitude(p, ref);
        TranslationalMeasurement meas{ref.position_ned_m, ref.velocity_ned_mps, attitude};
        OuterLoopCommand cmd;
        ASSERT_EQ(mpc.Update(meas, ref, &cmd), ControlStatus::kOk);
        const double thrust_ref = p.mass_kg * (Vec3(0.0, 0.0, p.gravity_mps2) - ref.acceleration_ned_mps2).norm();
        EXPECT_NEAR(cmd.thrust_main_n, thrust_ref, kThrustTol);
        EXPECT_NEAR(cmd.thrust_reference_n, thrust_ref, kThrustTol);
        EXPECT_LE((cmd.euler_desired_rad - attitude).lpNorm<Eigen::Infinity>(), kAngleTol);
        // The plant's translational equations (eq 2 with eq 10) at the commanded attitude and thrust.
        PlantState state;
        state.position_ned_m = ref.position_ned_m;
        state.velocity_ned_mps = ref.velocity_ned_mps;
        state.euler_rad = cmd.euler_desired_rad;
        RotorInputs u;
        u.thrust_main_n = cmd.thrust_main_n;
        const PlantState dx = PlantDerivative(p, {ForceModel::kPaper}, state, u, {});
        EXPECT_LE((dx.velocity_ned_mps - ref.acceleration_ned_mps2).lpNorm<Eigen::Infinity>(), kAccelerationTol)
            << "t = " << t;
        EXPECT_LE((dx.position_ned_m - ref.velocity_ned_mps).lpNorm<Eigen::Infinity>(), kAccelerationTol);
      }
    }
  }
}

// The paper's T_Mr = m (g - zddot_r) with the same direction leaves zddot - zddot_r = g (1 - g / |g e3 - a_r|),
// about |a_h|^2 / (2 g) = 2.5e-3 m/s^2 on the helix (|a_h| = r w^2 = 2/9 m/s^2): what the exact feed-forward removes.
TEST(ReferenceInputs, PaperThrustFeedForwardLeavesTheSecondOrderHeightError) {
  const HelicopterParameters p;
  const HelixTrajectory helix(HelixSettings{});
  const ReferenceSample ref = helix.Sample(1.0);
  const ReferenceInputs ff = ComputeReferenceInputs(p, ref.acceleration_ned_mps2);
  PlantState state;
  state.euler_rad = Vec3(DesiredRollPitch(ff.force_direction, ref.yaw_rad).x(),
                         DesiredRollPitch(ff.force_direction, ref.yaw_rad).y(), ref.yaw_rad);
  RotorInputs u;
  u.thrust_main_n = p.mass_kg * (p.gravity_mps2 - ref.acceleration_ned_mps2.z());  // the paper's T_Mr
  const double height_error =
      PlantDerivative(p, {ForceModel::kPaper}, state, u, {}).velocity_ned_mps.z() - ref.acceleration_ned_mps2.z();
  const double horizontal_accel = ref.acceleration_ned_mps2.head<2>().norm();
  EXPECT_NEAR(horizontal_accel, 2.0 / 9.0, 1e-12);
  // Series of g (1 - 1/sqrt(1 + x)), x = |a_h|^2/g^2: g (x/2 - 3x^2/8); the x^2 term is ~1e-7 here.
  EXPECT_NEAR(height_error, horizontal_accel * horizontal_accel / (2.0 * p.gravity_mps2), 1e-6);
  std::printf("paper T_Mr on the helix: height acceleration error %.4e m/s^2\n", height_error);
  u.thrust_main_n = ff.thrust_n;
  EXPECT_NEAR(PlantDerivative(p, {ForceModel::kPaper}, state, u, {}).velocity_ned_mps.z(),
              ref.acceleration_ned_mps2.z(), kAccelerationTol);
}

TEST(ReferenceInputs, HoverAndFreeFall) {
  const HelicopterParameters p;
  const ReferenceInputs hover = ComputeReferenceInputs(p, Vec3::Zero());
  EXPECT_NEAR(hover.thrust_n, p.WeightN(), kThrustTol);
  EXPECT_EQ(hover.force_direction, Vec2::Zero());
  EXPECT_NEAR(hover.vertical_direction, 1.0, 1e-15);
  // Climbing at 1 m/s^2 (NED z acceleration -1): the paper's m (g - zddot_r) exactly.
  EXPECT_NEAR(ComputeReferenceInputs(p, Vec3(0.0, 0.0, -1.0)).thrust_n, p.mass_kg * (p.gravity_mps2 + 1.0), kThrustTol);
  const ReferenceInputs fall = ComputeReferenceInputs(p, Vec3(0.0, 0.0, p.gravity_mps2));
  EXPECT_EQ(fall.thrust_n, 0.0);
  EXPECT_EQ(fall.force_direction, Vec2::Zero());
}

// ---------------------------------------------------------------------------------------------------------------
// The loop acts against the error (sign convention): checked through the plant, not through the controller's model.

TEST(OuterLoopMpc, CommandedAccelerationOpposesPositionAndVelocityErrors) {
  const HelicopterParameters p;
  for (const OuterLoopSolver solver : {OuterLoopSolver::kScaledGain, OuterLoopSolver::kTextbook}) {
    OuterLoopMpcSettings s;
    s.solver = solver;
    OuterLoopMpc mpc(p, s);
    for (const double yaw : {0.0, 0.7, kPi / 2.0, -2.5}) {
      for (int axis = 0; axis < 3; ++axis) {
        for (const bool velocity : {false, true}) {
          ReferenceSample ref;
          ref.yaw_rad = yaw;
          TranslationalMeasurement meas;
          meas.euler_rad = Vec3(0.0, 0.0, yaw);
          Vec3& error = velocity ? meas.velocity_ned_mps : meas.position_ned_m;
          error(axis) = 0.5;
          OuterLoopCommand cmd;
          ASSERT_TRUE(IsUsable(mpc.Update(meas, ref, &cmd)));
          PlantState state;
          state.euler_rad = cmd.euler_desired_rad;
          RotorInputs u;
          u.thrust_main_n = cmd.thrust_main_n;
          const Vec3 accel = PlantDerivative(p, {ForceModel::kPaper}, state, u, {}).velocity_ned_mps;
          EXPECT_LT(accel(axis), -1e-3) << "axis " << axis << " yaw " << yaw << " velocity " << velocity;
          if (axis == 2) {  // a height error moves nothing horizontally
            EXPECT_LT(accel.head<2>().norm(), kAccelerationTol);
          } else {
            // A horizontal error moves nothing along the other horizontal axis; the tilt costs the vertical
            // g (1 - sqrt(1 - |F|^2)) <= g |F|^2 that the height loop (which sees only the height error) leaves.
            EXPECT_LT(std::abs(accel(1 - axis)), kAccelerationTol);
            EXPECT_LE(std::abs(accel.z()), p.gravity_mps2 * cmd.force_direction.squaredNorm());
          }
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Limits

TEST(OuterLoopMpc, TiltAndThrustLimitsHoldAndPreserveTheDirection) {
  const HelicopterParameters p;
  std::mt19937_64 rng(307);
  std::uniform_real_distribution<double> yaw(-kPi, kPi), small(-0.2, 0.2);
  for (const OuterLoopSolver solver : {OuterLoopSolver::kScaledGain, OuterLoopSolver::kTextbook}) {
    OuterLoopMpcSettings s;
    s.solver = solver;
    s.tilt_max_rad = 0.35;
    s.thrust_min_n = 20.0;
    s.thrust_max_n = 150.0;
    OuterLoopMpcSettings wide = s;  // same thrust limits, tilt limit that never binds for these inputs
    wide.tilt_max_rad = 1.5;
    OuterLoopMpcSettings no_thrust_limit = s;
    no_thrust_limit.thrust_min_n = 0.0;
    no_thrust_limit.thrust_max_n = 1e6;
    OuterLoopMpc mpc(p, s), mpc_wide(p, wide), mpc_no_thrust_limit(p, no_thrust_limit);
    int tilt_saturations = 0, thrust_saturations = 0, wide_unsaturated = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      TranslationalMeasurement meas;
      meas.position_ned_m = test::RandomVec3(rng, -10.0, 10.0);
      meas.velocity_ned_mps = test::RandomVec3(rng, -4.0, 4.0);
      meas.euler_rad = test::DrawLastFirst<Vec3>([&](int i) { return i < 2 ? small(rng) : yaw(rng); });
      ReferenceSample ref;
      ref.acceleration_ned_mps2 = test::RandomVec3(rng, -3.0, 3.0);
      ref.yaw_rad = yaw(rng);
      OuterLoopCommand cmd, cmd_wide, cmd_free;
      const ControlStatus status = mpc.Update(meas, ref, &cmd);
      mpc_wide.Update(meas, ref, &cmd_wide);
      mpc_no_thrust_limit.Update(meas, ref, &cmd_free);
      EXPECT_EQ(status == ControlStatus::kSaturated, cmd.tilt_saturated || cmd.thrust_saturated);
      EXPECT_NE(status, ControlStatus::kInvalidInput);
      // Thrust: the clipped value of the unlimited loop's thrust.
      EXPECT_GE(cmd.thrust_main_n, s.thrust_min_n);
      EXPECT_LE(cmd.thrust_main_n, s.thrust_max_n);
      EXPECT_NEAR(cmd.thrust_main_n, std::clamp(cmd_free.thrust_main_n, s.thrust_min_n, s.thrust_max_n), kThrustTol);
      EXPECT_EQ(cmd.thrust_saturated,
                cmd_free.thrust_main_n < s.thrust_min_n || cmd_free.thrust_main_n > s.thrust_max_n);
      // Tilt of the commanded attitude, from the rotation matrix: acos of the body z axis' vertical component.
      const double tilt = std::acos(std::clamp(RotationBodyToNed(cmd.euler_desired_rad)(2, 2), -1.0, 1.0));
      EXPECT_LE(tilt, s.tilt_max_rad + 1e-12);
      EXPECT_LE(cmd.force_direction.norm(), std::sin(s.tilt_max_rad) * (1.0 + 1e-15));
      // Saturation scales the unlimited direction without turning it: the wide-limit loop scales the same vector
      // (or not at all), so the two commands are parallel and point the same way.
      const Vec2 wide_direction = cmd_wide.force_direction;
      EXPECT_NEAR(cmd.force_direction.x() * wide_direction.y() - cmd.force_direction.y() * wide_direction.x(), 0.0,
                  1e-12);
      EXPECT_GE(cmd.force_direction.dot(wide_direction), 0.0);
      if (cmd_wide.tilt_saturated) {
        EXPECT_TRUE(cmd.tilt_saturated);
      } else {
        ++wide_unsaturated;
        EXPECT_EQ(cmd.tilt_saturated, wide_direction.norm() > std::sin(s.tilt_max_rad));
      }
      if (cmd.tilt_saturated) {
        ++tilt_saturations;
        EXPECT_NEAR(cmd.force_direction.norm(), std::sin(s.tilt_max_rad), 1e-12);
      } else {
        EXPECT_LE((cmd.force_direction - wide_direction).lpNorm<Eigen::Infinity>(), 1e-12);
      }
      if (cmd.thrust_saturated) ++thrust_saturations;
    }
    // Both limits were actually exercised.
    EXPECT_GT(tilt_saturations, 100);
    EXPECT_GT(thrust_saturations, 100);
    EXPECT_GT(wide_unsaturated, 500);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Invalid input

TEST(OuterLoopMpc, NonFiniteInputGivesInvalidInputAndTheSafeOutput) {
  const HelicopterParameters p;
  for (const InputGainSource source : {InputGainSource::kCurrentMeasurement, InputGainSource::kReference}) {
    OuterLoopMpcSettings s;
    s.input_gain_source = source;
    OuterLoopMpc mpc(p, s);
    const double bad_values[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                 -std::numeric_limits<double>::infinity()};
    // Every scalar of the inputs in turn: 9 measurement + 14 reference fields.
    for (int field = 0; field < 23; ++field) {
      for (const double bad : bad_values) {
        TranslationalMeasurement meas;
        meas.position_ned_m = Vec3(0.3, -0.2, -1.0);
        ReferenceSample ref;
        ref.position_ned_m = Vec3(0.0, 0.0, -1.0);
        ref.yaw_rad = 0.4;
        double* slots[23];
        for (int i = 0; i < 3; ++i) {
          slots[i] = &meas.position_ned_m(i);
          slots[3 + i] = &meas.velocity_ned_mps(i);
          slots[6 + i] = &meas.euler_rad(i);
          slots[9 + i] = &ref.position_ned_m(i);
          slots[12 + i] = &ref.velocity_ned_mps(i);
          slots[15 + i] = &ref.acceleration_ned_mps2(i);
          slots[18 + i] = &ref.jerk_ned_mps3(i);
        }
        slots[21] = &ref.yaw_rad;
        slots[22] = &ref.yaw_rate_radps;
        *slots[field] = bad;
        OuterLoopCommand cmd;
        cmd.thrust_main_n = -1.0;  // must be overwritten
        EXPECT_EQ(mpc.Update(meas, ref, &cmd), ControlStatus::kInvalidInput) << "field " << field;
        EXPECT_EQ(cmd.status, ControlStatus::kInvalidInput);
        EXPECT_DOUBLE_EQ(cmd.thrust_main_n, p.WeightN());
        const double yaw = field == 21 ? 0.0 : 0.4;
        EXPECT_EQ(cmd.euler_desired_rad, Vec3(0.0, 0.0, yaw)) << "field " << field;
        EXPECT_EQ(cmd.yaw_rate_desired_radps, 0.0);
        EXPECT_EQ(cmd.force_direction, Vec2::Zero());
      }
    }
    EXPECT_EQ(mpc.Update(TranslationalMeasurement{}, ReferenceSample{}, nullptr), ControlStatus::kInvalidInput);
    // Huge but finite inputs that overflow the arithmetic also end in the safe output, never in NaN commands.
    TranslationalMeasurement huge;
    huge.position_ned_m = Vec3(1e308, -1e308, 1e308);
    huge.velocity_ned_mps = Vec3(1e308, 1e308, -1e308);
    ReferenceSample ref;
    ref.position_ned_m = Vec3(-1e308, 1e308, -1e308);
    OuterLoopCommand cmd;
    const ControlStatus status = mpc.Update(huge, ref, &cmd);
    EXPECT_TRUE(std::isfinite(cmd.thrust_main_n) && cmd.euler_desired_rad.allFinite());
    if (status == ControlStatus::kInvalidInput) {
      EXPECT_DOUBLE_EQ(cmd.thrust_main_n, p.WeightN());
    }
  }
}

TEST(OuterLoopMpc, InvalidSettingsAreRejectedNamingTheField) {
  const HelicopterParameters p;
  const auto message = [&](const OuterLoopMpcSettings& s) -> std::string {
    try {
      OuterLoopMpc mpc(p, s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  OuterLoopMpcSettings s;
  s.height.control_horizon = 6;  // > N2z = 5
  EXPECT_NE(message(s).find("control_horizon"), std::string::npos) << message(s);
  s = {};
  s.horizontal.input_weight = 0.0;
  EXPECT_NE(message(s).find("input_weight"), std::string::npos);
  s = {};
  s.tilt_max_rad = kPi / 2.0;
  EXPECT_NE(message(s).find("tilt_max_rad"), std::string::npos);
  s = {};
  s.sample_time_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(s).find("sample_time_s"), std::string::npos);
  s = {};
  s.thrust_max_n = s.thrust_min_n;
  EXPECT_NE(message(s).find("thrust_max_n"), std::string::npos);
  s = {};
  s.qp_max_disk_passes = 0;
  EXPECT_NE(message(s).find("qp_max_disk_passes"), std::string::npos);
  s = {};
  s.terminal_weight = TerminalWeight::kLqr;
  s.horizontal.state_weight(2) = 0.0;  // y position unweighted: the LQR problem is not detectable
  EXPECT_NE(message(s).find("terminal_weight"), std::string::npos) << message(s);
  s.terminal_weight = TerminalWeight::kNone;  // the paper's MPC accepts it (S stays positive definite)
  EXPECT_EQ(message(s), "");
  EXPECT_EQ(message(OuterLoopMpcSettings{}), "");
}

// ---------------------------------------------------------------------------------------------------------------
// kReference: B(k+i|k) from the reference thrust vector at a_r + i Delta t j_r

TEST(OuterLoopMpc, ReferenceGainSourceUsesTheExtrapolatedReferenceThrustVector) {
  const HelicopterParameters p;
  std::mt19937_64 rng(308);
  OuterLoopMpcSettings s;
  s.input_gain_source = InputGainSource::kReference;
  OuterLoopMpc mpc(p, s);
  PredictionModel height(HeightPredictionSpec(s, p)), horizontal(HorizontalPredictionSpec(s, p));
  for (int trial = 0; trial < 100; ++trial) {
    ReferenceSample ref;
    ref.acceleration_ned_mps2 = test::RandomVec3(rng, -2.0, 2.0);
    ref.jerk_ned_mps3 = test::RandomVec3(rng, -3.0, 3.0);
    TranslationalMeasurement meas;
    meas.position_ned_m = test::RandomVec3(rng, -0.5, 0.5);
    meas.velocity_ned_mps = test::RandomVec3(rng, -0.5, 0.5);
    OuterLoopCommand cmd;
    ASSERT_EQ(mpc.Update(meas, ref, &cmd), ControlStatus::kOk)
        << "trial " << trial << ": thrust " << cmd.thrust_main_n << " N, force direction "
        << cmd.force_direction.transpose();
    // The rule written out: at step i, T_Mr and c_theta_r c_phi_r of m (g e3 - a_r - i dt j_r).
    for (int i = 0; i < 10; ++i) {
      const Vec3 thrust_vector = p.mass_kg * (Vec3(0, 0, p.gravity_mps2) - ref.acceleration_ned_mps2 -
                                              i * s.sample_time_s * ref.jerk_ned_mps3);
      if (i < 5)
        height.SetInputGain(
            i, HeightErrorInputMatrix(s.sample_time_s, p.mass_kg, thrust_vector.z() / thrust_vector.norm()));
      horizontal.SetInputGain(i, HorizontalErrorInputMatrix(s.sample_time_s, p.mass_kg, thrust_vector.norm()));
    }
    height.Update();
    horizontal.Update();
    VectorXd uz(height.num_moves()), uxy(horizontal.num_moves());
    height.Solve(Eigen::Vector2d(meas.position_ned_m.z(), meas.velocity_ned_mps.z()), uz);
    horizontal.Solve(Eigen::Vector4d(meas.position_ned_m.x(), meas.velocity_ned_mps.x(), meas.position_ned_m.y(),
                                     meas.velocity_ned_mps.y()),
                     uxy);
    const ReferenceInputs ff = ComputeReferenceInputs(p, ref.acceleration_ned_mps2);
    EXPECT_NEAR(cmd.thrust_main_n, ff.thrust_n + uz(0), kThrustTol);
    EXPECT_LE((cmd.force_direction - (ff.force_direction + uxy.head<2>())).lpNorm<Eigen::Infinity>(), kFastPathTol);
  }
}

}  // namespace
}  // namespace helitrack
