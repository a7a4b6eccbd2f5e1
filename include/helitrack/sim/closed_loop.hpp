#pragma once
// The closed loop of Section V as an object that advances one plant step at a time: the plant with its actuators
// (transport delay, effectiveness, servos), the wind, the sensing loop and its estimator, the controller and the
// reference, each at its own rate on the plant-step grid. A caller can read the state, inject signals and stop
// between any two steps; Simulate (simulation.hpp) is a loop over it with the default sinks.
//
// One plant step j (time t_j = j h) does, in order:
//   1. the sensors due at j sample the state (the IMU under the input applied over the step that ended at t_j);
//   2. when j is a controller sample: the feedback (the estimate, or the true state) and the reference go to the
//      controller (through the position failsafe while the estimate's position is invalid), the sample is logged to the sinks, and the run stops if the state is non-finite or diverged
//      (the last sample is logged, not integrated past);
//   3. the command held since the last sample, plus the actuator injections at t_j, enters the delay line; its
//      output times the effectiveness is what the servos (or, without servos, the rotor) receive over [t_j, t_j+h];
//   4. the plant is integrated over the step with RK4, the wind held over it.
#include <array>
#include <chrono>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "helitrack/control/controller.hpp"
#include "helitrack/control/reference.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/sim/sensing.hpp"
#include "helitrack/sim/position_failsafe.hpp"
#include "helitrack/sim/simulation.hpp"
#include "helitrack/sim/turbulence.hpp"

namespace helitrack {

/// Where an additive signal enters the loop. Each is one scalar channel; the names (InjectionPointNames) are what
/// files, the CLI and Python call them.
enum class InjectionPoint : int {
  // The actuator commands before the delay, the effectiveness and the servos (ServoChannel order) [N, N, rad, rad].
  kActuatorThrustMain, kActuatorThrustTail, kActuatorTiltLon, kActuatorTiltLat,
  // The command between outer and inner loop (InnerLoopCommandOffset): attitude [rad], main-rotor thrust [N].
  kCommandRoll, kCommandPitch, kCommandYaw, kCommandThrustMain,
  // The position reference the controller tracks, NED [m].
  kReferenceNorth, kReferenceEast, kReferenceDown,
  // A disturbance force and torque on the airframe, body axes [N, N m].
  kForceBodyX, kForceBodyY, kForceBodyZ, kTorqueBodyX, kTorqueBodyY, kTorqueBodyZ,
  // The feedback the controller reads (the estimate with sensing, else the true state): position, ground
  // velocity (NED), Euler angles, body rates [m, m/s, rad, rad/s].
  kFeedbackNorth, kFeedbackEast, kFeedbackDown, kFeedbackVelocityNorth, kFeedbackVelocityEast,
  kFeedbackVelocityDown, kFeedbackRoll, kFeedbackPitch, kFeedbackYaw, kFeedbackRateX, kFeedbackRateY,
  kFeedbackRateZ,
  // Each sensor's output (with sensing active; SensorOutputOffsets): IMU specific force and rate (body), GNSS
  // position and velocity (NED), magnetometer (body) [T], dual-antenna yaw [rad], baro altitude [m].
  kImuAccelX, kImuAccelY, kImuAccelZ, kImuGyroX, kImuGyroY, kImuGyroZ,
  kGnssNorth, kGnssEast, kGnssDown, kGnssVelocityNorth, kGnssVelocityEast, kGnssVelocityDown,
  kMagnetometerX, kMagnetometerY, kMagnetometerZ, kHeadingYaw, kBaroAltitude,
  kCount
};
inline constexpr int kInjectionPointCount = static_cast<int>(InjectionPoint::kCount);

/// Every injection point with its name ("actuator.tilt_lon_rad", "command.roll_rad", "reference.north_m",
/// "force_body.x_n", "feedback.yaw_rad", "sensor.gnss.north_m", ...), in enum order.
std::span<const std::pair<std::string_view, InjectionPoint>> InjectionPointNames();
/// The point of a name, or nothing.
std::optional<InjectionPoint> InjectionPointFromName(std::string_view name);
std::string_view InjectionPointName(InjectionPoint point);

/// A signal: its value at a time [the point's unit]. Deterministic: a random signal draws from its own seeded
/// generator, so a flight is a function of its settings and signals. Evaluated on the plant-step grid (actuators,
/// disturbances, sensors) or at the controller's samples (command, reference, feedback), held in between.
using InjectionSignal = std::function<double(double time_s)>;

/// Why a closed loop refuses an injection (Inject returns it; nothing is added).
enum class InjectionError {
  kNone = 0,
  kEmptySignal,
  kUnknownPoint,
  kNotAtThisController,  ///< a command point on a controller that is not an outer/inner cascade
  kNoSensing,            ///< a sensor point on a flight with perfect feedback
};

/// What a plant step shows to a plant-step sink (a sensor-level log, a real-time bridge): the loop after step 1
/// of the header, before integration.
struct PlantStepView {
  long index = 0;
  double time_s = 0.0;
  const PlantState* state = nullptr;
  const RotorInputs* applied_inputs = nullptr;  ///< what the servos receive over this step
  const Disturbance* disturbance = nullptr;     ///< the wind and forces held over this step
};

class ClosedLoop {
 public:
  using SampleSink = std::function<void(const SimulationSample&)>;
  using PlantStepSink = std::function<void(const PlantStepView&)>;

