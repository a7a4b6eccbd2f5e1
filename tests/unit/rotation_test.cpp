// Attitude kinematics, eqs (5)-(6) and the gamma = H^-1 of Section IV.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "helitrack/math/rk4.hpp"
#include "helitrack/math/rotation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr int kTrials = 1000;
constexpr double kOrthonormalityTol = 1e-14;

Vec3 RandomAttitude(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> roll(-kPi, kPi), pitch(-1.4, 1.4), yaw(-kPi, kPi);
  return test::DrawLastFirst<Vec3>([&](int i) { return i == 0 ? roll(rng) : i == 1 ? pitch(rng) : yaw(rng); });
}

TEST(Rotation, IsOrthonormalWithUnitDeterminant) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < kTrials; ++i) {
    const Mat3 r = RotationBodyToNed(RandomAttitude(rng));
    EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), kOrthonormalityTol);
    EXPECT_NEAR(r.determinant(), 1.0, kOrthonormalityTol);
  }
}

TEST(Rotation, IsTheZyxProductOfElementaryRotations) {
  // Independent construction: R = Rz(psi) Ry(theta) Rx(phi).
  std::mt19937_64 rng(2);
  for (int i = 0; i < 100; ++i) {
    const Vec3 eta = RandomAttitude(rng);
    const Mat3 expected = (Eigen::AngleAxisd(eta.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(eta.y(), Vec3::UnitY()) *
                           Eigen::AngleAxisd(eta.x(), Vec3::UnitX()))
                              .toRotationMatrix();
    EXPECT_LT((RotationBodyToNed(eta) - expected).norm(), 1e-14);
    EXPECT_LT((EulerFromRotation(expected) - eta).norm(), 1e-12);
  }
}

TEST(Rotation, EulerRateMatrixMatchesFiniteDifferencesOfIntegratedRotation) {
  // Integrate Rdot = R [omega]x over a short time from R(eta), read the Euler angles back, and difference them.
  std::mt19937_64 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Vec3 eta = RandomAttitude(rng);
    const Vec3 omega = test::RandomVec3(rng, -2.0, 2.0);
    const double h = test::FiniteDifferenceStep();
    const auto rotate = [&](double dt) {
      const Mat3 r0 = RotationBodyToNed(eta);
      // Exact body-rate rotation over dt: R(dt) = R0 exp([omega]x dt).
      const Mat3 step = Eigen::AngleAxisd(omega.norm() * dt, omega.normalized()).toRotationMatrix();
      return EulerFromRotation(r0 * step);
    };
    Vec3 forward = rotate(h), backward = rotate(-h);
    for (int k = 0; k < 3; ++k) {  // unwrap angles across +-pi
      forward[k] = eta[k] + WrapAngle(forward[k] - eta[k]);
      backward[k] = eta[k] + WrapAngle(backward[k] - eta[k]);
    }
    const Vec3 euler_rate_fd = (forward - backward) / (2.0 * h);
    const Vec3 euler_rate = EulerRateMatrix(eta) * omega;
    const double scale = 1.0 / std::pow(std::cos(eta.y()), 3);  // H grows as 1/cos(theta)
    EXPECT_LT((euler_rate - euler_rate_fd).norm(), 1e-7 * scale * (1.0 + omega.norm())) << "eta " << eta.transpose();
  }
}

TEST(Rotation, InverseEulerRateMatrixAndItsDerivative) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < kTrials; ++i) {
    const Vec3 eta = RandomAttitude(rng);
    const Vec3 eta_dot = test::RandomVec3(rng, -3.0, 3.0);
    EXPECT_LT((EulerRateMatrixInverse(eta) * EulerRateMatrix(eta) - Mat3::Identity()).norm(),
              1e-12 / std::pow(std::cos(eta.y()), 2));
    // d/dt gamma(eta(t)) along eta(t) = eta + t eta_dot, by central differences.
    const double h = test::FiniteDifferenceStep();
    const Mat3 fd = (EulerRateMatrixInverse(eta + h * eta_dot) - EulerRateMatrixInverse(eta - h * eta_dot)) / (2 * h);
    EXPECT_LT((EulerRateMatrixInverseDot(eta, eta_dot) - fd).norm(), 1e-8 * (1.0 + eta_dot.squaredNorm()));
  }
}

TEST(Rotation, WrapAngleIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3.0 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.3), -0.3, 1e-15);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  for (int i = 0; i < kTrials; ++i) {
    const double x = u(rng);
    const double w = WrapAngle(x);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(x - w, 2.0 * kPi), 0.0, 1e-12);
  }
}

TEST(Rk4, IsFourthOrderOnALinearOde) {
  // x' = -x: the global error after a fixed time falls by 2^4 when the step halves.
  const auto f = [](double, double x) { return -x; };
  const auto error = [&](int steps) {
    double x = 1.0;
    const double h = 1.0 / steps;
    for (int i = 0; i < steps; ++i) x = Rk4Step(f, i * h, x, h);
    return std::abs(x - std::exp(-1.0));
  };
  const double ratio = error(20) / error(40);
  EXPECT_NEAR(ratio, 16.0, 0.5);
}

}  // namespace
}  // namespace helitrack
