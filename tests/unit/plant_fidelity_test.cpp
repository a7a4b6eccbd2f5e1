// The higher-fidelity plant options: rotor flapping, servo dynamics, fuselage drag
// (docs/plant-fidelity.md). Each is checked against a closed-form solution.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <iostream>
#include <random>

#include "helitrack/math/rk4.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/model/trim.hpp"
#include "plant_oracle.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kTrimAccelerationTol = 1e-9;  // [m/s^2], [rad/s^2] and actuator rates: rounding of the trim solve
// RK4 on a linear lag (tau = 0.1 s at h = 1e-3 s) or servo (omega_n h = 0.0036 at h = 1e-4 s) errs by
// ~ (h/tau)^5 / 120 ~ 1e-12 of the step per step, ~ 3e-10 over the run; the tolerance leaves rounding room.
constexpr double kLinearResponseRelTol = 1e-9;
constexpr double kOvershootTol = 1e-4;      // peak of a sampled response, h = 1e-4 s, vs exp(-pi zeta/sqrt(1-zeta^2))
constexpr double kRateLimitRelTol = 1e-12;  // |dy/dt| <= R up to rounding: every RK4 stage is clamped to R
constexpr double kTerminalVelocityRelTol = 1e-6;
constexpr double kDragForceRelTol = 1e-12;

PlantState AtRest(const HoverTrim& trim) {
  PlantState s;
  s.euler_rad = Vec3(trim.roll_rad, trim.pitch_rad, 0.0);
  return s;
}

// Only the actuator states move: the fuselage is clamped on a test stand, so the step responses are those of the
// actuators alone (the rigid body would tumble under a sustained tilt step).
PlantState ActuatorsOnly(PlantState dx) {
  dx.position_ned_m.setZero();
  dx.velocity_ned_mps.setZero();
  dx.euler_rad.setZero();
  dx.omega_body_radps.setZero();
  return dx;
}

// The oracle of plant_oracle.hpp evaluates eqs (1)-(12) in another order (its own trigonometry, pow for T^1.5, gravity
// added after the division by m): the two agree to a few ulps of the largest term.
constexpr double kOracleRelTol = 1e-13;

TEST(PlantFidelity, EveryOptionOffIsThePaperPlantToRoundingAndFreezesTheActuatorStates) {
  const HelicopterParameters p;
  std::mt19937_64 rng(81);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const ForceModel model : {ForceModel::kPaper, ForceModel::kFull}) {
    for (int i = 0; i < 200; ++i) {
      PlantState x;
      x.position_ned_m = test::RandomVec3(rng, -10.0, 10.0);
      x.velocity_ned_mps = test::RandomVec3(rng, -5.0, 5.0);
      x.euler_rad = test::RandomVec3(rng, -1.0, 1.0);
      x.omega_body_radps = test::RandomVec3(rng, -2.0, 2.0);
      // Arbitrary actuator states: with the options off they must not influence anything.
      x.flap_rad = test::DrawLastFirst<Vec2>([&](int) { return unit(rng); });
      x.servo_position = test::DrawLastFirst<Vec4>([&](int i) { return Vec4(100.0, 10.0, 1.0, 1.0)[i] * unit(rng); });
      x.servo_rate = test::DrawLastFirst<Vec4>([&](int) { return unit(rng); });
      const RotorInputs u{p.WeightN() * (1.0 + 0.5 * unit(rng)), 5.0 * unit(rng), 0.1 * unit(rng), 0.1 * unit(rng)};
      Disturbance d;
      d.wind_kinematic_ned_mps = test::RandomVec3(rng, -2.0, 2.0);
      d.wind_air_ned_mps = test::RandomVec3(rng, -2.0, 2.0);  // acts only through the (off) drag
      d.force_ned_n = test::RandomVec3(rng, -1.0, 1.0);
      d.torque_body_nm = test::RandomVec3(rng, -1.0, 1.0);
      PlantOptions options;
      options.force_model = model;
      const PlantState dx = PlantDerivative(p, options, x, u, d);
      const PlantState ref = test::OracleRigidBodyDerivative(p, model, x, u, d);
      EXPECT_EQ(dx.position_ned_m, ref.position_ned_m);
      EXPECT_LT((dx.velocity_ned_mps - ref.velocity_ned_mps).norm(), kOracleRelTol * (1.0 + ref.velocity_ned_mps.norm()));
      EXPECT_LT((dx.euler_rad - ref.euler_rad).norm(), kOracleRelTol * (1.0 + ref.euler_rad.norm()));
      EXPECT_LT((dx.omega_body_radps - ref.omega_body_radps).norm(),
                kOracleRelTol * (1.0 + ref.omega_body_radps.norm()));
      EXPECT_EQ(dx.flap_rad, Vec2::Zero());
      EXPECT_EQ(dx.servo_position, Vec4::Zero());
      EXPECT_EQ(dx.servo_rate, Vec4::Zero());
      // The inputs pass straight through.
      const RotorInputs r = RealisedRotorInputs(p, options, x, u);
      EXPECT_EQ(r.thrust_main_n, u.thrust_main_n);
      EXPECT_EQ(r.thrust_tail_n, u.thrust_tail_n);
      EXPECT_EQ(r.tilt_lon_rad, u.tilt_lon_rad);
      EXPECT_EQ(r.tilt_lat_rad, u.tilt_lat_rad);
    }
  }
}

