#pragma once
// System identification of the helicopter from what a vehicle records (sim/sensor_log.hpp; docs/identification.md):
// the frequency responses of the body rates and the specific force to the four actuator commands, measured in
// closed loop with the logged excitation signals as instruments (analysis/spectral.hpp, InstrumentalResponsesOf;
// several window lengths combined as CIFER does), then the physical parameters of the vehicle file and of
// `plant.*` fitted to them by CIFER's frequency-domain cost (Tischler and Remple, "Aircraft and Rotorcraft System
// Identification", 2nd ed., ch. 11):
//   J = 20 / n_w sum_w W_gamma [ (|H| - |T|)^2 + W_p (angle H - angle T)^2 ],  |.| in dB, angles in degrees,
//   W_gamma = [1.58 (1 - exp(-gamma^2))]^2, W_p = 0.01745,
// with Ceres Solver (Levenberg-Marquardt). The model T is the plant's exact linearisation (model/plant_jacobian.hpp)
// at the operating point the log flew, held at the log's sample period (zero-order hold) and delayed by the
// actuator delay. Each parameter comes with its Cramer-Rao bound and insensitivity; one the log does not determine
// (Tischler's guidelines: CR bound above 20 % or insensitivity above 10 % of the estimate) is held at its prior and
// said so, and the fit repeated without it. Never reads the simulator's true state: only the log.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "helitrack/analysis/spectral.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/model/plant_options.hpp"
#include "helitrack/sim/sensor_log.hpp"

