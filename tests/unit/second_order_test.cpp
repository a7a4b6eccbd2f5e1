// The second-order tools of the error-state EKF against analytic oracles: the moments of a quadratic function of a
// Gaussian (Isserlis' theorem), the same moments against a seeded Monte Carlo for a non-polynomial function, and
// the azimuth's gradient and Hessian against central differences of the exact rotation.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/math/second_order_moments.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

// y_k = a_k . x + x^T B_k x / 2 with x ~ N(0, S), S diagonal:
//   E[y_k] = tr(B_k S) / 2,  Cov(y_k, y_l) = a_k^T S a_l + tr(B_k S B_l S) / 2,  Cov(y_k, x) = a_k^T S.
// The B_k have off-diagonal terms, the products of two inputs that a sigma-point set along the axes misses.
TEST(SecondOrderMoments, AreExactForAQuadraticFunctionOfAGaussian) {
  const Vec3 sigma(0.3, 1.7, 0.05);
  const Mat3 s = sigma.array().square().matrix().asDiagonal();
  Eigen::Matrix<double, 2, 3> a;
  a << 1.0, -2.0, 0.5, 0.0, 3.0, -1.0;
  Mat3 b0, b1;
  b0 << 2.0, 0.7, -0.3, 0.7, -1.0, 0.4, -0.3, 0.4, 5.0;
  b1 << 0.0, 1.5, 0.0, 1.5, 0.2, -2.0, 0.0, -2.0, 0.0;
  const auto f = [&](const Vec3& x) {
    return Vec2(a.row(0).dot(x) + 0.5 * x.dot(b0 * x), a.row(1).dot(x) + 0.5 * x.dot(b1 * x));
  };
  Eigen::Matrix<double, 2, 3> cross;
  const SecondOrderMoments<2> m = SecondOrderMomentsOf<3, 2>(f, sigma, &cross);
  const Mat3* b[2] = {&b0, &b1};
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(m.mean[k], 0.5 * (*b[k] * s).trace(), 1e-12) << k;
    for (int l = 0; l < 2; ++l) {
      const double expected = a.row(k).dot(s * a.row(l).transpose()) + 0.5 * (*b[k] * s * *b[l] * s).trace();
      EXPECT_NEAR(m.covariance(k, l), expected, 1e-9 * std::abs(expected) + 1e-12) << k << l;
    }
  }
  const Eigen::Matrix<double, 2, 3> expected_cross = a * s;
  EXPECT_LT((cross - expected_cross).norm(), 1e-12);
}

// A smooth non-polynomial function of small inputs against 10^6 seeded antithetic pairs (x and -x: the linear
// part's sampling noise cancels in the mean, so the second-order shift itself is measured, not buried).
TEST(SecondOrderMoments, MatchAMonteCarloOfASmoothFunction) {
  const Vec2 sigma(0.05, 0.08);
  const auto f = [](const Vec2& x) {
    return Vec2(std::atan2(std::sin(x.x()) + 0.3, std::cos(x.y())), std::exp(x.x() * x.y()));
  };
  const SecondOrderMoments<2> m = SecondOrderMomentsOf<2, 2>(f, sigma);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  constexpr int kPairs = 1000000;
  Vec2 mean = Vec2::Zero();
  Mat2 second = Mat2::Zero();
  for (int i = 0; i < kPairs; ++i) {
    const double x0 = sigma.x() * n(rng);
    const double x1 = sigma.y() * n(rng);
    for (const double sign : {1.0, -1.0}) {
      const Vec2 y = f(sign * Vec2(x0, x1));
      mean += y / (2.0 * kPairs);
      second += y * y.transpose() / (2.0 * kPairs);
    }
  }
  const Mat2 covariance = second - mean * mean.transpose();
  const Vec2 f0 = f(Vec2::Zero());
  // First output: a second-order mean shift of 2.4e-4, to 6 % (its fourth-order remainder is ~1e-5).
  EXPECT_NEAR(m.mean.x() - f0.x(), mean.x() - f0.x(), 0.06 * std::abs(mean.x() - f0.x()));
  // Second output, 1 + x0 x1 + (x0 x1)^2 / 2: no second-order shift (the true one, sigma0^2 sigma1^2 / 2, is fourth
  // order), and a variance sigma0^2 sigma1^2 that is all the mixed product's.
  EXPECT_EQ(m.mean.y(), f0.y());
  EXPECT_NEAR(m.covariance(1, 1), sigma.x() * sigma.x() * sigma.y() * sigma.y(), 1e-3 * m.covariance(1, 1));
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(m.covariance(k, k), covariance(k, k), 0.02 * covariance(k, k)) << k;
}

