#pragma once
// A value a user gave, as a message echoes it: on one line and of bounded length, whatever was given (a 309-digit
// number, a 1 MB CSV field, a multi-line --set value). The message stays one line that a terminal shows whole.
#include <cstddef>
#include <string>
#include <string_view>

namespace helitrack::io {

/// The most characters of a value a message echoes.
inline constexpr std::size_t kMessageValueChars = 60;

/// `value` with line breaks, tabs and other control characters escaped ("\n", "\t", "\x1b"), cut after
/// `max_chars` characters (at a UTF-8 character's start) with "..." and the full length appended.
std::string CutValue(std::string_view value, std::size_t max_chars = kMessageValueChars);

}  // namespace helitrack::io
