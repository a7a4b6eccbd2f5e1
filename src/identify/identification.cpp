#include "helitrack/identify/identification.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>

#include "helitrack/analysis/linear_loop.hpp"
#include "helitrack/math/validation.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/model/plant_derivative.hpp"
#include "helitrack/model/plant_jacobian.hpp"
#include "helitrack/sim/closed_loop.hpp"

namespace helitrack::identify {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- Parameters -------------------------------------------------------------------------------------------------

struct ParameterAccess {
  const char* key;
  std::function<double&(VehicleModel&)> ref;
  bool positive;  ///< a magnitude (fitted as prior * exp(x)); else fitted additively (the delay, which may be 0)
};

const std::vector<ParameterAccess>& Accessors() {
  static const std::vector<ParameterAccess> table = {
      {"mass_kg", [](VehicleModel& m) -> double& { return m.vehicle.mass_kg; }, true},
      {"inertia_diag_kgm2[0]", [](VehicleModel& m) -> double& { return m.vehicle.inertia_diag_kgm2[0]; }, true},
      {"inertia_diag_kgm2[1]", [](VehicleModel& m) -> double& { return m.vehicle.inertia_diag_kgm2[1]; }, true},
      {"inertia_diag_kgm2[2]", [](VehicleModel& m) -> double& { return m.vehicle.inertia_diag_kgm2[2]; }, true},
      {"hub_stiffness_nm_per_rad", [](VehicleModel& m) -> double& { return m.vehicle.hub_stiffness_nm_per_rad; }, true},
      {"main_rotor_hub_m[2]", [](VehicleModel& m) -> double& { return m.vehicle.main_rotor_hub_m[2]; }, true},
      {"tail_rotor_hub_m[0]", [](VehicleModel& m) -> double& { return m.vehicle.tail_rotor_hub_m[0]; }, true},
      {"tail_rotor_hub_m[2]", [](VehicleModel& m) -> double& { return m.vehicle.tail_rotor_hub_m[2]; }, true},
      {"rotor_torque_coeff_m_per_sqrt_n",
       [](VehicleModel& m) -> double& { return m.vehicle.rotor_torque_coeff_m_per_sqrt_n; }, true},
      {"plant.actuator_delay_s", [](VehicleModel& m) -> double& { return m.actuator_delay_s; }, false},
      {"plant.dynamics.flapping_time_constant_s",
       [](VehicleModel& m) -> double& { return m.plant.dynamics.flapping_time_constant_s; }, true},
      {"plant.dynamics.servo_natural_frequency_radps",
       [](VehicleModel& m) -> double& { return m.plant.dynamics.servo_natural_frequency_radps; }, true},
      {"plant.dynamics.servo_damping_ratio",
       [](VehicleModel& m) -> double& { return m.plant.dynamics.servo_damping_ratio; }, true},
  };
  return table;
}

const ParameterAccess& Access(const std::string& key) {
  for (const ParameterAccess& a : Accessors())
    if (key == a.key) return a;
  std::string names;
  for (const ParameterAccess& a : Accessors()) (names += names.empty() ? "" : "|") += a.key;
  throw std::invalid_argument("unknown parameter '" + key + "' (one of " + names + ")");
}

// The delay is fitted as prior + kDelayScale x: x of order 1 for delays of tens of milliseconds.
constexpr double kDelayScale = 0.01;

// --- Signals on the log's grid ----------------------------------------------------------------------------------

enum class OutputKind { kState, kGnssState, kSpecificForce };
struct Outputs {
  const char* name;
  OutputKind kind;
  int index;  ///< the state (PlantStateAsVector's order), or the specific force's body axis
};
const std::vector<Outputs>& OutputTable() {
  static const std::vector<Outputs> table = {{"gyro.x_radps", OutputKind::kState, 9},
                                             {"gyro.y_radps", OutputKind::kState, 10},
                                             {"gyro.z_radps", OutputKind::kState, 11},
                                             {"accel.x_mps2", OutputKind::kSpecificForce, 0},
                                             {"accel.y_mps2", OutputKind::kSpecificForce, 1},
                                             {"accel.z_mps2", OutputKind::kSpecificForce, 2},
                                             {"gnss.velocity_north_mps", OutputKind::kGnssState, 3},
                                             {"gnss.velocity_east_mps", OutputKind::kGnssState, 4},
                                             {"gnss.velocity_down_mps", OutputKind::kGnssState, 5}};
  return table;
}
constexpr std::size_t kFirstGnssOutput = 6;
const Outputs& OutputNamed(const std::string& name) {
  for (const Outputs& o : OutputTable())
    if (name == o.name) return o;
  std::string names;
  for (const Outputs& o : OutputTable()) (names += names.empty() ? "" : "|") += o.name;
  throw std::invalid_argument("unknown response output '" + name + "' (" + names + ")");
}
int InputIndex(const std::string& name) {
  const std::optional<InjectionPoint> p = InjectionPointFromName(name);
  const int index = p ? static_cast<int>(*p) - static_cast<int>(InjectionPoint::kActuatorThrustMain) : -1;
  if (index < 0 || index > 3)
    throw std::invalid_argument("unknown response input '" + name +
                                "' (actuator.thrust_main_n|actuator.thrust_tail_n|actuator.tilt_lon_rad|"
                                "actuator.tilt_lat_rad)");
  return index;
}

/// One log on its controller-sample grid: the four commands, each actuator channel's excitation (summed over the
/// signals at that point), the outputs, and the operating point.
struct GriddedLog {
  double dt_s = 0.0;
  double gnss_period_s = 0.0;  ///< 0 without GNSS
  std::array<std::vector<double>, 4> command, excitation;
  std::array<bool, 4> excited{};
  std::vector<std::vector<double>> outputs;  ///< OutputTable order (GNSS ones empty without GNSS)
  Vec3 mean_euler_rad = Vec3::Zero();
  Vec4 mean_command = Vec4::Zero();
};

GriddedLog Grid(const SensorLog& log, std::size_t index) {
  const std::string which = "log " + std::to_string(index + 1);
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < log.actuator_time_s.size(); ++i)
    if (log.actuator_time_s[i] >= 0.0) rows.push_back(i);
  if (rows.size() < 64) throw IdentificationError(which + ": fewer than 64 actuator rows at t >= 0");
  GriddedLog g;
  g.dt_s = (log.actuator_time_s[rows.back()] - log.actuator_time_s[rows.front()]) / static_cast<double>(rows.size() - 1);
  for (std::size_t j = 1; j < rows.size(); ++j) {
    const double step = log.actuator_time_s[rows[j]] - log.actuator_time_s[rows[j - 1]];
    if (std::abs(step - g.dt_s) > 1e-6 * g.dt_s + 1e-9)
      throw IdentificationError(which + ": actuators.csv rows are not evenly spaced (" + FormatNumber(step) +
                                " s after t = " + FormatNumber(log.actuator_time_s[rows[j - 1]]) + " s, mean " +
                                FormatNumber(g.dt_s) + " s): the responses need one sample period");
  }
  if (log.imu.empty()) throw IdentificationError(which + ": no IMU samples");
  // Excitation per channel.
  for (std::size_t s = 0; s < log.excitation_points.size(); ++s) {
    const std::optional<InjectionPoint> p = InjectionPointFromName(log.excitation_points[s]);
    const int c = p ? static_cast<int>(*p) - static_cast<int>(InjectionPoint::kActuatorThrustMain) : -1;
    if (c < 0 || c > 3) continue;  // identification excites the actuators
    if (g.excitation[c].empty()) g.excitation[c].assign(rows.size(), 0.0);
    for (std::size_t j = 0; j < rows.size(); ++j) g.excitation[c][j] += log.excitation[s][rows[j]];
  }
  for (int c = 0; c < 4; ++c) {
    g.excited[c] = !g.excitation[c].empty() &&
                   std::any_of(g.excitation[c].begin(), g.excitation[c].end(), [](double v) { return v != 0.0; });
    g.command[c].resize(rows.size());
    for (std::size_t j = 0; j < rows.size(); ++j) g.command[c][j] = log.actuator_command[rows[j]][c];
  }
  // Outputs: the latest IMU sample at or before each row; GNSS velocity interpolated at its times of validity.
  g.outputs.assign(OutputTable().size(), {});
  std::size_t imu = 0;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const double t = log.actuator_time_s[rows[j]];
    while (imu + 1 < log.imu.size() && log.imu[imu + 1].time_s <= t + 1e-9) ++imu;
    for (int axis = 0; axis < 3; ++axis) {
      g.outputs[axis].push_back(log.imu[imu].gyro_radps[axis]);
      g.outputs[3 + axis].push_back(log.imu[imu].accel_mps2[axis]);
    }
  }
  if (log.gnss.size() >= 2) {
    g.gnss_period_s = (log.gnss.back().time_s - log.gnss.front().time_s) / static_cast<double>(log.gnss.size() - 1);
    std::size_t k = 0;
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const double t = log.actuator_time_s[rows[j]];
      while (k + 2 < log.gnss.size() && log.gnss[k + 1].time_s <= t) ++k;
      const GnssSample &a = log.gnss[k], &b = log.gnss[k + 1];
      const double w = std::clamp((t - a.time_s) / (b.time_s - a.time_s), 0.0, 1.0);
      for (int axis = 0; axis < 3; ++axis)
        g.outputs[kFirstGnssOutput + axis].push_back((1.0 - w) * a.velocity_ned_mps[axis] +
                                                     w * b.velocity_ned_mps[axis]);
    }
  }
  for (std::size_t j = 0; j < rows.size(); ++j) {
    g.mean_euler_rad += log.estimate_euler_rad[rows[j]];
    g.mean_command += log.actuator_command[rows[j]];
  }
  g.mean_euler_rad /= static_cast<double>(rows.size());
  g.mean_command /= static_cast<double>(rows.size());
  return g;
}

