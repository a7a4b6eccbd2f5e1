#include "helitrack/model/trim.hpp"

#include <Eigen/LU>
#include <cmath>

namespace helitrack {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// Unknowns z = (T_M, T_T, a, b, phi, theta).
PlantState TrimState(const Vec6& z, double yaw_rad) {
  PlantState s;
  s.euler_rad = Vec3(z[4], z[5], yaw_rad);
  return s;
}

RotorInputs TrimInputs(const Vec6& z) { return RotorInputs{z[0], z[1], z[2], z[3]}; }

Vec6 Residual(const HelicopterParameters& p, const PlantOptions& o, const Vec6& z, double yaw_rad) {
  const PlantState dx = PlantDerivative(p, o, TrimState(z, yaw_rad), TrimInputs(z), Disturbance{});
  Vec6 r;
  r << dx.velocity_ned_mps, dx.omega_body_radps;
  return r;
}

}  // namespace

HoverTrim SolveHoverTrim(const HelicopterParameters& p, ForceModel model, const TrimOptions& options) {
  PlantOptions plant;
  plant.force_model = model;
  Vec6 z;
  z << p.WeightN(), 0.0, 0.0, 0.0, 0.0, 0.0;
  HoverTrim trim;
  Vec6 r = Residual(p, plant, z, options.yaw_rad);
  for (trim.iterations = 0; trim.iterations < options.max_iterations && r.norm() > options.tolerance;
       ++trim.iterations) {
    Mat6 jacobian;
    for (int j = 0; j < 6; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
      Vec6 zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      jacobian.col(j) = (Residual(p, plant, zp, options.yaw_rad) - Residual(p, plant, zm, options.yaw_rad)) / (2 * h);
    }
    z -= jacobian.partialPivLu().solve(r);
    r = Residual(p, plant, z, options.yaw_rad);
  }
  trim.inputs = TrimInputs(z);
  trim.roll_rad = z[4];
  trim.pitch_rad = z[5];
  trim.residual_norm = r.norm();
  trim.converged = std::isfinite(trim.residual_norm) && trim.residual_norm <= 100.0 * options.tolerance;
  return trim;
}

}  // namespace helitrack
