#!/usr/bin/python3
"""Mutation testing of helitrack: one deliberate bug at a time, and does the unit suite notice?

Usage: /usr/bin/python3 tools/mutation.py [--work DIR] [--only ID ...] [--list] [--jobs N] [--timeout S]
                                          [--report FILE] [--skip-baseline]
  (or `make mutation`). Each mutant of MUTANTS below (file, exact original text, replacement) is applied to a copy
  of the repository's tracked and untracked-but-not-ignored files in DIR/src (never the working tree); one build
  folder DIR/build is reused (ccache, incremental: a mutant rebuilds one object and relinks); the unit-test binary is
  run with --gtest_fail_fast under a timeout, first on the mutant's `hint` filter (the tests that name the property
  it breaks), then, if those pass, the whole unit suite. A mutant is
    killed    a test failed (the first failing tests are recorded),
    survived  every test passed (listed at the end: a gap, or an equivalent mutant),
    stale     its original text is not in the file exactly once (the code moved on: update the entry),
    no-build  the mutant does not compile (counted apart; does not enter the score).
  Score = killed / (killed + survived). Slow (minutes per mutant): not part of .ci/run; docs/testing.md has the
  latest score. The machine may be shared: builds run one at a time with --jobs parallel compiles (default 1).
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

SOURCE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# (id, file, original, replacement, hint, what it breaks). `hint` is a gtest filter tried first.
MUTANTS = [
    # --- math -------------------------------------------------------------------------------------------------
    ("rot-r31-sign", "src/math/rotation.cpp", "      -sth, sphi * cth, cphi * cth;", "      sth, sphi * cth, cphi * cth;",
     "Rotation.*:PlantFidelity.*", "eq (5): sign of R(3,1)"),
    ("rot-h-cos", "src/math/rotation.cpp", "      0.0, sphi / cth, cphi / cth;", "      0.0, sphi * cth, cphi / cth;",
     "Rotation.*:PlantFidelity.*", "eq (6): H(eta) divides by cos theta"),
    ("rot-gammadot-sign", "src/math/rotation.cpp", "  gd << 0.0, 0.0, -cth * thd,", "  gd << 0.0, 0.0, cth * thd,",
     "Rotation.*:Backstepping*", "time derivative of H^-1"),
    ("rot-wrap-fmod", "src/math/rotation.cpp", "double wrapped = std::remainder(angle_rad, 2.0 * kPi);",
     "double wrapped = std::fmod(angle_rad, 2.0 * kPi);", "Rotation.*:Backstepping*", "yaw wrapped to (-pi, pi]"),
    ("riccati-two-doublings", "src/math/riccati.cpp",
     "converged = change <= kConvergenceTolerance * std::max(1.0, hk.cwiseAbs().maxCoeff());",
     "converged = change <= kConvergenceTolerance * std::max(1.0, hk.cwiseAbs().maxCoeff()) || out.iterations >= 2;",
     "Riccati*:*Dare*:ConstrainedMpc*", "DARE solved to convergence"),
    ("boxqp-upper-multiplier", "src/math/box_qp.cpp", "        lambda = -gradient_(i);", "        lambda = gradient_(i);",
     "BoxQp*", "sign of the multiplier of an upper bound (KKT)"),
    # --- model ------------------------------------------------------------------------------------------------
    ("thrust-eq7-sign", "src/model/rotor_trig.hpp",
     "return thrust_main_n * Vec3(-t.sa * t.cb, t.ca * t.sb, -t.ca * t.cb);",
     "return thrust_main_n * Vec3(t.sa * t.cb, t.ca * t.sb, -t.ca * t.cb);", "PlantFidelity.*:HoverTrim.*:TorqueMap.*",
     "eq (7): longitudinal thrust component"),
    ("hub-roll-sign", "src/model/rotor_trig.hpp", "const Vec3 hub(c_m * u.tilt_lat_rad - q_m * t.sa * t.cb,",
     "const Vec3 hub(c_m * u.tilt_lat_rad + q_m * t.sa * t.cb,", "TorqueMap.*:PlantFidelity.*:HoverTrim.*",
     "eq (12): hub roll moment"),
    ("tail-moment-sign", "src/model/rotor_trig.hpp", "p.tail_rotor_hub_m.cross(tail_thrust);",
     "tail_thrust.cross(p.tail_rotor_hub_m);", "TorqueMap.*:HoverTrim.*:PlantFidelity.*", "eq (11): h_T x T_T"),
    ("qm-drop-offset", "src/model/rotor_trig.hpp",
     "return p.rotor_torque_coeff_m_per_sqrt_n * t * std::sqrt(t) + p.rotor_torque_offset_nm;",
     "return p.rotor_torque_coeff_m_per_sqrt_n * t * std::sqrt(t);", "HoverTrim.*:TorqueMap.*:PlantFidelity.*",
     "eq (12): Q_M = C T^1.5 + D"),
    ("flap-gain-sign", "src/model/rotor_forces.cpp", "const double flap_gain = p.hub_stiffness_nm_per_rad - z_m * t;",
     "const double flap_gain = p.hub_stiffness_nm_per_rad + z_m * t;", "TorqueMap.*", "eq (13): c_m - z_m T"),
    ("torquemap-qm-sign", "src/model/rotor_forces.cpp", "      flap_gain, q_m, 0.0,        //",
     "      flap_gain, -q_m, 0.0,        //", "TorqueMap.*", "eq (13): A(2,2) = Q_M"),
    ("gravity-sign", "src/model/plant_derivative.cpp", "dx.velocity_ned_mps.z() += p.gravity_mps2;",
     "dx.velocity_ned_mps.z() -= p.gravity_mps2;", "Dynamics.*:PredictionModelVsPlant.*", "eq (2): gravity down (NED)"),
    ("gyro-sign", "src/model/plant_derivative.cpp",
     "(-x.omega_body_radps.cross(angular_momentum) + torque).cwiseQuotient(inertia);",
     "(x.omega_body_radps.cross(angular_momentum) + torque).cwiseQuotient(inertia);", "Dynamics.*:PlantFidelity.*",
     "eq (4): -omega x I omega"),
    ("wind-kinematics-dropped", "src/model/plant_derivative.cpp",
     "dx.position_ned_m = x.velocity_ned_mps + d.wind_kinematic_ned_mps;",
     "dx.position_ned_m = x.velocity_ned_mps;", "Dynamics.*:Simulation.*:PlantFidelity.*",
     "eq (1) with the kinematic wind (conventions.md erratum 7)"),
    ("flap-rate-coupling-sign", "src/model/actuators.cpp",
     "if (options.flapping_rate_coupling) dx->flap_rad -= Vec2(x.omega_body_radps.y(), x.omega_body_radps.x());",
     "if (options.flapping_rate_coupling) dx->flap_rad += Vec2(x.omega_body_radps.y(), x.omega_body_radps.x());",
     "PlantFidelity.*", "Gavrilets' a' = -q + ..., b' = -p + ..."),
    ("drag-half", "src/model/fuselage_drag.cpp", "return (-0.5 * f.air_density_kgpm3 * v_rel_body.norm())",
     "return (-1.0 * f.air_density_kgpm3 * v_rel_body.norm())", "PlantFidelity.*", "drag -1/2 rho S v |v|"),
    ("servo-damping-factor", "src/model/actuators.cpp",
     "double v_dot = wn * wn * (target[i] - y) - 2.0 * f.servo_damping_ratio * wn * v;",
     "double v_dot = wn * wn * (target[i] - y) - f.servo_damping_ratio * wn * v;", "PlantFidelity.*",
     "servo y'' = wn^2 (c - y) - 2 zeta wn y'"),
    ("trim-roll-pitch-swapped", "src/model/trim.cpp", "s.euler_rad = Vec3(z[4], z[5], yaw_rad);",
     "s.euler_rad = Vec3(z[5], z[4], yaw_rad);", "HoverTrim.*:TrimCli.*", "trim unknowns (phi, theta)"),
    # --- control ----------------------------------------------------------------------------------------------
    ("height-b-half-dt", "src/control/outer_loop_mpc.cpp",
     "return Eigen::Vector2d(0.0, -dt * cos_theta_cos_phi / mass_kg);",
     "return Eigen::Vector2d(0.0, -0.5 * dt * cos_theta_cos_phi / mass_kg);", "PredictionModelVsPlant.*",
     "eq (21): B_z = -Delta t c_theta c_phi / m"),
    ("horizontal-b-half", "src/control/outer_loop_mpc.cpp", "b(1, 0) = -dt * thrust_n / mass_kg;",
     "b(1, 0) = -0.5 * dt * thrust_n / mass_kg;", "PredictionModelVsPlant.*", "eq (23): B_xy = -Delta t T_M / m"),
    ("height-a-double-dt", "src/control/outer_loop_mpc.cpp", "a << 1.0, dt, 0.0, 1.0;  // eq (20)",
     "a << 1.0, 2.0 * dt, 0.0, 1.0;  // eq (20)", "PredictionModelVsPlant.*", "eq (20): A_z = [[1, dt], [0, 1]]"),
    ("horizontal-a-half-dt", "src/control/outer_loop_mpc.cpp", "a(2, 3) = dt;", "a(2, 3) = 0.5 * dt;",
     "PredictionModelVsPlant.*", "eq (22): y row of A_xy"),
    ("fast-horizontal-gain-half", "src/control/outer_loop_mpc.cpp",
     "x_fast.FirstMovePair(errors.horizontal.data(), errors.horizontal.data() + 2, out->thrust,",
     "x_fast.FirstMovePair(errors.horizontal.data(), errors.horizontal.data() + 2, 0.5 * out->thrust,", "PredictionModelVsPlant.*",
     "the default solver's horizontal input gain T_M"),
    ("fast-height-gain-level", "src/control/outer_loop_mpc.cpp",
     "height_fast.FirstMove(errors.height.data(), errors.cos_theta_cos_phi, &out->thrust_deviation);",
     "height_fast.FirstMove(errors.height.data(), 1.0, &out->thrust_deviation);", "PredictionModelVsPlant.*",
     "the default solver's height input gain c_theta c_phi"),
    ("feedforward-direction-sign", "src/control/outer_loop_mpc.cpp",
     "out.force_direction = thrust_vector.head<2>() / out.thrust_n;",
     "out.force_direction = -thrust_vector.head<2>() / out.thrust_n;", "PredictionModelVsPlant.*:OuterLoop*",
     "thrust-vector feed-forward (F_xr, F_yr)"),
    ("roll-extraction-sign", "src/control/outer_loop_mpc.cpp",
     "const double sin_phi = std::clamp(s_psi * f.x() - c_psi * f.y(), -1.0, 1.0);",
     "const double sin_phi = std::clamp(s_psi * f.x() + c_psi * f.y(), -1.0, 1.0);", "DesiredAttitude.*",
     "erratum 2: phi_d from (F_x, F_y)"),
    ("tilt-limit-off", "src/control/outer_loop_mpc.cpp", "  const bool over = norm > limit;",
     "  const bool over = norm > 2.0 * limit;", "OuterLoop*:DesiredAttitude.*", "eq (29): |F| <= sin(tilt_max)"),
    ("thrust-clip-off", "src/control/outer_loop_mpc.cpp",
     "return std::clamp(thrust_n, settings.thrust_min_n, settings.thrust_max_n);",
     "return thrust_n;", "OuterLoop*:RunCli.*:CompareCli.*",
     "eq (27) after its limits"),
    ("hold-second-to-last-move", "src/control/prediction_model.cpp",
     "return beyond_ == BeyondControlHorizon::kHoldLastMove ? nf_ - 1 : -1;",
     "return beyond_ == BeyondControlHorizon::kHoldLastMove ? nf_ - 2 : -1;",
     "PredictionModel*:OuterLoop*:DlibMpc*", "erratum 5: inputs after N_F hold the last move"),
    ("input-weight-half", "src/control/prediction_model.cpp", "hessian_.diagonal().array() += r_;",
     "hessian_.diagonal().array() += 0.5 * r_;", "PredictionModel*:OuterLoop*:DlibMpc*",
     "eq (24): S = H'QH + R"),
    ("mpc-every-inner-step", "src/control/mpc_backstepping_controller.cpp",
     "if (step_count_ % inner_steps_per_outer_ == 0) {", "if (true) {", "MultiRateSchedule.*",
     "the MPC solves once per Delta t"),
    ("schedule-reset-off-by-one", "src/control/mpc_backstepping_controller.cpp", "  step_count_ = 0;\n",
     "  step_count_ = 1;\n", "MultiRateSchedule.*", "the first MPC solve at t = 0 after Reset"),
    ("yaw-error-unwrapped", "src/control/backstepping.cpp", "  e.z() = WrapAngle(e.z());", "  e.z() = e.z();",
     "Backstepping*", "the yaw error takes the short way"),
    ("backstepping-h-not-transposed", "src/control/backstepping.cpp", "h.transpose() * settings_.k_eta.cwiseProduct(e)",
     "h * settings_.k_eta.cwiseProduct(e)", "Backstepping*", "Section IV: - H' K_eta e"),
    ("backstepping-omegaddot-sign", "src/control/backstepping.cpp",
     "const Vec3 omega_d_dot = gamma_dot * (reference_rate - settings_.alpha * e) +",
     "const Vec3 omega_d_dot = gamma_dot * (reference_rate + settings_.alpha * e) +", "Backstepping*",
     "d/dt omega_d = gamma_dot (...) + gamma (...)"),
    ("backstepping-tilt-limit", "src/control/backstepping.cpp", "  if (tilt > settings_.tilt_max_rad) {",
     "  if (tilt > 2.0 * settings_.tilt_max_rad) {", "Backstepping*", "rotor tilt limit of the inner loop"),
    ("pid-thrust-vector-sign", "src/control/cascaded_pid.cpp",
     "Vec3 thrust_vector = mass * (Vec3(0.0, 0.0, g) - accel_sp);",
     "Vec3 thrust_vector = mass * (Vec3(0.0, 0.0, g) + accel_sp);", "CascadedPid*", "PID thrust vector m (g e3 - a)"),
    ("pid-vertical-antiwindup-off", "src/control/cascaded_pid.cpp",
     "if (!vertical_saturated) velocity_integral_.z() += increment.z();", "velocity_integral_.z() += increment.z();",
     "CascadedPid*", "PID anti-windup on the vertical axis"),
    ("observer-gain", "src/control/disturbance_observer.cpp",
     "gain_disturbance_ = (1.0 - pole) * (1.0 - pole) / sample_time_s;",
     "gain_disturbance_ = (1.0 - pole) / sample_time_s;", "OffsetFree*:DisturbanceObserver*",
     "observer poles at exp(-omega h)"),
    ("line-direction", "src/control/reference.cpp", "ref.position_ned_m = start_ + t * velocity_;",
     "ref.position_ned_m = start_ - t * velocity_;", "LineTrajectory.*", "line: P = start + t v"),
    ("helix-jerk-sign", "src/control/reference.cpp",
     "ref.jerk_ned_mps3 = Vec3(r * w * w * w * sn, -r * w * w * w * c, 0.0);",
     "ref.jerk_ned_mps3 = Vec3(-r * w * w * w * sn, -r * w * w * w * c, 0.0);", "Reference*:Helix*:OuterLoop*",
     "helix jerk (input gains from the reference)"),
    # --- sim --------------------------------------------------------------------------------------------------
    ("sim-nonfinite-ignored", "src/sim/closed_loop.cpp", "if (!state_.AllFinite() || !std::isfinite(error)) {",
     "if (false) {", "SimulationFailure.*", "a non-finite state fails the run"),
    ("sim-one-sample-short", "src/sim/closed_loop.cpp",
     "samples_ = static_cast<long>(std::floor(settings.duration_s / period_s_ + 1e-9)) + 1;",
     "samples_ = static_cast<long>(std::floor(settings.duration_s / period_s_ + 1e-9));",
     "Simulation.*:MultiRateSchedule.*", "samples at t = 0 .. duration, both ends"),
    ("sim-measures-air-velocity", "src/sim/simulation.cpp",
     "m.velocity_ned_mps = GroundVelocity(state, disturbance);",
     "m.velocity_ned_mps = state.velocity_ned_mps; (void)disturbance;",
     "Simulation.*:ClosedLoopPins.*", "the controllers measure the ground velocity (erratum 7)"),
    ("sim-gust-late", "src/sim/simulation.cpp", "if (s.gust.enabled && time_s >= s.gust.onset_s) {",
     "if (s.gust.enabled && time_s > s.gust.onset_s) {", "Simulation.*:ClosedLoopPins.*", "the gust starts at onset"),
    ("sim-external-force-dropped", "src/sim/simulation.cpp", "  d.force_ned_n = s.external_force_ned_n;\n", "\n",
     "Simulation.*:Robustness*", "the constant external force acts"),
    ("metrics-last10s-divisor", "src/sim/metrics.cpp",
     "m.rms_pos_error_last10s_m = n_last > 0 ? std::sqrt(sum_sq_last / static_cast<double>(n_last)) : 0.0;",
     "m.rms_pos_error_last10s_m = n_last > 0 ? std::sqrt(sum_sq_last / n) : 0.0;", "Simulation.*:Metrics*",
     "rms over the last 10 s"),
    ("metrics-recovery-period", "src/sim/metrics.cpp",
     "m.recovery_time_s = *last_time_above_ + period - gust_.onset_s;",
     "m.recovery_time_s = *last_time_above_ - period - gust_.onset_s;", "Simulation.*:Metrics*",
     "recovery time counted to the first sample below 0.1 m"),
    ("turbulence-phi", "src/sim/turbulence.cpp", "k.u_phi = std::exp(-r_u);", "k.u_phi = std::exp(-2.0 * r_u);",
     "DrydenTurbulence.*", "exact discretisation of the u filter"),
    # --- io and app -------------------------------------------------------------------------------------------
    ("io-line-velocity", "src/io/kinds/trajectory_kinds.cpp",
     "return std::make_unique<LineTrajectory>(s.point_ned_m, s.velocity_ned_mps, s.yaw_rad);",
     "return std::make_unique<LineTrajectory>(s.point_ned_m, -s.velocity_ned_mps, s.yaw_rad);", "LineTrajectory.*",
     "the scenario's line velocity"),
    ("io-cost-horizon-key", "src/io/kinds/controller_kinds.cpp", "r.Read(\"cost_horizon\", &s->cost_horizon);",
     "r.Read(\"control_horizon\", &s->cost_horizon);", "Scenario.*", "N2 read from cost_horizon"),
    ("io-summary-failed", "src/io/summary_json.cpp", "j[\"failed\"] = m.failed;", "j[\"failed\"] = false;",
     "RunCli.*:CompareCli.*", "summary.json marks a failed run"),
    ("io-csv-xref", "src/io/timeseries_csv.cpp", "    {\"x_ref_m\", [](S s) { return s.reference.position_ned_m.x(); }},",
     "    {\"x_ref_m\", [](S s) { return s.reference.position_ned_m.y(); }},", "RunCli.*:Csv*", "timeseries.csv x_ref_m column"),
    ("cli-trim-json-ab-swapped", "apps/cmd_trim.cpp",
     "{\"a\", trim.inputs.tilt_lon_rad},    {\"b\", trim.inputs.tilt_lat_rad},",
     "{\"a\", trim.inputs.tilt_lat_rad},    {\"b\", trim.inputs.tilt_lon_rad},", "TrimCli.*", "trim --json a and b"),
    ("cli-trim-text-a", "apps/cmd_trim.cpp",
     "fmt::print(\"  a     = {:12.6e} rad    longitudinal tilt\\n\", trim.inputs.tilt_lon_rad);",
     "fmt::print(\"  a     = {:12.6e} rad    longitudinal tilt\\n\", trim.inputs.tilt_lat_rad);", "TrimCli.*",
     "trim text: the a line"),
    ("cli-compare-exit-code", "apps/cmd_compare.cpp", "  return report.any_failed ? kExitRunFailed : kExitOk;",
     "  return kExitOk;", "CompareCli.*", "compare exits 1 when a flight fails"),
    # --- tune -------------------------------------------------------------------------------------------------
    ("tune-local-stage-skipped", "src/tune/optimiser.cpp",
     "if (!run.error && !run.stopped && plan.local_evaluations > 0 && run.evaluations < run.budget) {",
     "if (false) {", "TuneOptimiser.*", "BOBYQA refines the global stage's best point"),
    ("tune-best-kept-worst", "src/tune/optimiser.cpp", "    if (value < best_value) {", "    if (value > best_value || evaluations == 1) {",
     "TuneOptimiser.*", "the best point is the lowest value seen"),
    ("tune-recovery-never", "src/tune/objective.cpp",
     "  return m.recovery_time_s ? *m.recovery_time_s : time_after_onset_s;",
     "  return m.recovery_time_s ? *m.recovery_time_s : 0.0 * time_after_onset_s;", "TuneObjective.*",
     "a flight that never recovers counts the rest of the flight"),
    ("tune-saturation-absolute", "src/tune/objective.cpp",
     "  score += w.saturation * (c.saturated_fraction - r.saturated_fraction);",
     "  score += w.saturation * c.saturated_fraction;", "TuneObjective.*", "saturation counts against the reference's"),
    ("tune-log-scale", "src/tune/tune_plan.cpp",
     "    double v = p.log ? std::exp(std::log(p.low) + t * (std::log(p.high) - std::log(p.low))) : p.low + t * (p.high - p.low);",
     "    double v = p.low + t * (p.high - p.low);", "TunePlan.*", "log ranges are searched on log(value)"),
    ("tune-tied-index", "src/tune/tune_plan.cpp",
     "    for (std::size_t index : p.indices) lists[p.key][index] =",
     "    for (std::size_t index : {p.indices.front()}) lists[p.key][index] =", "TunePlan.*",
     "KEY[i,j] sets both elements"),
    ("tune-tail-term", "src/tune/objective.cpp", "  result.objective = result.mean + w.tail_weight * result.tail;",
     "  result.objective = result.mean;", "TuneCli.*", "the objective carries the tail quantile"),
    ("cli-run-exit-code", "apps/cmd_run.cpp", "    return kExitRunFailed;\n", "    return kExitOk;\n", "RunCli.*",
     "run exits 1 when the flight fails"),
    ("cli-config-error-exit", "apps/cli.cpp",
     "  } catch (const io::ConfigError& e) {\n    std::fprintf(stderr, \"helitrack: error: %s\\n\", e.what());\n"
     "    return kExitBadInput;",
     "  } catch (const io::ConfigError& e) {\n    std::fprintf(stderr, \"helitrack: error: %s\\n\", e.what());\n"
     "    return kExitRunFailed;", "RunCli.*:BadScenario*:CompareCli.*:TrimCli.*", "bad input exits 2"),
    # --- the closed loop (sim/closed_loop) -------------------------------------------------------------------------
    ("loop-delay-one-more", "src/sim/closed_loop.cpp",
     "      out[c] = delay_line_[(delay_next_ + size - static_cast<std::size_t>(channel_delay_steps_[c])) % size][c];",
     "      out[c] = delay_line_[(delay_next_ + size - 1 - static_cast<std::size_t>(channel_delay_steps_[c])) % size][c];",
     "ClosedLoop.*", "the transport delay delays by exactly its steps (off by one in the ring)"),
    ("loop-effectiveness-dropped", "src/sim/closed_loop.cpp",
     "  applied_ = RotorInputsFromVector(settings_.actuators.effectiveness.cwiseProduct(RotorInputsAsVector(delayed)));",
     "  applied_ = delayed;", "ClosedLoop.*", "the effectiveness scales each channel"),
    ("loop-actuator-injection-axis", "src/sim/closed_loop.cpp",
     "    commanded_.tilt_lon_rad += Injected(P::kActuatorTiltLon, t);",
     "    commanded_.tilt_lat_rad += Injected(P::kActuatorTiltLon, t);", "ClosedLoop.*",
     "an actuator injection arrives on its own channel (swapped axis)"),
    ("loop-imu-sees-current-input", "src/sim/closed_loop.cpp",
     "PlantDerivative(world_, settings_.plant, state_, last_applied_, wind);",
     "PlantDerivative(world_, settings_.plant, state_, held_, wind);", "ClosedLoop.*:ClosedLoopPins.*:SensingScenario*",
     "the IMU reads the input applied over the step that ended at t (the loop equals Simulate's flight)"),
    ("loop-reference-injection-sign", "src/sim/closed_loop.cpp",
     "    sample.reference.position_ned_m += Injected3(P::kReferenceNorth, t);",
     "    sample.reference.position_ned_m -= Injected3(P::kReferenceNorth, t);",
     "ClosedLoop.*", "a reference injection adds to the reference"),
    ("loop-sink-rate", "src/sim/closed_loop.cpp", "    if (s.sink && sample_index_ % s.every == 0) s.sink(sample);",
     "    if (s.sink && (sample_index_ + 1) % s.every == 0) s.sink(sample);", "ClosedLoop.*",
     "a sink at its own rate sees every N-th sample, the first included"),
    ("body-force-frame", "src/model/plant_derivative.cpp",
     "(body_to_ned * (model_detail::RotorForceBody(options.force_model, u, tilt) + d.force_body_n) + d.force_ned_n) /",
     "(body_to_ned * model_detail::RotorForceBody(options.force_model, u, tilt) + d.force_body_n + d.force_ned_n) /",
     "ClosedLoop.*", "a body-axis force turns with the airframe (wrong frame: NED)"),
    ("sensing-gnss-offset-sign", "src/sim/sensing.cpp",
     "      gnss.position_ned_m += at_validity.gnss_position_ned_m;",
     "      gnss.position_ned_m -= at_validity.gnss_position_ned_m;", "ClosedLoop.*", "a sensor injection adds to the output"),
    ("mpc-inner-offset-dropped", "src/control/mpc_backstepping_controller.cpp",
     "  command.euler_desired_rad += offset.euler_rad;\n", "", "ClosedLoop.*",
     "the outer/inner injection reaches the MPC + backstepping's inner loop"),
    ("pid-psi-wrapped", "src/control/cascaded_pid.cpp",
     "  out->euler_desired_rad.z() = ref.yaw_rad + WrapAngle(out->euler_desired_rad.z() - ref.yaw_rad);\n", "",
     "Newcomer.*", "the PID logs psi_d unwrapped"),
    ("flight-designed-on-world", "src/io/scenario_flight.cpp",
     "MakeController(options.design_vehicle ? *options.design_vehicle : scenario.design_vehicle, scenario.controller);",
     "MakeController(options.design_vehicle ? *options.design_vehicle : scenario.vehicle, scenario.controller);",
     "ClosedLoop.*", "the controller is designed on the design vehicle, not the world"),
    ("runner-design-on-world", "src/study/runner.cpp", "  options.design_vehicle = &flight.design_vehicle;",
     "  options.design_vehicle = &flight.scenario.vehicle;", "Robustness*:Study*",
     "a study of model error designs every controller on the nominal vehicle"),
    ("pid-thrust-offset-dropped", "src/control/cascaded_pid.cpp",
     "std::clamp(thrust + offset.thrust_main_n, s.thrust_min_n, s.thrust_max_n);",
     "std::clamp(thrust, s.thrust_min_n, s.thrust_max_n);", "ClosedLoop.*", "the thrust command injection reaches the PID"),
    ("mpc-thrust-offset-dropped", "src/control/mpc_backstepping_controller.cpp",
     "  command.thrust_main_n += offset.thrust_main_n;\n", "", "ClosedLoop.*",
     "the thrust command injection reaches the MPC + backstepping"),
    ("sensing-gyro-offset-sign", "src/sim/sensing.cpp", "    sample.gyro_radps += offsets.gyro_radps;",
     "    sample.gyro_radps -= offsets.gyro_radps;", "ClosedLoop.*", "a gyro offset adds to the gyro's output"),
    ("range-low-above-high", "src/io/range_option.cpp", "  if (rules.empty_allowed && !(r.low <= r.high))",
     "  if (rules.empty_allowed && !(r.low <= r.high + 1e300))", "Robustness*:BadScale*",
     "a range whose LOW exceeds HIGH is refused"),
    # --- sensors and the filter ----------------------------------------------------------------------------------
    ("imu-bias-dropped", "src/sim/sensors.cpp", "  s.accel_mps2 += accel_bias_ + accel_noise;",
     "  s.accel_mps2 += accel_noise;", "ImuSensor.*:ErrorStateEkf.*", "the accelerometer reads its bias"),
    ("gnss-latency-ignored", "src/sim/sensors.cpp",
     "  if (oldest.time_s + settings_.latency_s > time_s + 5e-7) return false;",
     "  if (oldest.time_s > time_s + 5e-7) return false;", "GnssSensor.*:Sensing*:ErrorStateEkf.*",
     "a GNSS solution arrives after its latency"),
    ("ekf-gate-never-rejects", "src/estimation/error_state_ekf.cpp", "  if (!(*nis <= gate)) return false;",
     "  if (!(*nis <= gate + 1e300)) return false;", "ErrorStateEkf.*:Sensing*", "a gate that never rejects"),
    # --- trajectories -------------------------------------------------------------------------------------------
    ("lemniscate-v-rate", "src/control/trajectories/lemniscate.cpp", "  const Vec2 v(a * w * c1, a * w * c2);",
     "  const Vec2 v(a * w * c1, 0.5 * a * w * c2);", "Trajector*", "the lemniscate's velocity is its position's derivative"),
    ("lemniscate-jerk-term", "src/control/trajectories/lemniscate.cpp",
     "  const Vec2 jerk(-a * w * w * w * c1, -4.0 * a * w * w * w * c2);",
     "  const Vec2 jerk(-a * w * w * w * c1, -2.0 * a * w * w * w * c2);", "Trajector*", "the jerk of v = (A/2) sin 2 theta"),
    ("yaw-along-velocity-rate-sign", "src/control/trajectories/yaw.cpp",
     "    *rate = (vx * r.acceleration_ned_mps2.y() - vy * r.acceleration_ned_mps2.x()) / speed2;",
     "    *rate = (vy * r.acceleration_ned_mps2.x() - vx * r.acceleration_ned_mps2.y()) / speed2;", "Trajector*:Yaw*",
     "d/dt atan2(vy, vx)"),
    ("yaw-towards-point-swapped", "src/control/trajectories/yaw.cpp", "  *heading = std::atan2(dy, dx);",
     "  *heading = std::atan2(dx, dy);", "Trajector*:Yaw*", "the heading towards a point (swapped axes)"),
    ("orbit-yaw-faces-out", "src/control/trajectories/orbit.cpp",
     "  ref.yaw_rad = s.angular_rate_radps * t + s.phase_rad + kPi;",
     "  ref.yaw_rad = s.angular_rate_radps * t + s.phase_rad;", "Trajector*:Yaw*", "the orbit faces its centre"),
    ("feasibility-tilt-ignored", "src/control/trajectories/feasibility.cpp", "    if (tilt > limits.tilt_max_rad) {",
     "    if (tilt > 10.0 * limits.tilt_max_rad) {", "Feasib*:Trajector*", "a reference beyond the tilt limit is infeasible"),
    ("feasibility-gravity-sign", "src/control/trajectories/feasibility.cpp",
     "    const Vec3 specific = Vec3(0.0, 0.0, g) - r.acceleration_ned_mps2;  // thrust per mass, along -body z",
     "    const Vec3 specific = Vec3(0.0, 0.0, g) + r.acceleration_ned_mps2;  // thrust per mass, along -body z",
     "Feasib*:Trajector*", "thrust per mass m (g e3 - a)"),
    # --- studies --------------------------------------------------------------------------------------------------
    ("journal-partial-line-kept", "src/study/journal.cpp",
     "  if (complete < text.size()) {  // the last line was cut short by the kill: drop it, the flight is flown again",
     "  if (false) {  // the last line was cut short by the kill: drop it, the flight is flown again",
     "StudyJournal*:Robustness*:StudyFolder*", "a journal line cut short by a kill is dropped, the flight flown again"),
    ("journal-record-dropped", "src/study/robustness.cpp",
     "    journal.Append(outcome.record);  // before anything else: a kill from here on loses nothing\n", "",
     "StudyJournal*:Robustness*:StudyFolder*", "every flight is journalled (a resumed study flies only what is missing)"),
    ("runner-index-shift", "src/study/robustness.cpp", "    records[outcome.record.index] = std::move(outcome.record);",
     "    records[(outcome.record.index + 1) % records.size()] = std::move(outcome.record);",
     "Robustness*:StudyRunner*:Study*", "a flight's record lands at its own index"),
    ("mpi-delivered-twice", "src/mpi/mpi_runner.cpp", "    on_done(std::move(outcome));\n    ++done;",
     "    on_done(FlightOutcome(outcome));\n    on_done(std::move(outcome));\n    ++done;", "mpi_study_identity",
     "a rank's result merged once"),
    ("unique-name-collides", "src/study/runner.cpp", "  for (int k = 2; used->count(name); ++k) name = stem + \"_\" + std::to_string(k);",
     "  for (int k = 2; used->count(name) && k < 2; ++k) name = stem + \"_\" + std::to_string(k);",
     "UniqueName*:Compare*:Suite*", "two controllers of one stem get stem and stem_2"),
    # --- Python bindings ------------------------------------------------------------------------------------------
    ("py-robustness-seed", "python/src/simulation_bindings.cpp", "        settings.seed = seed;\n        settings.controller_files = controller_files;",
     "        settings.seed = seed + 1;\n        settings.controller_files = controller_files;", "robustness",
     "robustness from Python passes its seed (equal to the CLI's study)"),
    ("py-study-jobs-unchecked", "python/src/simulation_bindings.cpp",
     "  if (jobs < 0) throw py::value_error(\"jobs must be 0 (every core) or positive, got \" + std::to_string(jobs));",
     "  if (jobs < -1000) throw py::value_error(\"jobs must be 0 (every core) or positive, got \" + std::to_string(jobs));",
     "jobs", "a negative number of jobs is refused"),
    # --- the analysis room ---------------------------------------------------------------------------------------
    ("broken-loop-sign", "src/analysis/spectral.cpp", "r.response.push_back(-dc.response[k] / du.response[k]);",
     "r.response.push_back(dc.response[k] / du.response[k]);", "Spectral.*:LoopBreak.*",
     "L = -S_dc / S_du (negative feedback)"),
    ("cross-spectrum-conjugate", "src/analysis/spectral.cpp", "      s.sxy[k - 1] += std::conj(a) * b;",
     "      s.sxy[k - 1] += a * std::conj(b);", "Spectral.*:LoopBreak.*", "S_xy = E[conj(X) Y]"),
    ("delay-margin-2pi", "src/analysis/margins.cpp",
     "        const double delay = (pm * kPi / 180.0) / (2.0 * kPi * fc);",
     "        const double delay = (pm * kPi / 180.0) / fc;", "Margins.*:LoopBreak.*", "the delay margin is PM / w_c"),
    ("disk-margin-half", "src/analysis/margins.cpp", "    const double d = std::abs(s - 0.5);",
     "    const double d = std::abs(s);", "Margins.*", "the balanced disk margin is 1 / max |S - 1/2|"),
    ("chirp-hold-phase", "src/analysis/excitation.cpp",
     "    phase = w0 * s_.hold_s + w0 * std::expm1(b * (t - s_.hold_s)) / b;",
     "    phase = w0 * std::expm1(b * (t - s_.hold_s)) / b;", "Excitation.*", "the chirp's phase is continuous"),
    # --- input ---------------------------------------------------------------------------------------------------
    ("did-you-mean-off", "src/io/config_reader.cpp", "  if (tie) return std::nullopt;  // two keys equally close",
     "  if (tie || true) return std::nullopt;  // two keys equally close", "Newcomer.*",
     "an unknown key one typo away gets a did-you-mean"),
    ("utf8-continuation", "src/io/config_reader.cpp", "      if ((p[i] & 0xC0) != 0x80) return false;",
     "      if ((p[i] & 0x80) != 0x80) return false;", "Cases/BadInput.*", "UTF-8 continuation bytes are 10xxxxxx"),
    ("tune-zero-evaluations", "src/tune/tune_study.cpp", "  if (result.history.empty()) {\n    // Stopped",
     "  if (false) {\n    // Stopped", "TuneCli.AnInterrupt*", "an interrupt before the first evaluation writes no tuned file"),
]


def Room(path):
    """The room of a file: its folder under src/, or its top folder (apps, python, tests)."""
    parts = path.split("/")
    return parts[1] if parts[0] == "src" and len(parts) > 2 else parts[0]


def log(message):
    print(message, flush=True)


def tree_files():
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=SOURCE_DIR, check=True,
                         capture_output=True, text=True).stdout
    return [f for f in out.splitlines() if f and os.path.isfile(os.path.join(SOURCE_DIR, f))]


def sync_copy(copy_dir):
    """Copies the tree into copy_dir, rewriting only files whose content differs (keeps the build incremental)."""
    for rel in tree_files():
        src, dst = os.path.join(SOURCE_DIR, rel), os.path.join(copy_dir, rel)
        with open(src, "rb") as f:
            data = f.read()
        if os.path.isfile(dst):
            with open(dst, "rb") as f:
                if f.read() == data:
                    continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        with open(dst, "wb") as f:
            f.write(data)
        shutil.copymode(src, dst)


def build(copy_dir, build_dir, jobs, python=False):
    if not os.path.isfile(os.path.join(build_dir, "build.ninja")):
        launcher = ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"] if shutil.which("ccache") else []
        # The flags of the usual developer build (Release, warnings as errors): the same compile lines, so
        # the objects a mutant does not touch come from ccache.
        subprocess.run(["cmake", "-S", copy_dir, "-B", build_dir, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                        "-DHELITRACK_WERROR=ON", "-DHELITRACK_BUILD_BENCH=OFF",
                        # the report's npm libraries are not copied (ignored by git): the tree's own
                        "-DHELITRACK_WEB_MODULES=" + os.path.join(SOURCE_DIR, "web", "node_modules")] + launcher, check=True,
                       capture_output=True)
    targets = ["helitrack_tests"] + (["helitrack_python"] if python else [])
    r = subprocess.run(["cmake", "--build", build_dir, "-j", str(jobs), "--target"] + targets,
                       capture_output=True, text=True)
    return r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]


def run_tests(copy_dir, build_dir, gtest_filter, timeout):
    binary = os.path.join(build_dir, "bin", "helitrack_tests")
    args = [binary, "--gtest_fail_fast", "--gtest_brief=1"]
    if gtest_filter:
        args.append(f"--gtest_filter={gtest_filter}")
    try:
        r = subprocess.run(args, cwd=copy_dir, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, ["(timeout)"]
    failed = sorted(set(re.findall(r"\[  FAILED  \] (\S+?)(?:,| \(|$)", r.stdout, re.M)))
    if r.returncode != 0 and not failed:
        failed = [f"(exit {r.returncode})"]
    return r.returncode == 0, failed


def run_pytest(copy_dir, build_dir, keyword, timeout):
    """The Python suite of the copy (python/tests) against its build's module and CLI; `keyword` a pytest -k."""
    env = dict(os.environ, PYTHONPATH=os.path.join(build_dir, "python"),
               HELITRACK_CLI=os.path.join(build_dir, "bin", "helitrack"), HELITRACK_SOURCE_DIR=copy_dir)
    args = ["/usr/bin/python3", "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", os.path.join(copy_dir, "python", "tests")]
    if keyword:
        args += ["-k", keyword]
    try:
        r = subprocess.run(args, cwd=copy_dir, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return False, ["(timeout)"]
    failed = sorted(set(re.findall(r"^FAILED (\S+)", r.stdout, re.M)))
    if r.returncode != 0 and not failed:
        failed = [f"(pytest exit {r.returncode})"]
    return r.returncode == 0, failed


def run_ctest(copy_dir, build_dir, name, timeout):
    """One ctest of the copy's build by name (the MPI runner's mutants: its tests run under mpirun, not in the unit
    binary)."""
    try:
        r = subprocess.run(["ctest", "--test-dir", build_dir, "-R", name, "--output-on-failure"], cwd=copy_dir,
                           capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, ["(timeout)"]
    ran = re.search(r"(\d+) tests? failed out of (\d+)", r.stdout)
    if ran and int(ran.group(2)) == 0:
        return True, []
    return r.returncode == 0, [] if r.returncode == 0 else [name]


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--work", default=os.path.join(SOURCE_DIR, "build-mutation"),
                        help="folder for the copy and its build (default: build-mutation/)")
    parser.add_argument("--only", nargs="*", help="run only these mutant ids")
    parser.add_argument("--room", nargs="*",
                        help="run only the mutants of these rooms: the folder under src/ (math, model, control, "
                             "estimation, sim, io, study, tune, analysis) or apps, python")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--jobs", type=int, default=1, help="parallel compiles of the one build (default 1)")
    parser.add_argument("--timeout", type=float, default=1200.0, help="seconds per test run (default 1200)")
    parser.add_argument("--report", help="write the results as JSON to this file")
    parser.add_argument("--skip-baseline", action="store_true",
                        help="do not run the unmutated suite first (when it was just run in the tree)")
    args = parser.parse_args(argv[1:])

    ids = [m[0] for m in MUTANTS]
    if len(ids) != len(set(ids)):
        sys.exit("mutation.py: duplicate mutant ids")
    selected = [m for m in MUTANTS if (not args.only or m[0] in args.only) and (not args.room or Room(m[1]) in args.room)]
    if args.only and len(selected) != len(args.only):
        sys.exit(f"mutation.py: unknown mutant ids: {sorted(set(args.only) - set(ids))}")
    if args.list:
        for mid, path, _, _, _, what in selected:
            log(f"{mid:32} {path:44} {what}")
        log(f"{len(selected)} mutants")
        return 0

    # The build folder sits inside the copy as build/ does in the tree: the compile lines are the same, so ccache
    # serves every object a mutant does not change.
    copy_dir = os.path.join(args.work, "src")
    build_dir = os.path.join(copy_dir, "build")
    os.makedirs(copy_dir, exist_ok=True)
    log(f"copy of the tree: {copy_dir}; build: {build_dir}")
    sync_copy(copy_dir)
    ok, output = build(copy_dir, build_dir, args.jobs)
    if not ok:
        sys.exit(f"mutation.py: the unmutated copy does not build:\n{output}")
    if not args.skip_baseline:
        passed, failed = run_tests(copy_dir, build_dir, "", args.timeout)
        if not passed:
            sys.exit(f"mutation.py: the unmutated suite fails ({failed}); fix it first")

    results = []
    started = time.time()
    for n, (mid, path, original, replacement, hint, what) in enumerate(selected, start=1):
        target = os.path.join(copy_dir, path)
        with open(target) as f:
            text = f.read()
        entry = {"id": mid, "file": path, "breaks": what}
        if text.count(original) != 1:
            entry["status"] = "stale"
            entry["detail"] = f"original text found {text.count(original)} times"
        else:
            t0 = time.time()
            with open(target, "w") as f:
                f.write(text.replace(original, replacement))
            try:
                ok, output = build(copy_dir, build_dir, args.jobs, python=path.startswith("python/"))
                if not ok:
                    entry["status"], entry["detail"] = "no-build", output[-600:]
                else:
                    # A binding's mutant is for the Python suite (its hint a pytest -k); the rest for the unit suite.
                    if path.startswith("src/mpi/"):  # hint: the ctest's name
                        passed, failed = run_ctest(copy_dir, build_dir, hint, args.timeout)
                    else:
                        runner = run_pytest if path.startswith("python/") else run_tests
                        passed, failed = runner(copy_dir, build_dir, hint, args.timeout)
                        if passed:
                            passed, failed = runner(copy_dir, build_dir, "", args.timeout)
                    entry["status"] = "survived" if passed else "killed"
                    entry["killed_by"] = failed
            finally:
                with open(target, "w") as f:
                    f.write(text)
            entry["seconds"] = round(time.time() - t0, 1)
        results.append(entry)
        log(f"[{n}/{len(selected)}] {mid}: {entry['status']}"
            + (f" by {', '.join(entry.get('killed_by', [])[:3])}" if entry["status"] == "killed" else "")
            + (f" ({entry.get('seconds')} s)" if "seconds" in entry else ""))
        if args.report:  # written after every mutant, so an interrupted run keeps what it measured
            with open(args.report, "w") as f:
                json.dump({"results": results}, f, indent=2)
    build(copy_dir, build_dir, args.jobs)  # leave the copy's build unmutated

    killed = sum(r["status"] == "killed" for r in results)
    survived = [r for r in results if r["status"] == "survived"]
    other = [r for r in results if r["status"] in ("stale", "no-build")]
    scored = killed + len(survived)
    log(f"\nmutation score: {killed}/{scored} killed"
        + (f" = {100.0 * killed / scored:.1f} %" if scored else "")
        + f"; {len(other)} stale or not building; {time.time() - started:.0f} s")
    for r in survived:
        log(f"  survived: {r['id']} ({r['file']}): {r['breaks']}")
    for r in other:
        log(f"  {r['status']}: {r['id']} ({r['file']}): {r.get('detail', '')[:200]}")
    if args.report:
        with open(args.report, "w") as f:
            json.dump({"killed": killed, "scored": scored, "results": results}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