// --- The model --------------------------------------------------------------------------------------------------

/// The discrete plant at the operating point: x+ = Ad x + Bd u, sampled at the log's period, and the IMU's specific
/// force f = R^T (Vdot - g e3) + omega_dot x r linearised, f = force_state x + force_input u (an IMU sample sees
/// the input applied over the plant step before it: the previous sample's, z^-1).
struct LinearPlant {
  analysis::DiscreteSystem discrete;
  Eigen::Matrix<double, 3, kPlantStateDimension> force_state;
  Eigen::Matrix<double, 3, kRotorInputDimension> force_input;
};

LinearPlant PlantAt(const VehicleModel& model, double dt_s, const Vec3& euler_rad, const Vec4& inputs,
                    const Vec3& imu_position_body_m) {
  PlantState x;
  x.euler_rad = euler_rad;
  x.flap_rad = Vec2(inputs[2], inputs[3]);
  x.servo_position = inputs;
  const RotorInputs u = RotorInputsFromVector(inputs);
  const PlantJacobians j = PlantJacobiansAt(model.vehicle, model.plant, x, u, Disturbance{});
  LinearPlant plant;
  plant.discrete = analysis::ZeroOrderHold(j.state, j.input, dt_s);
  const auto force = [&](const PlantStateVector& xv, const Vec4& uv) {
    const PlantState state = PlantStateFromVector(xv);
    const PlantState d = PlantDerivative(model.vehicle, model.plant, state, RotorInputsFromVector(uv), Disturbance{});
    const Vec3 g(0.0, 0.0, model.vehicle.gravity_mps2);
    return Vec3(RotationBodyToNed(state.euler_rad).transpose() * (d.velocity_ned_mps - g) +
                d.omega_body_radps.cross(imu_position_body_m));
  };
  const PlantStateVector x0 = PlantStateAsVector(x);
  for (int i = 0; i < kPlantStateDimension; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x0[i]));
    PlantStateVector up = x0, down = x0;
    up[i] += h;
    down[i] -= h;
    plant.force_state.col(i) = (force(up, inputs) - force(down, inputs)) / (2.0 * h);
  }
  for (int i = 0; i < kRotorInputDimension; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(inputs[i]));
    Vec4 up = inputs, down = inputs;
    up[i] += h;
    down[i] -= h;
    plant.force_input.col(i) = (force(x0, up) - force(x0, down)) / (2.0 * h);
  }
  return plant;
}

/// The response of `output` to input `input` at `frequency_hz`: C (z I - Ad)^-1 Bd (+ D z^-1 for the specific
/// force) e^{-j w tau}, times the linear interpolation's sinc^2 for a GNSS output.
std::complex<double> Response(const LinearPlant& plant, const Eigen::PartialPivLU<Eigen::MatrixXcd>& lu,
                              const Outputs& output, int input, double frequency_hz, double delay_s, double dt_s,
                              double gnss_period_s) {
  const Eigen::VectorXcd column = lu.solve(plant.discrete.input.col(input).cast<std::complex<double>>());
  const double w = 2.0 * kPi * frequency_hz;
  std::complex<double> h;
  if (output.kind == OutputKind::kSpecificForce) {
    const std::complex<double> z_inverse = std::exp(std::complex<double>(0.0, -w * dt_s));
    const std::complex<double> through_state = plant.force_state.row(output.index).cast<std::complex<double>>() * column;
    h = through_state + plant.force_input(output.index, input) * z_inverse;
  } else {
    h = column(output.index);
  }
  h *= std::exp(std::complex<double>(0.0, -w * delay_s));
  if (output.kind == OutputKind::kGnssState && gnss_period_s > 0.0) {
    const double x = kPi * frequency_hz * gnss_period_s;
    const double sinc = x == 0.0 ? 1.0 : std::sin(x) / x;
    h *= sinc * sinc;
  }
  return h;
}

