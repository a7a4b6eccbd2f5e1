// The box QP solver allocates only in its constructor: Solve() (cold, warm, and every failure path) allocates
// nothing.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <random>

#include "allocation_counter.hpp"
#include "helitrack/math/box_qp.hpp"

namespace helitrack {
namespace {

TEST(BoxQpAllocation, SolveAllocatesNothing) {
  constexpr int kSize = 40;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd a(kSize, kSize);
  for (int j = 0; j < kSize; ++j)
    for (int i = 0; i < kSize; ++i) a(i, j) = normal(rng);
  const Eigen::MatrixXd h = a * a.transpose() + Eigen::MatrixXd::Identity(kSize, kSize);
  Eigen::VectorXd g(kSize);
  for (int i = 0; i < kSize; ++i) g(i) = 20.0 * normal(rng);  // large enough that many bounds are active
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(kSize, -1.0);
  const Eigen::VectorXd hi = Eigen::VectorXd::Constant(kSize, 1.0);
  Eigen::VectorXd crossed_hi = hi;
  crossed_hi(7) = -2.0;
  const Eigen::VectorXd g_next = g + 0.5 * Eigen::VectorXd::Ones(kSize);
  Eigen::VectorXd bad_g = g;
  bad_g(3) = std::numeric_limits<double>::quiet_NaN();
  // Fixed-size data and blocks bind to Eigen::Ref without a copy. (An expression such as g + d would be evaluated
  // into a temporary by the caller: not the solver's allocation, so none is passed here.)
  const Eigen::Matrix<double, 12, 12> h12 = h.topLeftCorner<12, 12>();
  Eigen::Matrix<double, 12, 1> x12 = Eigen::Matrix<double, 12, 1>::Zero();

  BoxQpSolver solver(kSize);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(kSize);
  BoxQpInfo info;
  ASSERT_EQ(solver.Solve(h, g, lo, hi, x, &info), BoxQpStatus::kOptimal);  // warm-up
  ASSERT_GT(info.active_set_size, 5);
  {
    test::AllocationScope scope;
    x.setZero();
    solver.Solve(h, g, lo, hi, x, &info);                              // cold
    solver.Solve(h, g_next, lo, hi, x, &info);                         // warm
    solver.Solve(h, g, lo, crossed_hi, x, &info);                      // infeasible
    solver.Solve(h, bad_g, lo, hi, x, &info);                          // invalid
    solver.Solve(h12, g.head<12>(), lo.head<12>(), hi.head<12>(), x12, &info);
    solver.Solve(h.topLeftCorner(20, 20), g.head(20), lo.head(20), hi.head(20), x.head(20), &info);
    EXPECT_EQ(scope.Allocations(), 0u);
  }
}

}  // namespace
}  // namespace helitrack
