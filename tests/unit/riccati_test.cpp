// The discrete algebraic Riccati equation (math/riccati.hpp), used for the LQR terminal weight of the outer loop:
// checked against the one-step value iteration P <- Q + A'PA - A'PB (R + B'PB)^-1 B'PA (test_util), against
// the equation itself, and on the problems it must reject.
#include "helitrack/math/riccati.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <stdexcept>

#include "test_util.hpp"

namespace helitrack {
namespace {

using Eigen::MatrixXd;

constexpr double kResidualTolerance = 1e-12;  // DARE residual relative to max |P|
constexpr double kOracleTolerance = 1e-9;     // against the value iteration, relative

TEST(Riccati, DoublingSolvesTheDareAndMatchesValueIterationOnRandomSystems) {
  std::mt19937_64 rng(1971);
  int unstable_open_loop = 0, max_doublings = 0;
  double worst_residual = 0.0, worst_oracle = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 4, m = 1 + trial % 2;
    const MatrixXd a = test::RandomMatrix(rng, n, n, -1.0, 1.0);
    const MatrixXd b = test::RandomMatrix(rng, n, m, -1.0, 1.0);  // random B: controllable with probability 1
    const MatrixXd c = test::RandomMatrix(rng, n, n, -1.0, 1.0);
    const MatrixXd q = c.transpose() * c + 1e-3 * MatrixXd::Identity(n, n);
    const MatrixXd d = test::RandomMatrix(rng, m, m, -1.0, 1.0);
    const MatrixXd r = d.transpose() * d + 0.1 * MatrixXd::Identity(m, m);
    unstable_open_loop += test::SpectralRadius(a) > 1.0 ? 1 : 0;
    const RiccatiSolution sol = SolveDiscreteRiccati(a, b, q, r);
    max_doublings = std::max(max_doublings, sol.iterations);
    const MatrixXd& p = sol.cost_to_go;
    const MatrixXd residual =
        q + a.transpose() * p * a -
        a.transpose() * p * b * (r + b.transpose() * p * b).ldlt().solve(b.transpose() * p * a) - p;
    const double scale = p.cwiseAbs().maxCoeff();
    worst_residual = std::max(worst_residual, residual.cwiseAbs().maxCoeff() / scale);
    worst_oracle = std::max(worst_oracle, (p - test::DareByValueIteration(a, b, q, r)).cwiseAbs().maxCoeff() / scale);
    EXPECT_LT(test::SpectralRadius(a - b * sol.gain), 1.0) << "the LQR law must stabilise, trial " << trial;
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<MatrixXd>(p).eigenvalues().minCoeff(), 0.0);
    EXPECT_NEAR(sol.residual, residual.cwiseAbs().maxCoeff() / std::max(1.0, scale), 1e-12);
  }
  std::printf("[riccati] 200 random systems (%d open-loop unstable): DARE residual worst %.2e, vs value iteration "
              "worst %.2e, at most %d doubling steps\n", unstable_open_loop, worst_residual, worst_oracle,
              max_doublings);
  EXPECT_LT(worst_residual, kResidualTolerance);
  EXPECT_LT(worst_oracle, kOracleTolerance);
  EXPECT_GT(unstable_open_loop, 20);  // the random set does include systems that need the feedback
}

TEST(Riccati, DoubleIntegratorMatchesTheClosedForm) {
  // Scalar check with a known answer: A = 1, B = 1, Q = q, R = r gives P^2 - q P - q r = 0, P = (q + sqrt(q^2 +
  // 4 q r)) / 2.
  const double q = 3.0, r = 7.0;
  const RiccatiSolution sol = SolveDiscreteRiccati(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Constant(1, 1, 1.0),
                                                   MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
  EXPECT_NEAR(sol.cost_to_go(0, 0), 0.5 * (q + std::sqrt(q * q + 4.0 * q * r)), 1e-13);
  EXPECT_NEAR(sol.gain(0, 0), sol.cost_to_go(0, 0) / (r + sol.cost_to_go(0, 0)), 1e-13);
}

TEST(Riccati, RejectsProblemsWithoutAStabilisingSolutionNamingTheReason) {
  const MatrixXd a = (MatrixXd(2, 2) << 1.2, 0.0, 0.0, 0.5).finished();
  const MatrixXd b = (MatrixXd(2, 1) << 0.0, 1.0).finished();  // the unstable mode 1.2 is not reachable
  const MatrixXd q = MatrixXd::Identity(2, 2), r = MatrixXd::Identity(1, 1);
  const auto message = [](auto&& call) {
    try {
      call();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([&] { SolveDiscreteRiccati(a, b, q, r); }).find("stabilis"), std::string::npos);
  // A double integrator whose position Q does not see: P converges (velocity cost only) but its law leaves the
  // position mode at eigenvalue 1, so it is not the stabilising solution.
  const MatrixXd integrator = (MatrixXd(2, 2) << 1.0, 0.1, 0.0, 1.0).finished();
  const MatrixXd velocity_only = (MatrixXd(2, 2) << 0.0, 0.0, 0.0, 1.0).finished();
  EXPECT_NE(message([&] { SolveDiscreteRiccati(integrator, b, velocity_only, r); }).find("stabilis"),
            std::string::npos);
  EXPECT_NE(message([&] { SolveDiscreteRiccati(a, b, (MatrixXd(2, 2) << 1, 2, 0, 1).finished(), r); }).find("Q"),
            std::string::npos);
  EXPECT_NE(message([&] { SolveDiscreteRiccati(a, b, q, MatrixXd::Constant(1, 1, -1.0)); }).find("R"),
            std::string::npos);
  EXPECT_NE(message([&] { SolveDiscreteRiccati(a, b, -q, r); }).find("semidefinite"), std::string::npos);
  EXPECT_NE(message([&] { SolveDiscreteRiccati(a, MatrixXd::Ones(3, 1), q, r); }).find("sizes"), std::string::npos);
  MatrixXd nan_a = a;
  nan_a(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message([&] { SolveDiscreteRiccati(nan_a, b, q, r); }).find("finite"), std::string::npos);
}

}  // namespace
}  // namespace helitrack
