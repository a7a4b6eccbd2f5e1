// Strict input and bounded work (docs/output-safety.md): a settings file means one thing (a key twice, a key that
// is not a name, a second document are errors naming the file, the key and the lines), a wrong type names its key,
// no raw yaml-cpp message reaches the user, and a run beyond the work limits is refused before it flies, naming the
// key. Every case: exit 2, one line, and the files that were there (an earlier result included) byte-identical.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;
using test::kPaperScenario;

std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> tree;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::stringstream s;
    if (entry.is_regular_file()) s << in.rdbuf();
    tree[fs::relative(entry.path(), root).string()] = entry.is_regular_file() ? s.str() : "<dir>";
  }
  return tree;
}

struct BadInputCase {
  const char* name;
  const char* file;       // written to config/case.yaml (a scenario), or empty
  const char* arguments;  // after `run config/case.yaml` (or the paper scenario when file is empty)
  const char* message;    // expected in the one line ("FILE" stands for the case file's path)
};

const BadInputCase kBadInputs[] = {
    {"duplicate_key", "duration_s: 10\nduration_s: 20\n", "", "'FILE': key 'duration_s' appears twice, at lines 1 and 2"},
    {"duplicate_nested_key", "plant:\n  step_s: 0.001\n  fidelity: full\n  step_s: 0.002\n", "",
     "'FILE': key 'plant.step_s' appears twice, at lines 2 and 4"},
    {"duplicate_in_flow_map", "initial_state: {euler_rad: [0, 0, 0], euler_rad: [0, 0, 1]}\n", "",
     "key 'initial_state.euler_rad' appears twice, at lines 1 and 1"},
    {"duplicate_in_list_element", "x:\n  - {a: 1, a: 2}\n", "", "key 'x[0].a' appears twice"},
    {"duplicate_in_controller_file", nullptr, "", "mpc_dup.yaml': key 'outer.sample_time_s' appears twice, at lines 3 and 4"},
    {"duplicate_in_set_value", "", "--set 'plant={step_s: 0.001, step_s: 0.002}'", "key 'step_s' appears twice"},
    {"list_as_key", "[1, 2]: 3\n", "", "'FILE' line 1: a key must be a plain name, got a list"},
    {"map_as_key", "plant:\n  ? {a: 1}\n  : 2\n", "", "'FILE' line 2: a key must be a plain name, got a map"},
    {"alias_as_key", "duration_s: &d 10\n*d : 3\n", "", "'FILE' line 2: a key must be a plain name, got an alias"},
    {"empty_key", ": 3\n", "", "'FILE' line 1: a key must be a plain name, got an empty key"},
    {"second_document", "duration_s: 10\n---\nduration_s: 20\n", "", "'FILE' line 2: a second YAML document"},
    {"not_utf8_value", "name: pa\xffper\n", "", "'FILE' line 1: the value of 'name' is not UTF-8 text"},
    {"not_utf8_nested_value", "trajectory:\n  type: \xc3\x28\n", "",
     "'FILE' line 2: the value of 'trajectory.type' is not UTF-8 text"},
    {"not_utf8_key", "na\xedme: x\n", "", "'FILE' line 1: a key is not UTF-8 text"},
    {"not_utf8_lead_as_continuation", "name: pa\xc3\xc3per\n", "", "'FILE' line 1: the value of 'name' is not UTF-8"},
    {"utf8_accepted", "name: pa\xc3\xa9per\nduration_s: [1]\n", "", "duration_s must be a number"},
    {"not_utf8_set_value", "", "--set 'name=pa\xffper'", "error: --set name: the value is not UTF-8 text"},
    {"list_for_number", "duration_s: [1, 2]\n", "", "duration_s must be a number, got a list ('FILE' line 1)"},
    {"list_for_nested_number", "plant:\n  fidelity: full\n  step_s: [1]\n", "",
     "plant.step_s must be a number, got a list ('FILE' line 3)"},
    {"list_for_number_by_set", "", "--set 'duration_s=[1, 2]'",
     "duration_s must be a number, got a list (from --set duration_s)"},
    {"unknown_key_line", "duration_s: 3\nplant:\n  stepp_s: 0.001\n", "",
     "unknown setting 'plant.stepp_s' (did you mean 'plant.step_s'?) (plant.stepp_s: 'FILE' line 3)"},
    // Long values are cut in messages (io::CutValue): at 60 characters, line breaks escaped, the length stated.
    {"long_set_value", "", "--set \"duration_s=$(head -c 100000 /dev/zero | tr '\\0' x)\"",
     "duration_s must be a number, got 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx... (100000 bytes)'"},
    {"multi_line_set_value", "", "--set \"duration_s=$(printf '[1,\\n2,\\n3')\"",
     "--set duration_s: cannot parse value '[1,\\n2,\\n3'"},
    {"long_option_value", "", "--samples 2 --jobs \"$(head -c 100000 /dev/zero | tr '\\0' 9)\"",
     "--jobs: expected a non-negative number, got '999999999999999999999999999999999999999999999999999999999999... "
     "(100000 bytes)'"},
    {"option_range_bound_not_printed", "", "--samples 2 --jobs -1e999",
     "--jobs: expected a non-negative number, got '-1e999' (see helitrack --help)"},
    {"long_cli11_echo", "", "--samples \"$(head -c 100000 /dev/zero | tr '\\0' 7)\"", "7... (100000 bytes)"},
    {"map_for_number", "duration_s: {a: 1}\n", "", "duration_s must be a number, got a map"},
    {"number_for_list", "initial_state: {position_ned_m: 5}\n", "",
     "initial_state.position_ned_m must be a list of 3 numbers, got '5'"},
    {"number_for_section", "plant: 5\n", "", "plant: expected a map of settings, got '5'"},
    {"list_for_section", "wind: [1]\n", "", "wind: expected a map of settings, got a list"},
    {"turbulence_key_not_doubled", "", "--set wind.turbulence.severity=light --set wind.turbulence.sample_time_s=-1",
     "error: wind.turbulence.sample_time_s must be positive and finite, got -1"},
    {"period_shorter_than_plant_step", "", "--set controller.inner.sample_time_s=0.0001",
     "controller.inner.sample_time_s must be a whole multiple of plant.step_s (0.001 s), got 0.0001"},
    {"seed_negative", "", "--seed -1", "--seed: expected a whole number from 0 to 18446744073709551615, got '-1'"},
    {"seed_fraction", "", "--seed 1.5", "--seed: expected a whole number"},
    {"seed_exponent", "", "--seed 1e3", "--seed: expected a whole number"},
    {"seed_too_large", "", "--seed 18446744073709551616", "got '18446744073709551616'"},
    // Work limits: refused before flying, naming the key.
    {"duration_too_long", "", "--set duration_s=1e9", "duration_s = 1e+09 s at plant.step_s = 0.001 s is 1e+12 plant steps"},
    {"plant_step_too_short", "", "--set plant.step_s=1e-9 --set controller.inner.sample_time_s=0.005",
     "duration_s = 1 s at plant.step_s = 1e-09 s is 1e+09 plant steps, beyond the limit"},
    {"horizon_too_long", "", "--set controller.outer.horizontal.cost_horizon=500",
     "controller.outer.horizontal.cost_horizon = 500 is beyond the limit of 200 steps (give --allow-large-work"},
    {"too_many_samples", "", "--set duration_s=20000 --set plant.step_s=0.005",
     "duration_s = 20000 s at controller.inner.sample_time_s = 0.005 s is 4e+06 controller samples"},
    {"study_too_large", "", "--samples 1000000000", "samples 1000000000 x 1 controller(s) makes 1e+09 flights"},
};