Eigen::PartialPivLU<Eigen::MatrixXcd> Resolvent(const LinearPlant& plant, double frequency_hz, double dt_s) {
  const std::complex<double> z = std::exp(std::complex<double>(0.0, 2.0 * kPi * frequency_hz * dt_s));
  const Eigen::Index n = plant.discrete.transition.rows();
  Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(n, n) - plant.discrete.transition.cast<std::complex<double>>();
  return Eigen::PartialPivLU<Eigen::MatrixXcd>(m);
}

// --- CIFER's cost -----------------------------------------------------------------------------------------------

double CoherenceWeight(double coherence) {
  const double w = 1.58 * (1.0 - std::exp(-coherence * coherence));
  return w * w;
}
constexpr double kPhaseWeight = 0.01745;

/// The points of the fit: measured response and its weight, pair by pair.
struct FitPoint {
  std::size_t pair = 0;
  double frequency_hz = 0.0;
  std::complex<double> measured;
  double weight = 0.0;  ///< 20 / n_w W_gamma
};

struct FitContext {
  const VehicleModel* start = nullptr;
  std::vector<std::string> keys;
  std::vector<double> priors;
  std::vector<bool> positive;
  std::vector<FitPoint> points;
  std::vector<const Outputs*> pair_output;
  std::vector<int> pair_input;
  double dt_s = 0.0, gnss_period_s = 0.0;
  Vec3 imu_position_body_m = Vec3::Zero();
  Vec3 euler_rad = Vec3::Zero();
  Vec4 inputs = Vec4::Zero();

  VehicleModel ModelAt(const double* x) const {
    VehicleModel m = *start;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const double value = positive[i] ? priors[i] * std::exp(x[i]) : priors[i] + kDelayScale * x[i];
      Access(keys[i]).ref(m) = value;
    }
    return m;
  }
  /// d value / d x at x.
  double Scale(std::size_t i, double value) const { return positive[i] ? value : kDelayScale; }

  std::vector<std::complex<double>> ModelAtPoints(const VehicleModel& m) const {
    const LinearPlant plant = PlantAt(m, dt_s, euler_rad, inputs, imu_position_body_m);
    std::vector<std::complex<double>> out(points.size());
    std::map<double, std::size_t> seen;  // frequency -> first point there (the resolvent is shared)
    std::vector<Eigen::PartialPivLU<Eigen::MatrixXcd>> resolvents;
    for (std::size_t p = 0; p < points.size(); ++p) {
      auto [it, inserted] = seen.emplace(points[p].frequency_hz, resolvents.size());
      if (inserted) resolvents.push_back(Resolvent(plant, points[p].frequency_hz, dt_s));
      const std::size_t pair = points[p].pair;
      out[p] = Response(plant, resolvents[it->second], *pair_output[pair], pair_input[pair], points[p].frequency_hz,
                        m.actuator_delay_s, dt_s, gnss_period_s);
    }
    return out;
  }
};

/// Residuals (magnitude in dB, phase in degrees, each weighted) of a model at the fit's points.
void Residuals(const FitContext& c, const std::vector<std::complex<double>>& model, double* residuals) {
  for (std::size_t p = 0; p < c.points.size(); ++p) {
    const std::complex<double> ratio = c.points[p].measured / model[p];
    const double magnitude_db = 20.0 * std::log10(std::max(std::abs(ratio), 1e-300));
    const double phase_deg = std::arg(ratio) * 180.0 / kPi;
    const double w = std::sqrt(c.points[p].weight);
    residuals[2 * p] = std::isfinite(magnitude_db) ? w * magnitude_db : 1e6;
    residuals[2 * p + 1] = std::isfinite(phase_deg) ? w * std::sqrt(kPhaseWeight) * phase_deg : 1e6;
  }
}

struct CiferCost {
  const FitContext* context;
  bool operator()(double const* const* parameters, double* residuals) const {
    // The bounds keep every magnitude positive; the linear model is evaluated even where a combination is not a
    // physical vehicle (the inertias' triangle inequality): the fit may pass through such points, the result is
    // checked at the end (Identify).
    Residuals(*context, context->ModelAtPoints(context->ModelAt(parameters[0])), residuals);
    return true;
  }
};

struct FitOutcome {
  std::vector<double> x;
  double cost = 0.0;     ///< Ceres's: 1/2 sum r^2
  Eigen::MatrixXd jacobian;   ///< of the residuals at the solution, in x
  Eigen::VectorXd residuals;
  int iterations = 0;
  bool converged = false;
};

FitOutcome Fit(const FitContext& c, int max_iterations) {
  FitOutcome out;
  const int p = static_cast<int>(c.keys.size());
  const int n = static_cast<int>(2 * c.points.size());
  out.x.assign(static_cast<std::size_t>(p), 0.0);
  ceres::Problem problem;
  auto* cost = new ceres::DynamicNumericDiffCostFunction<CiferCost, ceres::CENTRAL>(new CiferCost{&c});
  cost->AddParameterBlock(p);
  cost->SetNumResiduals(n);
  problem.AddResidualBlock(cost, nullptr, out.x.data());
  for (int i = 0; i < p; ++i) {
    // A factor of 4 either way for a magnitude; 0 to 0.2 s for the delay.
    if (c.positive[i]) {
      problem.SetParameterLowerBound(out.x.data(), i, -std::log(4.0));
      problem.SetParameterUpperBound(out.x.data(), i, std::log(4.0));
    } else {
      problem.SetParameterLowerBound(out.x.data(), i, -c.priors[i] / kDelayScale);
      problem.SetParameterUpperBound(out.x.data(), i, (0.2 - c.priors[i]) / kDelayScale);
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.num_threads = 1;  // deterministic whatever the machine
  options.logging_type = ceres::SILENT;
  options.function_tolerance = 1e-10;
  options.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE)
    throw IdentificationError("the fit failed: " + summary.message);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.cost = summary.final_cost;
  ceres::CRSMatrix jacobian;
  std::vector<double> residuals;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, &residuals, nullptr, &jacobian);
  out.residuals = Eigen::Map<const Eigen::VectorXd>(residuals.data(), static_cast<Eigen::Index>(residuals.size()));
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(jacobian.num_rows, jacobian.num_cols);
  for (int r = 0; r < jacobian.num_rows; ++r)
    for (int k = jacobian.rows[r]; k < jacobian.rows[r + 1]; ++k) j(r, jacobian.cols[k]) = jacobian.values[k];
  out.jacobian = j;
  return out;
}

}  // namespace

