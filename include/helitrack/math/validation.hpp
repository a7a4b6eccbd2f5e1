#pragma once
// One-line messages for rejected settings, shared by every Validate* function: "<field> must be <rule>, got <v>".
#include <cmath>
#include <optional>
#include <span>
#include <sstream>
#include <string>

namespace helitrack {

/// "<field> must be <requirement>, got <value>": the one style of every message about a rejected setting. The core
/// names a field relative to its own struct ("alpha", "height.cost_horizon"); io prefixes the file's path.
inline std::string FieldError(const std::string& field, const std::string& requirement, const std::string& value) {
  return field + " must be " + requirement + ", got " + value;
}

/// A number as messages print it: 6 significant digits, enough to recognise the value that was written.
inline std::string FormatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// The same with a number.
inline std::string FieldError(const std::string& field, const std::string& requirement, double value) {
  return FieldError(field, requirement, FormatNumber(value));
}

/// The same with a whole number (horizons, iteration counts).
inline std::string FieldError(const std::string& field, const std::string& requirement, int value) {
  return FieldError(field, requirement, std::to_string(value));
}

/// The name of element i of a vector field, as the file writes it: "k_eta[1]".
inline std::string ElementName(const std::string& field, int i) { return field + "[" + std::to_string(i) + "]"; }

/// A scalar setting and its sign rule: finite always; then positive, or non-negative.
struct ScalarRule {
  const char* name;
  double value;
  bool strictly_positive;
};

/// The message of a scalar that breaks its rule, or nothing.
inline std::optional<std::string> CheckScalar(const std::string& name, double value, bool strictly_positive) {
  if (!std::isfinite(value)) return FieldError(name, "finite", value);
  if (strictly_positive && !(value > 0.0)) return FieldError(name, "positive", value);
  if (!strictly_positive && value < 0.0) return FieldError(name, "non-negative", value);
  return std::nullopt;
}

/// The message of the first scalar that breaks its rule, or nothing.
inline std::optional<std::string> CheckScalars(std::span<const ScalarRule> rules) {
  for (const ScalarRule& s : rules)
    if (auto error = CheckScalar(s.name, s.value, s.strictly_positive)) return error;
  return std::nullopt;
}

/// A scalar field of a settings struct: its name as the file writes it relative to the struct, the member, and its
/// sign rule (as ScalarRule). One list per struct serves both its validator (CheckScalarFields) and the file's
/// reader (io::ConfigReader::ReadFields), so that a key is spelled once.
template <class Settings>
struct ScalarField {
  const char* name;
  double Settings::*member;
  bool strictly_positive;
};

/// The message of the first field of `s` that breaks its rule, its name after `prefix` ("sensors.imu."), or nothing.
template <class Settings>
std::optional<std::string> CheckScalarFields(const Settings& s, std::span<const ScalarField<Settings>> fields,
                                             const std::string& prefix = "") {
  for (const ScalarField<Settings>& f : fields)
    if (auto error = CheckScalar(prefix + f.name, s.*f.member, f.strictly_positive)) return error;
  return std::nullopt;
}

/// How many times `short_period` fits into `long_period` when that is a whole number >= 1 (to 1e-9 relative),
/// else 0: multi-rate loops need integer ratios of their periods.
inline long IntegerPeriodRatio(double long_period, double short_period) {
  if (!(short_period > 0.0) || !(long_period > 0.0)) return 0;
  const double ratio = long_period / short_period;
  const double rounded = std::round(ratio);
  return rounded >= 1.0 && std::abs(ratio - rounded) <= 1e-9 * rounded ? static_cast<long>(rounded) : 0;
}

}  // namespace helitrack
