#pragma once
// What a vehicle's flight computer records, taken from a closed loop: every sensor sample the estimator is fed (the
// IMU at its rate, GNSS at its time of validity, the heading sensor, the baro), and at each controller sample the
// actuator command sent to the servos (the excitation included), each excitation signal on its own, and the
// estimator's attitude. Identification (analysis/identification.hpp) reads this and never the simulator's true
// state; io/sensor_log_csv.hpp writes and reads it as the documented CSV layout (docs/identification.md), so a
// user's own vehicle can be logged in it.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/sim/closed_loop.hpp"
#include "helitrack/sim/sensing.hpp"

namespace helitrack {

struct SensorLog {
  std::vector<ImuSample> imu;
  std::vector<GnssSample> gnss;  ///< stamped with the time of validity
  std::vector<MagnetometerSample> magnetometer;
  std::vector<YawSample> yaw;
  std::vector<BaroSample> baro;
  /// One row per controller sample.
  std::vector<double> actuator_time_s;
  std::vector<Vec4> actuator_command;  ///< (T_M, T_T, a, b) sent to the servos, the excitation included [N, N, rad, rad]
  std::vector<Vec3> estimate_euler_rad;  ///< the estimator's roll, pitch, yaw at the sample
  std::vector<std::string> excitation_points;   ///< injection point names (InjectionPointNames)
  std::vector<std::vector<double>> excitation;  ///< [signal][row]: each signal's value at the row's time
};

/// Records a SensorLog from a closed loop. Wrap the scenario's estimator factory with Wrap before the loop is
/// built, then Attach the loop. Recording allocates (it is a logger, not a control step).
class SensorLogRecorder {
 public:
  SensorLogRecorder();
  /// A factory whose estimators forward everything to `inner`'s and record each sample they are fed; a Reset of
  /// the estimator (the loop's) starts the sensor records afresh.
  EstimatorFactory Wrap(EstimatorFactory inner);
  /// Subscribes to `loop`'s plant steps: at each controller sample, the commanded inputs after the actuator
  /// injections, the estimate's attitude and each named signal's value.
  void Attach(ClosedLoop& loop, std::vector<std::pair<std::string, InjectionSignal>> excitation);
  [[nodiscard]] const SensorLog& log() const { return *log_; }
  [[nodiscard]] SensorLog TakeLog() { return std::move(*log_); }

 private:
  std::shared_ptr<SensorLog> log_;
  std::vector<InjectionSignal> signals_;
};

}  // namespace helitrack
