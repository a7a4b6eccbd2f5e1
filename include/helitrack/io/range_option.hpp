#pragma once
// `KEY=LOW:HIGH[:log]`, the range options of the studies (`robustness --scale`, `tune --scale`, `tune --search`),
// parsed in one place, and the one number format of the values the studies write back as `--set` assignments.
#include <optional>
#include <string>

namespace helitrack::io {

struct RangeOption {
  std::string key;  ///< everything before '=' (a dotted path, maybe with element indices)
  double low = 0.0, high = 0.0;
  bool log = false;  ///< `:log` was given
};

struct RangeOptionRules {
  const char* option = "--scale";  ///< the option's name in messages
  const char* example = "vehicle.mass_kg=0.9:1.1";
  bool log_allowed = false;   ///< `:log` may follow (then LOW > 0)
  bool empty_allowed = true;  ///< LOW == HIGH is a range (a fixed factor); else LOW < HIGH
};

/// Parses `text`. Throws ConfigError naming the option and the part that is wrong (one line).
RangeOption ParseRangeOption(const std::string& text, const RangeOptionRules& rules);

/// A whole, finite number (the whole of `text`), or ConfigError "`what`: 'text' is not a finite number".
double ParseFiniteNumber(const std::string& text, const std::string& what);
/// The same without throwing: the number when all of `text` is one finite number, else nothing.
std::optional<double> FiniteNumberIn(const std::string& text);

/// The shortest text that reads back to the same double (what the studies write into `--set` assignments).
std::string FormatExactNumber(double value);

}  // namespace helitrack::io
