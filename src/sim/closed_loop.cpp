#include "helitrack/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>

#include "helitrack/math/rk4.hpp"
#include "helitrack/math/validation.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack {
namespace {

using P = InjectionPoint;
constexpr std::pair<std::string_view, InjectionPoint> kNames[] = {
    {"actuator.thrust_main_n", P::kActuatorThrustMain},
    {"actuator.thrust_tail_n", P::kActuatorThrustTail},
    {"actuator.tilt_lon_rad", P::kActuatorTiltLon},
    {"actuator.tilt_lat_rad", P::kActuatorTiltLat},
    {"command.roll_rad", P::kCommandRoll},
    {"command.pitch_rad", P::kCommandPitch},
    {"command.yaw_rad", P::kCommandYaw},
    {"command.thrust_main_n", P::kCommandThrustMain},
    {"reference.north_m", P::kReferenceNorth},
    {"reference.east_m", P::kReferenceEast},
    {"reference.down_m", P::kReferenceDown},
    {"force_body.x_n", P::kForceBodyX},
    {"force_body.y_n", P::kForceBodyY},
    {"force_body.z_n", P::kForceBodyZ},
    {"torque_body.x_nm", P::kTorqueBodyX},
    {"torque_body.y_nm", P::kTorqueBodyY},
    {"torque_body.z_nm", P::kTorqueBodyZ},
    {"feedback.north_m", P::kFeedbackNorth},
    {"feedback.east_m", P::kFeedbackEast},
    {"feedback.down_m", P::kFeedbackDown},
    {"feedback.velocity_north_mps", P::kFeedbackVelocityNorth},
    {"feedback.velocity_east_mps", P::kFeedbackVelocityEast},
    {"feedback.velocity_down_mps", P::kFeedbackVelocityDown},
    {"feedback.roll_rad", P::kFeedbackRoll},
    {"feedback.pitch_rad", P::kFeedbackPitch},
    {"feedback.yaw_rad", P::kFeedbackYaw},
    {"feedback.rate_x_radps", P::kFeedbackRateX},
    {"feedback.rate_y_radps", P::kFeedbackRateY},
    {"feedback.rate_z_radps", P::kFeedbackRateZ},
    {"sensor.imu.accel_x_mps2", P::kImuAccelX},
    {"sensor.imu.accel_y_mps2", P::kImuAccelY},
    {"sensor.imu.accel_z_mps2", P::kImuAccelZ},
    {"sensor.imu.gyro_x_radps", P::kImuGyroX},
    {"sensor.imu.gyro_y_radps", P::kImuGyroY},
    {"sensor.imu.gyro_z_radps", P::kImuGyroZ},
    {"sensor.gnss.north_m", P::kGnssNorth},
    {"sensor.gnss.east_m", P::kGnssEast},
    {"sensor.gnss.down_m", P::kGnssDown},
    {"sensor.gnss.velocity_north_mps", P::kGnssVelocityNorth},
    {"sensor.gnss.velocity_east_mps", P::kGnssVelocityEast},
    {"sensor.gnss.velocity_down_mps", P::kGnssVelocityDown},
    {"sensor.magnetometer.x_t", P::kMagnetometerX},
    {"sensor.magnetometer.y_t", P::kMagnetometerY},
    {"sensor.magnetometer.z_t", P::kMagnetometerZ},
    {"sensor.heading.yaw_rad", P::kHeadingYaw},
    {"sensor.baro.altitude_m", P::kBaroAltitude},
};
static_assert(std::size(kNames) == static_cast<std::size_t>(kInjectionPointCount), "one name per point");

constexpr int Index(InjectionPoint p) { return static_cast<int>(p); }

}  // namespace

std::span<const std::pair<std::string_view, InjectionPoint>> InjectionPointNames() { return kNames; }

std::optional<InjectionPoint> InjectionPointFromName(std::string_view name) {
  for (const auto& [n, p] : kNames)
    if (n == name) return p;
  return std::nullopt;
}

std::string_view InjectionPointName(InjectionPoint point) {
  const int i = Index(point);
  return i >= 0 && i < kInjectionPointCount ? kNames[i].first : std::string_view("unknown");
}

