#pragma once
// Reading YAML settings into typed structs with strict checking: every key must be known, every value must have
// the right type, and every setting used (read or defaulted) is recorded so that results can state the scenario
// as resolved. Errors are one line that names the dotted path of the offending key, in the one style of every
// settings message: "KEY must be CONDITION, got VALUE" (FieldError).
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>
#include <yaml-cpp/yaml.h>

#include "helitrack/io/message_value.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack::io {

/// A bad configuration: the message is one line naming the key (dotted path) or file.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The largest settings file read [bytes]: scenario, vehicle and controller files are a few kB.
inline constexpr std::uintmax_t kMaxSettingsFileBytes = 1u << 20;

/// Where the settings of a scenario stand, so that a message about one names its place: each dotted path, as the
/// messages spell it ("plant.step_s", "trajectory.waypoints_ned_m[2]", "vehicle.mass_kg"), mapped to the file and
/// line of its value, or to the command-line option that gave it. One table for every message: Locate appends the
/// places of the settings a message names, whichever check wrote it.
class SettingOrigins {
 public:
  struct Origin {
    std::string source;    ///< a file name, or the option ("--set plant.step_s", "--controller")
    int line = 0;          ///< from 1 in a file; 0 for an option
    bool is_map = false;   ///< a group of settings (its keys have origins of their own)
    bool covers_all = false;  ///< everything under the path came with it (a --set value)
  };

  /// Records the place of `path` (replacing any before).
  void Record(const std::string& path, Origin origin);
  /// `path` and everything under it now come from `source`, an option (a --set KEY=VALUE, its value parsed whole).
  void ReplaceByOption(const std::string& path, const std::string& source);
  /// The origins of a file read for the section `prefix` ("vehicle": `vehicle: {file: ...}`), under that prefix;
  /// a path this table holds already, or that lies under a value (not a group) this table holds, keeps its own:
  /// the section's keys overlay the file.
  void Graft(const std::string& prefix, const SettingOrigins& file);
  /// The place of `path` ("'FILE' line N", "--set KEY"), or nothing for a setting no file or option gave.
  std::optional<std::string> Where(const std::string& path) const;
  /// `message` with the places of the settings it names appended, on the one line: "MESSAGE ('FILE' line N)" for
  /// one, "MESSAGE (KEY: 'FILE' line N; KEY2: --set KEY2)" for several; unchanged when it names none.
  std::string Locate(const std::string& message) const;

  bool empty() const { return origins_.empty(); }

 private:
  const Origin* Find(const std::string& path) const;
  std::map<std::string, Origin> origins_;
};

/// Parses a YAML file strictly; a missing, oversized or malformed file is a ConfigError naming it (and the line).
/// Strict: one document; every mapping key a plain text that appears once in its mapping (a key twice is an
/// error naming the key, the file and both lines, where yaml-cpp alone would keep the first silently).
/// `origins` (may be null) receives the place of every value in the file.
YAML::Node LoadYamlFile(const std::string& path, SettingOrigins* origins = nullptr);

/// LoadYamlFile on a text; `source` names it in messages (a file name, or e.g. "--set KEY").
YAML::Node LoadYamlString(const std::string& text, const std::string& source, SettingOrigins* origins = nullptr);

/// Sets `root[a][b]...` = value for a dotted path "a.b.c"; the value is parsed as YAML (so "0.5", "true",
/// "[1, 2, 3]" and "full" all work). The key itself is checked later by the reader (unknown keys are errors).
void ApplyOverride(YAML::Node root, const std::string& dotted_path, const std::string& value);

/// Parses "KEY=VALUE" into its parts; a missing '=' or empty key is a ConfigError.
std::pair<std::string, std::string> SplitOverride(const std::string& assignment);

/// Recursively overlays `overlay` onto `base` (maps merge key by key, anything else replaces).
void MergeInto(YAML::Node base, const YAML::Node& overlay);

/// Renames the field words of a core message that the file spells differently from the struct: a word equal to a
/// `from` entry becomes its `to`; a `from` ending in '.' renames every word it begins ("gust." -> "wind.gust.").
std::string RenameFields(const std::string& message, const std::vector<std::pair<std::string, std::string>>& renames);

