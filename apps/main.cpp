#include <string_view>

#include "commands.hpp"

int main(int argc, char** argv) {
  // `tune` ends cleanly on Ctrl-C or SIGTERM at any moment: its handlers go in before the options are even parsed.
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg.empty() || arg.front() == '-') continue;
    if (arg == "tune") helitrack::app::CatchStopSignals();
    break;  // the first word that is not an option is the command
  }
  return helitrack::app::RunCli(argc, argv);
}