ClosedLoop::ClosedLoop(const HelicopterParameters& world, const SimulationSettings& settings,
                       const Trajectory& trajectory, TrackingController& controller)
    : world_(world),
      settings_(settings),
      trajectory_(trajectory),
      controller_(controller),
      turbulence_(settings.turbulence.dryden) {
  period_s_ = controller.SamplePeriod();
  steps_per_sample_ = std::max(1L, IntegerPeriodRatio(period_s_, settings.plant_step_s));
  plant_step_s_ = period_s_ / static_cast<double>(steps_per_sample_);
  samples_ = static_cast<long>(std::floor(settings.duration_s / period_s_ + 1e-9)) + 1;
  steps_per_turbulence_ = std::max(1L, std::lround(settings.turbulence.dryden.sample_time_s / plant_step_s_));
  for (int c = 0; c < 4; ++c) {
    const double delay_s = settings.actuators.delay_s + settings.actuators.channel_delay_s[c];
    channel_delay_steps_[c] = std::lround(delay_s / plant_step_s_);
  }
  if (channel_delay_steps_.maxCoeff() > 0)
    delay_line_.resize(static_cast<std::size_t>(channel_delay_steps_.maxCoeff()) + 1);
  trim_inputs_ = SolveHoverTrim(world, settings.plant.force_model).inputs;
  // Sensors and estimator (docs/sensing.md): constructed only when active, so the perfect default is untouched.
  if (settings.sensing.Active()) sensing_.emplace(settings.sensing, settings.plant_step_s, world.gravity_mps2);
  result_.controller_step_us.reserve(static_cast<std::size_t>(samples_));
  Reset();
}

void ClosedLoop::Reset() {
  start_ = std::chrono::steady_clock::now();
  controller_.Reset();
  const Vec4 effectiveness = settings_.actuators.effectiveness;
  const RotorInputs applied_trim =
      RotorInputsFromVector(effectiveness.cwiseProduct(RotorInputsAsVector(trim_inputs_)));
  failsafe_.Reset();
  reset_compensation_.Reset();
  failsafe_flew_ = false;
  if (sensing_) {
    // The sensor offsets act on the pad before take-off too (its times are negative): a signal that is non-zero
    // there is a bias the filter aligns with, as a real sensor's would be.
    SetSensorOffsets();
    sensing_->Reset();
    sensing_->AlignAtRest(settings_.initial_state);
  }
  // Actuator states (servos, flapping) start in equilibrium with what they receive at the hover trim.
  state_ = InitializeActuatorsAtTrim(world_, settings_.plant, settings_.initial_state, applied_trim);
  turbulence_.Reset(settings_.turbulence.dryden.seed);
  turbulence_ned_.setZero();
  next_turbulence_step_ = 0;
  step_index_ = 0;
  sample_index_ = 0;
  finished_ = false;
  // Before the first command the vehicle is at the trim: what was commanded, and what the IMU sees acting.
  held_ = commanded_ = trim_inputs_;
  applied_ = last_applied_ = applied_trim;
  std::fill(delay_line_.begin(), delay_line_.end(), RotorInputsAsVector(trim_inputs_));
  delay_next_ = 0;
  last_sample_ = SimulationSample{};
  std::vector<double> step_times = std::move(result_.controller_step_us);
  step_times.clear();
  result_ = SimulationResult{};
  result_.controller_step_us = std::move(step_times);
}

InjectionError ClosedLoop::Inject(InjectionPoint point, InjectionSignal signal) {
  if (!signal) return InjectionError::kEmptySignal;
  const int i = Index(point);
  if (i < 0 || i >= kInjectionPointCount) return InjectionError::kUnknownPoint;
  if (i >= Index(P::kCommandRoll) && i <= Index(P::kCommandThrustMain) && !controller_.AppliesInnerLoopCommandOffset())
    return InjectionError::kNotAtThisController;
  if (i >= Index(P::kImuAccelX) && !sensing_) return InjectionError::kNoSensing;
  injections_[static_cast<std::size_t>(i)].push_back(std::move(signal));
  return InjectionError::kNone;
}

void ClosedLoop::ClearInjections() {
  for (auto& signals : injections_) signals.clear();
  controller_.SetInnerLoopCommandOffset(InnerLoopCommandOffset{});
}

int ClosedLoop::Subscribe(SampleSink sink, long every) {
  sample_sinks_.push_back(Subscription{std::move(sink), std::max(1L, every)});
  return static_cast<int>(sample_sinks_.size()) - 1;
}

void ClosedLoop::Unsubscribe(int id) {
  if (id >= 0 && id < static_cast<int>(sample_sinks_.size())) sample_sinks_[static_cast<std::size_t>(id)].sink = nullptr;
}

void ClosedLoop::SubscribePlantSteps(PlantStepSink sink) { step_sinks_.push_back(std::move(sink)); }

double ClosedLoop::Injected(InjectionPoint point, double time_s) const {
  double sum = 0.0;
  for (const InjectionSignal& signal : injections_[static_cast<std::size_t>(Index(point))]) sum += signal(time_s);
  return sum;
}

