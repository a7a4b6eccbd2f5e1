#include "helitrack/sim/simulation.hpp"

#include <chrono>
#include <cmath>

#include "helitrack/math/rk4.hpp"
#include "helitrack/math/validation.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack {

std::optional<std::string> ValidateSimulationSettings(const SimulationSettings& s, double controller_period_s) {
  // Fields named relative to SimulationSettings ("plant_step_s", "turbulence.dryden.sample_time_s"); a file
  // reader maps them to its keys.
  if (!(s.duration_s > 0.0)) return FieldError("duration_s", "positive", s.duration_s);
  if (!(s.plant_step_s > 0.0)) return FieldError("plant_step_s", "positive", s.plant_step_s);
  if (IntegerPeriodRatio(controller_period_s, s.plant_step_s) == 0) {
    return FieldError("plant_step_s", "a whole fraction of the controller period (" + FormatNumber(controller_period_s) + " s)",
                      s.plant_step_s);
  }
  if (!s.initial_state.AllFinite()) return FieldError("initial_state", "finite", "a non-finite value");
  if (!(std::abs(s.initial_state.euler_rad.y()) < 0.5 * kPi))
    return FieldError("initial_state.euler_rad[1]", "a pitch within (-pi/2, pi/2)", s.initial_state.euler_rad.y());
  if (!s.gust.velocity_ned_mps.allFinite()) return FieldError("gust.velocity_ned_mps", "finite", "a non-finite value");
  if (!std::isfinite(s.gust.onset_s)) return FieldError("gust.onset_s", "finite", s.gust.onset_s);
  if (!s.external_force_ned_n.allFinite())
    return FieldError("external_force_ned_n", "finite", "a non-finite value");
  if (!(s.divergence_position_error_m > 0.0))
    return FieldError("divergence_position_error_m", "positive", s.divergence_position_error_m);
  if (const auto error = ValidateDynamicsParameters(s.plant.dynamics)) return "plant.dynamics." + *error;
  // Checked also while turbulence is off, so that a bad value is reported when it is written, not when enabled.
  if (const auto error = ValidateDrydenTurbulenceOptions(s.turbulence.dryden)) return "turbulence.dryden." + *error;
  if (s.turbulence.enabled && IntegerPeriodRatio(s.turbulence.dryden.sample_time_s, s.plant_step_s) == 0) {
    return FieldError("turbulence.dryden.sample_time_s", "a whole multiple of plant_step_s (" + FormatNumber(s.plant_step_s) + " s)",
                      s.turbulence.dryden.sample_time_s);
  }
  if (const auto error = ValidateSensingSettings(s.sensing, s.plant_step_s)) return error;
  const bool drag_wind = (s.gust.enabled && s.gust.entry == WindEntry::kDrag) ||
                         (s.turbulence.enabled && s.turbulence.entry == WindEntry::kDrag);
  if (drag_wind && !s.plant.fuselage_drag)
    return FieldError("plant.fuselage_drag", "true when wind enters through drag (otherwise it has no effect)",
                      "false");
  return std::nullopt;
}

Disturbance WindAt(const SimulationSettings& s, double time_s) {
  Disturbance d;
  d.force_ned_n = s.external_force_ned_n;
  if (s.gust.enabled && time_s >= s.gust.onset_s) {
    (s.gust.entry == WindEntry::kKinematic ? d.wind_kinematic_ned_mps : d.wind_air_ned_mps) = s.gust.velocity_ned_mps;
  }
  return d;
}

Measurement MeasureState(const PlantState& state, const Disturbance& disturbance, double time_s) {
  Measurement m;
  m.time_s = time_s;
  m.position_ned_m = state.position_ned_m;
  m.velocity_ned_mps = GroundVelocity(state, disturbance);
  m.euler_rad = state.euler_rad;
  m.omega_body_radps = state.omega_body_radps;
  return m;
}

SimulationResult Simulate(const HelicopterParameters& params, const SimulationSettings& s,
                          const Trajectory& trajectory, TrackingController& controller) {
  return Simulate(params, s, trajectory, controller, SimulateOptions{});
}