TEST(PlantFidelity, StateArithmeticCoversTheActuatorStates) {
  PlantState x;
  x.flap_rad = Vec2(1.0, 2.0);
  x.servo_position = Vec4(1.0, 2.0, 3.0, 4.0);
  x.servo_rate = Vec4(-1.0, -2.0, -3.0, -4.0);
  const PlantState y = x + 2.0 * x;  // = 3 x
  EXPECT_EQ(y.flap_rad, 3.0 * x.flap_rad);
  EXPECT_EQ(y.servo_position, 3.0 * x.servo_position);
  EXPECT_EQ(y.servo_rate, 3.0 * x.servo_rate);
  EXPECT_TRUE(y.AllFinite());
  PlantState bad = x;
  bad.flap_rad[1] = std::nan("");
  EXPECT_FALSE(bad.AllFinite());
  bad = x;
  bad.servo_position[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(bad.AllFinite());
  bad = x;
  bad.servo_rate[3] = std::nan("");
  EXPECT_FALSE(bad.AllFinite());
}

// ForEachField drives +, * and AllFinite: it must reach every scalar of the state exactly once. Each scalar gets its
// own index through the visitor; reading them back through the named fields must give 0, 1, ..., n-1.
TEST(PlantFidelity, ForEachFieldVisitsEveryScalarOfTheStateOnce) {
  PlantState x;
  int next = 0;
  ForEachField([&next](auto& field) {
    for (Eigen::Index i = 0; i < field.size(); ++i) field[i] = next++;
  }, x);
  ASSERT_EQ(next, kPlantStateDimension);
  Eigen::Matrix<double, kPlantStateDimension, 1> read;
  read << x.position_ned_m, x.velocity_ned_mps, x.euler_rad, x.omega_body_radps, x.flap_rad, x.servo_position,
      x.servo_rate;
  for (int i = 0; i < kPlantStateDimension; ++i) EXPECT_EQ(read[i], i);
}

TEST(PlantFidelity, HoverTrimWithActuatorsInitialisedIsAnEquilibrium) {
  const HelicopterParameters p;
  for (const ForceModel model : {ForceModel::kPaper, ForceModel::kFull}) {
    const HoverTrim trim = SolveHoverTrim(p, model);
    ASSERT_TRUE(trim.converged);
    // Each option alone and all together.
    for (int mask = 1; mask < 16; ++mask) {
      PlantOptions o;
      o.force_model = model;
      o.rotor_flapping = mask & 1;
      o.flapping_rate_coupling = mask & 2;
      o.servo_dynamics = mask & 4;
      o.fuselage_drag = mask & 8;
      const PlantState x = InitializeActuatorsAtTrim(p, o, AtRest(trim), trim.inputs);
      const PlantState dx = PlantDerivative(p, o, x, trim.inputs, {});
      EXPECT_LT(dx.velocity_ned_mps.lpNorm<Eigen::Infinity>(), kTrimAccelerationTol) << "mask " << mask;
      EXPECT_LT(dx.omega_body_radps.lpNorm<Eigen::Infinity>(), kTrimAccelerationTol) << "mask " << mask;
      EXPECT_LT(dx.flap_rad.lpNorm<Eigen::Infinity>(), kTrimAccelerationTol) << "mask " << mask;
      EXPECT_LT(dx.servo_position.lpNorm<Eigen::Infinity>(), kTrimAccelerationTol) << "mask " << mask;
      EXPECT_LT(dx.servo_rate.lpNorm<Eigen::Infinity>(), kTrimAccelerationTol) << "mask " << mask;
    }
  }
}

TEST(PlantFidelity, WithFlappingTheRotorMomentActsThroughTheRealisedTiltNotTheCommand) {
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  PlantOptions o;
  o.rotor_flapping = true;
  const PlantState x = InitializeActuatorsAtTrim(p, o, AtRest(trim), trim.inputs);
  RotorInputs step = trim.inputs;
  step.tilt_lon_rad += 0.05;
  step.tilt_lat_rad -= 0.05;
  // At the instant of the step the tip-path plane has not moved: no torque yet, but it starts to move.
  const PlantState dx = PlantDerivative(p, o, x, step, {});
  EXPECT_LT(dx.omega_body_radps.lpNorm<Eigen::Infinity>(), kTrimAccelerationTol);
  EXPECT_NEAR(dx.flap_rad[0], 0.05 / o.dynamics.flapping_time_constant_s, 1e-12);
  EXPECT_NEAR(dx.flap_rad[1], -0.05 / o.dynamics.flapping_time_constant_s, 1e-12);
  // Without flapping the same command torques the body at once: pitch acceleration (c_m - z_m T) 0.05 / I_yy.
  const PlantState direct = PlantDerivative(p, {}, AtRest(trim), step, {});
  EXPECT_GT(direct.omega_body_radps.y(), 0.9 * 70.9 * 0.05 / p.inertia_diag_kgm2.y());
}

TEST(PlantFidelity, FlappingStepIsAFirstOrderLagWithTimeConstantTauE) {
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  PlantOptions o;
  o.rotor_flapping = true;
  const double tau = o.dynamics.flapping_time_constant_s;
  PlantState x = InitializeActuatorsAtTrim(p, o, AtRest(trim), trim.inputs);
  const Vec2 start = x.flap_rad;
  RotorInputs command = trim.inputs;
  const Vec2 step(0.04, -0.03);
  command.tilt_lon_rad += step[0];
  command.tilt_lat_rad += step[1];
  const auto f = [&](double, const PlantState& s) { return ActuatorsOnly(PlantDerivative(p, o, s, command, {})); };
  const double h = 1e-3;
  const int steps_per_tau = static_cast<int>(std::lround(tau / h));
  for (int i = 1; i <= 30 * steps_per_tau; ++i) {
    x = Rk4Step(f, (i - 1) * h, x, h);
    if (i % steps_per_tau == 0) {
      const double t = i * h;
      const Vec2 analytic = start + (1.0 - std::exp(-t / tau)) * step;  // a(t) = a_c + (a_0 - a_c) e^{-t/tau}
      EXPECT_LT((x.flap_rad - analytic).norm(), kLinearResponseRelTol * step.norm()) << "t = " << t;
    }
    if (i == steps_per_tau) {
      const double fraction = (x.flap_rad[0] - start[0]) / step[0];
      std::cout << "[ measured ] flapping response at t = tau_e: " << fraction
                << " of the step (1 - 1/e = " << 1.0 - std::exp(-1.0) << ")\n";
      EXPECT_NEAR(fraction, 0.632120558828558, kLinearResponseRelTol);
    }
  }
  // Steady state equals the command (30 tau: e^-30 ~ 1e-13), and the realised inputs are the flap states.
  EXPECT_LT((x.flap_rad - Vec2(command.tilt_lon_rad, command.tilt_lat_rad)).norm(),
            kLinearResponseRelTol * step.norm());
  const RotorInputs realised = RealisedRotorInputs(p, o, x, command);
  EXPECT_EQ(realised.tilt_lon_rad, x.flap_rad[0]);
  EXPECT_EQ(realised.tilt_lat_rad, x.flap_rad[1]);
  EXPECT_EQ(realised.thrust_main_n, command.thrust_main_n);
}

TEST(PlantFidelity, FlappingRateCouplingDampsTheBodyRates) {
  // Gavrilets' a' = -q - a/tau_e + ..., b' = -p - b/tau_e + ...: the tip-path plane lags the fuselage's rotation and
  // its moment opposes it. With the commands held at trim, a pitch/roll rate perturbation decays with coupling and
  // persists without it (the trim torque balance is then undisturbed, so omega stays constant up to the small
  // gyroscopic exchange).
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  const Vec3 omega0(0.1, -0.1, 0.0);
  for (const bool coupling : {false, true}) {
    PlantOptions o;
    o.rotor_flapping = true;
    o.flapping_rate_coupling = coupling;
    PlantState x = InitializeActuatorsAtTrim(p, o, AtRest(trim), trim.inputs);
    x.omega_body_radps = omega0;
    const auto f = [&](double, const PlantState& s) { return PlantDerivative(p, o, s, trim.inputs, {}); };
    const double h = 1e-3;
    for (int i = 0; i < 2000; ++i) x = Rk4Step(f, i * h, x, h);
    const double rate_ratio = x.omega_body_radps.head<2>().norm() / omega0.head<2>().norm();
    std::cout << "[ measured ] |(p, q)| after 2 s / initial, rate coupling " << (coupling ? "on" : "off") << ": "
              << rate_ratio << "\n";
    if (coupling) {
      // Linearised pitch: q' = M a / I, a' = -q - a / tau_e, M = 70.9 N m/rad: s^2 + s/tau_e + M/I, real part
      // -1/(2 tau_e) = -5 /s (next test), so after 2 s the rate is below e^-10 of its start (x20 margin).
      EXPECT_LT(rate_ratio, 1e-3);
    } else {
      EXPECT_GT(rate_ratio, 0.99);
    }
  }
}

TEST(PlantFidelity, FlappingRateCouplingGivesTheRotorBodyModes) {
  // Linearisation of (p, q, r, a, b) at hover (finite-difference Jacobian of PlantDerivative). Per axis,
  // omega' = M flap / I, flap' = -omega - flap / tau_e with M = c_m - z_m T: s^2 + s / tau_e + M / I = 0, so
  // s = -1/(2 tau_e) +- i sqrt(M/I - 1/(4 tau_e^2)). The Q_M cross terms of eq (12) couple roll and pitch weakly.
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  PlantOptions o;
  o.rotor_flapping = true;
  o.flapping_rate_coupling = true;
  const double tau = o.dynamics.flapping_time_constant_s;
  const PlantState x0 = InitializeActuatorsAtTrim(p, o, AtRest(trim), trim.inputs);
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  const auto pack = [](const PlantState& s) {
    return Vec5(s.omega_body_radps[0], s.omega_body_radps[1], s.omega_body_radps[2], s.flap_rad[0], s.flap_rad[1]);
  };
  Eigen::Matrix<double, 5, 5> jacobian;
  const double h = test::FiniteDifferenceStep();
  for (int j = 0; j < 5; ++j) {
    PlantState up = x0, down = x0;
    if (j < 3) {
      up.omega_body_radps[j] += h;
      down.omega_body_radps[j] -= h;
    } else {
      up.flap_rad[j - 3] += h;
      down.flap_rad[j - 3] -= h;
    }
    jacobian.col(j) =
        (pack(PlantDerivative(p, o, up, trim.inputs, {})) - pack(PlantDerivative(p, o, down, trim.inputs, {}))) /
        (2 * h);
  }
  const Eigen::Matrix<std::complex<double>, 5, 1> eig =
      Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>>(jacobian).eigenvalues();
  const double moment_gain = p.hub_stiffness_nm_per_rad - p.main_rotor_hub_m.z() * trim.inputs.thrust_main_n;
  const double roll_freq = std::sqrt(moment_gain / p.inertia_diag_kgm2.x() - 0.25 / (tau * tau));
  const double pitch_freq = std::sqrt(moment_gain / p.inertia_diag_kgm2.y() - 0.25 / (tau * tau));
  double max_imag = 0.0, min_positive_imag = 1e9;
  int oscillatory = 0;
  for (int i = 0; i < 5; ++i) {
    if (std::abs(eig[i].imag()) < 1e-6) continue;  // the yaw rate: neutral (no yaw damping in the model)
    ++oscillatory;
    EXPECT_NEAR(eig[i].real(), -0.5 / tau, 1e-3) << eig[i];
    max_imag = std::max(max_imag, std::abs(eig[i].imag()));
    min_positive_imag = std::min(min_positive_imag, std::abs(eig[i].imag()));
  }
  std::cout << "[ measured ] rotor-body modes: -5 +- " << max_imag << " i (roll, decoupled " << roll_freq << "), -5 +- "
            << min_positive_imag << " i (pitch, decoupled " << pitch_freq << ")\n";
  EXPECT_EQ(oscillatory, 4);
  EXPECT_NEAR(max_imag, roll_freq, 0.01 * roll_freq);
  EXPECT_NEAR(min_positive_imag, pitch_freq, 0.01 * pitch_freq);
}

TEST(PlantFidelity, ServoSmallStepIsTheAnalyticUnderdampedSecondOrderResponse) {
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  PlantOptions o;
  o.servo_dynamics = true;
  const double wn = o.dynamics.servo_natural_frequency_radps, zeta = o.dynamics.servo_damping_ratio;
  ASSERT_EQ(wn, 36.0);
  ASSERT_EQ(zeta, 0.5);
  PlantState x = InitializeActuatorsAtTrim(p, o, AtRest(trim), trim.inputs);
  const Vec4 start = x.servo_position;
  // Small steps: the peak rate of the linear response, A wn exp(-zeta phi / sqrt(1 - zeta^2)) with phi = pi/3, is
  // 19.7 A, far below each rate limit (1000 N/s, 270 N/s, 1.7 rad/s).
  const Vec4 step(2.0, -0.5, 0.01, -0.008);
  RotorInputs command = trim.inputs;
  command.thrust_main_n += step[0];
  command.thrust_tail_n += step[1];
  command.tilt_lon_rad += step[2];
  command.tilt_lat_rad += step[3];
  const auto f = [&](double, const PlantState& s) { return ActuatorsOnly(PlantDerivative(p, o, s, command, {})); };
  const double h = 1e-4;
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  Vec4 peak_fraction = Vec4::Zero();
  double max_rate_tilt = 0.0;
  for (int i = 1; i <= 5000; ++i) {  // 0.5 s = 18 / (zeta wn): settled to e^-9
    x = Rk4Step(f, (i - 1) * h, x, h);
    const double t = i * h;
    // y(t) = y0 + A [1 - e^{-zeta wn t} (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t)]
    const double shape =
        1.0 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t));
    for (int c = 0; c < 4; ++c) {
      const double fraction = (x.servo_position[c] - start[c]) / step[c];
      EXPECT_NEAR(fraction, shape, kLinearResponseRelTol) << "channel " << c << " t = " << t;
      peak_fraction[c] = std::max(peak_fraction[c], fraction);
    }
    max_rate_tilt = std::max(max_rate_tilt, std::abs(x.servo_rate[kServoTiltLon]));
  }
  ASSERT_LT(max_rate_tilt, 0.5 * o.dynamics.servo_rate_limit_tilt_radps);         // the rate limit never acted
  const double overshoot = std::exp(-kPi * zeta / std::sqrt(1.0 - zeta * zeta));  // 0.163
  std::cout << "[ measured ] servo overshoot " << peak_fraction[kServoTiltLon] - 1.0 << " (analytic " << overshoot
            << ")\n";
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(peak_fraction[c] - 1.0, overshoot, kOvershootTol) << "channel " << c;
  // The physics sees the servo output.
  const RotorInputs realised = RealisedRotorInputs(p, o, x, command);
  EXPECT_EQ(realised.thrust_main_n, x.servo_position[kServoThrustMain]);
  EXPECT_EQ(realised.tilt_lat_rad, x.servo_position[kServoTiltLat]);
}