class BadInput : public ::testing::TestWithParam<BadInputCase> {};

TEST_P(BadInput, ExitsTwoNamingTheKeyOrFileAndTouchesNothing) {
  const BadInputCase& c = GetParam();
  const test::ScratchDir dir(c.name);
  fs::copy(test::SourcePath("config"), dir.path() / "config", fs::copy_options::recursive);
  std::string scenario = (dir.path() / "config/paper_helix.yaml").string();
  std::string file_shown;
  if (c.file == nullptr) {  // a duplicate in the controller file the scenario names
    dir.Write("config/controllers/mpc_dup.yaml",
              "type: mpc_backstepping\nouter:\n  sample_time_s: 0.05\n  sample_time_s: 0.1\n");
    std::string text = "name: dup\ncontroller: {file: controllers/mpc_dup.yaml}\n";
    scenario = dir.Write("config/case.yaml", text);
  } else if (*c.file != '\0') {
    scenario = dir.Write("config/case.yaml", c.file);
    file_shown = scenario;
  }
  // An earlier result at --out: refused input must leave it as it was.
  const fs::path out = dir.path() / "result";
  fs::create_directories(out);
  io::WriteResultMarker(out, {});
  std::ofstream(out / "summary.json") << "{\"earlier\": true}\n";
  const auto before = Snapshot(dir.path());
  const std::string arguments = c.arguments;
  const bool study = arguments.find("--seed") != std::string::npos || arguments.find("--samples") != std::string::npos;
  // Short flights for the cases on the paper's scenario (a case file is refused before anything flies, and a --set
  // would replace the value it gets wrong).
  const std::string shorten = c.file != nullptr && *c.file != '\0' ? " " : " --set duration_s=1 ";
  const std::string command = kCli + (study ? " robustness " : " run ") + scenario + shorten +
                              (study ? "--scale vehicle.mass_kg=1:1 " : "") + arguments + " --out " + out.string();
  const test::CommandResult r = test::RunCommand(command);
  std::string expected = c.message;
  if (const auto at = expected.find("FILE"); at != std::string::npos) expected.replace(at, 4, file_shown);
  EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_LT(r.output.size(), 600u) << r.output;  // a value echoed is cut, whatever was given
  EXPECT_EQ(r.output.find("bad conversion"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("yaml-cpp"), std::string::npos) << r.output;
  EXPECT_EQ(Snapshot(dir.path()), before);
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInput, ::testing::ValuesIn(kBadInputs),
                         [](const auto& info) { return std::string(info.param.name); });

// The largest seed is a seed; the flag lifts the work limits for a user who means it.
TEST(StrictInput, LargestSeedAndAllowLargeWorkAreAccepted) {
  const test::ScratchDir dir("accepted");
  const test::CommandResult seed = test::RunCommand(
      kCli + " robustness " + kPaperScenario + " --set duration_s=0.5 --samples 1 --scale vehicle.mass_kg=1:1 "
             "--seed 18446744073709551615 --out " + (dir.path() / "a").string());
  EXPECT_EQ(seed.exit_code, 0) << seed.output;
  const std::string big = kCli + " run " + kPaperScenario +
                          " --quiet --set duration_s=0.5 --set controller.outer.height.cost_horizon=201 --out " +
                          (dir.path() / "b").string();
  EXPECT_EQ(test::RunCommand(big).exit_code, 2);
  const test::CommandResult allowed = test::RunCommand(big + " --allow-large-work");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
}

TEST(StrictInput, LoadYamlStringRejectsDuplicatesAtAnyDepthAndAcceptsEqualKeysInDifferentMaps) {
  EXPECT_NO_THROW(io::LoadYamlString("a: {x: 1}\nb: {x: 1}\nc: [{x: 1}, {x: 2}]\n", "t"));
  EXPECT_THROW(io::LoadYamlString("a: {b: {c: 1, c: 2}}\n", "t"), io::ConfigError);
  EXPECT_THROW(io::LoadYamlString("- a: 1\n  a: 2\n", "t"), io::ConfigError);
  try {
    io::LoadYamlString("a:\n  b:\n    c: 1\n  d: 2\n  b: 3\n", "f.yaml");
    ADD_FAILURE() << "duplicate not found";
  } catch (const io::ConfigError& e) {
    EXPECT_STREQ(e.what(), "'f.yaml': key 'a.b' appears twice, at lines 2 and 5 (a key may appear once in a mapping)");
  }
}

// The library's own message, not only the CLI's line: a multi-line or huge --set value is echoed escaped and cut.
TEST(StrictInput, ASetValueIsEchoedOnOneLineAndCut) {
  for (const std::string& value : {std::string("[1,\n2,\n3"), "[" + std::string(100000, '1')}) {
    try {
      io::ApplyOverride(YAML::Node(YAML::NodeType::Map), "duration_s", value);
      ADD_FAILURE() << "accepted";
    } catch (const io::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
      EXPECT_LT(m.size(), 400u) << m.substr(0, 400);
      EXPECT_NE(m.find("cannot parse value '" + io::CutValue(value) + "'"), std::string::npos) << m.substr(0, 400);
    }
  }
  EXPECT_EQ(io::CutValue("[1,\n2,\n3"), "[1,\\n2,\\n3");
}

TEST(StrictInput, OversizedFileIsRefusedUnread) {
  const test::ScratchDir dir("oversized");
  const std::string path = dir.Write("big.yaml", "# " + std::string(io::kMaxSettingsFileBytes, 'x') + "\n");
  try {
    io::LoadScenario(path);
    ADD_FAILURE() << "oversized file loaded";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("a settings file may hold at most 1048576"), std::string::npos) << e.what();
  }
}

