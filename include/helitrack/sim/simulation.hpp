#pragma once
// The closed loop of Section V: the plant integrated with RK4 at a fine fixed step, a controller sampled at its own
// period with a zero-order hold on its inputs, a wind gust switched on at a given time.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "helitrack/control/controller.hpp"
#include "helitrack/control/reference.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/sim/sensing.hpp"
#include "helitrack/sim/turbulence.hpp"

namespace helitrack {

/// How a wind velocity acts on the vehicle (docs/plant-fidelity.md).
enum class WindEntry {
  kKinematic,  ///< added to the position kinematics, Pdot = V + V_wind (the paper's gust; conventions.md erratum 7)
  kDrag,       ///< air-mass velocity seen by the fuselage drag only (needs plant.fuselage_drag)
};

/// The paper's persistent gust: a constant wind velocity switched on at a time. A scenario gives it as the vector
/// velocity_ned_mps or by direction (GustDirection, docs/conventions.md "Gust direction"); the simulation flies the
/// vector.
struct GustSettings {
  bool enabled = true;
  Vec3 velocity_ned_mps = Vec3(1.0, 1.0, 0.5);
  double onset_s = 15.0;
  WindEntry entry = WindEntry::kKinematic;
};

/// A wind velocity by speed and direction (docs/conventions.md, "Gust direction"): `azimuth_rad` is the horizontal
/// direction the air moves toward, from north toward east (pi/2: toward east; the Dryden u axis of
/// turbulence.hpp uses the same angle); `elevation_rad` is the angle above the horizontal plane, in
/// [-pi/2, pi/2], so a positive elevation (air moving up) has a negative NED z component. The velocity is
/// speed * (cos(el) cos(az), cos(el) sin(az), -sin(el)).
struct GustDirection {
  double speed_mps = 0.0;
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
};

/// The NED velocity of a direction (the formula above).
Vec3 GustVelocityOf(const GustDirection& direction);
/// The direction of a NED velocity: speed |v|, azimuth atan2(v_e, v_n) in (-pi, pi], elevation
/// atan2(-v_d, |v_horizontal|); a zero or vertical vector has azimuth 0 (and a zero vector elevation 0).
GustDirection GustDirectionOf(const Vec3& velocity_ned_mps);

/// Dryden turbulence (MIL-F-8785C, low altitude) on top of the gust; altitude is -z above the NED origin.
struct TurbulenceSettings {
  bool enabled = false;
  DrydenTurbulenceOptions dryden;
  WindEntry entry = WindEntry::kDrag;
};

/// The actuator path between the controller and the servos (the closed loop applies it; docs/closed-loop.md).
struct ActuatorPathSettings {
  /// Transport delay of the commands: computation plus servo latency, a whole multiple of the plant step [s].
  double delay_s = 0.0;
  /// An extra delay per channel (T_M, T_T, a, b) on top of delay_s, whole multiples of the plant step (a slower
  /// servo on one channel; the delay margin of one loop break is checked with it) [s].
  Vec4 channel_delay_s = Vec4::Zero();
  /// Per channel (T_M, T_T, a, b): the fraction of the command the vehicle realises (a worn linkage, a rotor with
  /// less authority); 1 is nominal.
  Vec4 effectiveness = Vec4::Ones();
};

struct SimulationSettings {
  double duration_s = 40.0;
  double plant_step_s = 0.001;  ///< RK4 step; the controller period must be an integer multiple of it
  PlantOptions plant;
  ActuatorPathSettings actuators;
  PlantState initial_state;
  GustSettings gust;
  TurbulenceSettings turbulence;
  /// A constant external force on the airframe, from t = 0 (e.g. an unmodelled side force) [N].
  Vec3 external_force_ned_n = Vec3::Zero();
  /// Sensors and the state estimator between plant and controller (docs/sensing.md). The default (perfect) feeds
  /// the controller the true state, as MeasureState.
  SensingSettings sensing;
  /// A run fails (diverged) when the position error exceeds this, or a state is non-finite [m].
  double divergence_position_error_m = 50.0;
};

/// Returns a one-line message naming the first inconsistent setting, or nothing.
std::optional<std::string> ValidateSimulationSettings(const SimulationSettings& settings, double controller_period_s);

/// Disturbance at time t without turbulence: the gust and the constant external force.
Disturbance WindAt(const SimulationSettings& settings, double time_s);

/// Measures the plant: perfect full-state feedback with ground velocity. The seam for sensor noise and estimators.
Measurement MeasureState(const PlantState& state, const Disturbance& disturbance, double time_s);

/// One logged controller sample.
struct SimulationSample {
  double time_s = 0.0;
  PlantState state;
  Vec3 ground_velocity_ned_mps = Vec3::Zero();
  ReferenceSample reference;
  ControllerOutput output;
  Vec3 wind_ned_mps = Vec3::Zero();  ///< total wind velocity (kinematic + through drag)
  /// What the estimator told the controller at this sample (with sensing active; else default).
  EstimatorOutput estimate;
  /// The position failsafe flew this sample (sim/position_failsafe.hpp): the reference above is its hover.
  bool failsafe = false;
};

/// What the sensing loop did over a run (with sensing active).
struct SensingSummary {
  bool active = false;
  EstimatorCounters counters;
  Vec3 raw_gnss_position_error_sq_sum = Vec3::Zero();  ///< raw GNSS solutions against the truth at validity [m^2]
  long raw_gnss_count = 0;
  long failsafe_engagements = 0;  ///< times the position failsafe engaged
};

struct SimulationResult {
  std::vector<SimulationSample> samples;  ///< one per controller sample, in time order
  bool failed = false;
  std::string failure_reason;             ///< empty when the run completed
  std::vector<double> controller_step_us;  ///< wall time of each controller step [us]
  double wall_s = 0.0;                     ///< wall time of the whole run [s]
  SensingSummary sensing;
};

/// What Simulate does with the logged samples besides returning them.
struct SimulateOptions {
  /// Called with every logged sample, in time order, as the run goes (e.g. to write it to disk at once).
  std::function<void(const SimulationSample&)> on_sample;
  /// false: SimulationResult::samples stays empty, so memory does not grow with the run (with on_sample and a
  /// MetricsAccumulator, a run of any length). controller_step_us still holds one entry per sample.
  bool keep_samples = true;
};

class ClosedLoop;
/// Flies `loop` from where it is to its end with the sinks of `options` subscribed while it flies, and takes its
/// result. Simulate and the scenario flights (io/scenario_flight.hpp) use it.
SimulationResult RunClosedLoop(ClosedLoop& loop, const SimulateOptions& options);

/// Runs the closed loop (sim/closed_loop.hpp) from settings.initial_state for settings.duration_s. The controller is Reset() first.
/// Stops early, marked failed, when the state becomes non-finite or the error exceeds the divergence bound.
SimulationResult Simulate(const HelicopterParameters& params, const SimulationSettings& settings,
                          const Trajectory& trajectory, TrackingController& controller);
SimulationResult Simulate(const HelicopterParameters& params, const SimulationSettings& settings,
                          const Trajectory& trajectory, TrackingController& controller, const SimulateOptions& options);

}  // namespace helitrack