const std::vector<std::string>& IdentifiableParameterKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const ParameterAccess& a : Accessors()) k.emplace_back(a.key);
    return k;
  }();
  return keys;
}

double ParameterValue(const VehicleModel& model, const std::string& key) {
  VehicleModel copy = model;
  return Access(key).ref(copy);
}

void SetParameterValue(VehicleModel* model, const std::string& key, double value) { Access(key).ref(*model) = value; }

std::vector<ResponsePair> DefaultResponsePairs() {
  return {{"gyro.x_radps", "actuator.tilt_lat_rad"},  {"gyro.x_radps", "actuator.thrust_tail_n"},
          {"gyro.y_radps", "actuator.tilt_lon_rad"},  {"gyro.z_radps", "actuator.thrust_tail_n"},
          {"gyro.z_radps", "actuator.thrust_main_n"}, {"accel.z_mps2", "actuator.thrust_main_n"}};
}

std::vector<std::string> DefaultParameters(const VehicleModel& model) {
  std::vector<std::string> keys = {"mass_kg",
                                   "inertia_diag_kgm2[0]",
                                   "inertia_diag_kgm2[1]",
                                   "inertia_diag_kgm2[2]",
                                   "hub_stiffness_nm_per_rad",
                                   "rotor_torque_coeff_m_per_sqrt_n",
                                   "plant.actuator_delay_s"};
  if (model.plant.rotor_flapping) keys.emplace_back("plant.dynamics.flapping_time_constant_s");
  if (model.plant.servo_dynamics) keys.emplace_back("plant.dynamics.servo_natural_frequency_radps");
  return keys;
}

std::vector<std::complex<double>> ModelResponse(const VehicleModel& model, const ResponsePair& pair,
                                                const std::vector<double>& frequencies_hz, double sample_period_s,
                                                double gnss_period_s, const Vec3& euler_rad, const Vec4& inputs,
                                                const Vec3& imu_position_body_m) {
  const Outputs& output = OutputNamed(pair.output);
  const int input = InputIndex(pair.input);
  const LinearPlant plant = PlantAt(model, sample_period_s, euler_rad, inputs, imu_position_body_m);
  std::vector<std::complex<double>> out;
  for (const double f : frequencies_hz)
    out.push_back(Response(plant, Resolvent(plant, f, sample_period_s), output, input, f, model.actuator_delay_s,
                           sample_period_s, gnss_period_s));
  return out;
}