Vec3 ClosedLoop::Injected3(InjectionPoint first, double time_s) const {
  const int i = Index(first);
  return Vec3(Injected(first, time_s), Injected(static_cast<InjectionPoint>(i + 1), time_s),
              Injected(static_cast<InjectionPoint>(i + 2), time_s));
}

bool ClosedLoop::HasInjection(int first, int count) const {
  for (int i = first; i < first + count; ++i)
    if (!injections_[static_cast<std::size_t>(i)].empty()) return true;
  return false;
}

void ClosedLoop::SetSensorOffsets() {
  // The sensing loop asks for its offsets at each sample's time; a closure over this loop's signals, so that a
  // signal injected later is seen from then on.
  sensing_->SetOutputOffsets([this](double t, SensorOutputOffsets* o) {
    if (!HasInjection(Index(P::kImuAccelX), Index(P::kCount) - Index(P::kImuAccelX))) return;
    o->accel_mps2 = Injected3(P::kImuAccelX, t);
    o->gyro_radps = Injected3(P::kImuGyroX, t);
    o->gnss_position_ned_m = Injected3(P::kGnssNorth, t);
    o->gnss_velocity_ned_mps = Injected3(P::kGnssVelocityNorth, t);
    o->magnetometer_body_t = Injected3(P::kMagnetometerX, t);
    o->yaw_rad = Injected(P::kHeadingYaw, t);
    o->baro_altitude_m = Injected(P::kBaroAltitude, t);
  });
}

Disturbance ClosedLoop::DisturbanceAt(double time_s) const {
  Disturbance d = WindAt(settings_, time_s);
  if (settings_.turbulence.enabled) {
    (settings_.turbulence.entry == WindEntry::kKinematic ? d.wind_kinematic_ned_mps : d.wind_air_ned_mps) +=
        turbulence_ned_;
  }
  if (HasInjection(Index(P::kForceBodyX), 6)) {
    d.force_body_n += Injected3(P::kForceBodyX, time_s);
    d.torque_body_nm += Injected3(P::kTorqueBodyX, time_s);
  }
  return d;
}

void ClosedLoop::ControllerSample(double t, const Disturbance& wind) {
  using Clock = std::chrono::steady_clock;
  SimulationSample& sample = last_sample_;
  sample = SimulationSample{};
  sample.time_s = t;
  sample.state = state_;
  sample.ground_velocity_ned_mps = GroundVelocity(state_, wind);
  sample.reference = trajectory_.Sample(t);
  sample.wind_ned_mps = wind.wind_kinematic_ned_mps + wind.wind_air_ned_mps;
  if (HasInjection(Index(P::kReferenceNorth), 3)) {
    sample.reference.position_ned_m += Injected3(P::kReferenceNorth, t);
  }
  Measurement measurement;
  if (sensing_) {
    sample.estimate = sensing_->Estimate();
    measurement = sample.estimate.measurement;
    measurement.time_s = t;
    // No controller flies a position the estimator has declared invalid: the failsafe's hover instead.
    sample.failsafe = failsafe_.Apply(sample.estimate.position_valid, t, &measurement, &sample.reference);
    // A reset's step is no motion: the reference takes it, so the controller does not kick on it.
    reset_compensation_.Apply(sample.estimate, sample.failsafe || failsafe_flew_, t, &sample.reference);
    failsafe_flew_ = sample.failsafe;
  } else {
    measurement = MeasureState(state_, wind, t);
  }
  if (HasInjection(Index(P::kFeedbackNorth), 12)) {
    measurement.position_ned_m += Injected3(P::kFeedbackNorth, t);
    measurement.velocity_ned_mps += Injected3(P::kFeedbackVelocityNorth, t);
    measurement.euler_rad += Injected3(P::kFeedbackRoll, t);
    measurement.omega_body_radps += Injected3(P::kFeedbackRateX, t);
  }
  if (HasInjection(Index(P::kCommandRoll), 4)) {
    InnerLoopCommandOffset offset;
    offset.euler_rad = Vec3(Injected(P::kCommandRoll, t), Injected(P::kCommandPitch, t), Injected(P::kCommandYaw, t));
    offset.thrust_main_n = Injected(P::kCommandThrustMain, t);
    controller_.SetInnerLoopCommandOffset(offset);
  }
  const auto step_start = Clock::now();
  controller_.Step(measurement, sample.reference, &sample.output);
  const auto step_end = Clock::now();
  result_.controller_step_us.push_back(std::chrono::duration<double, std::micro>(step_end - step_start).count());
  for (const Subscription& s : sample_sinks_)
    if (s.sink && sample_index_ % s.every == 0) s.sink(sample);

  const double error = (state_.position_ned_m - sample.reference.position_ned_m).norm();
  if (!state_.AllFinite() || !std::isfinite(error)) {
    result_.failed = true;
    result_.failure_reason = "non-finite state at t = " + std::to_string(t) + " s";
    finished_ = true;
  } else if (error > settings_.divergence_position_error_m) {
    result_.failed = true;
    result_.failure_reason =
        "diverged: position error " + std::to_string(error) + " m at t = " + std::to_string(t) + " s";
    finished_ = true;
  }
  ++sample_index_;
  if (sample_index_ == samples_) finished_ = true;  // the last sample is logged, not integrated past the end
  held_ = sample.output.inputs;  // zero-order hold over the controller period
}

