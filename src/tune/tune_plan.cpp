// The resolved tuning problem: scenarios, samples and parameters checked; a candidate as overrides and as the tuned controller file.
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
#include "helitrack/io/work_limits.hpp"
#include "helitrack/math/statistics.hpp"

#include "tune_internal.hpp"

namespace helitrack::tune {
namespace {

using detail::FormatValue;

// The node at a dotted path of the resolved controller, or nullptr.
const nlohmann::json* Find(const nlohmann::json& root, const std::string& key) {
  const nlohmann::json* node = &root;
  std::stringstream path(key);
  std::string part;
  while (std::getline(path, part, '.')) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
  }
  return node;
}

}  // namespace

void CheckTuneWork(const TunePlan& plan, const std::string& lift) {
  const TuneSettings& s = plan.settings;
  for (const auto& t : plan.scenarios) {
    const io::Scenario sc = io::LoadScenario(t.file, {s.overrides, s.controller_file});
    io::CheckStudyLimits(sc, static_cast<double>(plan.samples_per_scenario) * (s.budget + 1) * plan.scenarios.size(),
                         "budget x samples x scenarios", lift);
  }
}

TunePlan TunePlan::Prepare(const TuneSettings& s, int jobs) {
  if (s.controller_file.empty()) throw io::ConfigError("--controller: give the base controller file");
  if (s.scenario_files.empty()) throw io::ConfigError("--scenarios: give at least one training scenario");
  if (s.search.empty()) throw io::ConfigError("--search: give at least one KEY=LOW:HIGH[:log]");
  if (s.samples < 0) throw io::ConfigError("--samples must be >= 1, got " + std::to_string(s.samples));
  const bool sampled = !s.scales.empty() || !s.draws.empty();
  if (!sampled && s.samples > 1)
    throw io::ConfigError("--samples " + std::to_string(s.samples) +
                          ": without --scale or --draw every sample is the same flight; give --scale or --samples 1");
  if (!(s.global_fraction >= 0.0 && s.global_fraction <= 1.0))
    throw io::ConfigError(fmt::format("--global-fraction must lie in [0, 1], got {}", s.global_fraction));
  TunePlan plan;
  plan.settings = s;
  if (plan.settings.samples == 0) plan.settings.samples = sampled ? 4 : 1;
  std::set<std::string> seen;
  for (const std::string& text : s.search) {
    SearchParameter p = ParseSearch(text);
    const std::vector<std::size_t> elements = p.indices.empty() ? std::vector<std::size_t>{0} : p.indices;
    for (std::size_t i : elements) {
      const std::string id = p.indices.empty() ? p.key : p.key + "[" + std::to_string(i) + "]";
      if (!seen.insert(id).second) throw io::ConfigError("--search " + id + ": searched twice");
    }
    plan.parameters.push_back(std::move(p));
  }
  if (s.budget < static_cast<int>(plan.parameters.size()) + 1) {
    throw io::ConfigError(fmt::format("--budget {}: searching {} parameters needs at least {} evaluations (the start "
                                      "point and one per parameter)",
                                      s.budget, plan.parameters.size(), plan.parameters.size() + 1));
  }
  std::set<std::string> inputs;
  for (std::size_t k = 0; k < s.scenario_files.size(); ++k) {
    const std::string& file = s.scenario_files[k];
    const io::Scenario base = io::LoadScenario(file, {s.overrides, s.controller_file});
    if (!s.reference_file.empty()) {
      const io::Scenario ref = io::LoadScenario(file, {s.overrides, s.reference_file});
      inputs.insert(ref.input_files.begin(), ref.input_files.end());
    }
    inputs.insert(base.input_files.begin(), base.input_files.end());
    if (k == 0) plan.base_controller = base.resolved["controller"];
    TrainingScenario t;
    t.file = file;
    t.name = base.name;
    t.design_vehicle = base.design_vehicle;
    const GustSettings& g = base.simulation.gust;
    t.gust = g.enabled && g.onset_s <= base.simulation.duration_s;
    t.time_after_onset_s = t.gust ? base.simulation.duration_s - g.onset_s : 0.0;
    if (!sampled) {
      t.sample_overrides.push_back(s.overrides);
    } else {
      study::RobustnessSettings rs;
      rs.scenario_file = file;
      rs.scales = s.scales;
      rs.draws = s.draws;
      rs.samples = plan.settings.samples;
      rs.seed = s.seed;
      rs.controller_files = {s.controller_file};
      if (!s.reference_file.empty()) rs.controller_files.push_back(s.reference_file);
      rs.overrides = s.overrides;
      const study::RobustnessPlan samples = study::RobustnessPlan::Prepare(rs, jobs);
      for (const study::RobustnessSample& sample : samples.samples) t.sample_overrides.push_back(sample.overrides);
    }
    plan.scenarios.push_back(std::move(t));
  }
  plan.samples_per_scenario = plan.scenarios.front().sample_overrides.size();
  plan.input_files.assign(inputs.begin(), inputs.end());
  // Every key must be a number (or a list of numbers) of the base controller, resolved.
  for (SearchParameter& p : plan.parameters) {
    const std::string display = "--search " + p.text.substr(0, p.text.find('='));
    const nlohmann::json* node = Find(plan.base_controller, p.key);
    if (!node) throw io::ConfigError(display + ": the controller has no setting '" + p.key + "'");
    const nlohmann::json* element = node;
    if (p.indices.empty()) {
      if (!node->is_number()) throw io::ConfigError(display + ": not a number (it is " + node->dump() + ")");
    } else {
      if (!node->is_array()) throw io::ConfigError(display + ": not a list (it is " + node->dump() + ")");
      for (std::size_t i : p.indices) {
        if (i >= node->size())
          throw io::ConfigError(fmt::format("{}: index {} beyond the list's {} elements", display, i, node->size()));
        if (!(*node)[i].is_number()) throw io::ConfigError(fmt::format("{}: element {} is not a number", display, i));
      }
      element = &(*node)[p.indices.front()];
    }
    p.integer = element->is_number_integer();
    p.base = std::clamp(element->get<double>(), p.low, p.high);
    if (p.integer && std::ceil(p.low) > std::floor(p.high))
      throw io::ConfigError(fmt::format("{}: a whole-number setting, but no whole number lies in [{}, {}]", display,
                                        p.low, p.high));
  }
  // The candidate overrides must load (e.g. a list written back whole): try the start point on the first flight.
  (void)plan.MakeFlight(0, plan.Overrides(plan.Values(plan.StartPoint())), false);
  return plan;
}

