#include <cstdio>
#include <exception>
#include <stdexcept>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/config_reader.hpp"

namespace helitrack::app {

int RunCli(int argc, char** argv) {
  CLI::App app{"helitrack: MPC + backstepping trajectory tracking for small unmanned helicopters"};
  app.set_version_flag("--version", std::string("helitrack ") + HELITRACK_VERSION);
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, Action>> commands;
  const auto add = [&](Action (*factory)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    Action action = factory(app);
    commands.emplace_back(app.get_subcommands({})[before], std::move(action));
  };
  add(&AddTrimCommand);
  add(&AddRunCommand);
  add(&AddCompareCommand);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "helitrack: error: %s (see helitrack --help)\n", e.what());
    return kExitBadInput;
  }
  try {
    for (auto& [command, action] : commands) {
      if (command->parsed()) return action();
    }
  } catch (const io::ConfigError& e) {
    std::fprintf(stderr, "helitrack: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {  // settings a constructor rejected: still bad input
    std::fprintf(stderr, "helitrack: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helitrack: error: %s\n", e.what());
    return kExitRunFailed;
  }
  return kExitBadInput;
}

}  // namespace helitrack::app
