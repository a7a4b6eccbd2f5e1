#pragma once
// A value a user gave, as a message echoes it: on one line and of bounded length, whatever was given (a 309-digit
// number, a 1 MB CSV field, a multi-line --set value). The message stays one line that a terminal shows whole.
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

namespace helitrack::io {

/// The most characters of a value a message echoes.
inline constexpr std::size_t kMessageValueChars = 60;

/// `value` with line breaks, tabs and other control characters escaped ("\n", "\t", "\x1b"), cut after
/// `max_chars` characters (at a UTF-8 character's start) with "..." and the full length appended.
inline std::string CutValue(std::string_view value, std::size_t max_chars = kMessageValueChars) {
  std::string out;
  std::size_t shown = 0, i = 0;
  for (; i < value.size(); ++i) {
    const auto c = static_cast<unsigned char>(value[i]);
    const bool continuation = (c & 0xC0) == 0x80;
    if (!continuation && shown == max_chars) break;
    if (!continuation) ++shown;
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (c < 0x20 || c == 0x7F) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (i < value.size()) {
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a literal + std::string temporary at -O3.
    out += "... (";
    out += std::to_string(value.size());
    out += " bytes)";
  }
  return out;
}

}  // namespace helitrack::io
