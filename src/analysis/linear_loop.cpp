#include "helitrack/analysis/linear_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/plant_jacobian.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::analysis {

namespace {

// The measured plant states: position, velocity, Euler angles, body rates (Measurement's fields, in order).
constexpr int kMeasured = 12;
constexpr int kFlapFirst = 12, kServoFirst = 14, kServoStates = 8;

std::vector<int> StatesTheOptionsUse(const PlantOptions& options) {
  std::vector<int> states;
  for (int i = 0; i < kMeasured; ++i) states.push_back(i);
  if (options.rotor_flapping) states.insert(states.end(), {kFlapFirst, kFlapFirst + 1});
  if (options.servo_dynamics) {
    for (int i = 0; i < kServoStates; ++i) states.push_back(kServoFirst + i);
  }
  return states;
}

Measurement MeasurementOf(const Eigen::Matrix<double, kMeasured, 1>& y, double time_s) {
  Measurement m;
  m.time_s = time_s;
  m.position_ned_m = y.segment<3>(0);
  m.velocity_ned_mps = y.segment<3>(3);  // the ground velocity: the operating point has no wind
  m.euler_rad = y.segment<3>(6);
  m.omega_body_radps = y.segment<3>(9);
  return m;
}

// One Step() of the controller from continuous state xi at `phase`, measuring y: its command and its next xi.
struct ControllerStepResult {
  Vec4 command;
  Eigen::VectorXd next_state;
  bool saturated = false;
};

ControllerStepResult StepControllerFrom(TrackingController& controller, int phase, const Eigen::VectorXd& xi,
                                        const Eigen::Matrix<double, kMeasured, 1>& y, const ReferenceSample& reference,
                                        double time_s) {
  controller.WriteContinuousState(std::span<const double>(xi.data(), static_cast<std::size_t>(xi.size())));
  controller.SetSchedulePhase(phase);
  ControllerOutput output;
  controller.Step(MeasurementOf(y, time_s), reference, &output);
  ControllerStepResult result;
  result.command = RotorInputsAsVector(output.inputs);
  result.next_state.resize(xi.size());
  controller.ReadContinuousState(
      std::span<double>(result.next_state.data(), static_cast<std::size_t>(result.next_state.size())));
  result.saturated = output.saturated;
  return result;
}

// A controller state that no sample moves (xi_i+ = xi_i whatever the measurement: an integrator with a zero gain)
// is a constant of the loop, not a mode of it: it would be a pole at z = 1 that nothing excites. Removed.
void RemoveConstantStates(std::vector<ControllerLinearisation>* phases) {
  constexpr double kExact = 1e-9;  // central differences of an untouched state are exact: (x + h - (x - h)) / 2h
  const Eigen::Index q = phases->front().state.rows();
  std::vector<Eigen::Index> kept;
  for (Eigen::Index i = 0; i < q; ++i) {
    bool constant = true;
    for (const ControllerLinearisation& k : *phases) {
      Eigen::RowVectorXd unit = Eigen::RowVectorXd::Zero(q);
      unit[i] = 1.0;
      constant = constant && (k.state.row(i) - unit).lpNorm<Eigen::Infinity>() < kExact &&
                 k.measurement.row(i).lpNorm<Eigen::Infinity>() < kExact;
    }
    if (!constant) kept.push_back(i);
  }
  for (ControllerLinearisation& k : *phases) {
    const Eigen::Index r = static_cast<Eigen::Index>(kept.size());
    ControllerLinearisation reduced{Eigen::MatrixXd(r, r), Eigen::MatrixXd(r, kMeasured),
                                    Eigen::MatrixXd(kRotorInputDimension, r), k.output_measurement};
    for (Eigen::Index a = 0; a < r; ++a) {
      for (Eigen::Index b = 0; b < r; ++b) reduced.state(a, b) = k.state(kept[a], kept[b]);
      reduced.measurement.row(a) = k.measurement.row(kept[a]);
      reduced.output_state.col(a) = k.output_state.col(kept[a]);
    }
    k = std::move(reduced);
  }
}

}  // namespace

DiscreteSystem ZeroOrderHold(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double period_s) {
  const Eigen::Index n = a.rows(), m = b.cols();
  // exp([[A, B], [0, 0]] T) = [[exp(A T), int_0^T exp(A s) ds B], [0, I]] (Van Loan).
  Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(n + m, n + m);
  augmented.topLeftCorner(n, n) = a * period_s;
  augmented.topRightCorner(n, m) = b * period_s;
  const Eigen::MatrixXd exponential = augmented.exp();
  return DiscreteSystem{exponential.topLeftCorner(n, n), exponential.topRightCorner(n, m)};
}