IdentificationResult Identify(const std::vector<SensorLog>& logs, const VehicleModel& start,
                              const IdentificationSettings& settings) {
  if (logs.empty()) throw IdentificationError("no log to identify from");
  std::vector<std::string> keys = settings.parameters.empty() ? DefaultParameters(start) : settings.parameters;
  for (const std::string& k : keys) (void)Access(k);  // unknown keys: std::invalid_argument naming it
  for (const ResponsePair& pair : settings.pairs) {
    (void)OutputNamed(pair.output);
    (void)InputIndex(pair.input);
  }
  IdentificationResult result;
  result.model = start;

  // Responses of every log, window by window; the logs' estimates combined by their averages.
  std::vector<GriddedLog> grids;
  for (std::size_t i = 0; i < logs.size(); ++i) grids.push_back(Grid(logs[i], i));
  const double dt = grids.front().dt_s;
  std::array<bool, 4> excited{};
  for (const GriddedLog& g : grids) {
    if (std::abs(g.dt_s - dt) > 1e-9 * dt) throw IdentificationError("the logs differ in their sample period");
    for (int c = 0; c < 4; ++c) excited[c] = excited[c] || g.excited[c];
  }
  std::vector<int> inputs;  // the excited channels: the instruments' inputs
  for (int c = 0; c < 4; ++c)
    if (excited[c]) inputs.push_back(c);
  if (inputs.empty())
    throw IdentificationError("the log has no excitation at an actuator point (actuators.csv has no column "
                              "excitation.actuator.*, or it is zero): nothing can be identified");
  Vec3 euler = Vec3::Zero();
  Vec4 operating_inputs = Vec4::Zero();
  double gnss_period = 0.0;
  for (const GriddedLog& g : grids) {
    euler += g.mean_euler_rad / static_cast<double>(grids.size());
    operating_inputs += g.mean_command / static_cast<double>(grids.size());
    gnss_period = std::max(gnss_period, g.gnss_period_s);
  }

  const std::vector<double> grid_hz =
      analysis::LogFrequencies(settings.low_frequency_hz, settings.high_frequency_hz, settings.frequencies);
  struct Estimate {
    std::vector<analysis::FrequencyResponse> per_window;
  };
  std::vector<Estimate> per_pair(settings.pairs.size());
  for (const double window_s : settings.window_s) {
    std::vector<analysis::InstrumentalResponses> per_log;
    for (const GriddedLog& g : grids) {
      const int segment = static_cast<int>(std::lround(window_s / dt));
      if (segment < 8 || static_cast<std::size_t>(segment) > g.command[0].size()) continue;
      std::vector<std::span<const double>> d, u, y;
      std::vector<double> zeros(g.command[0].size(), 0.0);
      for (const int c : inputs) {
        d.emplace_back(g.excited[c] ? std::span<const double>(g.excitation[c]) : std::span<const double>(zeros));
        u.emplace_back(g.command[c]);
      }
      for (const auto& o : g.outputs)
        if (!o.empty()) y.emplace_back(o);
      if (y.size() < OutputTable().size()) {  // no GNSS: the velocity outputs are absent
        for (std::size_t k = y.size(); k < OutputTable().size(); ++k) y.emplace_back(zeros);
      }
      per_log.push_back(analysis::InstrumentalResponsesOf(d, u, y, dt, segment));
    }
    if (per_log.empty()) continue;
    // Combine the logs' estimates (same window, same bins) weighted by their averages.
    analysis::InstrumentalResponses combined = per_log.front();
    if (per_log.size() > 1) {
      int total = 0;
      for (const auto& r : per_log) total += r.averages;
      for (std::size_t o = 0; o < combined.response.size(); ++o) {
        for (std::size_t k = 0; k < combined.frequency_hz.size(); ++k) {
          double g = 0.0;
          for (const auto& r : per_log) g += r.coherence[o][k] * r.averages / total;
          combined.coherence[o][k] = g;
          for (std::size_t i = 0; i < inputs.size(); ++i) {
            std::complex<double> h = 0.0;
            for (const auto& r : per_log) h += r.response[o][i][k] * (static_cast<double>(r.averages) / total);
            combined.response[o][i][k] = h;
          }
        }
      }
      combined.averages = total;
    }
    for (std::size_t p = 0; p < settings.pairs.size(); ++p) {
      const Outputs& output = OutputNamed(settings.pairs[p].output);
      const auto output_index = static_cast<std::size_t>(&output - OutputTable().data());
      const auto found = std::find(inputs.begin(), inputs.end(), InputIndex(settings.pairs[p].input));
      if (found == inputs.end()) continue;
      // A window resolves a frequency with at least two cycles in it (Tischler and Remple, sec. 8.4): below that
      // the window's leakage biases the ratio of spectra where the response is steep (the rates' 1/s).
      analysis::FrequencyResponse pair_window =
          combined.Pair(output_index, static_cast<std::size_t>(found - inputs.begin()));
      for (std::size_t k = 0; k < pair_window.size(); ++k)
        if (pair_window.frequency_hz[k] < 5.0 / window_s) {
          pair_window.coherence[k] = 0.0;
          pair_window.random_error[k] = std::numeric_limits<double>::infinity();
        }
      per_pair[p].per_window.push_back(std::move(pair_window));
    }
  }

  FitContext context;
  context.start = &start;
  context.dt_s = dt;
  context.gnss_period_s = gnss_period;
  context.euler_rad = euler;
  context.inputs = operating_inputs;
  context.imu_position_body_m = settings.imu_position_body_m;
  for (std::size_t p = 0; p < settings.pairs.size(); ++p) {
    const ResponsePair& pair = settings.pairs[p];
    const Outputs& output = OutputNamed(pair.output);
    context.pair_output.push_back(&output);
    context.pair_input.push_back(InputIndex(pair.input));
    PairFit fit;
    fit.pair = pair;
    if (per_pair[p].per_window.empty()) {
      result.notes.push_back(pair.output + " from " + pair.input + ": the input is not excited in the log");
      result.pairs.push_back(std::move(fit));
      continue;
    }
    const bool from_gnss = output.kind == OutputKind::kGnssState;
    if (from_gnss && gnss_period <= 0.0) {
      result.notes.push_back(pair.output + " from " + pair.input + ": the log has no GNSS");
      result.pairs.push_back(std::move(fit));
      continue;
    }
    fit.measured = analysis::CompositeResponse(per_pair[p].per_window, grid_hz);
    // GNSS outputs below a quarter of the GNSS rate: above it the interpolation's sinc^2 is no longer the whole story.
    const double top = from_gnss ? std::min(settings.high_frequency_hz, 0.25 / gnss_period)
                                        : settings.high_frequency_hz;
    std::vector<std::size_t> chosen;
    for (std::size_t k = 0; k < fit.measured.size(); ++k) {
      const bool use = fit.measured.coherence[k] >= settings.min_coherence &&
                       fit.measured.frequency_hz[k] >= settings.low_frequency_hz * (1.0 - 1e-9) &&
                       fit.measured.frequency_hz[k] <= top * (1.0 + 1e-9);
      fit.fitted.push_back(use);
      if (use) chosen.push_back(k);
    }
    fit.points = static_cast<int>(chosen.size());
    if (chosen.size() < 5) {
      result.notes.push_back(pair.output + " from " + pair.input + ": " + std::to_string(chosen.size()) +
                             " frequencies with coherence >= " + FormatNumber(settings.min_coherence) +
                             " (5 needed): not fitted");
    } else {
      for (const std::size_t k : chosen)
        context.points.push_back({p, fit.measured.frequency_hz[k], fit.measured.response[k],
                                  20.0 / static_cast<double>(chosen.size()) *
                                      CoherenceWeight(fit.measured.coherence[k])});
    }
    result.pairs.push_back(std::move(fit));
  }
  if (context.points.empty())
    throw IdentificationError("coherence below " + FormatNumber(settings.min_coherence) +
                              " at every frequency of every response: the log's excitation does not show in its "
                              "outputs; nothing is identified");

  // Fit, then hold the least determined parameter at its prior and fit again, until every free one meets the
  // guidelines (Tischler and Remple, sec. 11.6).
  std::vector<std::string> free = keys;
  std::map<std::string, std::string> held;
  FitOutcome outcome;
  std::vector<double> cramer_rao, insensitivity, values, sigma;
  Eigen::MatrixXd covariance;
  for (;;) {
    context.keys = free;
    context.priors.clear();
    context.positive.clear();
    for (const std::string& k : free) {
      context.priors.push_back(ParameterValue(start, k));
      context.positive.push_back(Access(k).positive && ParameterValue(start, k) != 0.0);
    }
    if (free.empty()) break;
    outcome = Fit(context, settings.max_iterations);
    result.iterations += outcome.iterations;
    const VehicleModel fitted = context.ModelAt(outcome.x.data());
    const auto p = static_cast<Eigen::Index>(free.size());
    // The estimator's covariance, the sandwich A^-1 B A^-1 with A = J^T J and B = sum_r sigma_g(r)^2 J_r^T J_r:
    // each response's magnitude and phase residuals have a variance of their own (a weak coupling's estimate is
    // noisier than an on-axis one), estimated from that group's residuals at the solution. A direction the
    // responses do not see (an eigenvalue of A below 1e-12 of the largest) gets the variance of that floor, so the
    // parameters along it show a huge bound (and are held) while the covariance stays symmetric and positive.
    const Eigen::Index rows = outcome.jacobian.rows();
    std::map<std::size_t, std::pair<double, int>> group;  // 2 pair + (0 magnitude, 1 phase) -> (sum r^2, count)
    for (Eigen::Index r = 0; r < rows; ++r) {
      auto& g = group[2 * context.points[static_cast<std::size_t>(r / 2)].pair + static_cast<std::size_t>(r % 2)];
      g.first += outcome.residuals(r) * outcome.residuals(r);
      ++g.second;
    }
    Eigen::MatrixXd a = outcome.jacobian.transpose() * outcome.jacobian;
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(p, p);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const auto& g = group[2 * context.points[static_cast<std::size_t>(r / 2)].pair + static_cast<std::size_t>(r % 2)];
      const double variance = g.first / std::max(1, g.second);
      b += variance * outcome.jacobian.row(r).transpose() * outcome.jacobian.row(r);
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(a);
    const double floor = 1e-12 * std::max(eigen.eigenvalues().maxCoeff(), 1e-300);
    const double pooled = outcome.residuals.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(1, rows));
    Eigen::VectorXd inverse = Eigen::VectorXd::Zero(p), unseen = Eigen::VectorXd::Zero(p);
    for (Eigen::Index i = 0; i < p; ++i) {
      if (eigen.eigenvalues()(i) > floor) inverse(i) = 1.0 / eigen.eigenvalues()(i);
      else unseen(i) = pooled / floor;
    }
    const Eigen::MatrixXd& v = eigen.eigenvectors();
    const Eigen::MatrixXd a_inverse = v * inverse.asDiagonal() * v.transpose();
    covariance = a_inverse * b * a_inverse + v * unseen.asDiagonal() * v.transpose();
    cramer_rao.assign(free.size(), 0.0);
    insensitivity.assign(free.size(), 0.0);
    values.assign(free.size(), 0.0);
    sigma.assign(free.size(), 0.0);
    std::size_t worst = free.size();
    double worst_excess = 0.0;
    for (std::size_t i = 0; i < free.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      values[i] = ParameterValue(fitted, free[i]);
      const double scale = context.Scale(i, values[i]);
      sigma[i] = std::abs(scale) * std::sqrt(std::max(0.0, covariance(ii, ii)));
      // The bound were this the only free parameter: the sandwich's one-parameter form sqrt(B_ii) / A_ii.
      const double insensitive = std::abs(scale) * std::sqrt(std::max(b(ii, ii), 0.0)) / std::max(a(ii, ii), 1e-300);
      // The delay may be near 0: its bounds are taken relative to at least one sample period.
      const double reference = Access(free[i]).positive ? std::abs(values[i]) : std::max(std::abs(values[i]), dt);
      cramer_rao[i] = 100.0 * sigma[i] / reference;
      insensitivity[i] = 100.0 * insensitive / reference;
      const double excess = std::max(cramer_rao[i] / settings.max_cramer_rao_percent,
                                     insensitivity[i] / settings.max_insensitivity_percent);
      if (excess > 1.0 && excess > worst_excess) {
        worst = i;
        worst_excess = excess;
      }
    }
    if (worst == free.size()) break;
    held[free[worst]] = "held at its prior: Cramer-Rao bound " + FormatNumber(cramer_rao[worst]) +
                        " %, insensitivity " + FormatNumber(insensitivity[worst]) + " % of the estimate (limits " +
                        FormatNumber(settings.max_cramer_rao_percent) + " %, " +
                        FormatNumber(settings.max_insensitivity_percent) + " %)";
    free.erase(free.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  if (!free.empty()) result.model = context.ModelAt(outcome.x.data());
  if (const auto error = ValidateParameters(result.model.vehicle))
    throw IdentificationError("the identified vehicle is not physical (" + *error +
                              "): the log does not determine these parameters together; identify fewer (--parameters) "
                              "or excite the vehicle more");
  result.free_keys = free;
  const auto p = static_cast<Eigen::Index>(free.size());
  result.correlation = Eigen::MatrixXd::Identity(p, p);
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index k = 0; k < p; ++k)
      if (i != k)
        result.correlation(i, k) = covariance(i, k) / std::sqrt(std::max(covariance(i, i) * covariance(k, k), 1e-300));
  for (const std::string& k : keys) {
    IdentifiedParameter ip;
    ip.key = k;
    ip.prior = ParameterValue(start, k);
    const auto at = std::find(free.begin(), free.end(), k);
    if (at == free.end()) {
      ip.estimate = ip.prior;
      ip.identified = false;
      ip.note = held.count(k) ? held[k] : "held at its prior";
    } else {
      const auto i = static_cast<std::size_t>(at - free.begin());
      ip.estimate = values[i];
      ip.sigma = sigma[i];
      ip.cramer_rao_percent = cramer_rao[i];
      ip.insensitivity_percent = insensitivity[i];
    }
    result.parameters.push_back(ip);
  }

  // Each pair's model and cost at the estimate.
  const std::vector<std::complex<double>> at_points = context.ModelAtPoints(result.model);
  std::vector<double> residuals(2 * context.points.size());
  Residuals(context, at_points, residuals.data());
  double total = 0.0;
  int fitted_pairs = 0;
  for (std::size_t pi = 0; pi < result.pairs.size(); ++pi) {
    PairFit& fit = result.pairs[pi];
    if (fit.measured.size() == 0) continue;
    fit.model = ModelResponse(result.model, fit.pair, fit.measured.frequency_hz, dt, gnss_period, euler,
                              operating_inputs, settings.imu_position_body_m);
    double j = 0.0;
    for (std::size_t q = 0; q < context.points.size(); ++q)
      if (context.points[q].pair == pi) j += residuals[2 * q] * residuals[2 * q] + residuals[2 * q + 1] * residuals[2 * q + 1];
    fit.cost = j;
    if (fit.points >= 5) {
      total += j;
      ++fitted_pairs;
    }
  }
  result.average_cost = fitted_pairs > 0 ? total / fitted_pairs : 0.0;

  // Combinations the rate responses determine: the moment per unit tilt (hub stiffness plus the thrust's lever)
  // over each inertia, and the tail thrust's yaw moment arm over Izz. Bounds from the parameters' covariance.
  const double thrust = operating_inputs[0];
  struct CombinationDef {
    const char* name;
    const char* definition;
    std::function<double(const VehicleModel&)> value;
  };
  const std::vector<CombinationDef> definitions = {
      {"roll_moment_per_tilt_over_ixx", "(hub_stiffness_nm_per_rad - T_M0 main_rotor_hub_m[2]) / inertia_diag_kgm2[0]",
       [thrust](const VehicleModel& m) {
         return (m.vehicle.hub_stiffness_nm_per_rad - thrust * m.vehicle.main_rotor_hub_m[2]) /
                m.vehicle.inertia_diag_kgm2[0];
       }},
      {"pitch_moment_per_tilt_over_iyy", "(hub_stiffness_nm_per_rad - T_M0 main_rotor_hub_m[2]) / inertia_diag_kgm2[1]",
       [thrust](const VehicleModel& m) {
         return (m.vehicle.hub_stiffness_nm_per_rad - thrust * m.vehicle.main_rotor_hub_m[2]) /
                m.vehicle.inertia_diag_kgm2[1];
       }},
      {"yaw_moment_per_tail_thrust_over_izz", "-tail_rotor_hub_m[0] / inertia_diag_kgm2[2]",
       [](const VehicleModel& m) { return -m.vehicle.tail_rotor_hub_m[0] / m.vehicle.inertia_diag_kgm2[2]; }},
  };
  for (const CombinationDef& def : definitions) {
    IdentifiedCombination c;
    c.name = def.name;
    c.definition = def.definition;
    c.estimate = def.value(result.model);
    // sigma^2 = g^T Cov_x g with g = d value / d x (central differences in x).
    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(p);
    std::vector<double> x = outcome.x;
    for (Eigen::Index i = 0; i < p; ++i) {
      const double h = 1e-6;
      std::vector<double> up = x, down = x;
      up[static_cast<std::size_t>(i)] += h;
      down[static_cast<std::size_t>(i)] -= h;
      gradient(i) = (def.value(context.ModelAt(up.data())) - def.value(context.ModelAt(down.data()))) / (2.0 * h);
    }
    c.sigma = p > 0 ? std::sqrt(std::max(0.0, gradient.dot(covariance * gradient))) : 0.0;
    result.combinations.push_back(c);
  }
  return result;
}

