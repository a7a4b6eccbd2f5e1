// `--search KEY=LOW:HIGH[:log]`: the searched settings (docs/tuning.md).
#include "helitrack/tune/tune.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/range_option.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/statistics.hpp"

#include "tune_internal.hpp"

namespace helitrack::tune {

SearchParameter ParseSearch(const std::string& text) {
  io::RangeOptionRules rules;
  rules.option = "--search";
  rules.example = "outer.horizontal.input_weight=1:100:log";
  rules.log_allowed = true;
  rules.empty_allowed = false;
  const io::RangeOption range = io::ParseRangeOption(text, rules);
  SearchParameter p;
  p.text = text;
  std::string key = range.key;
  if (key.rfind("controller.", 0) == 0) key = key.substr(11);
  const std::size_t bracket = key.find('[');
  if (bracket != std::string::npos) {
    if (key.back() != ']' || bracket == 0)
      throw io::ConfigError("--search " + key + ": element indices are written KEY[i] or KEY[i,j]");
    std::stringstream list(key.substr(bracket + 1, key.size() - bracket - 2));
    std::string item;
    while (std::getline(list, item, ',')) {
      const bool digits = !item.empty() && std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!digits || item.size() > 6) throw io::ConfigError("--search " + key + ": '" + item + "' is not an element index");
      p.indices.push_back(static_cast<std::size_t>(std::stoul(item)));
    }
    if (p.indices.empty()) throw io::ConfigError("--search " + key + ": no element index between the brackets");
    key = key.substr(0, bracket);
  }
  p.key = key;
  p.low = range.low;
  p.high = range.high;
  p.log = range.log;
  return p;
}

}  // namespace helitrack::tune