int LinearLoop::RegisterLength(int c) const { return delay_periods[c] + (delay_remainder_s[c] > 0.0 ? 1 : 0); }

int LinearLoop::RegisterOffset(int c) const {
  int offset = static_cast<int>(plant_states.size()) + static_cast<int>(controller.front().state.rows());
  for (int j = 0; j < c; ++j) offset += RegisterLength(j);
  return offset;
}

int LinearLoop::Dimension() const { return RegisterOffset(kRotorInputDimension); }

Eigen::MatrixXd LinearLoop::CommandRows(int phase) const {
  // c = D C x + H xi, C the measured rows of the plant states.
  const ControllerLinearisation& k = controller[static_cast<std::size_t>(phase)];
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(kRotorInputDimension, Dimension());
  rows.leftCols(kMeasured) = k.output_measurement;
  rows.middleCols(static_cast<Eigen::Index>(plant_states.size()), k.state.rows()) = k.output_state;
  return rows;
}

Eigen::MatrixXd LinearLoop::Transition(int phase) const {
  // x+ = Phi x + sum_c (late_c u_c(k - D_c) + early_c u_c(k - D_c - 1)), u = c (undisturbed); xi+ = F xi + G C x;
  // each channel's register shifts, its first entry taking u_c(k).
  const ControllerLinearisation& k = controller[static_cast<std::size_t>(phase)];
  const Eigen::Index n = static_cast<Eigen::Index>(plant_states.size()), q = k.state.rows();
  const Eigen::MatrixXd commands = CommandRows(phase);
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(Dimension(), Dimension());
  t.topLeftCorner(n, n) = plant.transition;
  t.block(n, 0, q, kMeasured) = k.measurement;
  t.block(n, n, q, q) = k.state;
  for (int c = 0; c < kRotorInputDimension; ++c) {
    const int length = RegisterLength(c), offset = RegisterOffset(c), d = delay_periods[c];
    // The command d periods old: this sample's own (d = 0) or register entry d (1-based).
    if (d == 0) {
      t.topRows(n) += input_late.col(c) * commands.row(c);
    } else {
      t.block(0, offset + d - 1, n, 1) += input_late.col(c);
    }
    if (delay_remainder_s[c] > 0.0) t.block(0, offset + d, n, 1) += input_early.col(c);
    if (length > 0) {
      t.row(offset) += commands.row(c);
      for (int j = 1; j < length; ++j) t(offset + j, offset + j - 1) = 1.0;
    }
  }
  return t;
}

Eigen::VectorXd LinearLoop::Injection(int channel) const {
  // d adds to the command before the delay line: where the undisturbed command enters, d enters.
  Eigen::VectorXd injection = Eigen::VectorXd::Zero(Dimension());
  const Eigen::Index n = static_cast<Eigen::Index>(plant_states.size());
  if (delay_periods[channel] == 0) injection.head(n) = input_late.col(channel);
  if (RegisterLength(channel) > 0) injection[RegisterOffset(channel)] = 1.0;
  return injection;
}

Eigen::MatrixXd LinearLoop::ScheduleTransition() const {
  Eigen::MatrixXd monodromy = Eigen::MatrixXd::Identity(Dimension(), Dimension());
  for (int k = 0; k < schedule_length; ++k) monodromy = Transition(k) * monodromy;
  return monodromy;
}

