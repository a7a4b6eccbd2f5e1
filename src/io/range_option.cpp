#include "helitrack/io/range_option.hpp"

#include <fmt/format.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/message_value.hpp"

namespace helitrack::io {

std::optional<double> FiniteNumberIn(const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

double ParseFiniteNumber(const std::string& text, const std::string& what) {
  const std::optional<double> v = FiniteNumberIn(text);
  if (!v) throw ConfigError(what + ": '" + CutValue(text) + "' is not a finite number");
  return *v;
}

std::string FormatExactNumber(double value) { return fmt::format("{}", value); }

RangeOption ParseRangeOption(const std::string& text, const RangeOptionRules& rules) {
  const std::string form = rules.log_allowed ? "KEY=LOW:HIGH[:log]" : "KEY=LOW:HIGH";
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(fmt::format("{} '{}': expected {}, e.g. {}", rules.option, CutValue(text), form, rules.example));
  RangeOption r;
  r.key = text.substr(0, eq);
  const std::string display = std::string(rules.option) + " " + CutValue(r.key);
  std::vector<std::string> parts;
  std::stringstream range(text.substr(eq + 1));
  std::string part;
  while (std::getline(range, part, ':')) parts.push_back(part);
  const bool shape = parts.size() == 2 || (rules.log_allowed && parts.size() == 3 && parts[2] == "log");
  if (!shape)
    throw ConfigError(fmt::format("{}: expected {} after '=', got '{}'", display,
                                  rules.log_allowed ? "LOW:HIGH or LOW:HIGH:log" : "LOW:HIGH",
                                  CutValue(text.substr(eq + 1))));
  r.low = ParseFiniteNumber(parts[0], display);
  r.high = ParseFiniteNumber(parts[1], display);
  r.log = parts.size() == 3;
  if (rules.empty_allowed && !(r.low <= r.high))
    throw ConfigError(fmt::format("{}: LOW {} must not exceed HIGH {}", display, r.low, r.high));
  if (!rules.empty_allowed && !(r.low < r.high))
    throw ConfigError(fmt::format("{}: LOW {} must be below HIGH {}", display, r.low, r.high));
  if (r.log && !(r.low > 0.0)) throw ConfigError(fmt::format("{}: a log scale needs LOW > 0, got {}", display, r.low));
  return r;
}

}  // namespace helitrack::io
