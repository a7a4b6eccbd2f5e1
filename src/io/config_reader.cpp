#include "helitrack/io/config_reader.hpp"

#include "helitrack/io/message_value.hpp"
#include "helitrack/math/validation.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

namespace helitrack::io {
namespace {

// Well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF).
bool IsUtf8(const std::string& text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* end = p + text.size();
  while (p < end) {
    const unsigned c = *p;
    int more = 0;
    unsigned min = 0, code = 0;
    if (c < 0x80) {
      ++p;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      more = 1, min = 0x80, code = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      more = 2, min = 0x800, code = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      more = 3, min = 0x10000, code = c & 0x07;
    } else {
      return false;
    }
    if (end - p <= more) return false;
    for (int i = 1; i <= more; ++i) {
      if ((p[i] & 0xC0) != 0x80) return false;
      code = (code << 6) | (p[i] & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    p += more + 1;
  }
  return true;
}

// A mapping key as text. Files are checked for non-text keys when loaded; nodes built in code could still hold one.
std::string KeyText(const YAML::Node& key, const std::string& where) {
  if (!key.IsScalar())
    throw ConfigError((where.empty() ? std::string("a setting") : where) + ": a key must be a plain name, got " +
                      (key.IsSequence() ? "a list" : key.IsMap() ? "a map" : "an empty key"));
  return key.Scalar();
}

std::string Describe(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + CutValue(node.Scalar()) + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

}  // namespace

namespace {

// The structure of a YAML text checked before it becomes a YAML::Node, from yaml-cpp's event stream: yaml-cpp's
// node builder keeps the first of two equal keys silently (other readers keep the last), and turns a list or map
// used as a key into a node whose conversion fails far away with "bad conversion". Here a key must be a plain
// text, appear once in its mapping, and the text must hold one document.
class StrictStructureHandler : public YAML::EventHandler {
 public:
  StrictStructureHandler(std::string source, SettingOrigins* origins)
      : source_(std::move(source)), origins_(origins) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1)
      throw ConfigError(Where(mark) + ": a second YAML document ('---'): a settings file holds one document");
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override {
    RecordValue(mark, false);
    Leaf(mark, nullptr);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    if (AtKey()) throw ConfigError(Where(mark) + ": a key must be a plain name, got an alias (*name)");
    RecordValue(mark, false);
    Leaf(mark, nullptr);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string& value) override {
    // Text that is not UTF-8 cannot be named in a message or written to JSON: bad input, refused where it stands.
    if (!IsUtf8(value)) {
      const std::string path = AtKey() ? PathTo("") : PathTo(stack_.empty() ? "" : stack_.back().key);
      throw ConfigError(Where(mark) + ": " + (AtKey() ? "a key" : "the value") +
                        (path.empty() ? std::string() : " of '" + path + "'") + " is not UTF-8 text");
    }
    RecordValue(mark, false);
    Leaf(mark, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Open(mark, false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Open(mark, true);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    bool is_map = false;
    bool at_key = true;                    // map: the next node is a key
    std::string key;                       // map: the key whose value is being read
    std::size_t index = 0;                 // list: index of the next element
    std::vector<std::pair<std::string, int>> keys;  // map: the keys seen, with their lines
  };

  bool AtKey() const { return !stack_.empty() && stack_.back().is_map && stack_.back().at_key; }

  std::string Where(const YAML::Mark& mark) const {
    return "'" + source_ + "' line " + std::to_string(mark.line + 1);
  }

  // The dotted path of the frames below the top `leave_out` ones, e.g. "controller.outer" ("[2]" for a list
  // element).
  std::string StackPath(std::size_t leave_out) const {
    std::string path;
    for (std::size_t i = 0; i + leave_out < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a literal + a temporary string here.
      if (f.is_map) {
        if (!path.empty()) path += '.';
        path += f.key;
      } else {
        path += '[';
        path += std::to_string(f.index);
        path += ']';
      }
    }
    return path;
  }

  // The dotted path of the node being read, e.g. "controller.outer.height".
  std::string PathTo(const std::string& last) const {
    const std::string path = StackPath(1);
    if (last.empty() || path.empty()) return path + last;
    return path + "." + last;
  }

  void Leaf(const YAML::Mark& mark, const std::string* scalar) {
    if (AtKey()) {
      Frame& f = stack_.back();
      if (scalar == nullptr) throw ConfigError(Where(mark) + ": a key must be a plain name, got an empty key");
      for (const auto& [key, line] : f.keys) {
        if (key == *scalar)
          throw ConfigError("'" + source_ + "': key '" + CutValue(PathTo(key)) + "' appears twice, at lines " +
                            std::to_string(line) + " and " + std::to_string(mark.line + 1) +
                            " (a key may appear once in a mapping)");
      }
      f.keys.emplace_back(*scalar, mark.line + 1);
      f.key = *scalar;
      f.at_key = false;
      return;
    }
    Done();
  }

  void Open(const YAML::Mark& mark, bool is_map) {
    if (AtKey())
      throw ConfigError(Where(mark) + ": a key must be a plain name, got " + (is_map ? "a map" : "a list") +
                        (stack_.size() > 1 ? " (in '" + PathTo("") + "')" : std::string()));
    RecordValue(mark, is_map);
    Frame f;
    f.is_map = is_map;
    stack_.push_back(std::move(f));
  }

  void Close() {
    stack_.pop_back();
    Done();
  }

  // A value (or list element) is complete.
  void Done() {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (f.is_map) f.at_key = true;
    else ++f.index;
  }

  // The place of the value that starts at `mark`: a mapping's value at its key's line (where a nested group or a
  // block list begins), a list's element at its own.
  void RecordValue(const YAML::Mark& mark, bool is_map) {
    if (origins_ == nullptr || stack_.empty() || AtKey()) return;  // a key is no value
    const std::string path = StackPath(0);
    const Frame& top = stack_.back();
    SettingOrigins::Origin origin;
    origin.source = source_;
    origin.line = top.is_map && !top.keys.empty() ? top.keys.back().second : mark.line + 1;
    origin.is_map = is_map;
    origins_->Record(path, std::move(origin));
  }

  std::string source_;
  SettingOrigins* origins_;
  int documents_ = 0;
  std::vector<Frame> stack_;
};

}  // namespace

YAML::Node LoadYamlString(const std::string& text, const std::string& source, SettingOrigins* origins) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    StrictStructureHandler handler(source, origins);
    while (parser.HandleNextDocument(handler)) {
    }
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("malformed YAML in '" + source + "' at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

YAML::Node LoadYamlFile(const std::string& path, SettingOrigins* origins) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw ConfigError("cannot open file '" + path + "'");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw ConfigError("cannot open file '" + path + "'");
  if (size > kMaxSettingsFileBytes)
    throw ConfigError("file '" + path + "' is " + std::to_string(size) + " bytes; a settings file may hold at most " +
                      std::to_string(kMaxSettingsFileBytes));
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw ConfigError("cannot read file '" + path + "'");
  return LoadYamlString(text.str(), path, origins);
}

std::pair<std::string, std::string> SplitOverride(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set expects KEY=VALUE, got '" + CutValue(assignment) + "'");
  return {assignment.substr(0, eq), assignment.substr(eq + 1)};
}

void ApplyOverride(YAML::Node root, const std::string& dotted_path, const std::string& value) {
  if (!IsUtf8(dotted_path)) throw ConfigError("--set: a key that is not UTF-8 text");
  if (!IsUtf8(value)) throw ConfigError("--set " + dotted_path + ": the value is not UTF-8 text");
  std::vector<std::string> parts;
  std::stringstream in(dotted_path);
  for (std::string part; std::getline(in, part, '.');) {
    if (part.empty()) throw ConfigError("--set: malformed key '" + CutValue(dotted_path) + "'");
    parts.push_back(part);
  }
  YAML::Node node;
  node.reset(root);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (node[parts[i]] && !node[parts[i]].IsMap())
      throw ConfigError("--set " + CutValue(dotted_path) + ": '" + CutValue(parts[i]) + "' is not a group of settings");
    YAML::Node child = node[parts[i]];  // creates the map entry when absent
    if (!child.IsMap()) child = YAML::Node(YAML::NodeType::Map);
    node.reset(child);
  }
  YAML::Node parsed;
  try {
    parsed = LoadYamlString(value, "--set " + CutValue(dotted_path));
  } catch (const ConfigError& e) {
    throw ConfigError("--set " + CutValue(dotted_path) + ": cannot parse value '" + CutValue(value) + "': " + e.what());
  }
  if (node[parts.back()] && node[parts.back()].IsMap())
    throw ConfigError("--set " + CutValue(dotted_path) + ": is a group of settings, not a single value");
  node[parts.back()] = parsed;
}

void MergeInto(YAML::Node base, const YAML::Node& overlay) {
  if (!overlay.IsMap()) return;
  for (const auto& kv : overlay) {
    const std::string key = KeyText(kv.first, "");
    if (kv.second.IsMap() && base[key] && base[key].IsMap()) {
      MergeInto(base[key], kv.second);
    } else {
      base[key] = YAML::Clone(kv.second);
    }
  }
}

namespace {

// "a.b[2]" -> "a.b", "a.b" -> "a", "a" -> "".
std::string ParentPath(const std::string& path) {
  const auto cut = path.find_last_of(".[");
  return cut == std::string::npos ? std::string() : path.substr(0, cut);
}

bool IsPathChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '[' || c == ']';
}

}  // namespace

void SettingOrigins::Record(const std::string& path, Origin origin) { origins_[path] = std::move(origin); }

void SettingOrigins::ReplaceByOption(const std::string& path, const std::string& source) {
  for (auto it = origins_.lower_bound(path); it != origins_.end() && it->first.rfind(path, 0) == 0;) {
    const char next = it->first.size() > path.size() ? it->first[path.size()] : '\0';
    if (next == '\0' || next == '.' || next == '[') it = origins_.erase(it);
    else ++it;
  }
  Origin origin;
  origin.source = source;
  origin.covers_all = true;
  origins_[path] = std::move(origin);
}

void SettingOrigins::Graft(const std::string& prefix, const SettingOrigins& file) {
  for (const auto& [path, origin] : file.origins_) {
    const std::string full = prefix.empty() ? path : prefix + "." + path;
    bool overlaid = origins_.count(full) > 0;
    for (std::string above = ParentPath(full); !overlaid && above.size() > prefix.size(); above = ParentPath(above)) {
      const auto it = origins_.find(above);
      overlaid = it != origins_.end() && (!it->second.is_map || it->second.covers_all);
    }
    if (!overlaid) origins_[full] = origin;
  }
}

const SettingOrigins::Origin* SettingOrigins::Find(const std::string& path) const {
  if (const auto it = origins_.find(path); it != origins_.end()) return &it->second;
  // A list element or a key under a value an option gave whole, or an element of a list written in a file.
  for (std::string above = ParentPath(path); !above.empty(); above = ParentPath(above)) {
    const auto it = origins_.find(above);
    if (it == origins_.end()) continue;
    const bool element_of_list = !it->second.is_map && path[above.size()] == '[';
    if (it->second.covers_all || element_of_list) return &it->second;
    return nullptr;
  }
  return nullptr;
}

std::optional<std::string> SettingOrigins::Where(const std::string& path) const {
  const Origin* origin = Find(path);
  if (origin == nullptr) return std::nullopt;
  if (origin->line <= 0) return origin->source;
  return "'" + origin->source + "' line " + std::to_string(origin->line);
}

std::string SettingOrigins::Locate(const std::string& message) const {
  // The words of the message that name settings: runs of [A-Za-z0-9_.[]] starting with a letter (not after a '-',
  // as in "--set"), without a sentence's full stop. A word without '.' or '[' counts when it is a top-level value,
  // not a group, whose name may be a word of the sentence ("the controller's period").
  std::vector<std::pair<std::string, std::string>> places;
  int unplaced = 0;  // other dotted words: settings no file gave, or file names
  for (std::size_t i = 0; i < message.size();) {
    if (!std::isalpha(static_cast<unsigned char>(message[i])) ||
        (i > 0 && (IsPathChar(message[i - 1]) || message[i - 1] == '-'))) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < message.size() && IsPathChar(message[end])) ++end;
    std::string word = message.substr(i, end - i);
    i = end;
    while (!word.empty() && word.back() == '.') word.pop_back();
    if (std::count(word.begin(), word.end(), '[') != std::count(word.begin(), word.end(), ']'))
      word = word.substr(0, word.find('['));
    const bool dotted = word.find_first_of(".[") != std::string::npos;
    const Origin* origin = Find(word);
    if (origin == nullptr || (!dotted && origin->is_map)) {
      unplaced += dotted ? 1 : 0;
      continue;
    }
    const bool seen = std::any_of(places.begin(), places.end(), [&](const auto& p) { return p.first == word; });
    if (!seen && places.size() < 4) places.emplace_back(word, *Where(word));
  }
  if (places.empty()) return message;
  if (places.size() == 1 && unplaced == 0) return message + " (" + places[0].second + ")";
  std::string out = message + " (";
  for (std::size_t k = 0; k < places.size(); ++k) out += (k ? "; " : "") + places[k].first + ": " + places[k].second;
  return out + ")";
}

ConfigReader::ConfigReader(YAML::Node node, std::string path, nlohmann::json* resolved)
    : node_(std::move(node)),
      path_(std::move(path)),
      owned_resolved_(resolved ? nullptr : std::make_shared<nlohmann::json>()),
      resolved_(resolved ? resolved : owned_resolved_.get()) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    throw ConfigError((path_.empty() ? std::string("the file") : path_) + ": expected a map of settings, got " +
                      Describe(node_));
  if (resolved_ && !resolved_->is_object()) *resolved_ = nlohmann::json::object();
}

YAML::Node ConfigReader::Get(const std::string& key) {
  consumed_.push_back(key);
  if (!node_ || !node_.IsMap()) return YAML::Node();
  const YAML::Node& const_node = node_;
  return const_node[key];
}

bool ConfigReader::Has(const std::string& key) const {
  if (!node_ || !node_.IsMap()) return false;
  const YAML::Node& const_node = node_;
  return static_cast<bool>(const_node[key]);
}

void ConfigReader::Consume(const std::string& key) { consumed_.push_back(key); }

void ConfigReader::Read(const std::string& key, double* value) {
  const YAML::Node n = Get(key);
  if (n) {
    double parsed = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, parsed))
      throw ConfigError(FieldError(Path(key), "a number", Describe(n)));
    if (!std::isfinite(parsed)) throw ConfigError(FieldError(Path(key), "a finite number", Describe(n)));
    *value = parsed;
  }
  if (resolved_) (*resolved_)[key] = *value;
}