// The estimate against the paper's scenario worked by hand: 40 s at the 1 ms plant step, the 200 Hz inner loop
// (both ends logged), the horizontal MPC's cost horizon of 10 the longest.
TEST(WorkLimits, EstimateOfThePapersScenario) {
  const io::WorkEstimate e = io::EstimateWork(io::LoadScenario(kPaperScenario));
  EXPECT_DOUBLE_EQ(e.plant_steps, 40000.0);
  EXPECT_DOUBLE_EQ(e.controller_samples, 8001.0);
  EXPECT_EQ(e.mpc_horizon, 10);
  EXPECT_DOUBLE_EQ(e.sample_memory_bytes, 8001.0 * static_cast<double>(sizeof(SimulationSample) + sizeof(double)));
  // Just inside and just outside the plant-step limit.
  io::Scenario s = io::LoadScenario(kPaperScenario);
  s.simulation.duration_s = io::kMaxPlantSteps * s.simulation.plant_step_s;
  s.simulation.plant_step_s = 0.001;
  s.controller.Get<MpcBacksteppingSettings>().inner_sample_time_s = 0.05;  // keep the sample count inside its own limit
  EXPECT_NO_THROW(io::CheckWorkLimits(s));
  s.simulation.duration_s *= 1.001;
  EXPECT_THROW(io::CheckWorkLimits(s), io::ConfigError);
}

}  // namespace
}  // namespace helitrack
