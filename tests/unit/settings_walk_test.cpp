// Every numeric setting of every shipped scenario (config/*.yaml with its vehicle and controller files resolved,
// and the paper's scenario with each file of config/controllers/),
// set through --set to values a user might mistype (-1, 0, +-1e9; each element of a list on its own): either the
// value is accepted and the run loads (scenario, trajectory and controller build), or the one-line ConfigError names
// exactly that key as the file spells it, and every other key it names exists too. The walk goes through
// LoadScenario in-process; a few cases go through the CLI for the exit code 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include <yaml-cpp/yaml.h>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;

struct Setting {
  std::string key;      ///< dotted path, as for --set
  nlohmann::json value;  ///< its resolved value: a number or a list of numbers
};

// The numeric leaves of a resolved scenario.
void CollectNumeric(const nlohmann::json& node, const std::string& path, std::vector<Setting>* out) {
  if (node.is_object()) {
    for (const auto& [key, child] : node.items()) CollectNumeric(child, path.empty() ? key : path + "." + key, out);
  } else if (node.is_number()) {
    out->push_back({path, node});
  } else if (node.is_array() && !node.empty() && node[0].is_number()) {
    out->push_back({path, node});
  }
}

// Every key and list element the file format has: "a.b", "a.b[2]".
void CollectKeys(const nlohmann::json& node, const std::string& path, std::set<std::string>* out) {
  if (!path.empty()) out->insert(path);
  if (node.is_object()) {
    for (const auto& [key, child] : node.items()) CollectKeys(child, path.empty() ? key : path + "." + key, out);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) out->insert(path + "[" + std::to_string(i) + "]");
  }
}

bool IsKeyChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '['; }

// The key-like words of a message: maximal runs of [A-Za-z0-9_.[\]] starting with a letter, trailing '.' dropped;
// only those holding a '.' when `dotted`.
std::vector<std::string> KeyWords(const std::string& message, bool dotted) {
  std::vector<std::string> words;
  std::string word;
  for (std::size_t i = 0; i <= message.size(); ++i) {
    const char c = i < message.size() ? message[i] : ' ';
    if (IsKeyChar(c) || (c == ']' && !word.empty())) {
      word += c;
      continue;
    }
    while (!word.empty() && word.back() == '.') word.pop_back();
    if ((!dotted || word.find('.') != std::string::npos) && !word.empty() &&
        std::isalpha(static_cast<unsigned char>(word[0])))
      words.push_back(word);
    word.clear();
  }
  return words;
}