double Azimuth(const Vec3& a, const Vec3& x) {
  const double angle = x.norm();
  const Vec3 q = angle > 0.0 ? Eigen::AngleAxisd(angle, x / angle) * a : a;
  return std::atan2(q.y(), q.x());
}

TEST(HeadingSensitivity, MatchesCentralDifferencesOfTheExactAzimuth) {
  std::mt19937_64 rng(3);
  constexpr double kStep = 1e-4;
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 a = test::RandomVec3(rng, -1.0, 1.0);
    if (a.head<2>().norm() < 0.2) continue;
    const HeadingSensitivity s = AzimuthOfRotatedVector(a);
    for (int i = 0; i < 3; ++i) {
      const Vec3 ei = Vec3::Unit(i) * kStep;
      const double fd_gradient = (Azimuth(a, ei) - Azimuth(a, -ei)) / (2.0 * kStep);
      EXPECT_NEAR(s.gradient[i], fd_gradient, 1e-6 * (1.0 + std::abs(fd_gradient))) << trial << i;
      for (int j = 0; j < 3; ++j) {
        const Vec3 ej = Vec3::Unit(j) * kStep;
        const double fd = (Azimuth(a, ei + ej) - Azimuth(a, ei - ej) - Azimuth(a, ej - ei) + Azimuth(a, -ei - ej)) /
                          (4.0 * kStep * kStep);
        EXPECT_NEAR(s.hessian(i, j), fd, 1e-5 * (1.0 + std::abs(fd))) << trial << i << j;
      }
    }
  }
}

// The two heading innovations as the filter forms them (FuseMagnetometer, FuseYaw), against central differences in
// the attitude error dtheta (R_true = Exp(dtheta) R): the signs of gradient and Hessian are the filter's.
void ExpectSecondOrderOf(const std::function<double(const Vec3&)>& innovation, const HeadingSensitivity& s) {
  constexpr double kStep = 1e-4;
  for (int i = 0; i < 3; ++i) {
    const Vec3 ei = Vec3::Unit(i) * kStep;
    const double g = (innovation(ei) - innovation(-ei)) / (2.0 * kStep);
    EXPECT_NEAR(s.gradient[i], g, 1e-6 * (1.0 + std::abs(g))) << i;
    for (int j = 0; j < 3; ++j) {
      const Vec3 ej = Vec3::Unit(j) * kStep;
      const double h = (innovation(ei + ej) - innovation(ei - ej) - innovation(ej - ei) + innovation(-ei - ej)) /
                       (4.0 * kStep * kStep);
      EXPECT_NEAR(s.hessian(i, j), h, 1e-5 * (1.0 + std::abs(h))) << i << j;
    }
  }
}

Mat3 Exp(const Vec3& x) {
  const double angle = x.norm();
  return angle > 0.0 ? Eigen::AngleAxisd(angle, x / angle).toRotationMatrix() : Mat3::Identity();
}

TEST(HeadingSensitivity, IsTheFiltersMagnetometerAndYawInnovationToSecondOrder) {
  const Vec3 field(2.1e-5, -0.6e-5, 4.4e-5);
  const auto mag = [&](const Vec3& dtheta) {
    const Vec3 predicted = Exp(-dtheta) * field;  // R m_b with R = Exp(-dtheta) R_true
    return std::atan2(field.y(), field.x()) - std::atan2(predicted.y(), predicted.x());
  };
  ExpectSecondOrderOf(mag, MagnetometerHeadingSensitivity(field));
  const Mat3 r = RotationBodyToNed(Vec3(0.2, -0.15, 2.5));
  const auto yaw = [&](const Vec3& dtheta) {
    const Mat3 r_true = Exp(dtheta) * r;
    return std::atan2(r_true(1, 0), r_true(0, 0)) - std::atan2(r(1, 0), r(0, 0));
  };
  ExpectSecondOrderOf(yaw, YawSensitivity(r));
}

}  // namespace
}  // namespace helitrack