TEST(PlantFidelity, ServoBigStepSlewsAtTheRateLimitAndNeverFaster) {
  const HelicopterParameters p;
  PlantOptions o;
  o.servo_dynamics = true;
  const double rate_limit = o.dynamics.servo_rate_limit_tilt_radps;
  PlantState x = InitializeActuatorsAtTrim(p, o, PlantState{}, RotorInputs{p.WeightN(), 0.0, -0.15, 0.15});
  const RotorInputs command{p.WeightN(), 0.0, 0.15, -0.15};  // 0.3 rad: the linear peak rate would be 5.9 rad/s
  const auto f = [&](double, const PlantState& s) { return ActuatorsOnly(PlantDerivative(p, o, s, command, {})); };
  const double h = 1e-4;
  double max_speed = 0.0;
  double slewing_time_s = 0.0;
  for (int i = 0; i < 10000; ++i) {  // 1 s: after the slew, 0.8 s = 14 / (zeta omega_n) to settle
    const PlantState next = Rk4Step(f, i * h, x, h);
    for (const int c : {kServoTiltLon, kServoTiltLat}) {
      const double speed = std::abs(next.servo_position[c] - x.servo_position[c]) / h;
      max_speed = std::max(max_speed, speed);
      EXPECT_LE(speed, rate_limit * (1.0 + kRateLimitRelTol)) << "t = " << i * h;
    }
    if (std::abs(next.servo_position[kServoTiltLon] - x.servo_position[kServoTiltLon]) / h > rate_limit * (1.0 - 1e-9))
      slewing_time_s += h;
    x = next;
  }
  std::cout << "[ measured ] big tilt step: max servo speed " << max_speed << " rad/s (limit " << rate_limit
            << "), time at the limit " << slewing_time_s << " s\n";
  // The limit is reached and held: most of the 0.3 rad is travelled at the limit (0.3 / 1.7 = 0.176 s).
  EXPECT_NEAR(max_speed, rate_limit, rate_limit * 1e-9);
  EXPECT_GT(slewing_time_s, 0.8 * 0.3 / rate_limit);
  // It still arrives: settled at the command.
  EXPECT_NEAR(x.servo_position[kServoTiltLon], 0.15, 1e-6);
  EXPECT_NEAR(x.servo_position[kServoTiltLat], -0.15, 1e-6);
}

