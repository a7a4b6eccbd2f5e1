#include "helitrack/sim/excitation.hpp"

#include <algorithm>
#include <cmath>

#include "helitrack/math/validation.hpp"

namespace helitrack {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The raised-cosine fade of a signal of length `total` at time t into it: 0 at both ends, 1 between the fades.
double FadeWindow(double t, double total, double fade_in_s, double fade_out_s) {
  if (fade_in_s > 0.0 && t < fade_in_s) return 0.5 - 0.5 * std::cos(kPi * t / fade_in_s);
  if (fade_out_s > 0.0 && t > total - fade_out_s) return 0.5 - 0.5 * std::cos(kPi * (total - t) / fade_out_s);
  return 1.0;
}

/// The start of the hold period containing t (a 1e-9 guard: t on a period boundary is its own sample), or t.
double HeldTime(double time_s, double hold_period_s) {
  if (hold_period_s <= 0.0) return time_s;
  return std::floor(time_s / hold_period_s + 1e-9) * hold_period_s;
}

std::optional<std::string> CheckStartAndFades(double start_time_s, double fade_in_s, double fade_out_s,
                                              double total_s, const char* total_name) {
  if (!std::isfinite(start_time_s)) return FieldError("start_time_s", "finite", start_time_s);
  if (fade_in_s + fade_out_s > total_s)
    return FieldError("fade_in_s", std::string("with fade_out_s at most ") + total_name, fade_in_s);
  return std::nullopt;
}

}  // namespace

std::optional<std::string> ValidateLogChirp(const LogChirpSettings& s) {
  const ScalarRule rules[] = {
      {"magnitude", s.magnitude, false},          {"start_frequency_hz", s.start_frequency_hz, true},
      {"stop_frequency_hz", s.stop_frequency_hz, true}, {"hold_s", s.hold_s, false},
      {"sweep_s", s.sweep_s, true},               {"fade_in_s", s.fade_in_s, false},
      {"fade_out_s", s.fade_out_s, false},        {"hold_period_s", s.hold_period_s, false},
  };
  if (auto error = CheckScalars(rules)) return error;
  if (!(s.stop_frequency_hz > s.start_frequency_hz))
    return FieldError("stop_frequency_hz", "above start_frequency_hz (" + FormatNumber(s.start_frequency_hz) + ")",
                      s.stop_frequency_hz);
  return CheckStartAndFades(s.start_time_s, s.fade_in_s, s.fade_out_s, s.hold_s + s.sweep_s, "hold_s + sweep_s");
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
  const double w0 = 2.0 * kPi * s_.start_frequency_hz;
  double phase = w0 * t;  // the hold: constant frequency
  if (t > s_.hold_s) {
    // phi(tau) = w0 (exp(b tau) - 1) / b, b = ln(f1/f0) / T: the integral of w0 exp(b tau), continuous with the hold.
    const double b = std::log(s_.stop_frequency_hz / s_.start_frequency_hz) / s_.sweep_s;
    phase = w0 * s_.hold_s + w0 * std::expm1(b * (t - s_.hold_s)) / b;
  }
  return FadeWindow(t, total, s_.fade_in_s, s_.fade_out_s) * s_.magnitude * std::sin(phase);
}

double LogChirp::operator()(double time_s) const noexcept { return Unheld(HeldTime(time_s, s_.hold_period_s)); }

std::optional<std::string> ValidateMultisine(const MultisineSettings& s) {
  const ScalarRule rules[] = {
      {"magnitude", s.magnitude, false},         {"low_frequency_hz", s.low_frequency_hz, true},
      {"high_frequency_hz", s.high_frequency_hz, true}, {"period_s", s.period_s, true},
      {"duration_s", s.duration_s, true},        {"fade_in_s", s.fade_in_s, false},
      {"fade_out_s", s.fade_out_s, false},       {"hold_period_s", s.hold_period_s, false},
  };
  if (auto error = CheckScalars(rules)) return error;
  if (s.axis_count < 1) return FieldError("axis_count", "at least 1", s.axis_count);
  if (s.axis_index < 0 || s.axis_index >= s.axis_count)
    return FieldError("axis_index", "from 0 to axis_count - 1 (" + std::to_string(s.axis_count - 1) + ")",
                      s.axis_index);
  if (!(s.high_frequency_hz > s.low_frequency_hz))
    return FieldError("high_frequency_hz", "above low_frequency_hz (" + FormatNumber(s.low_frequency_hz) + ")",
                      s.high_frequency_hz);
  // At most 10^5 harmonics: a period of days over a bandwidth of kHz is a typo, and each sample sums them all.
  const double harmonics = (s.high_frequency_hz - s.low_frequency_hz) * s.period_s / s.axis_count;
  if (harmonics > 1e5) return FieldError("period_s", "giving at most 100000 harmonics in the band", s.period_s);
  if (std::floor(s.high_frequency_hz * s.period_s) < std::ceil(s.low_frequency_hz * s.period_s))
    return FieldError("period_s", "long enough for a harmonic k / period_s in the band", s.period_s);
  return CheckStartAndFades(s.start_time_s, s.fade_in_s, s.fade_out_s, s.duration_s, "duration_s");
}