LinearLoop LineariseLoop(const io::Scenario& scenario, const LinearisationSettings& settings) {
  const SimulationSettings& sim = scenario.simulation;
  if (sim.sensing.Active()) {
    throw std::invalid_argument("linear model: sensing is on (sensors.profile " + scenario.sensor_profile +
                                "); the linear loop is of perfect feedback: set sensors.profile=perfect");
  }
  io::ScenarioFlight flight(scenario);
  ClosedLoop& closed = flight.loop();
  TrackingController& controller = flight.controller();
  LinearLoop loop;
  loop.period_s = controller.SamplePeriod();
  loop.schedule_length = std::max(1, controller.ScheduleLength());
  // Settle on a sample of the controller, so that the next step is one.
  const double settle = std::ceil(settings.settle_s / loop.period_s) * loop.period_s;
  closed.AdvanceTo(settle);
  if (closed.failed() || closed.finished()) {
    throw std::invalid_argument("linear model: the flight did not reach the operating point (" +
                                (closed.failed() ? closed.failure_reason() : std::string("too short")) + ")");
  }
  const double time = closed.time_s();
  loop.operating_state = closed.state();
  loop.operating_inputs = closed.controller_output().inputs;
  const ReferenceSample reference = flight.trajectory().Sample(time);
  const Measurement measured = MeasureState(loop.operating_state, Disturbance{}, time);
  Eigen::Matrix<double, kMeasured, 1> y0;
  y0 << measured.position_ned_m, measured.velocity_ned_mps, measured.euler_rad, measured.omega_body_radps;

  // The plant at the point, discretised with the hold; the actuator effectiveness scales what the servos receive.
  const PlantJacobians jacobians =
      PlantJacobiansAt(scenario.vehicle, sim.plant, loop.operating_state, loop.operating_inputs, Disturbance{});
  loop.plant_states = StatesTheOptionsUse(sim.plant);
  const Eigen::Index n = static_cast<Eigen::Index>(loop.plant_states.size());
  Eigen::MatrixXd a(n, n), b(n, kRotorInputDimension);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = jacobians.state(loop.plant_states[i], loop.plant_states[j]);
    b.row(i) = jacobians.input.row(loop.plant_states[i]);
  }
  const Eigen::MatrixXd b_applied = b * sim.actuators.effectiveness.asDiagonal();
  loop.plant = ZeroOrderHold(a, b_applied, loop.period_s);
  // Each channel's delay on the plant-step grid (the ring of ClosedLoop), split into whole periods and a remainder.
  const long steps_per_period = closed.steps_per_sample();
  loop.input_late = loop.plant.input;
  loop.input_early = Eigen::MatrixXd::Zero(n, kRotorInputDimension);
  for (int c = 0; c < kRotorInputDimension; ++c) {
    const long steps = closed.delay_steps(c);
    loop.delay_periods[c] = static_cast<int>(steps / steps_per_period);
    const double remainder = static_cast<double>(steps % steps_per_period) * closed.plant_step_s();
    loop.delay_remainder_s[c] = remainder;
    if (remainder > 0.0) {
      // Over [0, r) the older command, then the newer over [r, T):
      // early = exp(A (T - r)) Gamma(r), late = Gamma(T - r).
      const DiscreteSystem first = ZeroOrderHold(a, b_applied.col(c), remainder);
      const DiscreteSystem rest = ZeroOrderHold(a, b_applied.col(c), loop.period_s - remainder);
      loop.input_early.col(c) = rest.transition * first.input;
      loop.input_late.col(c) = rest.input;
    }
  }

  // The controller, by central differences about its state at each sample of the schedule: from the settled state,
  // stepped on the operating point's measurement to phase 0, then once per phase.
  const int q = controller.ContinuousStateSize();
  Eigen::VectorXd xi(q);
  controller.ReadContinuousState(std::span<double>(xi.data(), static_cast<std::size_t>(q)));
  int phase = controller.SchedulePhase();
  while (phase != 0) {
    xi = StepControllerFrom(controller, phase, xi, y0, reference, time).next_state;
    phase = (phase + 1) % loop.schedule_length;
  }
  for (int k = 0; k < loop.schedule_length; ++k) {
    ControllerLinearisation lin{Eigen::MatrixXd(q, q), Eigen::MatrixXd(q, kMeasured),
                                Eigen::MatrixXd(kRotorInputDimension, q),
                                Eigen::MatrixXd(kRotorInputDimension, kMeasured)};
    const ControllerStepResult nominal = StepControllerFrom(controller, k, xi, y0, reference, time);
    loop.saturated_at_point = loop.saturated_at_point || nominal.saturated;
    for (int j = 0; j < q + kMeasured; ++j) {
      Eigen::VectorXd xi_up = xi, xi_down = xi;
      Eigen::Matrix<double, kMeasured, 1> y_up = y0, y_down = y0;
      double& up = j < q ? xi_up[j] : y_up[j - q];
      double& down = j < q ? xi_down[j] : y_down[j - q];
      const double h = settings.relative_step * std::max(1.0, std::abs(up));
      up += h;
      down -= h;
      const ControllerStepResult plus = StepControllerFrom(controller, k, xi_up, y_up, reference, time);
      const ControllerStepResult minus = StepControllerFrom(controller, k, xi_down, y_down, reference, time);
      const Eigen::VectorXd d_state = (plus.next_state - minus.next_state) / (2.0 * h);
      const Vec4 d_command = (plus.command - minus.command) / (2.0 * h);
      if (j < q) {
        lin.state.col(j) = d_state;
        lin.output_state.col(j) = d_command;
      } else {
        lin.measurement.col(j - q) = d_state;
        lin.output_measurement.col(j - q) = d_command;
      }
    }
    loop.controller.push_back(std::move(lin));
    xi = nominal.next_state;
  }
  RemoveConstantStates(&loop.controller);
  return loop;
}