nlohmann::json IdentificationToJson(const IdentificationResult& r) {
  nlohmann::json doc;
  doc["average_cost"] = r.average_cost;
  doc["iterations"] = r.iterations;
  nlohmann::json parameters = nlohmann::json::array();
  for (const IdentifiedParameter& p : r.parameters) {
    nlohmann::json j = {{"key", p.key}, {"prior", p.prior}, {"estimate", p.estimate}, {"identified", p.identified}};
    if (p.identified) {
      j["sigma"] = p.sigma;
      j["cramer_rao_percent"] = p.cramer_rao_percent;
      j["insensitivity_percent"] = p.insensitivity_percent;
    } else {
      j["note"] = p.note;
    }
    parameters.push_back(j);
  }
  doc["parameters"] = parameters;
  doc["correlation"] = {{"keys", r.free_keys}, {"matrix", nlohmann::json::array()}};
  for (Eigen::Index i = 0; i < r.correlation.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < r.correlation.cols(); ++k) row.push_back(r.correlation(i, k));
    doc["correlation"]["matrix"].push_back(row);
  }
  doc["combinations"] = nlohmann::json::array();
  for (const IdentifiedCombination& c : r.combinations)
    doc["combinations"].push_back(
        {{"name", c.name}, {"definition", c.definition}, {"estimate", c.estimate}, {"sigma", c.sigma}});
  doc["responses"] = nlohmann::json::array();
  for (const PairFit& f : r.pairs) {
    nlohmann::json j = {{"output", f.pair.output}, {"input", f.pair.input}, {"cost", f.cost}, {"points", f.points}};
    nlohmann::json points = nlohmann::json::array();
    for (std::size_t k = 0; k < f.measured.size(); ++k) {
      nlohmann::json point = {{"frequency_hz", f.measured.frequency_hz[k]},
                              {"magnitude_db", 20.0 * std::log10(std::abs(f.measured.response[k]))},
                              {"phase_deg", std::arg(f.measured.response[k]) * 180.0 / kPi},
                              {"coherence", f.measured.coherence[k]},
                              {"fitted", static_cast<bool>(f.fitted[k])}};
      if (k < f.model.size()) {
        point["model_magnitude_db"] = 20.0 * std::log10(std::abs(f.model[k]));
        point["model_phase_deg"] = std::arg(f.model[k]) * 180.0 / kPi;
      }
      points.push_back(point);
    }
    j["frequency_response"] = points;
    doc["responses"].push_back(j);
  }
  doc["notes"] = r.notes;
  return doc;
}