void ConfigReader::Read(const std::string& key, int* value) {
  const YAML::Node n = Get(key);
  if (n) {
    int parsed = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, parsed))
      throw ConfigError(FieldError(Path(key), "a whole number", Describe(n)));
    *value = parsed;
  }
  if (resolved_) (*resolved_)[key] = *value;
}

void ConfigReader::Read(const std::string& key, bool* value) {
  const YAML::Node n = Get(key);
  if (n) {
    bool parsed = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, parsed))
      throw ConfigError(FieldError(Path(key), "true or false", Describe(n)));
    *value = parsed;
  }
  if (resolved_) (*resolved_)[key] = *value;
}

void ConfigReader::Read(const std::string& key, std::string* value) {
  const YAML::Node n = Get(key);
  if (n) {
    if (!n.IsScalar()) throw ConfigError(FieldError(Path(key), "a text value", Describe(n)));
    *value = n.Scalar();
  }
  if (resolved_) (*resolved_)[key] = *value;
}

template <int N>
void ConfigReader::ReadVector(const std::string& key, Eigen::Matrix<double, N, 1>* value) {
  const YAML::Node n = Get(key);
  if (n) {
    if (!n.IsSequence() || n.size() != static_cast<std::size_t>(N))
      throw ConfigError(FieldError(Path(key), "a list of " + std::to_string(N) + " numbers", Describe(n)));
    for (int i = 0; i < N; ++i) {
      double parsed = 0.0;
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], parsed) || !std::isfinite(parsed))
        throw ConfigError(FieldError(ElementName(Path(key), i), "a finite number", Describe(n[i])));
      (*value)[i] = parsed;
    }
  }
  if (resolved_) (*resolved_)[key] = std::vector<double>(value->data(), value->data() + N);
}