SimulationResult Simulate(const HelicopterParameters& params, const SimulationSettings& s,
                          const Trajectory& trajectory, TrackingController& controller, const SimulateOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto run_start = Clock::now();
  SimulationResult result;
  const double period = controller.SamplePeriod();
  const long steps_per_sample = std::max(1L, IntegerPeriodRatio(period, s.plant_step_s));
  const double h = period / static_cast<double>(steps_per_sample);
  const long samples = static_cast<long>(std::floor(s.duration_s / period + 1e-9)) + 1;
  if (options.keep_samples) result.samples.reserve(static_cast<std::size_t>(samples));
  result.controller_step_us.reserve(static_cast<std::size_t>(samples));

  controller.Reset();
  // Sensors and estimator (docs/sensing.md): constructed only when active, so the perfect default is untouched.
  std::optional<SensingLoop> sensing;
  if (s.sensing.Active()) {
    sensing.emplace(s.sensing, s.plant_step_s, params.gravity_mps2);
    sensing->AlignAtRest(s.initial_state);
  }
  // Actuator states (servos, flapping) start at the hover trim's inputs, in equilibrium.
  const RotorInputs trim_inputs = SolveHoverTrim(params, s.plant.force_model).inputs;
  PlantState state = InitializeActuatorsAtTrim(params, s.plant, s.initial_state, trim_inputs);
  DrydenTurbulence turbulence(s.turbulence.dryden);
  Vec3 turbulence_ned = Vec3::Zero();
  long next_turbulence_step = 0;  // turbulence is sampled on the plant-step grid at its own period
  const long plant_steps_per_turbulence =
      std::max(1L, std::lround(s.turbulence.dryden.sample_time_s / h));
  long plant_step_index = 0;
  RotorInputs previous_held = trim_inputs;  // the input the IMU sees acting before the first command
  const auto disturbance_at = [&](double time_s) {
    Disturbance d = WindAt(s, time_s);
    if (s.turbulence.enabled) {
      (s.turbulence.entry == WindEntry::kKinematic ? d.wind_kinematic_ned_mps : d.wind_air_ned_mps) += turbulence_ned;
    }
    return d;
  };
  for (long k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * period;
    const Disturbance wind = disturbance_at(t);
    SimulationSample sample;
    sample.time_s = t;
    sample.state = state;
    sample.ground_velocity_ned_mps = GroundVelocity(state, wind);
    sample.reference = trajectory.Sample(t);
    sample.wind_ned_mps = wind.wind_kinematic_ned_mps + wind.wind_air_ned_mps;

    Measurement measurement;
    if (sensing) {
      // Sample at t before the controller reads the estimate; the IMU sees the acceleration under the input held
      // over the period that ends at t.
      const long index = k * steps_per_sample;
      if (sensing->ImuDue(index)) {
        const PlantState derivative = PlantDerivative(params, s.plant, state, previous_held, wind);
        sensing->Step(index, t, state, wind, &derivative);
      } else {
        sensing->Step(index, t, state, wind, nullptr);
      }
      sample.estimate = sensing->Estimate();
      measurement = sample.estimate.measurement;
      measurement.time_s = t;
    } else {
      measurement = MeasureState(state, wind, t);
    }
    const auto step_start = Clock::now();
    controller.Step(measurement, sample.reference, &sample.output);
    const auto step_end = Clock::now();
    result.controller_step_us.push_back(std::chrono::duration<double, std::micro>(step_end - step_start).count());
    if (options.on_sample) options.on_sample(sample);
    if (options.keep_samples) result.samples.push_back(sample);

    const double error = (state.position_ned_m - sample.reference.position_ned_m).norm();
    if (!state.AllFinite() || !std::isfinite(error)) {
      result.failed = true;
      result.failure_reason = "non-finite state at t = " + std::to_string(t) + " s";
      break;
    }
    if (error > s.divergence_position_error_m) {
      result.failed = true;
      result.failure_reason = "diverged: position error " + std::to_string(error) + " m at t = " +
                              std::to_string(t) + " s";
      break;
    }
    if (k + 1 == samples) break;  // the last sample is logged, not integrated past the end
    const RotorInputs held = sample.output.inputs;  // zero-order hold over the controller period
    previous_held = held;
    for (long i = 0; i < steps_per_sample; ++i) {
      const double ti = t + static_cast<double>(i) * h;
      if (sensing && i > 0) {
        const long index = k * steps_per_sample + i;
        const Disturbance wind_s = disturbance_at(ti);
        if (sensing->ImuDue(index)) {
          const PlantState derivative = PlantDerivative(params, s.plant, state, held, wind_s);
          sensing->Step(index, ti, state, wind_s, &derivative);
        } else {
          sensing->Step(index, ti, state, wind_s, nullptr);
        }
      }
      if (s.turbulence.enabled && plant_step_index == next_turbulence_step) {
        const Vec3 air_velocity = state.velocity_ned_mps - disturbance_at(ti).wind_air_ned_mps;
        turbulence_ned = turbulence.Step(-state.position_ned_m.z(), air_velocity.norm());
        next_turbulence_step += plant_steps_per_turbulence;
      }
      ++plant_step_index;
      // The wind is held over each plant step, so a gust switched on at a step boundary is not smeared by RK4.
      const Disturbance wind_i = disturbance_at(ti);
      const auto f = [&](double, const PlantState& x) { return PlantDerivative(params, s.plant, x, held, wind_i); };
      state = Rk4Step(f, ti, state, h);
    }
  }
  if (sensing) {
    result.sensing.active = true;
    result.sensing.counters = sensing->counters();
    result.sensing.raw_gnss_position_error_sq_sum = sensing->raw_gnss_error_sq_sum();
    result.sensing.raw_gnss_count = sensing->raw_gnss_count();
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - run_start).count();
  return result;
}

}  // namespace helitrack
