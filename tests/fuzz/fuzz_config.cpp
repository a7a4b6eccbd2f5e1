// libFuzzer target of the settings loaders (tests/fuzz/run_fuzz.sh, docs/testing.md): any bytes given as a
// scenario file, a vehicle file, a controller file, a --set assignment (or, once the trajectory library has landed,
// a path CSV file) either load or raise io::ConfigError; nothing else may escape (an uncaught exception aborts, and
// the sanitizers turn memory errors and undefined behaviour into crashes). The work-limit check runs on what
// loads, since the CLI runs it before flying.
//
// HELITRACK_FUZZ_TARGET chooses the loader the bytes go to: scenario, vehicle, controller, set, path_csv, or all
// (the default: every loader, one after the other, on each input). run_fuzz.sh fuzzes each loader on its own, with
// a corpus of its own, so that the coverage feedback of one does not drown in the others'.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "helitrack/io/work_limits.hpp"
// The trajectory CSV reader arrives with the trajectory library (io::ReadPathCsv, the `file` trajectory); the
// path_csv target is fuzzed from the build that has it, with the CSV files under config/ as seeds.
#if __has_include("helitrack/io/path_csv.hpp")
#include "helitrack/io/path_csv.hpp"
#define HELITRACK_FUZZ_PATH_CSV 1
#endif

namespace fs = std::filesystem;

namespace {

fs::path g_config;  // a private copy of config/, so that the input's file references resolve
std::string g_target = "all";

template <class F>
void LoadsOrConfigError(F&& load) {
  try {
    load();
  } catch (const helitrack::io::ConfigError&) {
    // the one error type a settings file may raise
  }
}

bool Fuzzes(const char* target) { return g_target == "all" || g_target == target; }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* target = std::getenv("HELITRACK_FUZZ_TARGET"); target != nullptr && *target != '\0') {
    g_target = target;
  }
  const bool known = g_target == "all" || g_target == "scenario" || g_target == "vehicle" ||
                     g_target == "controller" || g_target == "set" || g_target == "path_csv";
  if (!known) {
    std::fprintf(stderr, "helitrack_fuzz_config: unknown HELITRACK_FUZZ_TARGET '%s'\n", g_target.c_str());
    std::exit(2);
  }
#ifndef HELITRACK_FUZZ_PATH_CSV
  if (g_target == "path_csv") {
    std::fprintf(stderr, "helitrack_fuzz_config: this build has no trajectory CSV reader (io/path_csv.hpp)\n");
    std::exit(2);
  }
#endif
  const fs::path root = fs::temp_directory_path() / ("helitrack_fuzz_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  fs::copy(HELITRACK_SOURCE_DIR "/config", root / "config", fs::copy_options::recursive);
  g_config = root / "config";
  std::atexit([] { std::error_code ec; fs::remove_all(g_config.parent_path(), ec); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const fs::path input = g_config / "fuzz_input.yaml";
  {
    std::ofstream out(input, std::ios::binary | std::ios::trunc);
    out << text;
  }
  using namespace helitrack;
  const std::string paper = (g_config / "paper_helix.yaml").string();
  if (Fuzzes("scenario")) {
    LoadsOrConfigError([&] {
      const io::Scenario s = io::LoadScenario(input.string());
      io::CheckWorkLimits(s);
    });
  }
  if (Fuzzes("vehicle")) LoadsOrConfigError([&] { io::LoadVehicleFile(input.string()); });
  if (Fuzzes("controller")) {
    LoadsOrConfigError([&] {  // as a controller file, the way `compare --controllers` reads it
      const io::Scenario s = io::LoadScenario(paper, {{}, input.string()});
      io::CheckWorkLimits(s);
    });
  }
  if (Fuzzes("set")) {
    // The first line as a --set assignment on the paper's scenario.
    const std::string first_line = text.substr(0, text.find('\n'));
    LoadsOrConfigError([&] {
      const io::Scenario s = io::LoadScenario(paper, {{first_line}, ""});
      io::CheckWorkLimits(s);
    });
  }
#ifdef HELITRACK_FUZZ_PATH_CSV
  if (Fuzzes("path_csv")) LoadsOrConfigError([&] { io::ReadPathCsv(input.string()); });
#endif
  return 0;
}