namespace helitrack::identify {

/// The vehicle as the fit sees it: the vehicle file's numbers, the plant's options and dynamics numbers, and the
/// actuator delay (`plant.actuator_delay_s`).
struct VehicleModel {
  HelicopterParameters vehicle;
  PlantOptions plant;
  double actuator_delay_s = 0.0;
};

/// The keys a fit may free, as the vehicle file and the scenario's plant section spell them: mass_kg,
/// inertia_diag_kgm2[0..2], hub_stiffness_nm_per_rad, main_rotor_hub_m[2], tail_rotor_hub_m[0], tail_rotor_hub_m[2],
/// rotor_torque_coeff_m_per_sqrt_n, plant.actuator_delay_s, plant.dynamics.flapping_time_constant_s,
/// plant.dynamics.servo_natural_frequency_radps, plant.dynamics.servo_damping_ratio.
const std::vector<std::string>& IdentifiableParameterKeys();
/// The value of a key in a model, and a model with it changed (keys of IdentifiableParameterKeys).
double ParameterValue(const VehicleModel& model, const std::string& key);
void SetParameterValue(VehicleModel* model, const std::string& key, double value);

/// One measured response the fit matches: an output (gyro.x_radps, gyro.y_radps, gyro.z_radps, accel.x_mps2,
/// accel.y_mps2, accel.z_mps2, gnss.velocity_north_mps, gnss.velocity_east_mps, gnss.velocity_down_mps) from an
/// actuator input (actuator.thrust_main_n, actuator.thrust_tail_n, actuator.tilt_lon_rad, actuator.tilt_lat_rad).
struct ResponsePair {
  std::string output;
  std::string input;
};
/// The on-axis responses and the couplings that separate inertias from moments: roll rate from the lateral tilt and
/// from the tail thrust (its hub height is a known lever), pitch rate from the longitudinal tilt, yaw rate from the
/// tail thrust and the main thrust (rotor torque), the vertical specific force from the main thrust (the mass).
std::vector<ResponsePair> DefaultResponsePairs();

struct IdentificationSettings {
  /// Keys freed in the fit (IdentifiableParameterKeys); empty: DefaultParameters(model).
  std::vector<std::string> parameters;
  std::vector<ResponsePair> pairs = DefaultResponsePairs();
  std::vector<double> window_s = {5.0, 10.0, 20.0};  ///< CIFER's composite: Welch windows of these lengths
  double low_frequency_hz = 0.3;
  double high_frequency_hz = 8.0;
  int frequencies = 60;            ///< log-spaced points of the composite per pair
  double min_coherence = 0.6;      ///< points below it are not fitted (Tischler's guideline)
  double max_cramer_rao_percent = 20.0;   ///< Tischler's guidelines for an identified parameter
  double max_insensitivity_percent = 10.0;
  int max_iterations = 100;
  Vec3 imu_position_body_m = Vec3::Zero();  ///< the IMU's lever arm from the centre of mass, body axes [m]
};

/// The default keys for a model: mass, the inertias, the hub stiffness and the rotor torque coefficient, the
/// actuator delay, and the flapping time constant and servo bandwidth when those options are on. The hub positions
/// are measured, not identified: the tail hub's height is the lever that tells the roll inertia from the hub
/// stiffness (with it free, only their combinations are determined).
std::vector<std::string> DefaultParameters(const VehicleModel& model);

struct IdentifiedParameter {
  std::string key;
  double prior = 0.0;
  double estimate = 0.0;
  double sigma = 0.0;                 ///< the Cramer-Rao bound (1 sigma), in the key's unit
  double cramer_rao_percent = 0.0;    ///< 100 sigma / |estimate|
  double insensitivity_percent = 0.0; ///< the bound were it the only free parameter, % of the estimate
  bool identified = true;             ///< false: held at its prior (`note` says why)
  std::string note;
};

/// One fitted response: the measured composite and the model on its frequencies.
struct PairFit {
  ResponsePair pair;
  analysis::FrequencyResponse measured;
  std::vector<std::complex<double>> model;
  std::vector<bool> fitted;  ///< the points in the cost (coherence >= min_coherence, in the band)
  double cost = 0.0;         ///< CIFER's J of this pair (its fitted points)
  int points = 0;
};

/// A combination of parameters the responses determine better than each (a control sensitivity, moment over
/// inertia), with its bound from the parameters' covariance.
struct IdentifiedCombination {
  std::string name;
  std::string definition;
  double estimate = 0.0;
  double sigma = 0.0;
};

struct IdentificationResult {
  VehicleModel model;  ///< the start with every identified parameter at its estimate
  std::vector<IdentifiedParameter> parameters;
  std::vector<std::string> free_keys;   ///< the identified ones, in the correlation's order
  Eigen::MatrixXd correlation;          ///< of free_keys
  std::vector<PairFit> pairs;
  std::vector<IdentifiedCombination> combinations;
  double average_cost = 0.0;            ///< mean J over the fitted pairs (Tischler: <= 100 is a good fit)
  int iterations = 0;
  std::vector<std::string> notes;       ///< what the log could not support (a pair without coherence, ...)
};

/// A problem with the log that leaves nothing to identify (no excitation, coherence too low everywhere, records
/// too short): the message names it.
class IdentificationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Identifies `start`'s free parameters from `logs` (one or more flights; their responses are averaged window by
/// window). Throws IdentificationError when the logs support no fit, std::invalid_argument for settings naming
/// an unknown key.
IdentificationResult Identify(const std::vector<SensorLog>& logs, const VehicleModel& start,
                              const IdentificationSettings& settings = {});

/// The time-domain check of a model on a flight it was not fitted to (Tischler and Remple ch. 12, "verification"):
/// the linear model at the flight's operating point driven by the logged commands over each excitation of the log
/// (from 1 s before it to 4 s after it ends), from rest; per window a bias and a trend are removed from each measured
/// output (the reference shift: the trim the window starts from is not known exactly), and Theil's inequality
/// coefficient TIC = rms(y - y_model) / (rms(y) + rms(y_model)) is taken over all windows (0: a perfect match; up
/// to 0.25-0.3 a good model, Jategaonkar 2006).
struct ValidationOutput {
  std::string output;         ///< gyro.x_radps, ..., gnss.velocity_down_mps
  double theil = 0.0;
  double rms_measured = 0.0;  ///< of the detrended measured deviation
  int samples = 0;
};
struct ValidationResult {
  std::vector<ValidationOutput> outputs;
  int windows = 0;
  /// For the figures, each output over the first window that checks it: time, measured and model, [output][sample]
  /// (OutputTable order; empty for an output not checked).
  std::vector<std::vector<double>> time_s, measured, model;
};
/// Throws IdentificationError for a log without excitation at an actuator point.
ValidationResult Validate(const VehicleModel& model, const SensorLog& log,
                          const Vec3& imu_position_body_m = Vec3::Zero());

/// The result as identify.json writes it (docs/identification.md): the parameters with their bounds, the
/// correlations, the combinations, each response's cost and points (frequency, measured and model magnitude in dB and
/// phase in degrees, coherence, fitted or not), the notes.
nlohmann::json IdentificationToJson(const IdentificationResult& result);

/// The model's response of `pair` at frequencies [Hz] for a log sampled at `sample_period_s` about the operating
/// point (hover at `euler_rad` with inputs `inputs`). Exposed for the tests and the figures.
std::vector<std::complex<double>> ModelResponse(const VehicleModel& model, const ResponsePair& pair,
                                                const std::vector<double>& frequencies_hz, double sample_period_s,
                                                double gnss_period_s, const Vec3& euler_rad, const Vec4& inputs,
                                                const Vec3& imu_position_body_m = Vec3::Zero());

}  // namespace helitrack::identify
