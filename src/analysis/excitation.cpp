#include "helitrack/analysis/excitation.hpp"

#include <cmath>

#include "helitrack/math/validation.hpp"

namespace helitrack::analysis {

std::optional<std::string> ValidateLogChirp(const LogChirpSettings& s) {
  const ScalarRule rules[] = {
      {"magnitude", s.magnitude, false},          {"start_frequency_hz", s.start_frequency_hz, true},
      {"stop_frequency_hz", s.stop_frequency_hz, true}, {"hold_s", s.hold_s, false},
      {"sweep_s", s.sweep_s, true},               {"fade_in_s", s.fade_in_s, false},
      {"fade_out_s", s.fade_out_s, false},        {"hold_period_s", s.hold_period_s, false},
  };
  if (auto error = CheckScalars(rules)) return error;
  if (!std::isfinite(s.start_time_s)) return FieldError("start_time_s", "finite", s.start_time_s);
  if (!(s.stop_frequency_hz > s.start_frequency_hz))
    return FieldError("stop_frequency_hz", "above start_frequency_hz (" + FormatNumber(s.start_frequency_hz) + ")",
                      s.stop_frequency_hz);
  if (s.fade_in_s + s.fade_out_s > s.hold_s + s.sweep_s)
    return FieldError("fade_in_s", "with fade_out_s at most hold_s + sweep_s", s.fade_in_s);
  return std::nullopt;
}

LogChirp::LogChirp(const LogChirpSettings& settings) : s_(settings) {}

double LogChirp::FrequencyHz(double time_s) const noexcept {
  const double t = time_s - s_.start_time_s;
  if (t < 0.0 || t > DurationS()) return 0.0;
  if (t <= s_.hold_s) return s_.start_frequency_hz;
  const double rate = std::log(s_.stop_frequency_hz / s_.start_frequency_hz) / s_.sweep_s;
  return s_.start_frequency_hz * std::exp(rate * (t - s_.hold_s));
}

double LogChirp::Unheld(double time_s) const noexcept {
  const double t = time_s - s_.start_time_s;
  const double total = DurationS();
  if (t < 0.0 || t > total) return 0.0;
  const double pi = 3.14159265358979323846;
  double window = 1.0;
  if (s_.fade_in_s > 0.0 && t < s_.fade_in_s) window = 0.5 - 0.5 * std::cos(pi * t / s_.fade_in_s);
  if (s_.fade_out_s > 0.0 && t > total - s_.fade_out_s) window = 0.5 - 0.5 * std::cos(pi * (total - t) / s_.fade_out_s);
  const double w0 = 2.0 * pi * s_.start_frequency_hz;
  double phase = w0 * t;  // the hold: constant frequency
  if (t > s_.hold_s) {
    // phi(tau) = w0 (exp(b tau) - 1) / b, b = ln(f1/f0) / T: the integral of w0 exp(b tau), continuous with the hold.
    const double b = std::log(s_.stop_frequency_hz / s_.start_frequency_hz) / s_.sweep_s;
    phase = w0 * s_.hold_s + w0 * std::expm1(b * (t - s_.hold_s)) / b;
  }
  return window * s_.magnitude * std::sin(phase);
}

double LogChirp::operator()(double time_s) const noexcept {
  if (s_.hold_period_s > 0.0) {
    // The value at the start of the period containing t (a 1e-9 guard: t on a period boundary is its own sample).
    const double k = std::floor(time_s / s_.hold_period_s + 1e-9);
    return Unheld(k * s_.hold_period_s);
  }
  return Unheld(time_s);
}

}  // namespace helitrack::analysis