  /// The loop of `world` (the vehicle flown) under `settings`, tracking `trajectory` with `controller` (designed
  /// on whatever vehicle its maker chose). Settings must be valid (ValidateSimulationSettings); the referenced
  /// objects must outlive the loop. Reset() is called: the loop starts at t = 0.
  ClosedLoop(const HelicopterParameters& world, const SimulationSettings& settings, const Trajectory& trajectory,
             TrackingController& controller);

  /// Back to t = 0: the plant at the initial state with its actuators at the hover trim, the controller Reset(),
  /// the sensors reseeded and the estimator aligned again. Injections and sinks are kept.
  void Reset();

  /// Adds `signal` at `point` (signals at one point add up). Between any two steps.
  InjectionError Inject(InjectionPoint point, InjectionSignal signal);
  void ClearInjections();

  /// Calls `sink` with every `every`-th logged controller sample (the first included), in time order. Returns an
  /// id for Unsubscribe.
  int Subscribe(SampleSink sink, long every = 1);
  void Unsubscribe(int id);
  /// Calls `sink` at every plant step (after the sensors, before integration).
  void SubscribePlantSteps(PlantStepSink sink);

  /// One plant step. Returns false, and does nothing, once the loop has finished (its last sample logged, or
  /// stopped as failed).
  bool Step();
  /// Steps until time_s() >= t (to the plant-step grid) or the loop finishes; returns !finished().
  bool AdvanceTo(double t);
  /// Steps to the end.
  void Run();

  [[nodiscard]] bool finished() const { return finished_; }
  [[nodiscard]] bool failed() const { return result_.failed; }
  [[nodiscard]] const std::string& failure_reason() const { return result_.failure_reason; }
  /// Time of the next step (the state's time) [s].
  [[nodiscard]] double time_s() const { return static_cast<double>(step_index_) * plant_step_s_; }
  [[nodiscard]] long step_index() const { return step_index_; }
  [[nodiscard]] double plant_step_s() const { return plant_step_s_; }
  [[nodiscard]] long steps_per_sample() const { return steps_per_sample_; }
  /// The transport delay of channel c (0-3: T_M, T_T, a, b) in plant steps; without c, the longest.
  [[nodiscard]] long delay_steps(int c) const { return channel_delay_steps_[c]; }
  [[nodiscard]] long delay_steps() const { return channel_delay_steps_.maxCoeff(); }
  /// Controller samples a whole flight logs (duration / period + 1).
  [[nodiscard]] long sample_count() const { return samples_; }
  [[nodiscard]] const PlantState& state() const { return state_; }
  /// The controller's last output (held until its next sample).
  [[nodiscard]] const ControllerOutput& controller_output() const { return last_sample_.output; }
  /// The last step's command after the actuator injections, entering the delay line.
  [[nodiscard]] const RotorInputs& commanded_inputs() const { return commanded_; }
  /// The last step's input to the servos: the delayed command times the effectiveness.
  [[nodiscard]] const RotorInputs& applied_inputs() const { return applied_; }
  /// The last logged controller sample.
  [[nodiscard]] const SimulationSample& last_sample() const { return last_sample_; }
  [[nodiscard]] const SensingLoop* sensing() const { return sensing_ ? &*sensing_ : nullptr; }

  /// The run's result (samples empty: they went to the sinks) with the sensing counters and the wall time since
  /// Reset(), moved out: call it once, at the end.
  [[nodiscard]] SimulationResult TakeResult();

 private:
  double Injected(InjectionPoint point, double time_s) const;
  /// The three consecutive points from `first` (an x, y, z or N, E, D triple) as a vector.
  Vec3 Injected3(InjectionPoint first, double time_s) const;
  bool HasInjection(int first, int count) const;
  Disturbance DisturbanceAt(double time_s) const;
  void ControllerSample(double time_s, const Disturbance& wind);
  void SetSensorOffsets();

  const HelicopterParameters& world_;
  const SimulationSettings& settings_;
  const Trajectory& trajectory_;
  TrackingController& controller_;
  double period_s_ = 0.0, plant_step_s_ = 0.0;
  long steps_per_sample_ = 1, samples_ = 0, steps_per_turbulence_ = 1;
  Eigen::Matrix<long, 4, 1> channel_delay_steps_ = Eigen::Matrix<long, 4, 1>::Zero();
  RotorInputs trim_inputs_;

  std::optional<SensingLoop> sensing_;
  PositionFailsafe failsafe_;
  ResetCompensation reset_compensation_;  ///< the estimator's resets taken out of what the controller sees
  bool failsafe_flew_ = false;            ///< at the previous controller sample
  DrydenTurbulence turbulence_;
  Vec3 turbulence_ned_ = Vec3::Zero();
  long next_turbulence_step_ = 0;

  PlantState state_;
  long step_index_ = 0, sample_index_ = 0;
  bool finished_ = false;
  RotorInputs held_, commanded_, applied_, last_applied_;
  /// The commands of the last (longest delay + 1) steps, a ring: written at delay_next_, channel c read delay_steps(c)
  /// behind it.
  std::vector<Vec4> delay_line_;
  std::size_t delay_next_ = 0;
  SimulationSample last_sample_;
  SimulationResult result_;
  std::chrono::steady_clock::time_point start_;

  std::array<std::vector<InjectionSignal>, kInjectionPointCount> injections_;
  struct Subscription {
    SampleSink sink;
    long every = 1;
  };
  std::vector<Subscription> sample_sinks_;
  std::vector<PlantStepSink> step_sinks_;
};

}  // namespace helitrack