TEST(PlantFidelity, ServoPositionStaysWithinTheVehicleLimits) {
  const HelicopterParameters p;
  PlantOptions o;
  o.servo_dynamics = true;
  o.rotor_flapping = true;  // the flapping follows the servo output, so it stays within the limits too
  const ServoLimits limits = ComputeServoLimits(p);
  EXPECT_EQ(limits.lower, Vec4(0.0, -p.thrust_tail_max_n, -p.tilt_max_rad, -p.tilt_max_rad));
  EXPECT_EQ(limits.upper, Vec4(p.thrust_main_max_n, p.thrust_tail_max_n, p.tilt_max_rad, p.tilt_max_rad));
  // Start mid-range and command far past every limit; then command exactly the limit from the other side, where
  // an unlimited servo would overshoot by 16 %.
  PlantState x = InitializeActuatorsAtTrim(p, o, PlantState{}, RotorInputs{p.WeightN(), 0.0, 0.0, 0.0});
  const RotorInputs beyond{-50.0, 1000.0, 1.0, -1.0};
  const RotorInputs at_limit{p.thrust_main_max_n, -p.thrust_tail_max_n, -p.tilt_max_rad, p.tilt_max_rad};
  const double h = 1e-3;
  // The state may pass a stop by at most one step at the rate limit before the stop acts; the realised input never.
  const Vec4 rate_limits(o.dynamics.servo_rate_limit_thrust_main_nps, o.dynamics.servo_rate_limit_thrust_tail_nps,
                         o.dynamics.servo_rate_limit_tilt_radps, o.dynamics.servo_rate_limit_tilt_radps);
  for (const RotorInputs& command : {beyond, at_limit}) {
    const auto f = [&](double, const PlantState& s) { return ActuatorsOnly(PlantDerivative(p, o, s, command, {})); };
    for (int i = 0; i < 2000; ++i) {
      x = Rk4Step(f, i * h, x, h);
      const RotorInputs r = RealisedRotorInputs(p, o, x, command);
      const Vec4 realised(r.thrust_main_n, r.thrust_tail_n, r.tilt_lon_rad, r.tilt_lat_rad);
      for (int c = 0; c < 4; ++c) {
        EXPECT_GE(realised[c], limits.lower[c]);
        EXPECT_LE(realised[c], limits.upper[c]);
        EXPECT_GE(x.servo_position[c], limits.lower[c] - h * rate_limits[c]) << "channel " << c;
        EXPECT_LE(x.servo_position[c], limits.upper[c] + h * rate_limits[c]) << "channel " << c;
      }
    }
  }
  // Settled at the limits of the last command.
  EXPECT_NEAR(x.servo_position[kServoThrustMain], p.thrust_main_max_n, 1e-6);
  EXPECT_NEAR(x.flap_rad[0], -p.tilt_max_rad, 1e-6);
}

