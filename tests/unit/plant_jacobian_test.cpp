// The plant's exact Jacobians (model/plant_jacobian.hpp): against central differences of PlantDerivative at random
// states of every plant option, and against the paper's own first-order expansions at hover (eq 13's torque-input
// map, eq 2's tilt-to-acceleration gain).
#include "helitrack/model/plant_jacobian.hpp"

#include <gtest/gtest.h>

#include <random>

#include "helitrack/model/actuators.hpp"
#include "helitrack/model/plant_derivative.hpp"
#include "helitrack/model/rotor_forces.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack {
namespace {

// Central differences with h = 1e-6 (scaled by the coordinate) on a smooth function of O(1e3) curvature: truncation
// ~h^2 f''' and rounding ~eps f / h are both below 1e-6 of the entry's scale.
constexpr double kCentralDifferenceRelTol = 1e-6;

struct OptionCase {
  const char* name;
  PlantOptions options;
};

std::vector<OptionCase> EveryOptionSet() {
  std::vector<OptionCase> cases;
  for (const ForceModel model : {ForceModel::kPaper, ForceModel::kFull}) {
    PlantOptions bare;
    bare.force_model = model;
    PlantOptions all = bare;
    all.rotor_flapping = all.flapping_rate_coupling = all.servo_dynamics = all.fuselage_drag = true;
    PlantOptions flapping_only = bare;
    flapping_only.rotor_flapping = true;
    const bool paper = model == ForceModel::kPaper;
    cases.push_back({paper ? "paper" : "full", bare});
    cases.push_back({paper ? "paper+flapping" : "full+flapping", flapping_only});
    cases.push_back({paper ? "paper+all" : "full+all", all});
  }
  return cases;
}

// A state and command away from every kink (servo rate and position limits, zero thrust), with wind so that the drag
// sees a non-zero air velocity.
struct Point {
  PlantState state;
  RotorInputs commands;
  Disturbance disturbance;
};

Point RandomPoint(const HelicopterParameters& p, const PlantOptions& o, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const auto vec = [&](int n, double scale) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = scale * unit(*rng);
    return v;
  };
  Point point;
  PlantState& x = point.state;
  x.position_ned_m = vec(3, 10.0);
  x.velocity_ned_mps = vec(3, 5.0);
  x.euler_rad = Vec3(0.8 * unit(*rng), 0.8 * unit(*rng), 3.0 * unit(*rng));
  x.omega_body_radps = vec(3, 1.5);
  x.flap_rad = vec(2, 0.8 * p.tilt_max_rad);
  x.servo_position = Vec4(p.WeightN() * (1.0 + 0.3 * unit(*rng)), 0.8 * p.thrust_tail_max_n * unit(*rng),
                          0.8 * p.tilt_max_rad * unit(*rng), 0.8 * p.tilt_max_rad * unit(*rng));
  const PlantDynamicsParameters& f = o.dynamics;
  x.servo_rate = 0.5 * Vec4(f.servo_rate_limit_thrust_main_nps * unit(*rng), f.servo_rate_limit_thrust_tail_nps *
                                                                                 unit(*rng),
                            f.servo_rate_limit_tilt_radps * unit(*rng), f.servo_rate_limit_tilt_radps * unit(*rng));
  point.commands = RotorInputs{p.WeightN() * (1.0 + 0.3 * unit(*rng)), 0.8 * p.thrust_tail_max_n * unit(*rng),
                               0.8 * p.tilt_max_rad * unit(*rng), 0.8 * p.tilt_max_rad * unit(*rng)};
  point.disturbance.wind_kinematic_ned_mps = vec(3, 2.0);
  point.disturbance.wind_air_ned_mps = vec(3, 8.0);
  point.disturbance.force_body_n = vec(3, 5.0);
  point.disturbance.torque_body_nm = vec(3, 1.0);
  return point;
}

TEST(PlantJacobian, EqualsCentralDifferencesAtRandomStatesOfEveryOption) {
  const HelicopterParameters p;
  std::mt19937_64 rng(20261222);
  for (const OptionCase& c : EveryOptionSet()) {
    for (int trial = 0; trial < 20; ++trial) {
      const Point point = RandomPoint(p, c.options, &rng);
      const PlantJacobians exact = PlantJacobiansAt(p, c.options, point.state, point.commands, point.disturbance);
      const auto f = [&](const PlantStateVector& x, const Vec4& u) {
        return PlantStateAsVector(PlantDerivative(p, c.options, PlantStateFromVector(x), RotorInputsFromVector(u),
                                                  point.disturbance));
      };
      const PlantStateVector x0 = PlantStateAsVector(point.state);
      const Vec4 u0 = RotorInputsAsVector(point.commands);
      Eigen::Matrix<double, kPlantStateDimension, kPlantStateDimension + kRotorInputDimension> differences;
      for (int j = 0; j < kPlantStateDimension + kRotorInputDimension; ++j) {
        PlantStateVector x_up = x0, x_down = x0;
        Vec4 u_up = u0, u_down = u0;
        double& up = j < kPlantStateDimension ? x_up[j] : u_up[j - kPlantStateDimension];
        double& down = j < kPlantStateDimension ? x_down[j] : u_down[j - kPlantStateDimension];
        const double h = 1e-6 * std::max(1.0, std::abs(up));
        up += h;
        down -= h;
        differences.col(j) = (f(x_up, u_up) - f(x_down, u_down)) / (2.0 * h);
      }
      Eigen::Matrix<double, kPlantStateDimension, kPlantStateDimension + kRotorInputDimension> jacobian;
      jacobian << exact.state, exact.input;
      for (int j = 0; j < jacobian.cols(); ++j) {
        const double scale = std::max(1.0, differences.col(j).lpNorm<Eigen::Infinity>());
        EXPECT_LT((jacobian.col(j) - differences.col(j)).lpNorm<Eigen::Infinity>(), kCentralDifferenceRelTol * scale)
            << c.name << ", trial " << trial << ", column " << j;
      }
      // The value part is PlantDerivative's (the same expressions, not a second model).
      ASSERT_TRUE(jacobian.allFinite()) << c.name;
    }
  }
}