void ConfigReader::Read(const std::string& key, Vec2* value) { ReadVector<2>(key, value); }
void ConfigReader::Read(const std::string& key, Vec3* value) { ReadVector<3>(key, value); }
void ConfigReader::Read(const std::string& key, Vec4* value) { ReadVector<4>(key, value); }

void ConfigReader::Read(const std::string& key, std::vector<double>* value) {
  const YAML::Node n = Get(key);
  if (n) {
    if (!n.IsSequence()) throw ConfigError(Path(key) + ": expected a list of numbers, got " + Describe(n));
    std::vector<double> parsed(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], parsed[i]) || !std::isfinite(parsed[i]))
        throw ConfigError(Path(key) + "[" + std::to_string(i) + "]: expected a finite number, got " +
                          Describe(n[i]));
    }
    *value = std::move(parsed);
  }
  if (resolved_) (*resolved_)[key] = *value;
}

void ConfigReader::Read(const std::string& key, std::vector<Vec3>* value) {
  const YAML::Node n = Get(key);
  if (n) {
    if (!n.IsSequence()) throw ConfigError(Path(key) + ": expected a list of [x, y, z] points, got " + Describe(n));
    std::vector<Vec3> parsed(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string at = Path(key) + "[" + std::to_string(i) + "]";
      if (!n[i].IsSequence() || n[i].size() != 3)
        throw ConfigError(at + ": expected a list of 3 numbers, got " + Describe(n[i]));
      for (std::size_t k = 0; k < 3; ++k) {
        double x = 0.0;
        if (!n[i][k].IsScalar() || !YAML::convert<double>::decode(n[i][k], x) || !std::isfinite(x))
          throw ConfigError(at + "[" + std::to_string(k) + "]: expected a finite number, got " + Describe(n[i][k]));
        parsed[i](static_cast<int>(k)) = x;
      }
    }
    *value = std::move(parsed);
  }
  if (resolved_) {
    nlohmann::json list = nlohmann::json::array();
    for (const Vec3& p : *value) list.push_back({p.x(), p.y(), p.z()});
    (*resolved_)[key] = list;
  }
}