bool ClosedLoop::Step() {
  if (finished_) return false;
  const long j = step_index_;
  // The time as k T + i h (sample k, sub-step i), not j h: the controller samples fall exactly on k T.
  const long k = j / steps_per_sample_, i = j % steps_per_sample_;
  const double t = static_cast<double>(k) * period_s_ + static_cast<double>(i) * plant_step_s_;
  const bool controller_due = i == 0;
  const Disturbance wind = DisturbanceAt(t);
  if (sensing_) {
    // Sampled before the controller reads the estimate; the IMU sees the acceleration under the input applied
    // over the step that ends at t.
    if (sensing_->ImuDue(j)) {
      const PlantState derivative = PlantDerivative(world_, settings_.plant, state_, last_applied_, wind);
      sensing_->Step(j, t, state_, wind, &derivative);
    } else {
      sensing_->Step(j, t, state_, wind, nullptr);
    }
  }
  if (controller_due) {
    ControllerSample(t, wind);
    if (finished_) return true;
  }

  // The actuator path: the held command plus the actuator injections, the transport delay, the effectiveness.
  commanded_ = held_;
  if (HasInjection(Index(P::kActuatorThrustMain), 4)) {
    commanded_.thrust_main_n += Injected(P::kActuatorThrustMain, t);
    commanded_.thrust_tail_n += Injected(P::kActuatorThrustTail, t);
    commanded_.tilt_lon_rad += Injected(P::kActuatorTiltLon, t);
    commanded_.tilt_lat_rad += Injected(P::kActuatorTiltLat, t);
  }
  RotorInputs delayed = commanded_;
  if (!delay_line_.empty()) {
    const std::size_t size = delay_line_.size();
    delay_line_[delay_next_] = RotorInputsAsVector(commanded_);
    Vec4 out;
    for (int c = 0; c < 4; ++c)  // the command written delay_steps(c) steps ago (the ring starts at the trim)
      out[c] = delay_line_[(delay_next_ + size - static_cast<std::size_t>(channel_delay_steps_[c])) % size][c];
    delayed = RotorInputsFromVector(out);
    delay_next_ = (delay_next_ + 1) % size;
  }
  applied_ = RotorInputsFromVector(settings_.actuators.effectiveness.cwiseProduct(RotorInputsAsVector(delayed)));

  if (settings_.turbulence.enabled && j == next_turbulence_step_) {
    const Vec3 air_velocity = state_.velocity_ned_mps - wind.wind_air_ned_mps;
    turbulence_ned_ = turbulence_.Step(-state_.position_ned_m.z(), air_velocity.norm());
    next_turbulence_step_ += steps_per_turbulence_;
  }
  // The wind is held over each plant step, so a gust switched on at a step boundary is not smeared by RK4.
  const Disturbance wind_held = settings_.turbulence.enabled ? DisturbanceAt(t) : wind;
  if (!step_sinks_.empty()) {
    const PlantStepView view{j, t, &state_, &applied_, &wind_held};
    for (const PlantStepSink& sink : step_sinks_) sink(view);
  }
  const RotorInputs applied = applied_;
  const auto f = [&](double, const PlantState& x) {
    return PlantDerivative(world_, settings_.plant, x, applied, wind_held);
  };
  state_ = Rk4Step(f, t, state_, plant_step_s_);
  last_applied_ = applied_;
  ++step_index_;
  return true;
}

bool ClosedLoop::AdvanceTo(double t) {
  while (!finished_ && time_s() < t - 0.5 * plant_step_s_) Step();
  return !finished_;
}

void ClosedLoop::Run() {
  while (Step()) {
  }
}

SimulationResult ClosedLoop::TakeResult() {
  SimulationResult out = std::move(result_);
  result_ = SimulationResult{};
  if (sensing_) {
    out.sensing.active = true;
    out.sensing.counters = sensing_->counters();
    out.sensing.raw_gnss_position_error_sq_sum = sensing_->raw_gnss_error_sq_sum();
    out.sensing.raw_gnss_count = sensing_->raw_gnss_count();
    out.sensing.failsafe_engagements = failsafe_.engagements();
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return out;
}

}  // namespace helitrack
