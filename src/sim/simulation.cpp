#include "helitrack/sim/simulation.hpp"

#include <cmath>

#include "helitrack/math/validation.hpp"
#include "helitrack/sim/closed_loop.hpp"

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
  if (!(std::isfinite(s.actuators.delay_s) && s.actuators.delay_s >= 0.0))
    return FieldError("actuators.delay_s", "non-negative and finite", s.actuators.delay_s);
  if (s.actuators.delay_s > 0.0 &&
      std::abs(s.actuators.delay_s / s.plant_step_s - std::round(s.actuators.delay_s / s.plant_step_s)) > 1e-6)
    return FieldError("actuators.delay_s", "a whole multiple of plant_step_s (" + FormatNumber(s.plant_step_s) + " s)",
                      s.actuators.delay_s);
  for (int i = 0; i < 4; ++i) {
    const double d = s.actuators.channel_delay_s[i];
    if (!(std::isfinite(d) && d >= 0.0))
      return FieldError(ElementName("actuators.channel_delay_s", i), "non-negative and finite", d);
    if (d > 0.0 && std::abs(d / s.plant_step_s - std::round(d / s.plant_step_s)) > 1e-6)
      return FieldError(ElementName("actuators.channel_delay_s", i),
                        "a whole multiple of plant_step_s (" + FormatNumber(s.plant_step_s) + " s)", d);
  }
  for (int i = 0; i < 4; ++i)
    if (!(std::isfinite(s.actuators.effectiveness[i]) && s.actuators.effectiveness[i] > 0.0))
      return FieldError(ElementName("actuators.effectiveness", i), "positive and finite", s.actuators.effectiveness[i]);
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

Vec3 GustVelocityOf(const GustDirection& g) {
  const double horizontal = g.speed_mps * std::cos(g.elevation_rad);
  return Vec3(horizontal * std::cos(g.azimuth_rad), horizontal * std::sin(g.azimuth_rad),
              -g.speed_mps * std::sin(g.elevation_rad));
}

GustDirection GustDirectionOf(const Vec3& v) {
  GustDirection g;
  g.speed_mps = v.norm();
  const double horizontal = std::hypot(v.x(), v.y());
  g.azimuth_rad = horizontal > 0.0 ? std::atan2(v.y(), v.x()) : 0.0;
  g.elevation_rad = g.speed_mps > 0.0 ? std::atan2(-v.z(), horizontal) : 0.0;
  return g;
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

SimulationResult RunClosedLoop(ClosedLoop& loop, const SimulateOptions& options) {
  std::vector<SimulationSample> samples;
  int keep = -1, on_sample = -1;
  if (options.keep_samples) {
    samples.reserve(static_cast<std::size_t>(loop.sample_count()));
    keep = loop.Subscribe([&samples](const SimulationSample& sample) { samples.push_back(sample); });
  }
  if (options.on_sample) on_sample = loop.Subscribe(options.on_sample);
  loop.Run();
  loop.Unsubscribe(keep);
  loop.Unsubscribe(on_sample);
  SimulationResult result = loop.TakeResult();
  result.samples = std::move(samples);
  return result;
}

SimulationResult Simulate(const HelicopterParameters& params, const SimulationSettings& s,
                          const Trajectory& trajectory, TrackingController& controller, const SimulateOptions& options) {
  ClosedLoop loop(params, s, trajectory, controller);
  return RunClosedLoop(loop, options);
}

}  // namespace helitrack