ConfigReader ConfigReader::Child(const std::string& key) {
  YAML::Node n = Get(key);
  ConfigReader child(n ? n : YAML::Node(YAML::NodeType::Map), Path(key), &(*resolved_)[key]);
  child.owned_resolved_ = owned_resolved_;  // the child's record lives in this reader's
  return child;
}

std::vector<ConfigReader> ConfigReader::Items(const std::string& key) {
  const YAML::Node n = Get(key);
  std::vector<ConfigReader> items;
  if (!n || n.IsNull()) return items;
  if (!n.IsSequence()) throw ConfigError(FieldError(Path(key), "a list of maps", Describe(n)));
  // The record's array is sized first: its elements' addresses, held by the item readers, then stay put.
  nlohmann::json& list = (*resolved_)[key];
  list = nlohmann::json::array();
  for (std::size_t i = 0; i < n.size(); ++i) list.push_back(nlohmann::json::object());
  for (std::size_t i = 0; i < n.size(); ++i) {
    ConfigReader item(n[i], Path(key) + "[" + std::to_string(i) + "]", &list[i]);
    item.owned_resolved_ = owned_resolved_;
    items.push_back(std::move(item));
  }
  return items;
}

namespace {

bool IsFieldChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; }

// A dotted path "a.b.c" of a leaf of `record`.
bool IsRecordedLeaf(const nlohmann::json& record, const std::string& dotted) {
  const nlohmann::json* node = &record;
  std::stringstream in(dotted);
  for (std::string part; std::getline(in, part, '.');) {
    if (part.empty() || !node->is_object() || !node->contains(part)) return false;
    node = &(*node)[part];
  }
  return !node->is_object();
}

}  // namespace

