#pragma once
// Excitation signals injected through the closed loop's injection points (sim/closed_loop.hpp): for frequency
// sweeps of the margins (analysis/loop_break.hpp) and for the identification flights of a scenario's `excitation:`
// section (docs/identification.md).
//
// - The logarithmic chirp has ArduPilot's SYSID shape (its Chirp class, libraries/AP_Math/chirp): a hold at the
//   start frequency, then a sweep whose frequency grows exponentially from start to stop, with a raised-cosine
//   fade-in at the beginning and fade-out at the end so the vehicle is not kicked.
// - The multisine is a sum of sines at harmonics of one period with Schroeder's phases (M. R. Schroeder, "Synthesis
//   of low-peak-factor signals and binary sequences with low autocorrelation", IEEE Trans. Inf. Theory 16, 1970),
//   which keep its peak low for a flat spectrum. The harmonics can be dealt out over several axes (every
//   axis_count-th harmonic to one axis), so that the axes of one flight are excited at disjoint frequencies and
//   identified together.
// - The doublet and the 3-2-1-1 are the classic pulse trains of flight testing (Tischler and Remple, "Aircraft and
//   Rotorcraft System Identification", ch. 5): +A, -A of one pulse width; +A for 3, -A for 2, +A for 1, -A for 1.
// A sample-and-hold at a period (hold_period_s > 0) makes each what a flight computer injects at its loop rate.
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace helitrack {

struct LogChirpSettings {
  double magnitude = 0.01;          ///< amplitude [the injection point's unit]
  double start_frequency_hz = 0.1;  ///< f0
  double stop_frequency_hz = 10.0;  ///< f1 > f0
  double hold_s = 0.0;              ///< time at f0 before the sweep (whole cycles are advisable)
  double sweep_s = 60.0;            ///< time from f0 to f1
  double fade_in_s = 1.0;           ///< raised-cosine ramp of the amplitude from 0 at the start
  double fade_out_s = 1.0;          ///< and back to 0 at the end
  double start_time_s = 0.0;        ///< the flight time at which the chirp begins (0 before it)
  double hold_period_s = 0.0;       ///< > 0: the value is held over each period (a loop-rate injection)
};

/// One-line message naming the first invalid field, or nothing.
std::optional<std::string> ValidateLogChirp(const LogChirpSettings& settings);

/// The chirp's value at a flight time; zero before start_time_s and after the sweep. The frequency at sweep time
/// tau is f0 exp(tau ln(f1 / f0) / sweep_s); the phase is its integral, so the signal is smooth.
class LogChirp {
 public:
  explicit LogChirp(const LogChirpSettings& settings);  ///< settings must be valid
  [[nodiscard]] double operator()(double time_s) const noexcept;
  /// The instantaneous frequency at a flight time [Hz] (f0 during the hold; 0 outside the chirp).
  [[nodiscard]] double FrequencyHz(double time_s) const noexcept;
  /// Total length: hold + sweep [s].
  [[nodiscard]] double DurationS() const { return s_.hold_s + s_.sweep_s; }
  [[nodiscard]] const LogChirpSettings& settings() const { return s_; }

 private:
  double Unheld(double time_s) const noexcept;
  LogChirpSettings s_;
};

struct MultisineSettings {
  double magnitude = 0.01;          ///< the peak of the sum [the injection point's unit]
  double low_frequency_hz = 0.2;    ///< lowest harmonic at or above this
  double high_frequency_hz = 5.0;   ///< highest harmonic at or below this
  double period_s = 20.0;           ///< the fundamental period: harmonics k / period_s
  int axis_index = 0;               ///< this axis takes the harmonics k with k mod axis_count = axis_index
  int axis_count = 1;               ///< how many axes share the harmonics (disjoint frequencies)
  double duration_s = 60.0;         ///< whole periods give each harmonic whole cycles
  double fade_in_s = 1.0;           ///< raised-cosine ramps, as the chirp's
  double fade_out_s = 1.0;
  double start_time_s = 0.0;
  double hold_period_s = 0.0;
};

std::optional<std::string> ValidateMultisine(const MultisineSettings& settings);

/// sum_k A cos(2 pi f_k t + phi_k) with Schroeder's phases phi_k = -pi k (k - 1) / K over the K harmonics of this
/// axis, A chosen so that the peak over one period is `magnitude`.
class Multisine {
 public:
  explicit Multisine(const MultisineSettings& settings);  ///< settings must be valid
  [[nodiscard]] double operator()(double time_s) const noexcept;
  [[nodiscard]] const std::vector<double>& frequencies_hz() const { return frequencies_hz_; }
  [[nodiscard]] double component_amplitude() const { return amplitude_; }
  [[nodiscard]] double DurationS() const { return s_.duration_s; }

 private:
  double Sum(double t) const noexcept;
  double Unheld(double time_s) const noexcept;
  MultisineSettings s_;
  std::vector<double> frequencies_hz_, phases_rad_;
  double amplitude_ = 0.0;
};

enum class PulseTrainType { kDoublet, kThreeTwoOneOne };

struct PulseTrainSettings {
  PulseTrainType type = PulseTrainType::kDoublet;
  double magnitude = 0.01;     ///< A [the injection point's unit]
  double pulse_s = 0.5;        ///< the unit pulse width
  double start_time_s = 0.0;
  double hold_period_s = 0.0;
};

std::optional<std::string> ValidatePulseTrain(const PulseTrainSettings& settings);

/// The doublet (+A, -A) or the 3-2-1-1 (+A x3, -A x2, +A, -A) of unit width pulse_s from start_time_s; 0 outside.
class PulseTrain {
 public:
  explicit PulseTrain(const PulseTrainSettings& settings);
  [[nodiscard]] double operator()(double time_s) const noexcept;
  [[nodiscard]] double DurationS() const;

 private:
  PulseTrainSettings s_;
};

/// One excitation signal of any kind.
using ExcitationSettings = std::variant<LogChirpSettings, MultisineSettings, PulseTrainSettings>;

std::optional<std::string> ValidateExcitation(const ExcitationSettings& settings);
/// The flight time at which the signal has ended [s].
double ExcitationEndS(const ExcitationSettings& settings);
/// Sets the sample-and-hold period of any kind.
void SetExcitationHoldPeriod(ExcitationSettings* settings, double hold_period_s);
/// The signal as a function of flight time (an InjectionSignal of the closed loop); settings must be valid.
std::function<double(double)> ExcitationSignal(const ExcitationSettings& settings);

}  // namespace helitrack
