#pragma once
// Notes on how the files and options of a command combined (io::Scenario::notes), printed once each to stderr.
#include <string>
#include <vector>

namespace helitrack::app {

/// Prints each note once, in order, as "helitrack: note: ...".
void PrintNotes(const std::vector<std::string>& notes);

}  // namespace helitrack::app