Multisine::Multisine(const MultisineSettings& settings) : s_(settings) {
  const long k_low = static_cast<long>(std::ceil(s_.low_frequency_hz * s_.period_s - 1e-9));
  const long k_high = static_cast<long>(std::floor(s_.high_frequency_hz * s_.period_s + 1e-9));
  for (long k = std::max(1L, k_low); k <= k_high; ++k)
    if (k % s_.axis_count == s_.axis_index) frequencies_hz_.push_back(static_cast<double>(k) / s_.period_s);
  const auto count = static_cast<double>(frequencies_hz_.size());
  for (std::size_t i = 0; i < frequencies_hz_.size(); ++i) {
    const auto k = static_cast<double>(i + 1);
    phases_rad_.push_back(-kPi * k * (k - 1.0) / count);  // Schroeder: a flat spectrum with a low peak factor
  }
  // The peak of the unit-amplitude sum over one period, on a grid of 16 points per cycle of the highest harmonic.
  double peak = 0.0;
  if (!frequencies_hz_.empty()) {
    const long points = std::max(4096L, static_cast<long>(16.0 * frequencies_hz_.back() * s_.period_s));
    amplitude_ = 1.0;
    for (long j = 0; j < points; ++j) peak = std::max(peak, std::abs(Sum(s_.period_s * j / points)));
  }
  amplitude_ = peak > 0.0 ? s_.magnitude / peak : 0.0;
}

double Multisine::Sum(double t) const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < frequencies_hz_.size(); ++i)
    sum += std::cos(2.0 * kPi * frequencies_hz_[i] * t + phases_rad_[i]);
  return amplitude_ * sum;
}

double Multisine::Unheld(double time_s) const noexcept {
  const double t = time_s - s_.start_time_s;
  if (t < 0.0 || t > s_.duration_s) return 0.0;
  return FadeWindow(t, s_.duration_s, s_.fade_in_s, s_.fade_out_s) * Sum(t);
}

double Multisine::operator()(double time_s) const noexcept { return Unheld(HeldTime(time_s, s_.hold_period_s)); }

std::optional<std::string> ValidatePulseTrain(const PulseTrainSettings& s) {
  const ScalarRule rules[] = {
      {"magnitude", s.magnitude, false}, {"pulse_s", s.pulse_s, true}, {"hold_period_s", s.hold_period_s, false}};
  if (auto error = CheckScalars(rules)) return error;
  if (!std::isfinite(s.start_time_s)) return FieldError("start_time_s", "finite", s.start_time_s);
  return std::nullopt;
}

PulseTrain::PulseTrain(const PulseTrainSettings& settings) : s_(settings) {}

double PulseTrain::DurationS() const { return (s_.type == PulseTrainType::kDoublet ? 2.0 : 7.0) * s_.pulse_s; }

double PulseTrain::operator()(double time_s) const noexcept {
  const double t = HeldTime(time_s, s_.hold_period_s) - s_.start_time_s;
  if (t < 0.0 || t >= DurationS()) return 0.0;
  const double units = t / s_.pulse_s;
  if (s_.type == PulseTrainType::kDoublet) return units < 1.0 ? s_.magnitude : -s_.magnitude;
  // 3-2-1-1: + over [0, 3), - over [3, 5), + over [5, 6), - over [6, 7).
  if (units < 3.0) return s_.magnitude;
  if (units < 5.0) return -s_.magnitude;
  return units < 6.0 ? s_.magnitude : -s_.magnitude;
}

std::optional<std::string> ValidateExcitation(const ExcitationSettings& settings) {
  return std::visit(
      [](const auto& s) -> std::optional<std::string> {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, LogChirpSettings>) return ValidateLogChirp(s);
        else if constexpr (std::is_same_v<S, MultisineSettings>) return ValidateMultisine(s);
        else return ValidatePulseTrain(s);
      },
      settings);
}

double ExcitationEndS(const ExcitationSettings& settings) {
  return std::visit(
      [](const auto& s) -> double {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, LogChirpSettings>) return s.start_time_s + s.hold_s + s.sweep_s;
        else if constexpr (std::is_same_v<S, MultisineSettings>) return s.start_time_s + s.duration_s;
        else return s.start_time_s + PulseTrain(s).DurationS();
      },
      settings);
}

std::function<double(double)> ExcitationSignal(const ExcitationSettings& settings) {
  return std::visit(
      [](const auto& s) -> std::function<double(double)> {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, LogChirpSettings>) return LogChirp(s);
        else if constexpr (std::is_same_v<S, MultisineSettings>) return Multisine(s);
        else return PulseTrain(s);
      },
      settings);
}

void SetExcitationHoldPeriod(ExcitationSettings* settings, double hold_period_s) {
  std::visit([hold_period_s](auto& s) { s.hold_period_s = hold_period_s; }, *settings);
}

}  // namespace helitrack
