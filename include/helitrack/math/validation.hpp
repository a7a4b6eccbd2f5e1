#pragma once
// One-line messages for rejected settings, shared by every Validate* function: "<field> must be <rule>, got <v>".
#include <cmath>
#include <optional>
#include <span>
#include <sstream>
#include <string>

namespace helitrack {

inline std::string FieldError(const std::string& field, const std::string& requirement, double value) {
  std::ostringstream out;
  out << field << " must be " << requirement << ", got " << value;
  return out.str();
}

/// A scalar setting and its sign rule: finite always; then positive, or non-negative.
struct ScalarRule {
  const char* name;
  double value;
  bool strictly_positive;
};

/// The message of the first scalar that breaks its rule, or nothing.
inline std::optional<std::string> CheckScalars(std::span<const ScalarRule> rules) {
  for (const ScalarRule& s : rules) {
    if (!std::isfinite(s.value)) return FieldError(s.name, "finite", s.value);
    if (s.strictly_positive && !(s.value > 0.0)) return FieldError(s.name, "positive", s.value);
    if (!s.strictly_positive && s.value < 0.0) return FieldError(s.name, "non-negative", s.value);
  }
  return std::nullopt;
}

}  // namespace helitrack
