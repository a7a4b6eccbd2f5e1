#include "helitrack/io/message_value.hpp"

#include <cstdio>

namespace helitrack::io {

// Out of line: inlined into "'" + CutValue(x) + "'", GCC 12 at -O3 warns falsely (-Wrestrict) on the string
// concatenation it then sees through.
std::string CutValue(std::string_view value, std::size_t max_chars) {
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