TEST(PlantFidelity, DragIsMinusHalfRhoSVAbsVPerBodyAxis) {
  const HelicopterParameters p;
  PlantOptions o;
  o.fuselage_drag = true;
  const PlantDynamicsParameters& f = o.dynamics;
  const double rho = f.air_density_kgpm3;
  PlantState x;
  x.velocity_ned_mps = Vec3(3.0, -2.0, 1.0);
  const double speed = std::sqrt(14.0);
  const Vec3 expected(-0.5 * rho * 0.1 * 3.0 * speed, -0.5 * rho * 0.22 * -2.0 * speed,
                      -0.5 * rho * 0.15 * 1.0 * speed);
  // Zero attitude: body = NED. Zero thrust: the only forces are gravity and drag.
  const PlantState dx = PlantDerivative(p, o, x, RotorInputs{}, {});
  const Vec3 drag_force = p.mass_kg * (dx.velocity_ned_mps - Vec3(0, 0, p.gravity_mps2));
  EXPECT_LT((drag_force - expected).norm(), kDragForceRelTol * expected.norm());
  EXPECT_LT((FuselageDragBody(f, x, {}) - expected).norm(), kDragForceRelTol * expected.norm());
  // The areas act along the BODY axes: yawed 90 deg (nose east), a north velocity is along body -y and sees S_y.
  x.euler_rad = Vec3(0.0, 0.0, 0.5 * kPi);
  x.velocity_ned_mps = Vec3(4.0, 0.0, 0.0);
  const PlantState yawed = PlantDerivative(p, o, x, RotorInputs{}, {});
  const Vec3 yawed_force = p.mass_kg * (yawed.velocity_ned_mps - Vec3(0, 0, p.gravity_mps2));
  EXPECT_NEAR(yawed_force.x(), -0.5 * rho * 0.22 * 16.0, 1e-12);
  EXPECT_NEAR(yawed_force.y(), 0.0, 1e-12);
  // The plant applies exactly the helper's body-axis force, rotated to NED.
  EXPECT_LT((yawed_force - RotationBodyToNed(x.euler_rad) * FuselageDragBody(f, x, {})).norm(), 1e-12);
}

