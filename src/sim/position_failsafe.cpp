#include "helitrack/sim/position_failsafe.hpp"

#include "helitrack/control/trajectories/yaw.hpp"

namespace helitrack {

bool PositionFailsafe::Apply(bool position_valid, double time_s, Measurement* measurement,
                             ReferenceSample* reference) noexcept {
  if (!position_valid) {
    if (!engaged_) {
      engaged_ = true;
      rejoining_ = false;
      ++engagements_;
      hold_ = ReferenceSample{};
      // The last valid position; the estimate of this very sample if none was ever valid.
      hold_.position_ned_m = has_valid_ ? last_valid_position_ned_m_ : measurement->position_ned_m;
      hold_.yaw_rad = reference->yaw_rad;
    }
    measurement->position_ned_m.head<2>() = hold_.position_ned_m.head<2>();
    *reference = hold_;
    return true;
  }
  if (engaged_) {
    engaged_ = false;
    rejoining_ = true;
    rejoin_start_s_ = time_s;
    rejoin_from_ned_m_ << measurement->position_ned_m.head<2>(), hold_.position_ned_m.z();
  }
  last_valid_position_ned_m_ = measurement->position_ned_m;
  has_valid_ = true;
  if (!rejoining_) return false;
  const double tau = (time_s - rejoin_start_s_) / kRejoinS;
  if (tau >= 1.0) {
    rejoining_ = false;
    return false;
  }
  // p = p0 + s d with d = p_ref - p0 (p0 fixed): v = s v_ref + s' d, a = s a_ref + 2 s' v_ref + s'' d, and the jerk
  // likewise; s' = ds/dt.
  const auto [s, ds, dds, ddds] = QuinticBlendAt(tau, kRejoinS);
  const Vec3 d = reference->position_ned_m - rejoin_from_ned_m_;
  ReferenceSample r = *reference;
  r.position_ned_m = rejoin_from_ned_m_ + s * d;
  r.velocity_ned_mps = s * reference->velocity_ned_mps + ds * d;
  r.acceleration_ned_mps2 = s * reference->acceleration_ned_mps2 + 2.0 * ds * reference->velocity_ned_mps + dds * d;
  r.jerk_ned_mps3 = s * reference->jerk_ned_mps3 + 3.0 * ds * reference->acceleration_ned_mps2 +
                    3.0 * dds * reference->velocity_ned_mps + ddds * d;
  r.yaw_rad = hold_.yaw_rad + s * (reference->yaw_rad - hold_.yaw_rad);
  r.yaw_rate_radps = s * reference->yaw_rate_radps + ds * (reference->yaw_rad - hold_.yaw_rad);
  *reference = r;
  return false;
}

void ResetCompensation::Apply(const EstimatorOutput& estimate, bool failsafe_flies, double time_s,
                              ReferenceSample* reference) noexcept {
  if (!has_count_) {  // the resets before the first sample (none after an alignment) are no step in flight
    has_count_ = true;
    last_count_ = estimate.reset_count;
  }
  Vec3 remaining = Vec3::Zero(), remaining_rate = Vec3::Zero();
  const auto shift_at = [&](double t, Vec3* o, Vec3* o1, Vec3* o2, Vec3* o3) {
    // o = q g with q = dp + dv dt and g = 1 - s: o' = dv g + q g', o'' = 2 dv g' + q g'', o''' = 3 dv g'' + q g'''.
    const double dt = t - start_s_;
    const QuinticBlendRates b = QuinticBlendAt(dt / kBlendS, kBlendS);
    const Vec3 q = shift_ned_m_ + shift_rate_ned_mps_ * dt;
    *o = q * (1.0 - b.s);
    *o1 = shift_rate_ned_mps_ * (1.0 - b.s) - q * b.ds;
    if (o2 != nullptr) *o2 = -2.0 * shift_rate_ned_mps_ * b.ds - q * b.dds;
    if (o3 != nullptr) *o3 = -3.0 * shift_rate_ned_mps_ * b.dds - q * b.ddds;
  };
  if (estimate.reset_count != last_count_) {
    last_count_ = estimate.reset_count;
    ++resets_;
    // A reset while a shift decays: the new one starts from what is left of it.
    if (active_) shift_at(time_s, &remaining, &remaining_rate, nullptr, nullptr);
    Vec3 step = estimate.position_reset_ned_m;
    if (failsafe_flies) step.head<2>().setZero();
    shift_ned_m_ = remaining + step;
    shift_rate_ned_mps_ = remaining_rate + estimate.velocity_reset_ned_mps;
    start_s_ = time_s;
    active_ = true;
  }
  if (!active_) return;
  if (time_s - start_s_ >= kBlendS) {
    active_ = false;
    return;
  }
  Vec3 o, o1, o2, o3;
  shift_at(time_s, &o, &o1, &o2, &o3);
  reference->position_ned_m += o;
  reference->velocity_ned_mps += o1;
  reference->acceleration_ned_mps2 += o2;
  reference->jerk_ned_mps3 += o3;
}

}  // namespace helitrack
