#pragma once
// The closed loop linearised about an operating point: the plant's exact Jacobians (model/plant_jacobian.hpp)
// discretised with the zero-order hold of the controller period, and the controller linearised about its own state
// at each sample of its multirate schedule. The result is a discrete periodic system, exact for the sample-and-hold
// and the MPC's slower rate (no continuous approximation of either): its broken-loop responses are what a sweep at
// the same break point measures (analysis/loop_break.hpp), its poles the closed loop's.
#include <complex>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/model/plant_state.hpp"
#include "helitrack/model/rotor_inputs.hpp"

namespace helitrack::analysis {

/// The zero-order hold of x' = A x + B u over a period T: x[k+1] = transition x[k] + input u[k], transition =
/// exp(A T), input = int_0^T exp(A s) ds B (one matrix exponential of the augmented system).
struct DiscreteSystem {
  Eigen::MatrixXd transition;
  Eigen::MatrixXd input;
};
DiscreteSystem ZeroOrderHold(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double period_s);

/// The controller linearised at one sample of its schedule: with xi its continuous state
/// (TrackingController::ReadContinuousState) and y the measured plant state (position, ground velocity, Euler
/// angles, body rates: the first 12 plant states), xi+ = state xi + measurement y and c = output_state xi +
/// output_measurement y, c the rotor command (T_M, T_T, a, b).
struct ControllerLinearisation {
  Eigen::MatrixXd state, measurement, output_state, output_measurement;
};

struct LinearLoop {
  double period_s = 0.0;         ///< T: the controller's sample period (the hold)
  int schedule_length = 1;       ///< N: samples of the controller's multirate schedule (1: single-rate)
  std::vector<int> plant_states; ///< the plant states the options use, as indices into PlantStateAsVector
  DiscreteSystem plant;          ///< on those states, inputs (T_M, T_T, a, b) as the servos receive them
  /// The transport delay of each channel (T_M, T_T, a, b; plant.actuator_delay_s + actuator_channel_delay_s) as
  /// whole controller periods D and a remainder r: over a period the channel's hold is the command D + 1 periods old
  /// for its first r, and D periods old for the rest, input_early and input_late (plant.input when there is no
  /// delay). The old commands are states of the loop, a register per delayed channel.
  Eigen::Array4i delay_periods = Eigen::Array4i::Zero();
  Eigen::Array4d delay_remainder_s = Eigen::Array4d::Zero();
  Eigen::MatrixXd input_early, input_late;
  std::vector<ControllerLinearisation> controller;  ///< one per sample of the schedule, from phase 0
  PlantState operating_state;    ///< the plant at the operating point
  RotorInputs operating_inputs;  ///< the command there
  /// A limit was applied in the controller at the operating point: the linearisation then describes the branch
  /// the point is on, not the loop with the limit inactive.
  bool saturated_at_point = false;

  /// Dimension of the loop's state: plant states, the controller's, the delayed commands.
  [[nodiscard]] int Dimension() const;
  /// The loop's transition over sample k of the schedule (from phase k to k + 1), on (plant states, xi, delayed
  /// commands), with the commands entering the delay line undisturbed.
  [[nodiscard]] Eigen::MatrixXd Transition(int phase) const;
  /// The commands (T_M, T_T, a, b) the controller sends at sample k, as rows on the loop's state.
  [[nodiscard]] Eigen::MatrixXd CommandRows(int phase) const;
  /// Where a disturbance added to channel c's command (before the delay line) enters the loop's state.
  [[nodiscard]] Eigen::VectorXd Injection(int channel) const;
  /// The transition over one whole schedule (the monodromy matrix): its eigenvalues are the closed-loop poles.
  [[nodiscard]] Eigen::MatrixXd ScheduleTransition() const;

 private:
  [[nodiscard]] int RegisterLength(int channel) const;
  [[nodiscard]] int RegisterOffset(int channel) const;
};

struct LinearisationSettings {
  double settle_s = 5.0;             ///< flown before the point is taken (the loop at rest at hover)
  double relative_step = 1e-6;       ///< central differences on the controller: step relative to max(1, |value|)
};

/// Flies `scenario` (an operating-point scenario, e.g. HoverOperatingPoint's) for settle_s and linearises the loop
/// there, with the scenario's transport delays and actuator effectiveness. Throws std::invalid_argument when the loop
/// cannot be linearised as it is set: sensing on (the model is of perfect feedback), a flight that fails while it
/// settles.
LinearLoop LineariseLoop(const io::Scenario& scenario, const LinearisationSettings& settings = {});

/// The broken-loop response at actuator channel `channel` (0-3: T_M, T_T, a, b) with the other channels closed, at
/// each frequency: L = -T_dc / T_du, d a sinusoid added to the channel's command, c the command and u = c + d,
/// each the component at d's own frequency of the periodic system's steady state (what Welch's cross-spectra of a
/// sweep estimate: analysis/loop_break.hpp). For a single-rate loop this is the usual L(e^{j w T}).
std::vector<std::complex<double>> BrokenLoopResponse(const LinearLoop& loop, int channel,
                                                     std::span<const double> frequency_hz);

/// The input sensitivity S = (I + L)^-1 of the loop broken at the actuator vector (all four channels T_M, T_T, a, b
/// at once), at each frequency: u = S d for sinusoids d added to the four commands, S = I + T_dc, each entry the
/// component at d's own frequency of the periodic steady state. Its multiloop disk margin
/// (analysis/margins.hpp, MultiloopDiskMarginOf) bounds simultaneous gain and phase variations of every channel.
std::vector<Eigen::MatrixXcd> ActuatorVectorSensitivity(const LinearLoop& loop, std::span<const double> frequency_hz);

/// The loop with each channel's command multiplied by gains[c] where it enters the plant (u = diag(gains) c: the
/// effectiveness of plant.actuator_effectiveness as a perturbation of this linearisation, the operating point kept).
LinearLoop WithChannelGains(const LinearLoop& loop, const Eigen::Vector4d& gains);

/// How far a linear model's response is from a measured one: the largest magnitude and phase differences at the
/// measured frequencies with coherence of at least `min_coherence` within the decade about `crossover_hz` (from
/// f_c / sqrt(10) to f_c sqrt(10)); `points` is how many such frequencies there were.
struct ResponseAgreement {
  double max_db = 0.0;
  double max_deg = 0.0;
  int points = 0;
};
ResponseAgreement CompareOverCrossoverDecade(const FrequencyResponse& measured,
                                             std::span<const std::complex<double>> model, double crossover_hz,
                                             double min_coherence = 0.9);

/// A closed-loop pole: z an eigenvalue of the schedule's transition, s = ln(z) / (N T) its continuous equivalent.
struct ClosedLoopPole {
  std::complex<double> z;
  std::complex<double> s;        ///< -inf real part when z = 0 (a pure delay of the schedule)
  double frequency_hz = 0.0;     ///< |s| / (2 pi)
  double damping = 1.0;          ///< -Re(s) / |s| (1 for a real or deadbeat pole)
};
std::vector<ClosedLoopPole> ClosedLoopPoles(const LinearLoop& loop);

}  // namespace helitrack::analysis
