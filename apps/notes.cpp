#include "notes.hpp"

#include <fmt/core.h>

#include <set>

namespace helitrack::app {

void PrintNotes(const std::vector<std::string>& notes) {
  std::set<std::string> printed;
  for (const std::string& note : notes)
    if (printed.insert(note).second) fmt::print(stderr, "helitrack: note: {}\n", note);
}

}  // namespace helitrack::app