std::string RenameFields(const std::string& message, const std::vector<std::pair<std::string, std::string>>& renames) {
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    if (!IsFieldChar(message[i]) || (i > 0 && IsFieldChar(message[i - 1]))) {
      out += message[i++];
      continue;
    }
    std::size_t end = i;
    while (end < message.size() && IsFieldChar(message[end])) ++end;
    std::string word = message.substr(i, end - i);
    while (!word.empty() && word.back() == '.') word.pop_back();
    const std::size_t length = word.size();
    for (const auto& [from, to] : renames) {
      const bool prefix = !from.empty() && from.back() == '.';
      if (word == from || (prefix && word.rfind(from, 0) == 0)) {
        word = to + word.substr(from.size());
        break;
      }
    }
    out += word;
    i += length;  // a sentence's full stop is copied as it stands
  }
  return out;
}

std::string ConfigReader::Qualify(const std::string& message) const {
  if (path_.empty()) return message;
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    if (!IsFieldChar(message[i]) || (i > 0 && (IsFieldChar(message[i - 1]) || message[i - 1] == ']'))) {
      out += message[i++];
      continue;
    }
    std::size_t end = i;
    while (end < message.size() && IsFieldChar(message[end])) ++end;
    std::string word = message.substr(i, end - i);
    while (!word.empty() && word.back() == '.') word.pop_back();  // the full stop of a sentence
    if (!word.empty() && std::isalpha(static_cast<unsigned char>(word[0])) && IsRecordedLeaf(*resolved_, word))
      out += path_ + ".";
    out += word;
    i += word.size();
  }
  return out;
}