std::string FormatValue(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

struct Outcome {
  bool accepted = false;
  std::string message;
};

// A scenario file, and the controller file that replaces its own ("" for its own).
struct Walked {
  std::string scenario;
  std::string controller;
  std::string name;
};

void PrintTo(const Walked& walked, std::ostream* out) { *out << walked.name; }

Outcome Load(const Walked& walked, const std::string& assignment) {
  Outcome outcome;
  try {
    const io::Scenario s = io::LoadScenario(walked.scenario, {{assignment}, walked.controller});
    io::MakeTrajectory(s.trajectory);
    io::MakeController(s.vehicle, s.controller);  // what the validation let through, the constructors accept
    outcome.accepted = true;
  } catch (const io::ConfigError& e) {
    outcome.message = e.what();
  }
  return outcome;
}

// Every shipped scenario with its own controller, and the paper's scenario with every shipped controller file.
std::vector<Walked> ShippedConfigurations() {
  std::vector<Walked> walked;
  for (const auto& entry : fs::directory_iterator(test::SourcePath("config")))
    if (entry.path().extension() == ".yaml") walked.push_back({entry.path().string(), "", entry.path().stem().string()});
  for (const auto& entry : fs::directory_iterator(test::SourcePath("config/controllers")))
    if (entry.path().extension() == ".yaml")
      walked.push_back({test::SourcePath("config/paper_helix.yaml"), entry.path().string(),
                        "paper_helix_with_" + entry.path().stem().string()});
  std::sort(walked.begin(), walked.end(), [](const Walked& a, const Walked& b) { return a.name < b.name; });
  return walked;
}

class SettingsWalk : public ::testing::TestWithParam<Walked> {};

TEST_P(SettingsWalk, EveryBadNumberIsAcceptedOrNamedByItsKey) {
  const io::Scenario nominal = io::LoadScenario(GetParam().scenario, {{}, GetParam().controller});
  std::vector<Setting> settings;
  CollectNumeric(nominal.resolved, "", &settings);
  std::set<std::string> keys;
  CollectKeys(nominal.resolved, "", &keys);
  std::set<std::string> sections;
  for (const auto& [key, value] : nominal.resolved.items())
    if (value.is_object()) sections.insert(key);
  ASSERT_GT(settings.size(), 50u);

  int rejected = 0, cases = 0;
  for (const Setting& setting : settings) {
    const bool whole = setting.value.is_array() ? setting.value[0].is_number_integer() : setting.value.is_number_integer();
    const std::vector<double> bad = whole ? std::vector<double>{-1.0, 0.0} : std::vector<double>{-1.0, 0.0, 1e9, -1e9};
    const std::size_t elements = setting.value.is_array() ? setting.value.size() : 1;
    for (std::size_t i = 0; i < elements; ++i) {
      for (const double v : bad) {
        std::string assignment = setting.key + "=";
        std::string named = setting.key;
        if (setting.value.is_array()) {
          named += "[" + std::to_string(i) + "]";
          assignment += "[";
          for (std::size_t j = 0; j < elements; ++j)
            assignment += (j ? ", " : "") + (j == i ? FormatValue(v) : setting.value[j].dump());
          assignment += "]";
        } else {
          assignment += FormatValue(v);
        }
        ++cases;
        const Outcome outcome = Load(GetParam(), assignment);
        if (outcome.accepted) continue;
        ++rejected;
        const std::string& m = outcome.message;
        EXPECT_EQ(m.find('\n'), std::string::npos) << assignment << ": " << m;
        // The key itself (the element, or the whole list), as a word of its own.
        bool names_it = false;
        for (const std::string& word : KeyWords(m, false)) names_it = names_it || word == named || word == setting.key;
        EXPECT_TRUE(names_it) << "--set " << assignment << "\n  answered: " << m;
        // The value came from the command line, and the message says so.
        EXPECT_NE(m.find("from --set " + setting.key), std::string::npos) << "--set " << assignment << "\n  answered: " << m;
        // Every scenario-level path it names exists in the file format.
        for (const std::string& word : KeyWords(m, true)) {
          const std::string section = word.substr(0, word.find('.'));
          if (sections.count(section)) {
            EXPECT_TRUE(keys.count(word)) << "--set " << assignment << ": no key " << word << " (in: " << m << ")";
          }
        }
      }
    }
  }
  EXPECT_GT(rejected, 20) << "of " << cases;  // the walk must reach the validators, not only accept
}

INSTANTIATE_TEST_SUITE_P(Shipped, SettingsWalk, ::testing::ValuesIn(ShippedConfigurations()),
                         [](const auto& info) { return info.param.name; });

// ---- Every value of every shipped file, made wrong in the file ---------------------------------------------------

// A scalar of a settings file: its dotted path as the messages name it, its line, and where its text stands.
struct FileValue {
  std::string path;
  int line = 0;
  std::size_t pos = 0, length = 0;  // length 0: the text could not be found (a folded or escaped scalar)
  bool number = false;
};

void CollectValues(const YAML::Node& node, const std::string& path, const std::string& text,
                   std::vector<FileValue>* out) {
  if (node.IsMap()) {
    for (const auto& kv : node)
      CollectValues(kv.second, path.empty() ? kv.first.Scalar() : path + "." + kv.first.Scalar(), text, out);
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) CollectValues(node[i], path + "[" + std::to_string(i) + "]", text, out);
  } else if (node.IsScalar()) {
    FileValue v;
    v.path = path;
    v.line = node.Mark().line + 1;
    v.pos = static_cast<std::size_t>(node.Mark().pos);
    double number = 0.0;
    v.number = YAML::convert<double>::decode(node, number);
    const char first = v.pos < text.size() ? text[v.pos] : '\0';
    if (first == '"' || first == '\'') {
      const auto close = text.find(first, v.pos + 1);
      if (close != std::string::npos) v.length = close - v.pos + 1;
    } else if (text.compare(v.pos, node.Scalar().size(), node.Scalar()) == 0) {
      v.length = node.Scalar().size();
    }
    out->push_back(v);
  }
}

// Every path of a file's settings, groups included: a referenced file's value the scenario overlays is not read.
void CollectPaths(const YAML::Node& node, const std::string& path, std::set<std::string>* out) {
  if (!path.empty()) out->insert(path);
  if (node.IsMap())
    for (const auto& kv : node) CollectPaths(kv.second, path.empty() ? kv.first.Scalar() : path + "." + kv.first.Scalar(), out);
}

// Every shipped scenario file: config/*.yaml, config/suite/*.yaml, config/analysis/*.yaml (relative to config/).
std::vector<std::string> ShippedScenarioFiles() {
  std::vector<std::string> files;
  for (const char* folder : {"", "suite", "analysis"})
    for (const auto& entry : fs::directory_iterator(test::SourcePath("config") + "/" + folder))
      if (entry.path().extension() == ".yaml")
        files.push_back(fs::relative(entry.path(), test::SourcePath("config")).string());
  std::sort(files.begin(), files.end());
  return files;
}

