// The datasheet numbers of the shipped sensor sets (sim/sensor_profiles.hpp; sources in docs/sensing.md).
#include "helitrack/sim/sensor_profiles.hpp"

#include "helitrack/math/types.hpp"

namespace helitrack {
namespace {

constexpr double kDegToRad = kPi / 180.0;
constexpr double kStandardGravity = 9.80665;  // [m/s^2] per g of the datasheets
// A circular Gaussian holds 50 % of its samples within CEP = sqrt(2 ln 2) sigma = 1.1774 sigma of its centre; a
// 1-D Gaussian within R50 = 0.6745 sigma.
constexpr double kCepPerSigma = 1.1774100225154747;
constexpr double kR50PerSigma = 0.6744897501960817;

// The ICM-42688-P (TDK InvenSense, datasheet DS-000347): both non-perfect profiles fly the same IMU.
ImuSensorSettings Icm42688p() {
  ImuSensorSettings imu;
  imu.rate_hz = 200.0;
  imu.gyro_noise_density_radps_rthz = 0.0028 * kDegToRad;            // 2.8 mdps/sqrt(Hz)
  imu.accel_noise_density_mps2_rthz = 70e-6 * kStandardGravity;      // 70 ug/sqrt(Hz)
  imu.gyro_bias_turn_on_sigma_radps = 0.5 * kDegToRad;               // zero-rate output tolerance +-0.5 dps
  imu.accel_bias_turn_on_sigma_mps2 = 20e-3 * kStandardGravity;      // zero-g offset +-20 mg
  // Not in the datasheet: assumed bias random walks of a consumer MEMS IMU (docs/sensing.md).
  imu.gyro_bias_random_walk_radps_rts = 4e-5;
  imu.accel_bias_random_walk_mps2_rts = 4e-4;
  imu.gyro_range_radps = 2000.0 * kDegToRad;                          // +-2000 dps full scale
  imu.accel_range_mps2 = 16.0 * kStandardGravity;                     // +-16 g full scale
  imu.gyro_resolution_radps = imu.gyro_range_radps / 262144.0;        // 19-bit FIFO gyro format
  imu.accel_resolution_mps2 = imu.accel_range_mps2 / 131072.0;        // 18-bit FIFO accel format
  return imu;
}

HeadingSensorSettings Rm3100() {
  HeadingSensorSettings h;
  h.type = HeadingSensorType::kMagnetometer;
  h.rate_hz = 50.0;
  h.magnetometer_noise_t = 15e-9;  // PNI RM3100: ~15 nT system noise at 200 cycle counts
  return h;
}

BaroSensorSettings Ms5611() {
  BaroSensorSettings b;
  b.rate_hz = 50.0;
  // MS5611-01BA03: resolution RMS 0.012 mbar at OSR 4096 = 1.2 Pa; dh = dp / (rho g) = 1.2 / (1.225 * 9.81).
  b.noise_m = 1.2 / (1.225 * 9.81);
  b.drift_random_walk_mrts = 0.005;  // assumed (docs/sensing.md): ~3 cm over 40 s
  return b;
}

// What both profiles share: the IMU, the heading sensor, the barometer and the GNSS timing.
SensorSettings CommonSensors() {
  SensorSettings s;
  s.imu = Icm42688p();
  s.heading = Rm3100();
  s.baro = Ms5611();
  s.gnss.rate_hz = 10.0;
  s.gnss.latency_s = 0.11;  // PX4 EKF2_GPS_DELAY default (u-blox does not specify the output latency)
  return s;
}

}  // namespace

SensorSettings RtkSensorProfile() {
  SensorSettings s = CommonSensors();
  // u-blox ZED-F9P: RTK 0.01 m + 1 ppm CEP horizontal, 0.01 m + 1 ppm R50 vertical (baseline < 1 km: the ppm term
  // is below 1 mm); velocity 0.05 m/s (50 %).
  s.gnss.position_sigma_m = Vec3(0.01 / kCepPerSigma, 0.01 / kCepPerSigma, 0.01 / kR50PerSigma);
  s.gnss.velocity_sigma_mps = Vec3::Constant(0.05 / kCepPerSigma);
  s.gnss.fix_type = GnssFixType::kRtkFixed;
  // A lost RTK fix falls back to the standalone solution, PVT 1.5 m CEP horizontal; vertical not specified: 1.5 x
  // horizontal (as for the NEO-M9N below).
  const double standalone = 1.5 / kCepPerSigma;
  s.gnss.fix_loss_fix_type = GnssFixType::kThreeD;
  s.gnss.fix_loss_position_sigma_m = Vec3(standalone, standalone, 1.5 * standalone);
  return s;
}

SensorSettings StandardSensorProfile() {
  SensorSettings s = CommonSensors();
  // u-blox NEO-M9N: 2.0 m CEP horizontal; velocity 0.05 m/s (50 %). Vertical not specified: 1.5 x horizontal.
  const double horizontal = 2.0 / kCepPerSigma;
  s.gnss.position_sigma_m = Vec3(horizontal, horizontal, 1.5 * horizontal);
  s.gnss.velocity_sigma_mps = Vec3::Constant(0.05 / kCepPerSigma);
  s.gnss.fix_type = GnssFixType::kThreeD;  // a 3-D fix is its best: a fix loss keeps its figures
  s.gnss.fix_loss_fix_type = GnssFixType::kThreeD;
  s.gnss.fix_loss_position_sigma_m = s.gnss.position_sigma_m;
  return s;
}

}  // namespace helitrack
