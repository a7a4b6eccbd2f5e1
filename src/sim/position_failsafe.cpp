#include "helitrack/sim/position_failsafe.hpp"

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
  const double t2 = tau * tau, t3 = t2 * tau;
  const double s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
  const double ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / kRejoinS;
  const double dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (kRejoinS * kRejoinS);
  const double ddds = 60.0 * (1.0 - 6.0 * tau + 6.0 * t2) / (kRejoinS * kRejoinS * kRejoinS);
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

}  // namespace helitrack
