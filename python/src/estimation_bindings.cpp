// State estimators as step-by-step objects (docs/sensing.md, docs/python.md): feed IMU samples at the IMU rate and
// the slower aiding measurements (GNSS, heading, barometric altitude) as they arrive, read the estimate. The same
// StateEstimator seam the simulator flies on; ErrorStateEkf is the 16-state error-state filter, PerfectEstimator
// passes the truth through.
#include <string>

#include "common.hpp"
#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/io/config_reader.hpp"

namespace helitrack::python {

namespace {

// The sample types, counters and output of an estimator.
void BindEstimatorSamples(py::module_& m) {
  py::enum_<EstimatorStatus>(m, "EstimatorStatus", "What an estimator's output is good for.")
      .value("ok", EstimatorStatus::kOk, "a navigation solution")
      .value("aligning", EstimatorStatus::kAligning, "not yet aligned: not a navigation solution")
      .value("dead_reckoning", EstimatorStatus::kDeadReckoning, "no GNSS fused recently: IMU only, covariance growing")
      .value("fault", EstimatorStatus::kFault, "a non-finite input or state: the last good solution is held");
  m.def("is_usable", [](EstimatorStatus s) { return IsUsable(s); }, py::arg("status"),
        "True when an estimator output with this status may be flown on (ok or dead_reckoning).");

  py::class_<ImuSample> imu(m, "ImuSample", "One IMU sample (body axes).");
  imu.def(py::init([](double t, py::handle gyro, py::handle accel) {
            return ImuSample{t, ToVec<3>(gyro, "gyro_radps"), ToVec<3>(accel, "accel_mps2")};
          }),
          py::arg("time_s") = 0.0, py::arg("gyro_radps") = Vec3::Zero(), py::arg("accel_mps2") = Vec3::Zero())
      .def_readwrite("time_s", &ImuSample::time_s, "t [s]");
  DefVector(imu, "gyro_radps", &ImuSample::gyro_radps, "angular rate, body axes, shape (3,) [rad/s]");
  DefVector(imu, "accel_mps2", &ImuSample::accel_mps2,
            "specific force f = a - g, body axes, shape (3,) [m/s^2] (level at rest: (0, 0, -g))");
  imu.def_readwrite("gyro_clipped", &ImuSample::gyro_clipped, "axes at full scale, 3 bools")
      .def_readwrite("accel_clipped", &ImuSample::accel_clipped, "axes at full scale, 3 bools");

  py::enum_<GnssFixType>(m, "GnssFixType", "The fix a receiver reports, worst to best (UBX-NAV-PVT).")
      .value("three_d", GnssFixType::kThreeD, "a 3-D fix")
      .value("rtk_float", GnssFixType::kRtkFloat, "a float carrier-phase (RTK) solution")
      .value("rtk_fixed", GnssFixType::kRtkFixed, "a fixed carrier-phase (RTK) solution");

  py::class_<GnssSample> gnss(m, "GnssSample", "One GNSS solution, stamped with its time of validity.");
  gnss.def(py::init([](double t, py::handle p, py::handle v) {
             return GnssSample{t, ToVec<3>(p, "position_ned_m"), ToVec<3>(v, "velocity_ned_mps")};
           }),
           py::arg("time_s") = 0.0, py::arg("position_ned_m") = Vec3::Zero(), py::arg("velocity_ned_mps") = Vec3::Zero())
      .def_readwrite("time_s", &GnssSample::time_s, "time of validity [s]");
  DefVector(gnss, "position_ned_m", &GnssSample::position_ned_m, "shape (3,) [m]");
  DefVector(gnss, "velocity_ned_mps", &GnssSample::velocity_ned_mps, "ground velocity, shape (3,) [m/s]");
  gnss.def_readwrite("fix_type", &GnssSample::fix_type, "GnssFixType")
      .def_readwrite("horizontal_accuracy_m", &GnssSample::horizontal_accuracy_m,
                     "reported 1-sigma per horizontal axis (hAcc), 0: not reported [m]")
      .def_readwrite("vertical_accuracy_m", &GnssSample::vertical_accuracy_m, "reported 1-sigma down (vAcc) [m]")
      .def_readwrite("speed_accuracy_mps", &GnssSample::speed_accuracy_mps,
                     "reported 1-sigma per velocity axis (sAcc) [m/s]");

  py::class_<MagnetometerSample> mag(m, "MagnetometerSample", "One magnetometer sample (body axes).");
  mag.def(py::init([](double t, py::handle b) { return MagnetometerSample{t, ToVec<3>(b, "field_body_t")}; }),
          py::arg("time_s") = 0.0, py::arg("field_body_t") = Vec3::Zero())
      .def_readwrite("time_s", &MagnetometerSample::time_s, "t [s]");
  DefVector(mag, "field_body_t", &MagnetometerSample::field_body_t, "magnetic field, body axes, shape (3,) [T]");

  py::class_<YawSample>(m, "YawSample", "A direct yaw measurement (dual-antenna GNSS heading).")
      .def(py::init([](double t, double yaw) { return YawSample{t, yaw}; }), py::arg("time_s") = 0.0,
           py::arg("yaw_rad") = 0.0)
      .def_readwrite("time_s", &YawSample::time_s, "time of validity [s]")
      .def_readwrite("yaw_rad", &YawSample::yaw_rad, "psi [rad]");
  py::class_<BaroSample>(m, "BaroSample", "Barometric altitude (up, from an arbitrary datum).")
      .def(py::init([](double t, double h) { return BaroSample{t, h}; }), py::arg("time_s") = 0.0,
           py::arg("altitude_m") = 0.0)
      .def_readwrite("time_s", &BaroSample::time_s, "t [s]")
      .def_readwrite("altitude_m", &BaroSample::altitude_m, "altitude up [m]");

  py::class_<EstimatorCounters>(m, "EstimatorCounters", "What an estimator did with its aiding since reset().")
      .def_readonly("gnss_position_fused", &EstimatorCounters::gnss_position_fused)
      .def_readonly("gnss_position_rejected", &EstimatorCounters::gnss_position_rejected,
                    "failed the chi-square innovation gate")
      .def_readonly("gnss_velocity_fused", &EstimatorCounters::gnss_velocity_fused)
      .def_readonly("gnss_velocity_rejected", &EstimatorCounters::gnss_velocity_rejected)
      .def_readonly("heading_fused", &EstimatorCounters::heading_fused)
      .def_readonly("heading_rejected", &EstimatorCounters::heading_rejected)
      .def_readonly("baro_fused", &EstimatorCounters::baro_fused)
      .def_readonly("baro_rejected", &EstimatorCounters::baro_rejected)
      .def_readonly("late_dropped", &EstimatorCounters::late_dropped, "older than the fusion horizon on arrival")
      .def_readonly("resets", &EstimatorCounters::resets, "position/velocity reset to GNSS after persistent rejection")
      .def_readonly("imu_clipped", &EstimatorCounters::imu_clipped, "IMU samples with an axis at full scale");

  py::class_<EstimatorOutput> out(m, "EstimatorOutput", "An estimator's output at the latest IMU sample.");
  out.def(py::init<>())
      .def_readwrite("measurement", &EstimatorOutput::measurement,
                     "the Measurement a controller takes (position, ground velocity, Euler angles, body rates)")
      .def_readwrite("status", &EstimatorOutput::status, "EstimatorStatus")
      .def_readwrite("position_valid", &EstimatorOutput::position_valid,
                     "false: dead-reckoned past ErrorStateEkfSettings.dead_reckoning_limit_s, not to be flown on");
  DefVector(out, "position_sigma_m", &EstimatorOutput::position_sigma_m, "1-sigma, NED, shape (3,) [m]");
  DefVector(out, "velocity_sigma_mps", &EstimatorOutput::velocity_sigma_mps, "1-sigma, NED, shape (3,) [m/s]");
  DefVector(out, "attitude_sigma_rad", &EstimatorOutput::attitude_sigma_rad,
            "1-sigma of the attitude error about the NED axes, shape (3,) [rad]");
  DefVector(out, "gyro_bias_radps", &EstimatorOutput::gyro_bias_radps, "estimated, shape (3,) [rad/s]");
  DefVector(out, "accel_bias_mps2", &EstimatorOutput::accel_bias_mps2, "estimated, shape (3,) [m/s^2]");
  DefVector(out, "gnss_position_innovation_m", &EstimatorOutput::gnss_position_innovation_m,
            "of the last GNSS solution fused or rejected, NED, shape (3,) [m]");

  py::enum_<HeadingAiding>(m, "HeadingAiding", "Which heading measurement the filter fuses.")
      .value("magnetometer", HeadingAiding::kMagnetometer)
      .value("gnss_yaw", HeadingAiding::kGnssYaw);
}

// The estimator interface, the error-state EKF and its settings, the perfect estimator.
void BindEstimators(py::module_& m) {
  py::class_<ErrorStateEkfSettings> settings(
      m, "ErrorStateEkfSettings",
      "The error-state EKF's settings (docs/sensing.md); the defaults are the RTK profile's datasheet numbers. A\n"
      "scenario's own: Scenario.estimator_settings().");
  settings.def(py::init<>())
      .def_readwrite("gravity_mps2", &ErrorStateEkfSettings::gravity_mps2, "[m/s^2]")
      .def_readwrite("imu_period_s", &ErrorStateEkfSettings::imu_period_s, "nominal IMU period [s]")
      .def_readwrite("gyro_noise_density_radps_rthz", &ErrorStateEkfSettings::gyro_noise_density_radps_rthz)
      .def_readwrite("accel_noise_density_mps2_rthz", &ErrorStateEkfSettings::accel_noise_density_mps2_rthz)
      .def_readwrite("gyro_bias_random_walk_radps_rts", &ErrorStateEkfSettings::gyro_bias_random_walk_radps_rts)
      .def_readwrite("accel_bias_random_walk_mps2_rts", &ErrorStateEkfSettings::accel_bias_random_walk_mps2_rts)
      .def_readwrite("accel_bias_initial_sigma_mps2", &ErrorStateEkfSettings::accel_bias_initial_sigma_mps2)
      .def_readwrite("heading", &ErrorStateEkfSettings::heading, "HeadingAiding")
      .def_readwrite("magnetometer_sigma_t", &ErrorStateEkfSettings::magnetometer_sigma_t, "[T]")
      .def_readwrite("hard_iron_sigma_t", &ErrorStateEkfSettings::hard_iron_sigma_t,
                     "prior 1-sigma of the estimated hard iron per body axis, 0: none estimated [T]")
      .def_readwrite("yaw_sigma_rad", &ErrorStateEkfSettings::yaw_sigma_rad, "[rad]")
      .def_readwrite("fuse_baro", &ErrorStateEkfSettings::fuse_baro)
      .def_readwrite("baro_sigma_m", &ErrorStateEkfSettings::baro_sigma_m, "[m]")
      .def_readwrite("baro_drift_random_walk_mrts", &ErrorStateEkfSettings::baro_drift_random_walk_mrts)
      .def_readwrite("fusion_horizon_s", &ErrorStateEkfSettings::fusion_horizon_s,
                     "the filter runs this far behind the newest IMU sample [s]")
      .def_readwrite("compensate_gnss_delay", &ErrorStateEkfSettings::compensate_gnss_delay)
      .def_readwrite("gate_probability", &ErrorStateEkfSettings::gate_probability, "chi-square gate")
      .def_readwrite("dead_reckoning_limit_s", &ErrorStateEkfSettings::dead_reckoning_limit_s,
                     "IMU-only time after which the position is reported invalid (inf: never) [s]")
      .def_readwrite("gnss_timeout_s", &ErrorStateEkfSettings::gnss_timeout_s, "[s]")
      .def_readwrite("reset_timeout_s", &ErrorStateEkfSettings::reset_timeout_s, "[s]")
      .def_readwrite("alignment_duration_s", &ErrorStateEkfSettings::alignment_duration_s,
                     "at rest, before the first solution [s]")
      .def_readwrite("gnss_use_reported_accuracy", &ErrorStateEkfSettings::gnss_use_reported_accuracy,
                     "weight each solution by the receiver's reported accuracy, never below the sigmas")
      .def_readwrite("gnss_alignment_min_fix", &ErrorStateEkfSettings::gnss_alignment_min_fix,
                     "the worst fix the filter aligns on (GnssFixType)")
      .def_readwrite("gnss_alignment_max_horizontal_accuracy_m",
                     &ErrorStateEkfSettings::gnss_alignment_max_horizontal_accuracy_m, "pre-flight check [m]")
      .def_readwrite("gnss_alignment_max_vertical_accuracy_m",
                     &ErrorStateEkfSettings::gnss_alignment_max_vertical_accuracy_m, "pre-flight check [m]")
      .def_readwrite("gnss_alignment_max_speed_accuracy_mps",
                     &ErrorStateEkfSettings::gnss_alignment_max_speed_accuracy_mps, "pre-flight check [m/s]");
  DefVector(settings, "imu_position_body_m", &ErrorStateEkfSettings::imu_position_body_m,
            "IMU position from the centre of mass, body axes, shape (3,) [m]");
  DefVector(settings, "gnss_position_sigma_m", &ErrorStateEkfSettings::gnss_position_sigma_m, "NED, shape (3,) [m]");
  DefVector(settings, "gnss_velocity_sigma_mps", &ErrorStateEkfSettings::gnss_velocity_sigma_mps,
            "NED, shape (3,) [m/s]");
  DefVector(settings, "magnetic_field_ned_t", &ErrorStateEkfSettings::magnetic_field_ned_t,
            "Earth field the heading is referred to, NED, shape (3,) [T]");

  py::class_<StateEstimator>(m, "StateEstimator",
                             "The estimator seam: feed_* the samples in time order, output() the estimate.")
      .def("reset", &StateEstimator::Reset)
      .def("feed_imu", &StateEstimator::FeedImu, py::arg("sample"))
      .def("feed_gnss", &StateEstimator::FeedGnss, py::arg("sample"))
      .def("feed_magnetometer", &StateEstimator::FeedMagnetometer, py::arg("sample"))
      .def("feed_yaw", &StateEstimator::FeedYaw, py::arg("sample"))
      .def("feed_baro", &StateEstimator::FeedBaro, py::arg("sample"))
      .def(
          "output",
          [](const StateEstimator& e) {
            EstimatorOutput o;
            e.Output(&o);
            return o;
          },
          "The estimate at the time of the latest IMU sample (EstimatorOutput).")
      .def_property_readonly("counters", &StateEstimator::counters, py::return_value_policy::copy);

  py::class_<ErrorStateEkf, StateEstimator>(m, "ErrorStateEkf",
                                             "The 16-state error-state EKF (docs/sensing.md). Aligns at rest over "
                                             "alignment_duration_s, then fuses GNSS, heading and baro.")
      .def(py::init([](const ErrorStateEkfSettings& s) {
             if (const auto problem = ValidateErrorStateEkfSettings(s))
               throw io::ConfigError("estimator." + *problem);
             return ErrorStateEkf(s);
           }),
           py::arg("settings") = ErrorStateEkfSettings{},
           "Raises ConfigError naming the first invalid setting.")
      .def_property_readonly("filter_time_s", &ErrorStateEkf::filter_time_s,
                             "the filter's own time, fusion_horizon_s behind the newest IMU sample [s]");

  py::class_<PerfectEstimator, StateEstimator>(m, "PerfectEstimator", "Passes the true state through.")
      .def(py::init<>())
      .def("set_truth", &PerfectEstimator::SetTruth, py::arg("measurement"));
}

}  // namespace

void BindEstimation(py::module_& m) {
  BindEstimatorSamples(m);
  BindEstimators(m);
}

}  // namespace helitrack::python
