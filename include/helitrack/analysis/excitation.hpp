#pragma once
// Excitation signals for frequency sweeps through the closed loop's injection points (sim/closed_loop.hpp).
//
// The logarithmic chirp has ArduPilot's SYSID shape (its Chirp class, libraries/AP_Math/chirp): a hold at the start
// frequency, then a sweep whose frequency grows exponentially from start to stop, with a raised-cosine fade-in at
// the beginning and fade-out at the end so the vehicle is not kicked. A sample-and-hold at the controller period
// makes it what a flight computer injects at its loop rate.
#include <optional>
#include <string>

namespace helitrack::analysis {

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

}  // namespace helitrack::analysis
