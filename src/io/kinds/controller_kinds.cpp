// The controller kinds: each kind's settings reader beside its factory, and the table that names them.
#include "helitrack/io/kinds/controller_kinds.hpp"

#include "helitrack/io/config_reader.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack::io {
namespace {

// ---- mpc_backstepping: the paper's MPC outer loop and backstepping inner loop ---------------------------------

template <int N>
void ReadSubsystem(ConfigReader r, SubsystemMpcSettings<N>* s) {
  r.Read("cost_horizon", &s->cost_horizon);
  r.Read("control_horizon", &s->control_horizon);
  Eigen::Matrix<double, N, 1> weight = s->state_weight;
  if constexpr (N == 2) r.Read("state_weight", &weight);
  if constexpr (N == 4) r.Read("state_weight", &weight);
  s->state_weight = weight;
  r.Read("input_weight", &s->input_weight);
  r.Finish();  // the values are checked with the whole outer loop (ValidateOuterLoopMpcSettings)
}

void ReadOuter(ConfigReader r, OuterLoopMpcSettings* o) {
  r.Read("sample_time_s", &o->sample_time_s);
  ReadSubsystem(r.Child("height"), &o->height);
  ReadSubsystem(r.Child("horizontal"), &o->horizontal);
  r.ReadEnum("beyond_control_horizon", &o->beyond_control_horizon,
             {{"hold_last_move", BeyondControlHorizon::kHoldLastMove},
              {"zero_deviation", BeyondControlHorizon::kZeroDeviation}});
  r.ReadEnum("terminal_weight", &o->terminal_weight,
             {{"none", TerminalWeight::kNone}, {"lqr", TerminalWeight::kLqr}});
  r.ReadEnum("input_gain_source", &o->input_gain_source,
             {{"current_measurement", InputGainSource::kCurrentMeasurement},
              {"reference", InputGainSource::kReference}});
  r.ReadEnum("solver", &o->solver,
             {{"scaled_gain", OuterLoopSolver::kScaledGain}, {"textbook", OuterLoopSolver::kTextbook}});
  r.Read("tilt_max_rad", &o->tilt_max_rad);
  r.Read("thrust_min_n", &o->thrust_min_n);
  r.Read("thrust_max_n", &o->thrust_max_n);
  r.Read("constrained", &o->constrained);  // docs/constrained-mpc.md
  r.Read("qp_max_iterations", &o->qp_max_iterations);
  r.Read("qp_warm_start", &o->qp_warm_start);
  r.ReadEnum("tilt_constraint", &o->tilt_constraint, {{"disk", TiltConstraint::kDisk}, {"box", TiltConstraint::kBox}});
  r.Read("qp_max_disk_passes", &o->qp_max_disk_passes);
  if (const auto error = ValidateOuterLoopMpcSettings(*o)) r.Fail(*error);
  r.Finish();
}

void ReadInner(ConfigReader r, MpcBacksteppingSettings* s) {
  BacksteppingSettings& b = s->inner;
  r.Read("sample_time_s", &s->inner_sample_time_s);
  r.Read("k_eta", &b.k_eta);
  r.Read("alpha", &b.alpha);
  r.Read("feedforward_euler_rate", &b.feedforward_euler_rate);
  r.Read("k_z", &b.k_z);
  r.Read("tilt_max_rad", &b.tilt_max_rad);
  r.Read("thrust_tail_max_n", &b.thrust_tail_max_n);
  if (const auto error = ValidateBacksteppingSettings(b)) r.Fail(*error);
  r.Finish();
}

void ReadMpcBackstepping(ConfigReader& r, const HelicopterParameters& vehicle, MpcBacksteppingSettings* s) {
  // Vehicle limits are the defaults of the controller's limits.
  s->outer.thrust_max_n = vehicle.thrust_main_max_n;
  s->inner.tilt_max_rad = vehicle.tilt_max_rad;
  s->inner.thrust_tail_max_n = vehicle.thrust_tail_max_n;
  ReadOuter(r.Child("outer"), &s->outer);
  ReadInner(r.Child("inner"), s);
  r.Read("offset_free", &s->offset_free);
  {
    ConfigReader dr = r.Child("disturbance_observer");
    dr.Read("bandwidth_radps", &s->disturbance_observer.bandwidth_radps);
    dr.Read("limit_mps2", &s->disturbance_observer.limit_mps2);
    dr.Finish();
  }
  // The file groups the inner loop's period with its gains.
  if (const auto error = ValidateMpcBacksteppingSettings(*s))
    r.Fail(RenameFields(*error, {{"inner_sample_time_s", "inner.sample_time_s"}}));
  if (s->outer.thrust_max_n > vehicle.thrust_main_max_n + 1e-9)
    r.Fail(FieldError("outer.thrust_max_n",
                      "at most vehicle.limits.thrust_main_max_n (" +
                          FormatNumber(vehicle.thrust_main_max_n) + " N)",
                      s->outer.thrust_max_n));
}

std::unique_ptr<TrackingController> MakeMpcBackstepping(const MpcBacksteppingSettings& s,
                                                        const HelicopterParameters& vehicle) {
  return std::make_unique<MpcBacksteppingController>(vehicle, s);
}

// ---- cascaded_pid: the PX4 / ArduPilot style baseline ---------------------------------------------------------

void ReadCascadedPid(ConfigReader& r, const HelicopterParameters& vehicle, CascadedPidSettings* s) {
  s->thrust_max_n = vehicle.thrust_main_max_n;
  s->tilt_input_max_rad = vehicle.tilt_max_rad;
  s->thrust_tail_max_n = vehicle.thrust_tail_max_n;
  r.Read("sample_time_s", &s->sample_time_s);
  r.Read("position_p", &s->position_p);
  r.Read("velocity_p", &s->velocity_p);
  r.Read("velocity_i", &s->velocity_i);
  r.Read("velocity_d", &s->velocity_d);
  r.Read("velocity_integral_limit_mps2", &s->velocity_integral_limit_mps2);
  r.Read("max_speed_mps", &s->max_speed_mps);
  r.Read("tilt_max_rad", &s->tilt_max_rad);
  r.Read("thrust_min_n", &s->thrust_min_n);
  r.Read("thrust_max_n", &s->thrust_max_n);
  r.Read("attitude_p", &s->attitude_p);
  r.Read("rate_max_radps", &s->rate_max_radps);
  r.Read("rate_p", &s->rate_p);
  r.Read("rate_i", &s->rate_i);
  r.Read("rate_d", &s->rate_d);
  r.Read("rate_ff", &s->rate_ff);
  r.Read("tilt_input_max_rad", &s->tilt_input_max_rad);
  r.Read("thrust_tail_max_n", &s->thrust_tail_max_n);
  if (const auto error = ValidateCascadedPidSettings(*s)) r.Fail(*error);
  if (s->thrust_max_n > vehicle.thrust_main_max_n + 1e-9)
    r.Fail(FieldError("thrust_max_n",
                      "at most vehicle.limits.thrust_main_max_n (" +
                          FormatNumber(vehicle.thrust_main_max_n) + " N)",
                      s->thrust_max_n));
}

std::unique_ptr<TrackingController> MakeCascadedPid(const CascadedPidSettings& s,
                                                    const HelicopterParameters& vehicle) {
  return std::make_unique<CascadedPid>(vehicle, s);
}

// The period at which each kind's Step() is called, and its key: a kind missing here is a compile error, not a
// wrong period.
struct SamplePeriodOf {
  double operator()(const MpcBacksteppingSettings& s) const { return s.inner_sample_time_s; }
  double operator()(const CascadedPidSettings& s) const { return s.sample_time_s; }
};
struct SamplePeriodKeyOf {
  std::string operator()(const MpcBacksteppingSettings&) const { return "inner.sample_time_s"; }
  std::string operator()(const CascadedPidSettings&) const { return "sample_time_s"; }
};
// The limits each kind commands the thrust vector within, and where they are keys.
// The yaw acceleration limit is the tail rotor's (ReferenceYawAccelerationLimit of the kind's thrust_tail_max_n). The
// yaw rate limit: the PID clamps its yaw-rate setpoint to rate_max_radps[2], so a faster reference is not followed;
// the backstepping law has no rate limit of its own and gets the same 2 rad/s (the tail rotor's authority is the
// acceleration's; between PX4's MPC_YAWRAUTO_MAX 0.79 and MC_YAWRATE_MAX 3.49 rad/s).
constexpr double kMpcBacksteppingYawRateMaxRadps = 2.0;
struct ReferenceLimitsOf {
  FeasibilityLimits operator()(const MpcBacksteppingSettings& s) const {
    return {s.outer.thrust_min_n, s.outer.thrust_max_n, s.outer.tilt_max_rad, kMpcBacksteppingYawRateMaxRadps,
            s.inner.thrust_tail_max_n};
  }
  FeasibilityLimits operator()(const CascadedPidSettings& s) const {
    return {s.thrust_min_n, s.thrust_max_n, s.tilt_max_rad, s.rate_max_radps.z(), s.thrust_tail_max_n};
  }
};
struct ReferenceLimitKeyOf {
  const std::string& limit;
  std::string operator()(const MpcBacksteppingSettings&) const {
    if (limit == "yaw_rate_max_radps") return "the mpc_backstepping kind's yaw-rate limit";
    if (limit == "yaw_acceleration_max_radps2") return "half the tail rotor's authority, from controller.inner.thrust_tail_max_n,";
    return "controller.outer." + limit;
  }
  std::string operator()(const CascadedPidSettings&) const {
    if (limit == "yaw_rate_max_radps") return "controller.rate_max_radps[2]";
    if (limit == "yaw_acceleration_max_radps2") return "half the tail rotor's authority, from controller.thrust_tail_max_n,";
    return "controller." + limit;
  }
};

}  // namespace

const ControllerKindTable& ControllerKinds() {
  static const ControllerKindTable table(
      "controller", "mpc_backstepping",
      {
          ControllerKindTable::MakeRow("mpc_backstepping", &ReadMpcBackstepping, &MakeMpcBackstepping),
          ControllerKindTable::MakeRow("cascaded_pid", &ReadCascadedPid, &MakeCascadedPid),
      });
  return table;
}

double ControllerConfig::SamplePeriod() const { return std::visit(SamplePeriodOf{}, settings); }

std::string ControllerConfig::SamplePeriodKey() const { return std::visit(SamplePeriodKeyOf{}, settings); }

FeasibilityLimits ControllerConfig::ReferenceLimits() const { return std::visit(ReferenceLimitsOf{}, settings); }

std::string ControllerConfig::ReferenceLimitKey(const std::string& limit) const {
  return std::visit(ReferenceLimitKeyOf{limit}, settings);
}

}  // namespace helitrack::io
