#pragma once
// The progress line of long studies on stderr: flights done / total, rate, time left. Only when stderr is a
// terminal (a log file gets no carriage returns), and never with --quiet.
#include <functional>

#include "helitrack/study/runner.hpp"

namespace helitrack::app {

/// A progress callback for the runner, or an empty function when nothing is to be shown.
std::function<void(const study::Progress&)> MakeProgressLine(bool quiet);

/// Ends the progress line (a newline) if one was shown.
void EndProgressLine(bool quiet);

}  // namespace helitrack::app