namespace {

// The periodic steady state's component at each frequency of the commands of `channels` when a sinusoid d_j =
// e^{j w k T} is added to the command of channel j: column j of T_dc (k x k, k the number of channels), each entry
// the command's component at d's own frequency (what Welch's cross-spectra of a sweep estimate).
std::vector<Eigen::MatrixXcd> CommandResponses(const LinearLoop& loop, std::span<const int> channels,
                                               std::span<const double> frequency_hz) {
  using Complex = std::complex<double>;
  for (const int channel : channels) {
    if (channel < 0 || channel >= kRotorInputDimension) {
      throw std::invalid_argument("linear model: actuator channel must be 0-3, got " + std::to_string(channel));
    }
  }
  const int big_n = loop.schedule_length;
  const Eigen::Index dim = loop.Dimension(), k_ch = static_cast<Eigen::Index>(channels.size());
  std::vector<Eigen::MatrixXd> transitions;
  std::vector<Eigen::MatrixXd> command_rows;  // the channels' commands, rows on the loop's state at each phase
  for (int k = 0; k < big_n; ++k) {
    transitions.push_back(loop.Transition(k));
    const Eigen::MatrixXd all_rows = loop.CommandRows(k);
    Eigen::MatrixXd rows(k_ch, dim);
    for (Eigen::Index c = 0; c < k_ch; ++c) rows.row(c) = all_rows.row(channels[static_cast<std::size_t>(c)]);
    command_rows.push_back(rows);
  }
  Eigen::MatrixXd injection(dim, k_ch);
  for (Eigen::Index c = 0; c < k_ch; ++c) injection.col(c) = loop.Injection(channels[static_cast<std::size_t>(c)]);
  // w_k = A_{N-1} ... A_{k+1} B: the injection of sample k carried to the end of the schedule.
  std::vector<Eigen::MatrixXd> carried(static_cast<std::size_t>(big_n));
  Eigen::MatrixXd tail_product = Eigen::MatrixXd::Identity(dim, dim);
  for (int k = big_n - 1; k >= 0; --k) {
    carried[static_cast<std::size_t>(k)] = tail_product * injection;
    tail_product = tail_product * transitions[static_cast<std::size_t>(k)];
  }
  const Eigen::MatrixXd& monodromy = tail_product;  // A_{N-1} ... A_0: the schedule's transition, built above
  // Complex copies made once: the loop below runs per frequency.
  std::vector<Eigen::MatrixXcd> transitions_c, command_rows_c, carried_c;
  for (int k = 0; k < big_n; ++k) {
    transitions_c.push_back(transitions[static_cast<std::size_t>(k)].cast<Complex>());
    command_rows_c.push_back(command_rows[static_cast<std::size_t>(k)].cast<Complex>());
    carried_c.push_back(carried[static_cast<std::size_t>(k)].cast<Complex>());
  }
  const Eigen::MatrixXcd monodromy_c = monodromy.cast<Complex>();
  const Eigen::MatrixXcd injection_c = injection.cast<Complex>();
  const Eigen::MatrixXcd identity = Eigen::MatrixXcd::Identity(dim, dim);
  std::vector<Eigen::MatrixXcd> responses;
  responses.reserve(frequency_hz.size());
  Eigen::MatrixXcd rhs(dim, k_ch), p(dim, k_ch);
  for (const double f : frequency_hz) {
    // d_k = e^{j w k T}: the steady state is z_k = e^{j w k T} p_k with p periodic over the schedule, p_{k+1} =
    // e^{-j w T} (A_k p_k + B); one schedule gives (I - e^{-j w N T} M) p_0 = sum_k e^{-j w (N - k) T} w_k.
    const double w_t = 2.0 * kPi * f * loop.period_s;
    const Complex back = std::polar(1.0, -w_t);
    rhs.setZero();
    for (int k = 0; k < big_n; ++k) rhs += std::polar(1.0, -w_t * (big_n - k)) * carried_c[static_cast<std::size_t>(k)];
    p = (identity - std::polar(1.0, -w_t * big_n) * monodromy_c).partialPivLu().solve(rhs);
    // The commands' component at d's frequency: the mean over the schedule of q_k = c_k e^{-j w k T}.
    Eigen::MatrixXcd t_dc = Eigen::MatrixXcd::Zero(k_ch, k_ch);
    for (int k = 0; k < big_n; ++k) {
      t_dc += command_rows_c[static_cast<std::size_t>(k)] * p;
      p = back * (transitions_c[static_cast<std::size_t>(k)] * p + injection_c);
    }
    responses.push_back(t_dc / static_cast<double>(big_n));
  }
  return responses;
}

}  // namespace