TEST(PlantFidelity, ABodyMovingWithTheAirHasNoDrag) {
  const HelicopterParameters p;
  PlantOptions o;
  o.fuselage_drag = true;
  std::mt19937_64 rng(91);
  for (int i = 0; i < 50; ++i) {
    PlantState x;
    x.euler_rad = test::RandomVec3(rng, -1.0, 1.0);
    x.velocity_ned_mps = test::RandomVec3(rng, -10.0, 10.0);
    // Air wind equal to the airframe's velocity: zero relative velocity.
    Disturbance with_air;
    with_air.wind_air_ned_mps = x.velocity_ned_mps;
    EXPECT_LT(FuselageDragBody(o.dynamics, x, with_air).norm(), 1e-12);
    EXPECT_LT((PlantDerivative(p, o, x, RotorInputs{}, with_air).velocity_ned_mps - Vec3(0, 0, p.gravity_mps2)).norm(),
              1e-12);
    // The paper's kinematic wind carries the vehicle: at V = 0 it moves at the wind and feels no drag.
    PlantState carried = x;
    carried.velocity_ned_mps.setZero();
    Disturbance kinematic;
    kinematic.wind_kinematic_ned_mps = x.velocity_ned_mps;
    const PlantState dx = PlantDerivative(p, o, carried, RotorInputs{}, kinematic);
    EXPECT_LT((dx.velocity_ned_mps - Vec3(0, 0, p.gravity_mps2)).norm(), 1e-12);
    EXPECT_EQ(dx.position_ned_m, kinematic.wind_kinematic_ned_mps);
  }
}