/// The one message for a name that is none of a fixed set (an enum's value, a kind's or a profile's type):
/// "KEY must be one of a|b|c, got 'x'". `names` lists them as "a|b|c".
inline std::string OneOfMessage(const std::string& key_path, const std::string& names, const std::string& got) {
  std::string quoted = "'";  // appended, not "'" + temporary: GCC 12 warns falsely on that at -O3 (PR 105329)
  quoted += CutValue(got);
  quoted += "'";
  return FieldError(key_path, "one of " + names, quoted);
}

/// The key of `known` closest to `key` (a typo: at most two edits, fewer than a third of its letters), or nothing
/// when none is close or two are equally close. For "did you mean" in unknown-setting messages.
std::optional<std::string> ClosestKey(const std::string& key, const std::vector<std::string>& known);

class ConfigReader {
 public:
  /// `node` must be a map (or null, read as empty). `resolved` (may be null) receives every setting used.
  ConfigReader(YAML::Node node, std::string path, nlohmann::json* resolved);

  /// Optional keys: absent keeps the default already in *value. Present with the wrong type is an error.
  void Read(const std::string& key, double* value);
  void Read(const std::string& key, int* value);
  void Read(const std::string& key, bool* value);
  void Read(const std::string& key, std::string* value);
  void Read(const std::string& key, Vec2* value);
  void Read(const std::string& key, Vec3* value);
  void Read(const std::string& key, Vec4* value);
  /// Lists: `[1, 2, 3]` and `[[x, y, z], ...]`; every element a finite number.
  void Read(const std::string& key, std::vector<double>* value);
  void Read(const std::string& key, std::vector<Vec3>* value);

  /// Reads a string from a fixed set of names into an enum.
  template <class Enum>
  void ReadEnum(const std::string& key, Enum* value, const std::vector<std::pair<std::string, Enum>>& names) {
    std::string current;
    for (const auto& [name, e] : names)
      if (e == *value) current = name;
    std::string text = current;
    Read(key, &text);
    for (const auto& [name, e] : names) {
      if (name == text) {
        *value = e;
        return;
      }
    }
    std::string options;
    for (const auto& n : names) options += (options.empty() ? "" : "|") + n.first;
    throw ConfigError(OneOfMessage(Path(key), options, text));
  }

  /// Reads every field of the list into *s (optional keys, as Read): the list its validator checks.
  template <class Settings>
  void ReadFields(std::span<const ScalarField<Settings>> fields, Settings* s) {
    for (const ScalarField<Settings>& f : fields) Read(f.name, &(s->*f.member));
  }

  bool Has(const std::string& key) const;
  /// A nested map (absent reads as empty). The child must be finished before its parent.
  ConfigReader Child(const std::string& key);
  /// A list of maps (absent reads as empty): one reader per element, its path "key[i]". Each must be finished
  /// before this reader.
  std::vector<ConfigReader> Items(const std::string& key);
  /// Marks a key as handled without reading it (e.g. a file reference resolved elsewhere).
  void Consume(const std::string& key);
  /// Every key present must have been read: an unknown key is a ConfigError naming it.
  void Finish() const;

  std::string Path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  /// A core validator's message, whose fields are named relative to the struct this section was read into
  /// ("alpha must be positive", "height.cost_horizon ..."), with every such field name prefixed by this section's
  /// path: the message names the keys as the file spells them ("controller.inner.alpha must be positive"). A word
  /// is a field name when it is a key read through this reader or its children (or an element "key[i]" of one).
  std::string Qualify(const std::string& message) const;
  /// ConfigError(Qualify(message)).
  [[noreturn]] void Fail(const std::string& message) const;

 private:
  template <int N>
  void ReadVector(const std::string& key, Eigen::Matrix<double, N, 1>* value);
  YAML::Node Get(const std::string& key);
  nlohmann::json* Resolved() { return resolved_; }

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<nlohmann::json> owned_resolved_;  // when the caller keeps no record: Qualify still needs one
  nlohmann::json* resolved_;
  std::vector<std::string> consumed_;
};

}  // namespace helitrack::io
