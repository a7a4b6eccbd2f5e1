#pragma once
// The interface every trajectory-tracking controller implements (the paper's MPC + backstepping, the cascaded PID
// baseline, ...), so that the simulator, the CLI and a flight computer drive them the same way.
#include <cmath>

#include "helitrack/control/reference.hpp"
#include "helitrack/control/status.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/helicopter.hpp"

namespace helitrack {

/// What a controller measures at one sample: full state feedback, with the ground velocity Pdot that a GPS/INS
/// gives (with a kinematic wind that is V + V_wind, not the plant's V).
struct Measurement {
  double time_s = 0.0;
  Vec3 position_ned_m = Vec3::Zero();
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< ground velocity Pdot
  Vec3 euler_rad = Vec3::Zero();
  Vec3 omega_body_radps = Vec3::Zero();

  [[nodiscard]] bool AllFinite() const {
    return std::isfinite(time_s) && position_ned_m.allFinite() && velocity_ned_mps.allFinite() &&
           euler_rad.allFinite() && omega_body_radps.allFinite();
  }
};

/// What a controller outputs at one sample.
struct ControllerOutput {
  RotorInputs inputs;                     ///< commanded (T_M, T_T, a, b), inside the vehicle limits
  Vec3 euler_desired_rad = Vec3::Zero();  ///< attitude the inner loop tracks (for logs and figures)
  bool saturated = false;                 ///< a limit was applied somewhere in the cascade this sample
  ControlStatus status = ControlStatus::kOk;
};

/// A tracking controller called once per sample at its own fixed period. Step() never allocates, never throws,
/// and on failure returns a non-usable status with a safe output.
class TrackingController {
 public:
  virtual ~TrackingController() = default;
  /// The period at which Step() must be called [s].
  virtual double SamplePeriod() const = 0;
  /// Clears every internal state (integrators, holds, warm starts).
  virtual void Reset() noexcept = 0;
  virtual ControlStatus Step(const Measurement& measurement, const ReferenceSample& reference,
                             ControllerOutput* output) noexcept = 0;
};

}  // namespace helitrack
