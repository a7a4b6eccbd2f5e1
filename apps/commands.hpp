#pragma once
// The helitrack command-line program: option parsing and file handling only; the work is in the libraries.
#include <CLI/CLI.hpp>
#include <functional>

namespace helitrack::app {

/// Exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;  ///< the run went wrong (diverged, non-finite state)
inline constexpr int kExitBadInput = 2;   ///< bad command line, configuration or file

/// A subcommand registers its options and returns the action to run once parsing succeeded.
using Action = std::function<int()>;

Action AddTrimCommand(CLI::App& app);
Action AddRunCommand(CLI::App& app);
Action AddCompareCommand(CLI::App& app);

int RunCli(int argc, char** argv);

}  // namespace helitrack::app