std::vector<double> TunePlan::Values(const std::vector<double>& u) const {
  std::vector<double> values(parameters.size());
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const SearchParameter& p = parameters[i];
    const double t = std::clamp(u[i], 0.0, 1.0);
    double v = p.log ? std::exp(std::log(p.low) + t * (std::log(p.high) - std::log(p.low))) : p.low + t * (p.high - p.low);
    if (p.integer) {
      v = std::clamp(std::round(v), std::ceil(p.low), std::floor(p.high));
    } else {
      // Six significant digits: finer differences in a gain do not show in a flight, and the start point maps
      // back to the base controller's value exactly (not 19.999999999999996 through the log).
      v = std::clamp(std::stod(fmt::format("{:.6g}", v)), p.low, p.high);
    }
    values[i] = v;
  }
  return values;
}

std::vector<double> TunePlan::StartPoint() const {
  std::vector<double> u(parameters.size());
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const SearchParameter& p = parameters[i];
    u[i] = p.log ? (std::log(p.base) - std::log(p.low)) / (std::log(p.high) - std::log(p.low))
                 : (p.base - p.low) / (p.high - p.low);
    u[i] = std::clamp(u[i], 0.0, 1.0);
  }
  return u;
}

std::vector<std::string> TunePlan::Overrides(const std::vector<double>& values) const {
  // Lists are written back whole: the base list with the searched elements replaced, in the order of --search.
  std::map<std::string, nlohmann::json> lists;
  std::vector<std::string> order;
  std::vector<std::string> overrides;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const SearchParameter& p = parameters[i];
    if (p.indices.empty()) {
      overrides.push_back("controller." + p.key + "=" + FormatValue(values[i], p.integer));
      continue;
    }
    if (!lists.count(p.key)) {
      lists[p.key] = *Find(base_controller, p.key);
      order.push_back(p.key);
    }
    for (std::size_t index : p.indices) lists[p.key][index] = p.integer ? nlohmann::json(std::llround(values[i]))
                                                                        : nlohmann::json(values[i]);
  }
  for (const std::string& key : order) {
    std::string text = "[";
    const nlohmann::json& list = lists[key];
    for (std::size_t i = 0; i < list.size(); ++i) {
      text += i ? ", " : "";
      text += list[i].is_number_integer() ? FormatValue(list[i].get<double>(), true)
                                          : FormatValue(list[i].get<double>(), false);
    }
    overrides.push_back("controller." + key + "=" + text + "]");
  }
  return overrides;
}

