// dlib::mpc as an independent oracle for helitrack's MPC: on the horizontal subsystem of eqs (22)-(24)
// with NF = N2 = 10, Delta t = 0.1 s, Q = (5, 15, 5, 15), R = 85 and a box so wide it is inactive, dlib's first
// move equals helitrack's (fast scaled-gain path and textbook eq (26)) to 1e-6 at seeded states and thrusts.
// dlib minimises sum_i 0.5 x_{i+1}'Q x_{i+1} + 0.5 u_i'R u_i, x_{i+1} = A x_i + B u_i + C (C = 0, target 0): half of
// eq (24), the same minimiser, computed by a different algorithm (coordinate descent, then accelerated projected
// gradient on the uncondensed problem) from code written by someone else.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <dlib/control.h>
#include <random>

#include "helitrack/control/outer_loop_mpc.hpp"
#include "helitrack/control/prediction_model.hpp"
#include "helitrack/model/parameters.hpp"
#include "support/dlib_bridge.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr int kHorizon = 10;                 // NF = N2 (dlib has a single horizon)
constexpr double kSampleTimeS = 0.1;         // Delta t
constexpr double kInputWeight = 85.0;        // R_xy of Section V
constexpr double kBox = 1e3;                 // dlib's bounds, far outside every move below (checked)
// dlib stops when its largest gradient component is below eps; its Hessian is >= R I = 85 I, so its moves are within
// eps / 85 ~ 1.2e-9 of the minimiser. helitrack's solutions are exact to round-off (~1e-14 here).
constexpr double kDlibEpsilon = 1e-7;
constexpr unsigned long kDlibMaxIterations = 1000000;
constexpr double kAgreementTol = 1e-6;       // acceptance tolerance on the first move
constexpr int kStates = 12;

using DlibMpc = dlib::mpc<4, 2, kHorizon>;

PredictionModelSpec Spec() {
  PredictionModelSpec spec;
  spec.state_matrix = HorizontalErrorStateMatrix(kSampleTimeS);
  spec.num_inputs = 2;
  spec.cost_horizon = kHorizon;
  spec.control_horizon = kHorizon;
  spec.state_weight = Eigen::Vector4d(5.0, 15.0, 5.0, 15.0);
  spec.input_weight = kInputWeight;
  return spec;
}

// A fresh (cold-started) dlib solve of the problem with input matrix b at state x: its first move.
Eigen::Vector2d DlibFirstMove(const Eigen::Matrix<double, 4, 2>& b, const Eigen::Vector4d& x) {
  const PredictionModelSpec spec = Spec();
  test::DlibMpcProblem problem;
  problem.state_matrix = spec.state_matrix;
  problem.input_matrix = b;
  problem.state_weight = spec.state_weight;
  problem.input_weight = Eigen::Vector2d::Constant(kInputWeight);
  problem.lower = Eigen::Vector2d::Constant(-kBox);
  problem.upper = Eigen::Vector2d::Constant(kBox);
  problem.epsilon = kDlibEpsilon;
  problem.max_iterations = kDlibMaxIterations;
  DlibMpc mpc = test::MakeDlibMpc<4, 2, kHorizon>(problem);
  return test::FromDlib(mpc(test::ToDlib<4, 1>(x)));
}

TEST(DlibMpcOracle, FirstMoveOfHorizontalSubsystemEqualsDlibMpcAtSeededStatesAndThrusts) {
  const HelicopterParameters params;
  PredictionModel unit(Spec());
  unit.SetConstantInputGain(HorizontalErrorInputMatrix(kSampleTimeS, params.mass_kg, 1.0));
  unit.Update();
  const ScaledGainMpc fast(unit);  // the path OuterLoopMpc runs, B = T_M B0
  PredictionModel textbook(Spec());

  std::mt19937_64 rng(6006);
  std::uniform_real_distribution<double> position(-2.0, 2.0), velocity(-1.5, 1.5), thrust_factor(0.7, 1.3);
  double largest_move = 0.0;
  for (int trial = 0; trial < kStates; ++trial) {
    // Hover thrust first, then thrusts around it (the fast path's scale).
    const double thrust = params.WeightN() * (trial == 0 ? 1.0 : thrust_factor(rng));
    const auto x = test::DrawLastFirst<Eigen::Vector4d>([&](int i) { return i % 2 == 0 ? position(rng) : velocity(rng); });
    const Eigen::Matrix<double, 4, 2> b = HorizontalErrorInputMatrix(kSampleTimeS, params.mass_kg, thrust);

    const Eigen::Vector2d oracle = DlibFirstMove(b, x);
    Eigen::Vector2d fast_move;
    fast.FirstMove(x.data(), thrust, fast_move.data());
    textbook.SetConstantInputGain(b);
    textbook.Update();
    Eigen::VectorXd moves(textbook.num_moves());
    textbook.Solve(x, moves);

    EXPECT_LE((fast_move - oracle).cwiseAbs().maxCoeff(), kAgreementTol) << "trial " << trial;
    EXPECT_LE((moves.head<2>() - oracle).cwiseAbs().maxCoeff(), kAgreementTol) << "trial " << trial;
    // The problem must be non-trivial (a zero move would agree with anything) and the box inactive.
    EXPECT_GT(oracle.cwiseAbs().maxCoeff(), 100.0 * kAgreementTol) << "trial " << trial;
    largest_move = std::max(largest_move, moves.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(largest_move, 1e-3 * kBox);
}

}  // namespace
}  // namespace helitrack