/// Whether a window exciting `channels` checks `output`: each output on its own inputs' windows (roll rate and
/// lateral velocity on the lateral tilt and the tail thrust, pitch rate and longitudinal velocity on the
/// longitudinal tilt, yaw rate on the tail and main thrust, vertical force and velocity on the main thrust).
static bool OnAxisInput(const Outputs& output, const std::array<bool, 4>& channels) {
  enum { kMain = 0, kTail = 1, kLon = 2, kLat = 3 };
  const std::string name = output.name;
  if (name == "gyro.x_radps" || name == "accel.y_mps2" || name == "gnss.velocity_east_mps")
    return channels[kLat] || channels[kTail];
  if (name == "gyro.y_radps" || name == "accel.x_mps2" || name == "gnss.velocity_north_mps") return channels[kLon];
  if (name == "gyro.z_radps") return channels[kTail] || channels[kMain];
  return channels[kMain];  // accel.z_mps2, gnss.velocity_down_mps
}

ValidationResult Validate(const VehicleModel& model, const SensorLog& log, const Vec3& imu_position_body_m) {
  const GriddedLog g = Grid(log, 0);
  const std::size_t n = g.command[0].size();
  // The windows: each maximal run of non-zero excitation on any actuator channel, widened by 1 s before and 4 s
  // after (runs closer than that merge).
  std::vector<bool> active(n, false);
  for (int c = 0; c < 4; ++c)
    if (g.excited[c])
      for (std::size_t k = 0; k < n; ++k) active[k] = active[k] || g.excitation[c][k] != 0.0;
  const auto before = static_cast<std::size_t>(std::lround(1.0 / g.dt_s)),
             after = static_cast<std::size_t>(std::lround(4.0 / g.dt_s));
  std::vector<std::pair<std::size_t, std::size_t>> windows;
  std::vector<std::array<bool, 4>> window_channels;  // the channels excited in each window
  for (std::size_t k = 0; k < n; ++k) {
    if (!active[k]) continue;
    std::size_t end = k;
    while (end + 1 < n && active[end + 1]) ++end;
    const std::size_t first = k > before ? k - before : 0, last = std::min(n - 1, end + after);
    std::array<bool, 4> channels{};
    for (int c = 0; c < 4; ++c)
      for (std::size_t j = k; j <= end && g.excited[c]; ++j) channels[c] = channels[c] || g.excitation[c][j] != 0.0;
    if (!windows.empty() && first <= windows.back().second) {
      windows.back().second = last;
      for (int c = 0; c < 4; ++c) window_channels.back()[c] = window_channels.back()[c] || channels[c];
    } else {
      windows.emplace_back(first, last);
      window_channels.push_back(channels);
    }
    k = end;
  }
  if (windows.empty())
    throw IdentificationError("validation log: no excitation at an actuator point (actuators.csv has no non-zero "
                              "excitation.actuator.* column)");
  const LinearPlant plant = PlantAt(model, g.dt_s, g.mean_euler_rad, g.mean_command, imu_position_body_m);
  const auto delay_steps = static_cast<std::size_t>(std::lround(model.actuator_delay_s / g.dt_s));
  const Eigen::Index states = plant.discrete.transition.rows();
  ValidationResult result;
  result.windows = static_cast<int>(windows.size());
  std::vector<double> sum_error(OutputTable().size(), 0.0), sum_measured(OutputTable().size(), 0.0),
      sum_model(OutputTable().size(), 0.0);
  std::vector<int> count(OutputTable().size(), 0);
  result.measured.assign(OutputTable().size(), {});
  result.model.assign(OutputTable().size(), {});
  result.time_s.assign(OutputTable().size(), {});
  // The outputs the log has (no GNSS: no velocities).
  std::vector<std::size_t> used;
  for (std::size_t o = 0; o < OutputTable().size(); ++o)
    if (!g.outputs[o].empty()) used.push_back(o);
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const std::size_t first = windows[w].first, last = windows[w].second;  // (clang 14 cannot capture bindings)
    const std::size_t length = last - first + 1;
    // The model's outputs over the window from an initial state and an input deviation: the commands' deviations
    // from the window's start (delayed), plus `shift` on every sample.
    const auto simulate = [&](const Eigen::VectorXd& x_start, const Vec4& shift, bool commands) {
      Eigen::VectorXd x = x_start;
      std::vector<std::vector<double>> y(OutputTable().size(), std::vector<double>(length, 0.0));
      Vec4 previous_input = Vec4::Zero();
      for (std::size_t k = 0; k < length; ++k) {
        const std::size_t at = first + k;
        Vec4 du = shift;
        if (commands && at >= first + delay_steps)
          for (int c = 0; c < 4; ++c) du[c] += g.command[c][at - delay_steps] - g.command[c][first];
        for (const std::size_t o : used) {
          const Outputs& out = OutputTable()[o];
          y[o][k] = out.kind == OutputKind::kSpecificForce
                        ? (plant.force_state.row(out.index) * x)(0) + plant.force_input.row(out.index) * previous_input
                        : x(out.index);
        }
        x = plant.discrete.transition * x + plant.discrete.input * du;
        previous_input = du;
      }
      return y;
    };
    // What the window's start does not tell (Tischler and Remple sec. 12.2: bias and reference shift): the state the
    // vehicle was in (velocity, attitude, rates), a constant offset on each input (the trim is not the window's
    // first command), and a bias on each output; fitted by least squares over every output at once, each scaled
    // by its measured spread, so that the responses to the logged commands are what is compared.
    const std::vector<std::vector<double>> base = simulate(Eigen::VectorXd::Zero(states), Vec4::Zero(), true);
    std::vector<std::vector<std::vector<double>>> regressors;
    for (int i = 3; i < 12; ++i) {
      Eigen::VectorXd x0 = Eigen::VectorXd::Zero(states);
      x0(i) = 1.0;
      regressors.push_back(simulate(x0, Vec4::Zero(), false));
    }
    for (int c = 0; c < 4; ++c) regressors.push_back(simulate(Eigen::VectorXd::Zero(states), Vec4::Unit(c), false));
    const auto shared = static_cast<Eigen::Index>(regressors.size());
    const auto columns = shared + static_cast<Eigen::Index>(used.size());
    Eigen::MatrixXd design = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(length * used.size()), columns);
    Eigen::VectorXd target(design.rows());
    std::vector<double> scale(used.size(), 1.0);
    for (std::size_t u = 0; u < used.size(); ++u) {
      const std::size_t o = used[u];
      double mean = 0.0, spread = 0.0;
      for (std::size_t k = 0; k < length; ++k) mean += g.outputs[o][first + k] / static_cast<double>(length);
      for (std::size_t k = 0; k < length; ++k)
        spread += std::pow(g.outputs[o][first + k] - mean, 2) / static_cast<double>(length);
      scale[u] = 1.0 / std::max(std::sqrt(spread), 1e-12);
      for (std::size_t k = 0; k < length; ++k) {
        const auto row = static_cast<Eigen::Index>(u * length + k);
        target(row) = scale[u] * (g.outputs[o][first + k] - base[o][k]);
        for (Eigen::Index j = 0; j < shared; ++j) design(row, j) = scale[u] * regressors[j][o][k];
        design(row, shared + static_cast<Eigen::Index>(u)) = scale[u];
      }
    }
    const Eigen::VectorXd theta = design.colPivHouseholderQr().solve(target);
    const long gnss_half_width = g.gnss_period_s > 0.0 ? std::lround(g.gnss_period_s / g.dt_s) : 0;
    for (std::size_t u = 0; u < used.size(); ++u) {
      const std::size_t o = used[u];
      std::vector<double> measured(length), modelled(length);
      const bool on_axis = OnAxisInput(OutputTable()[o], window_channels[w]);
      for (std::size_t k = 0; k < length; ++k) {
        double adjusted = base[o][k];
        for (Eigen::Index j = 0; j < shared; ++j) adjusted += theta(j) * regressors[j][o][k];
        const double bias = theta(shared + static_cast<Eigen::Index>(u));
        measured[k] = g.outputs[o][first + k] - bias;
        modelled[k] = adjusted;
      }
      if (OutputTable()[o].kind == OutputKind::kGnssState && gnss_half_width > 0) {
        // The logged velocity is GNSS solutions interpolated linearly: the model's, smoothed by the same triangle.
        std::vector<double> smoothed(length, 0.0);
        for (std::size_t k = 0; k < length; ++k) {
          double sum = 0.0, weights = 0.0;
          for (long j = -gnss_half_width; j <= gnss_half_width; ++j) {
            const long at = static_cast<long>(k) + j;
            if (at < 0 || at >= static_cast<long>(length)) continue;
            const double weight = 1.0 - std::abs(static_cast<double>(j)) / static_cast<double>(gnss_half_width + 1);
            sum += weight * modelled[static_cast<std::size_t>(at)];
            weights += weight;
          }
          smoothed[k] = sum / weights;
        }
        modelled = smoothed;
      }
      if (!on_axis) continue;  // checked on the windows of the inputs that move it
      // Both about the measured mean: Theil's coefficient compares the motions, not the trim.
      double mean = 0.0;
      for (std::size_t k = 0; k < length; ++k) mean += measured[k] / static_cast<double>(length);
      for (std::size_t k = 0; k < length; ++k) {
        measured[k] -= mean;
        modelled[k] -= mean;
        sum_error[o] += (measured[k] - modelled[k]) * (measured[k] - modelled[k]);
        sum_measured[o] += measured[k] * measured[k];
        sum_model[o] += modelled[k] * modelled[k];
      }
      count[o] += static_cast<int>(length);
      if (result.measured[o].empty()) {  // the first window that checks this output, for the figures
        result.measured[o] = measured;
        result.model[o] = modelled;
        for (std::size_t k = 0; k < length; ++k)
          result.time_s[o].push_back(static_cast<double>(first + k) * g.dt_s);
      }
    }
  }
  for (std::size_t o = 0; o < OutputTable().size(); ++o) {
    // An output the model does not move (the paper's force model has no body x, y force) is not a check.
    // (below 5 % of the measured rms: what it shows is noise)
    if (count[o] == 0 || !(sum_model[o] > 0.0025 * sum_measured[o])) continue;
    ValidationOutput v;
    v.output = OutputTable()[o].name;
    v.samples = count[o];
    const double rms_error = std::sqrt(sum_error[o] / count[o]);
    v.rms_measured = std::sqrt(sum_measured[o] / count[o]);
    const double rms_model = std::sqrt(sum_model[o] / count[o]);
    v.theil = rms_error / std::max(v.rms_measured + rms_model, 1e-300);
    result.outputs.push_back(v);
  }
  return result;
}

}  // namespace helitrack::identify