study::Flight TunePlan::MakeFlight(std::size_t index, const std::vector<std::string>& candidate, bool reference) const {
  const TrainingScenario& t = scenarios[index / samples_per_scenario];
  std::vector<std::string> overrides = t.sample_overrides[index % samples_per_scenario];
  const std::string& file =
      reference && !settings.reference_file.empty() ? settings.reference_file : settings.controller_file;
  if (!reference) overrides.insert(overrides.end(), candidate.begin(), candidate.end());
  return study::Flight{io::LoadScenario(t.file, {overrides, file}), t.design_vehicle};
}

std::string TunePlan::BatchContext(const std::vector<std::string>& candidate, bool reference) {
  return nlohmann::json{{"reference", reference}, {"overrides", candidate}}.dump();
}

study::FlightFactory TunePlan::FactoryOf(const std::string& context) const {
  const nlohmann::json j = nlohmann::json::parse(context);
  const bool reference = j.at("reference").get<bool>();
  const std::vector<std::string> candidate = j.at("overrides").get<std::vector<std::string>>();
  return [this, reference, candidate](std::size_t i) { return MakeFlight(i, candidate, reference); };
}

std::string TunePlan::TunedControllerYaml(const std::vector<double>& values) const {
  YAML::Node root = YAML::LoadFile(settings.controller_file);
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const SearchParameter& p = parameters[i];
    std::vector<std::string> parts;
    std::stringstream path(p.key);
    std::string part;
    while (std::getline(path, part, '.')) parts.push_back(part);
    // yaml-cpp nodes are handles: walk down, creating maps for keys the file leaves to their defaults.
    std::vector<YAML::Node> chain{root};
    for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
      YAML::Node child = chain.back()[parts[k]];
      if (!child.IsMap()) child = YAML::Node(YAML::NodeType::Map);
      chain.back()[parts[k]] = child;
      chain.push_back(chain.back()[parts[k]]);
    }
    YAML::Node parent = chain.back();
    const std::string& leaf = parts.back();
    const auto scalar = [&](double v) { return YAML::Node(FormatValue(v, p.integer)); };
    if (p.indices.empty()) {
      parent[leaf] = scalar(values[i]);
    } else {
      YAML::Node list = parent[leaf];
      if (!list.IsSequence()) {  // left to its default in the file: write the resolved list
        list = YAML::Node(YAML::NodeType::Sequence);
        for (const nlohmann::json& v : *Find(base_controller, p.key))
          list.push_back(YAML::Node(FormatValue(v.get<double>(), v.is_number_integer())));
      }
      for (std::size_t index : p.indices) list[index] = scalar(values[i]);
      list.SetStyle(YAML::EmitterStyle::Flow);
      parent[leaf] = list;
    }
  }
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

nlohmann::json TunePlan::Identity() const {
  nlohmann::json params = nlohmann::json::array();
  for (const SearchParameter& p : parameters)
    params.push_back({{"search", p.text}, {"key", p.key}, {"indices", p.indices}, {"low", p.low}, {"high", p.high},
                      {"log", p.log}, {"integer", p.integer}, {"base", p.base}});
  nlohmann::json scen = nlohmann::json::array();
  for (const TrainingScenario& t : scenarios) scen.push_back({{"file", t.file}, {"name", t.name}, {"gust", t.gust}});
  nlohmann::json identity = {{"controller", settings.controller_file},
          {"reference", settings.reference_file.empty() ? settings.controller_file : settings.reference_file},
          {"parameters", params},
          {"scenarios", scen},
          {"scales", settings.scales},
          {"samples", samples_per_scenario},
          {"budget", settings.budget},
          {"seed", settings.seed},
          {"overrides", settings.overrides},
          {"global_fraction", settings.global_fraction},
          {"objective", WeightsToJson(settings.weights)},
          {"margin_requirements", {{"min_gain_margin_db", settings.margins.min_gain_margin_db},
                                   {"min_phase_margin_deg", settings.margins.min_phase_margin_deg},
                                   {"min_delay_margin_s", settings.margins.min_delay_margin_s}}}};
  if (!settings.draws.empty()) identity["draws"] = settings.draws;  // only with --draw: older identities unchanged
  return identity;
}

}  // namespace helitrack::tune