TEST(PlantFidelity, FreeFallWithDragReachesTheTerminalVelocity) {
  const HelicopterParameters p;
  PlantOptions o;
  o.fuselage_drag = true;
  Disturbance d;
  d.torque_body_nm = -BodyTorque(p, RotorInputs{});  // cancel the zero-thrust rotor torque D^M: a level fall
  PlantState x;
  const auto f = [&](double, const PlantState& s) { return PlantDerivative(p, o, s, RotorInputs{}, d); };
  const double h = 1e-2;
  // v' = g - k v^2 converges like tanh: the error decays as e^{-2 g t / v_t} = e^{-0.66 t}; 60 s leaves e^-40.
  for (int i = 0; i < 6000; ++i) x = Rk4Step(f, i * h, x, h);
  const double terminal =
      std::sqrt(2.0 * p.mass_kg * p.gravity_mps2 / (o.dynamics.air_density_kgpm3 * o.dynamics.drag_area_m2.z()));
  std::cout << "[ measured ] terminal velocity " << x.velocity_ned_mps.z()
            << " m/s, sqrt(2 m g / (rho S_z)) = " << terminal << " m/s\n";
  EXPECT_NEAR(x.velocity_ned_mps.z(), terminal, kTerminalVelocityRelTol * terminal);
  EXPECT_LT(x.velocity_ned_mps.head<2>().norm(), 1e-12);
}

