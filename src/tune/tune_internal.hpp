#pragma once
// What the tuning's translation units share (not installed): the one format of a setting's value.
#include <cmath>
#include <string>

#include "helitrack/io/range_option.hpp"

namespace helitrack::tune::detail {

/// Integers as integers; other numbers in the shortest form that reads back to the same double.
inline std::string FormatValue(double v, bool integer) {
  return integer ? std::to_string(static_cast<long long>(std::llround(v))) : io::FormatExactNumber(v);
}

}  // namespace helitrack::tune::detail