class FileSettingsWalk : public ::testing::TestWithParam<std::string> {};

// Each value of the scenario and of the vehicle and controller files it names is replaced in its file by a list
// (where a number, a text or a flag stands) and, for a number, by a text: the load must fail with one line that
// names the key as the scenario spells it, the file that holds the value and the value's line.
TEST_P(FileSettingsWalk, EveryBadValueIsNamedByItsFileKeyAndLine) {
  const test::ScratchDir dir("file_walk");
  fs::copy(test::SourcePath("config"), dir.path() / "config", fs::copy_options::recursive);
  const fs::path scenario = dir.path() / "config" / GetParam();
  const YAML::Node root = YAML::LoadFile(scenario.string());
  std::set<std::string> overlaid;
  CollectPaths(root, "", &overlaid);
  std::vector<std::pair<std::string, fs::path>> files = {{"", scenario}};  // (section, file)
  for (const char* section : {"vehicle", "design_vehicle", "controller"})
    if (root[section] && root[section]["file"])
      files.emplace_back(section, (scenario.parent_path() / root[section]["file"].Scalar()).lexically_normal());

  int cases = 0, unfound = 0;
  for (const auto& [section, file] : files) {
    const std::string text = test::ReadFile(file);
    std::vector<FileValue> values;
    CollectValues(YAML::Load(text), "", text, &values);
    for (const FileValue& v : values) {
      const std::string key = section.empty() ? v.path : section + "." + v.path;
      if (!section.empty() && overlaid.count(key)) continue;  // the scenario's own value is the one read
      if (v.length == 0) {
        ++unfound;
        continue;
      }
      std::vector<std::string> bad = {"[1, 2]"};
      if (v.number) bad.push_back("abc");
      for (const std::string& value : bad) {
        ++cases;
        { std::ofstream(file, std::ios::binary | std::ios::trunc) << text.substr(0, v.pos) << value << text.substr(v.pos + v.length); }
        std::string message = "(loaded)";
        try {
          io::LoadScenario(scenario.string());
        } catch (const io::ConfigError& e) {
          message = e.what();
        }
        const std::string change = file.filename().string() + " line " + std::to_string(v.line) + ": " + key + ": " + value;
        EXPECT_EQ(message.find('\n'), std::string::npos) << change << ": " << message;
        bool names_key = false;
        for (const std::string& word : KeyWords(message, false))
          names_key = names_key || word == key || key.rfind(word + "[", 0) == 0;
        EXPECT_TRUE(names_key) << change << "\n  answered: " << message;
        const std::string place = "'" + file.string() + "' line " + std::to_string(v.line);
        const auto at = message.find(place);
        const bool names_place = at != std::string::npos &&
                                 !std::isdigit(static_cast<unsigned char>(message[std::min(at + place.size(), message.size() - 1)]));
        EXPECT_TRUE(names_place) << change << "\n  answered: " << message << "\n  expected: " << place;
      }
    }
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  }
  EXPECT_GT(cases, 20);
  EXPECT_EQ(unfound, 0);
}

INSTANTIATE_TEST_SUITE_P(Shipped, FileSettingsWalk, ::testing::ValuesIn(ShippedScenarioFiles()), [](const auto& info) {
  std::string name = info.param.substr(0, info.param.size() - 5);
  std::replace(name.begin(), name.end(), '/', '_');
  return name;
});

// The same through the CLI binary: exit code 2 and the one line on stderr, for a setting of each section.
TEST(SettingsWalkCli, BadSettingsExitTwoNamingTheKey) {
  const std::string cli = HELITRACK_CLI;
  const std::string scenario = test::SourcePath("config/xcell_full_wind.yaml");
  for (const char* key : {"plant.dynamics.flapping_time_constant_s", "vehicle.mass_kg", "controller.inner.alpha",
                          "wind.turbulence.sample_time_s", "controller.outer.height.cost_horizon"}) {
    const test::CommandResult r =
        test::RunCommand(cli + " run " + scenario + " --set " + key + "=-1 --out /tmp/helitrack_never_written");
    EXPECT_EQ(r.exit_code, 2) << key << ": " << r.output;
    EXPECT_EQ(r.output.rfind(std::string("helitrack: error: ") + key + " must be ", 0), 0u) << r.output;
  }
  EXPECT_FALSE(fs::exists("/tmp/helitrack_never_written"));
}

}  // namespace
}  // namespace helitrack