void ConfigReader::Fail(const std::string& message) const { throw ConfigError(Qualify(message)); }

namespace {

// Optimal string alignment distance (Levenshtein with adjacent transpositions): a typo's usual shapes, a letter
// dropped, added, changed or two swapped, each cost 1.
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace

std::optional<std::string> ClosestKey(const std::string& key, const std::vector<std::string>& known) {
  // Close: at most 2 edits, and fewer than a third of the key's letters (so `x` is not "did you mean `y`"). A key
  // far longer than any setting's name is no typo (and its distance table would take memory in proportion).
  if (key.size() > 4 * kMessageValueChars) return std::nullopt;
  const std::size_t limit = std::min<std::size_t>(2, std::max<std::size_t>(1, key.size() / 3));
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  bool tie = false;
  for (const std::string& candidate : known) {
    if (candidate == key) continue;
    const std::size_t distance = EditDistance(key, candidate);
    if (distance < best_distance) {
      best = candidate;
      best_distance = distance;
      tie = false;
    } else if (distance == best_distance && best && *best != candidate) {
      tie = true;
    }
  }
  if (tie) return std::nullopt;  // two keys equally close: naming one would be a guess
  return best;
}

void ConfigReader::Finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = KeyText(kv.first, path_);
    if (std::find(consumed_.begin(), consumed_.end(), key) == consumed_.end()) {
      const std::optional<std::string> close = ClosestKey(key, consumed_);
      throw ConfigError("unknown setting '" + CutValue(Path(key)) + "'" +
                        (close ? " (did you mean '" + Path(*close) + "'?)" : std::string()));
    }
  }
}

}  // namespace helitrack::io