TEST(PlantFidelity, ValidationNamesTheBadField) {
  EXPECT_FALSE(ValidateDynamicsParameters(PlantDynamicsParameters{}).has_value());
  const auto expect_names = [](PlantDynamicsParameters f, const std::string& field) {
    const auto message = ValidateDynamicsParameters(f);
    ASSERT_TRUE(message.has_value()) << field;
    EXPECT_EQ(message->rfind(field, 0), 0u) << *message;  // named relative to the struct: io adds plant.dynamics.
  };
  PlantDynamicsParameters f;
  f.flapping_time_constant_s = 0.0;
  expect_names(f, "flapping_time_constant_s must be");
  f = {};
  f.servo_natural_frequency_radps = -36.0;
  expect_names(f, "servo_natural_frequency_radps must be");
  f = {};
  f.servo_damping_ratio = std::nan("");
  expect_names(f, "servo_damping_ratio must be");
  f = {};
  f.servo_rate_limit_tilt_radps = 0.0;
  expect_names(f, "servo_rate_limit_tilt_radps must be");
  f = {};
  f.servo_rate_limit_thrust_main_nps = -1.0;
  expect_names(f, "servo_rate_limit_thrust_main_nps must be");
  f = {};
  f.servo_rate_limit_thrust_tail_nps = std::numeric_limits<double>::infinity();
  expect_names(f, "servo_rate_limit_thrust_tail_nps must be");
  f = {};
  f.drag_area_m2.y() = -0.22;
  expect_names(f, "drag_area_m2[1] must be");
  f = {};
  f.air_density_kgpm3 = 0.0;
  expect_names(f, "air_density_kgpm3 must be");
  f = {};
  f.drag_area_m2 = Vec3::Zero();  // zero drag area is allowed (drag-free axis)
  EXPECT_FALSE(ValidateDynamicsParameters(f).has_value());
}

}  // namespace
}  // namespace helitrack