std::vector<std::complex<double>> BrokenLoopResponse(const LinearLoop& loop, int channel,
                                                     std::span<const double> frequency_hz) {
  const int channels[] = {channel};
  std::vector<std::complex<double>> response;
  response.reserve(frequency_hz.size());
  for (const Eigen::MatrixXcd& t : CommandResponses(loop, channels, frequency_hz)) {
    const std::complex<double> t_dc = t(0, 0);
    response.push_back(-t_dc / (1.0 + t_dc));  // L = -T_dc / T_du, T_du = 1 + T_dc
  }
  return response;
}

std::vector<Eigen::MatrixXcd> ActuatorVectorSensitivity(const LinearLoop& loop, std::span<const double> frequency_hz) {
  const int channels[] = {0, 1, 2, 3};
  std::vector<Eigen::MatrixXcd> sensitivity = CommandResponses(loop, channels, frequency_hz);
  // u = c + d = (I + T_dc) d: the input sensitivity S = (I + L)^-1 with L = -T_dc (I + T_dc)^-1.
  for (Eigen::MatrixXcd& s : sensitivity) s += Eigen::MatrixXcd::Identity(s.rows(), s.cols());
  return sensitivity;
}

LinearLoop WithChannelGains(const LinearLoop& loop, const Eigen::Vector4d& gains) {
  LinearLoop scaled = loop;
  for (int c = 0; c < kRotorInputDimension; ++c) {
    scaled.plant.input.col(c) *= gains[c];
    if (scaled.input_early.cols() > c) scaled.input_early.col(c) *= gains[c];
    if (scaled.input_late.cols() > c) scaled.input_late.col(c) *= gains[c];
  }
  return scaled;
}

ResponseAgreement CompareOverCrossoverDecade(const FrequencyResponse& measured,
                                             std::span<const std::complex<double>> model, double crossover_hz,
                                             double min_coherence) {
  ResponseAgreement agreement;
  const double low = crossover_hz / std::sqrt(10.0), high = crossover_hz * std::sqrt(10.0);
  for (std::size_t i = 0; i < measured.size() && i < model.size(); ++i) {
    const double f = measured.frequency_hz[i];
    if (measured.coherence[i] < min_coherence || f < low || f > high) continue;
    const std::complex<double> ratio = model[i] / measured.response[i];
    agreement.max_db = std::max(agreement.max_db, std::abs(20.0 * std::log10(std::abs(ratio))));
    agreement.max_deg = std::max(agreement.max_deg, std::abs(std::arg(ratio)) * 180.0 / kPi);
    ++agreement.points;
  }
  return agreement;
}

std::vector<ClosedLoopPole> ClosedLoopPoles(const LinearLoop& loop) {
  const Eigen::VectorXcd eigenvalues = Eigen::EigenSolver<Eigen::MatrixXd>(loop.ScheduleTransition()).eigenvalues();
  const double schedule_s = loop.period_s * loop.schedule_length;
  std::vector<ClosedLoopPole> poles;
  for (const std::complex<double>& z : eigenvalues) {
    ClosedLoopPole pole;
    pole.z = z;
    if (std::abs(z) == 0.0) {
      pole.s = {-std::numeric_limits<double>::infinity(), 0.0};
    } else {
      pole.s = std::log(z) / schedule_s;
      pole.frequency_hz = std::abs(pole.s) / (2.0 * kPi);
      pole.damping = std::abs(pole.s) > 0.0 ? -pole.s.real() / std::abs(pole.s) : 1.0;
    }
    poles.push_back(pole);
  }
  std::sort(poles.begin(), poles.end(),
            [](const ClosedLoopPole& x, const ClosedLoopPole& y) { return std::abs(x.z) > std::abs(y.z); });
  return poles;
}

}  // namespace helitrack::analysis