TEST(PlantJacobian, AtHoverMatchesThePapersFirstOrderExpansions) {
  // At hover trim (phi, theta, a, b small, psi = 0) on the paper's force model: the torque rows of the input
  // Jacobian are eq (13)'s map A(T_M) (columns a, b, T_T) over the inertias, evaluated at zero tilt; the thrust enters
  // the vertical acceleration as -1/m; a pitch angle tilts the thrust into -g of forward acceleration and a roll angle
  // into +g of lateral (eq 2).
  HelicopterParameters p;
  PlantState hover;
  const RotorInputs level{p.WeightN(), 0.0, 0.0, 0.0};
  const PlantJacobians j = PlantJacobiansAt(p, PlantOptions{}, hover, level, {});
  const TorqueInputMap map = ComputeTorqueInputMap(p, level.thrust_main_n);
  const Eigen::DiagonalMatrix<double, 3> inverse_inertia(p.inertia_diag_kgm2.cwiseInverse());
  constexpr int kOmega = 9, kVelocity = 3, kEuler = 6;
  Mat3 torque_rows;  // columns a, b, T_T as eq (13) orders them
  torque_rows << j.input.block<3, 1>(kOmega, kServoTiltLon), j.input.block<3, 1>(kOmega, kServoTiltLat),
      j.input.block<3, 1>(kOmega, kServoThrustTail);
  EXPECT_LT((torque_rows - inverse_inertia * map.a).norm(), 1e-12 * map.a.norm()) << torque_rows;
  EXPECT_NEAR(j.input(kVelocity + 2, kServoThrustMain), -1.0 / p.mass_kg, 1e-15);
  EXPECT_NEAR(j.state(kVelocity + 0, kEuler + 1), -p.gravity_mps2, 1e-12);
  EXPECT_NEAR(j.state(kVelocity + 1, kEuler + 0), p.gravity_mps2, 1e-12);
  // Kinematics: P' = V and eta' = omega at level attitude.
  EXPECT_TRUE((j.state.block<3, 3>(0, kVelocity) - Mat3::Identity()).isZero(0.0));
  EXPECT_LT((j.state.block<3, 3>(kEuler, kOmega) - Mat3::Identity()).norm(), 1e-15);
  // Options that are off leave their states out: no row or column for the flapping and servo states.
  EXPECT_TRUE(j.state.bottomRows(10).isZero(0.0));
  EXPECT_TRUE(j.state.rightCols(10).isZero(0.0));
}

TEST(PlantJacobian, FlappingAndServoChannelsAtHover) {
  // With flapping and servos on, the command reaches the servo's acceleration as omega_n^2, the servo position the
  // flapping as 1/tau_e, and the flapping the torque: the chain command -> servo -> flap -> body of
  // docs/plant-fidelity.md, one link per Jacobian entry.
  const HelicopterParameters p;
  PlantOptions o;
  o.rotor_flapping = o.servo_dynamics = true;
  const HoverTrim trim = SolveHoverTrim(p, o.force_model);
  PlantState x;
  x.euler_rad = Vec3(trim.roll_rad, trim.pitch_rad, 0.0);
  x = InitializeActuatorsAtTrim(p, o, x, trim.inputs);
  const PlantJacobians j = PlantJacobiansAt(p, o, x, trim.inputs, {});
  constexpr int kFlap = 12, kServoPosition = 14, kServoRate = 18;
  const double wn = o.dynamics.servo_natural_frequency_radps, tau = o.dynamics.flapping_time_constant_s;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(j.input(kServoRate + i, i), wn * wn, 1e-9) << i;
    EXPECT_NEAR(j.state(kServoPosition + i, kServoRate + i), 1.0, 1e-15) << i;
  }
  EXPECT_NEAR(j.state(kFlap + 0, kServoPosition + kServoTiltLon), 1.0 / tau, 1e-12);
  EXPECT_NEAR(j.state(kFlap + 1, kServoPosition + kServoTiltLat), 1.0 / tau, 1e-12);
  // The command no longer reaches the body directly: it goes through the servo.
  EXPECT_TRUE(j.input.topRows(kFlap).isZero(0.0));
}

}  // namespace
}  // namespace helitrack
