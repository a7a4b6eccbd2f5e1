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

namespace helitrack::tune {
namespace {

namespace fs = std::filesystem;

std::string FormatValue(double v, bool integer) {
  // Integers as integers; other numbers in the shortest form that reads back to the same double.
  return integer ? fmt::format("{}", static_cast<long long>(std::llround(v))) : io::FormatExactNumber(v);
}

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

// Recovery time with "never recovered" counted as the rest of the flight.
double RecoveryOrRest(const RunMetrics& m, double time_after_onset_s) {
  return m.recovery_time_s ? *m.recovery_time_s : time_after_onset_s;
}

double Ratio(double candidate, double reference, double floor) { return candidate / std::max(reference, floor); }

}  // namespace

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

void SetWeight(const std::string& assignment, ObjectiveWeights* w) {
  const std::size_t eq = assignment.find('=');
  const std::string name = assignment.substr(0, eq);
  if (eq == std::string::npos) throw io::ConfigError("--weight '" + assignment + "': expected NAME=VALUE");
  const double value = io::ParseFiniteNumber(assignment.substr(eq + 1), "--weight " + name);
  const std::map<std::string, double*> fields = {
      {"rms_last10s", &w->rms_last10s},       {"peak_after_gust", &w->peak_after_gust}, {"recovery", &w->recovery},
      {"travel", &w->travel},                 {"saturation", &w->saturation},
      {"outside_limits", &w->outside_limits}, {"failure", &w->failure},                 {"tail_weight", &w->tail_weight},
      {"tail_quantile", &w->tail_quantile}};
  const auto it = fields.find(name);
  if (it == fields.end()) {
    std::string known;
    for (const auto& entry : fields) {
      if (!known.empty()) known.append(", ");
      known.append(entry.first);
    }
    throw io::ConfigError("--weight " + name + ": unknown weight (known: " + known + ")");
  }
  if (value < 0.0) throw io::ConfigError(fmt::format("--weight {}: must not be negative, got {}", name, value));
  if (name == "tail_quantile" && value > 1.0)
    throw io::ConfigError(fmt::format("--weight tail_quantile: a quantile lies in [0, 1], got {}", value));
  *it->second = value;
}

nlohmann::json WeightsToJson(const ObjectiveWeights& w) {
  return {{"rms_last10s", w.rms_last10s},   {"peak_after_gust", w.peak_after_gust}, {"recovery", w.recovery},
          {"travel", w.travel},             {"saturation", w.saturation},           {"outside_limits", w.outside_limits},
          {"failure", w.failure},           {"tail_weight", w.tail_weight},         {"tail_quantile", w.tail_quantile}};
}

double FlightScore(const RunMetrics& c, const RunMetrics& r, const ObjectiveWeights& w, bool gust,
                   double time_after_onset_s) {
  if (c.failed) return w.failure;
  // Floors keep a near-perfect reference from making the ratio explode: 0.1 mm, 1 mm, 50 ms.
  double weighted = w.rms_last10s * Ratio(c.rms_pos_error_last10s_m, r.rms_pos_error_last10s_m, 1e-4);
  double total = w.rms_last10s;
  if (gust) {
    weighted += w.peak_after_gust *
                Ratio(c.max_pos_error_after_gust_m.value_or(0.0), r.max_pos_error_after_gust_m.value_or(0.0), 1e-3);
    weighted += w.recovery *
                Ratio(RecoveryOrRest(c, time_after_onset_s), RecoveryOrRest(r, time_after_onset_s), 0.05);
    total += w.peak_after_gust + w.recovery;
  }
  const double travel = 0.25 * (Ratio(c.thrust_main.travel_per_s, r.thrust_main.travel_per_s, 1e-6) +
                                Ratio(c.thrust_tail.travel_per_s, r.thrust_tail.travel_per_s, 1e-6) +
                                Ratio(c.tilt_lon.travel_per_s, r.tilt_lon.travel_per_s, 1e-6) +
                                Ratio(c.tilt_lat.travel_per_s, r.tilt_lat.travel_per_s, 1e-6));
  weighted += w.travel * travel;
  total += w.travel;
  double score = total > 0.0 ? weighted / total : 0.0;
  // Saturation against the reference's (so that the reference scores 1); leaving the limits is absolute.
  score += w.saturation * (c.saturated_fraction - r.saturated_fraction);
  if (!c.inputs_within_limits) score += w.outside_limits;
  return score;
}

TunePlan TunePlan::Prepare(const TuneSettings& s, int jobs) {
  if (s.controller_file.empty()) throw io::ConfigError("--controller: give the base controller file");
  if (s.scenario_files.empty()) throw io::ConfigError("--scenarios: give at least one training scenario");
  if (s.search.empty()) throw io::ConfigError("--search: give at least one KEY=LOW:HIGH[:log]");
  if (s.samples < 0) throw io::ConfigError("--samples must be >= 1, got " + std::to_string(s.samples));
  if (s.scales.empty() && s.samples > 1)
    throw io::ConfigError("--samples " + std::to_string(s.samples) +
                          ": without --scale every sample is the same flight; give --scale or --samples 1");
  if (!(s.global_fraction >= 0.0 && s.global_fraction <= 1.0))
    throw io::ConfigError(fmt::format("--global-fraction must lie in [0, 1], got {}", s.global_fraction));
  TunePlan plan;
  plan.settings = s;
  if (plan.settings.samples == 0) plan.settings.samples = s.scales.empty() ? 1 : 4;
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
    if (s.scales.empty()) {
      t.sample_overrides.push_back(s.overrides);
    } else {
      study::RobustnessSettings rs;
      rs.scenario_file = file;
      rs.scales = s.scales;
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
  return {{"controller", settings.controller_file},
          {"reference", settings.reference_file.empty() ? settings.controller_file : settings.reference_file},
          {"parameters", params},
          {"scenarios", scen},
          {"scales", settings.scales},
          {"samples", samples_per_scenario},
          {"budget", settings.budget},
          {"seed", settings.seed},
          {"overrides", settings.overrides},
          {"global_fraction", settings.global_fraction},
          {"objective", WeightsToJson(settings.weights)}};
}

void Evaluator::Fly(const std::string& context, const std::function<void(study::FlightOutcome&&)>& on_done) const {
  std::vector<std::size_t> todo(plan_.FlightCount());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  const study::FlightFactory make = plan_.FactoryOf(context);
  if (executor_) {
    executor_(context, make, todo, runner_, on_done);
  } else {
    study::RunFlights(make, todo, runner_, on_done);
  }
}

Evaluator::Evaluator(const TunePlan& plan, const study::RunnerOptions& runner, BatchExecutor executor)
    : plan_(plan), runner_(runner), executor_(std::move(executor)) {
  runner_.keep_results = false;
  runner_.after_flight = nullptr;
  reference_.resize(plan.FlightCount());
  Fly(TunePlan::BatchContext({}, true), [&](study::FlightOutcome&& o) { reference_[o.record.index] = o.record; });
  for (std::size_t i = 0; i < reference_.size(); ++i) {
    if (reference_[i].metrics.failed) {
      const auto& t = plan.scenarios[i / plan.samples_per_scenario];
      throw io::ConfigError(fmt::format("--reference: the reference controller fails {} sample {} ({}); choose "
                                        "another reference or narrower --scale ranges",
                                        t.name, i % plan.samples_per_scenario, reference_[i].failure_reason));
    }
  }
  runner_.progress = nullptr;  // the reference flights are the only ones worth a progress line
}

CandidateScore Evaluator::Score(const std::vector<double>& values) const {
  const std::vector<std::string> overrides = plan_.Overrides(values);
  std::vector<double> scores(plan_.FlightCount(), 0.0);
  CandidateScore result;
  const ObjectiveWeights& w = plan_.settings.weights;
  // The controller's refusal of the candidate's settings is found here, on this process, before any flight: the
  // same message whichever process would have flown the flight. Only that refusal is a rejected candidate; an error
  // while the batch flies (the runner, an MPI rank, a write) is not the candidate's and ends the tuning.
  bool refused = false;
  try {
    (void)plan_.MakeFlight(0, overrides, false);
  } catch (const io::ConfigError& e) {
    refused = true;
    result.rejected = e.what();
  } catch (const std::invalid_argument& e) {  // a settings constructor's refusal
    refused = true;
    result.rejected = e.what();
  }
  if (refused) {
    result.failed_flights = static_cast<int>(plan_.FlightCount());
    std::fill(scores.begin(), scores.end(), w.failure);
  } else {
    Fly(TunePlan::BatchContext(overrides, false), [&](study::FlightOutcome&& o) {
      const std::size_t i = o.record.index;
      const auto& t = plan_.scenarios[i / plan_.samples_per_scenario];
      scores[i] = FlightScore(o.record.metrics, reference_[i].metrics, w, t.gust, t.time_after_onset_s);
      if (o.record.metrics.failed) ++result.failed_flights;
    });
  }
  double sum = 0.0;
  for (double v : scores) sum += v;  // index order: the same sum whatever the threads
  result.mean = sum / static_cast<double>(scores.size());
  result.tail = Quantile(scores, w.tail_quantile);
  result.objective = result.mean + w.tail_weight * result.tail;
  return result;
}

TuneResult RunTune(const TunePlan& plan, const Evaluator& evaluator,
                   const std::function<void(const TuneResult& so_far, bool improved)>& on_evaluation,
                   const std::function<bool()>& stop_requested) {
  TuneResult result;
  std::map<std::vector<double>, CandidateScore> scored;
  double best = std::numeric_limits<double>::infinity();
  const UnitObjective objective = [&](const std::vector<double>& unit, Stage stage) {
    HistoryRow row;
    row.evaluation = static_cast<int>(result.history.size()) + 1;
    row.stage = stage;
    row.values = plan.Values(unit);
    const auto it = scored.find(row.values);
    row.cached = it != scored.end();
    row.score = row.cached ? it->second : evaluator.Score(row.values);
    if (!row.cached) scored.emplace(row.values, row.score);
    const bool improved = row.score.objective < best;
    if (improved) {
      best = row.score.objective;
      result.best_values = row.values;
      result.best_score = row.score;
    }
    if (stage == Stage::kStart) result.start_score = row.score;
    row.best_so_far = best;
    result.history.push_back(row);
    if (on_evaluation) on_evaluation(result, improved);
    return row.score.objective;
  };
  OptimiserSettings o;
  o.budget = plan.settings.budget;
  o.seed = plan.settings.seed;
  o.global_fraction = plan.settings.global_fraction;
  result.optimiser = Minimise(plan.Dimension(), plan.StartPoint(), objective, o, stop_requested);
  return result;
}

std::string HistoryCsv(const TunePlan& plan, const std::vector<HistoryRow>& rows) {
  std::string csv = "evaluation,stage";
  for (const SearchParameter& p : plan.parameters) {
    csv.push_back(',');
    csv.append(p.text, 0, p.text.find('='));
  }
  csv += ",objective,mean,tail,failed_flights,cached,best_so_far,rejected\n";
  for (const HistoryRow& r : rows) {
    csv += fmt::format("{},{}", r.evaluation, StageName(r.stage));
    for (std::size_t i = 0; i < r.values.size(); ++i) {
      csv.push_back(',');
      csv.append(FormatValue(r.values[i], plan.parameters[i].integer));
    }
    std::string rejected = r.score.rejected;
    std::replace(rejected.begin(), rejected.end(), '"', '\'');
    std::replace(rejected.begin(), rejected.end(), '\n', ' ');
    csv += fmt::format(",{},{},{},{},{},{},\"{}\"\n", r.score.objective, r.score.mean,
                       r.score.tail, r.score.failed_flights, r.cached ? 1 : 0, r.best_so_far, rejected);
  }
  return csv;
}

std::string ConvergenceSvg(const std::vector<HistoryRow>& rows, const std::string& title) {
  constexpr double kW = 640, kH = 400, kLeft = 70, kRight = 20, kTop = 40, kBottom = 50;
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{2}\" y=\"22\" font-size=\"14\">{3}</text>\n",
      kW, kH, kLeft, title);
  if (rows.empty()) return svg + "</svg>\n";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const HistoryRow& r : rows) {
    lo = std::min({lo, r.best_so_far, r.score.objective});
    hi = std::max(hi, std::min(r.score.objective, 4.0 * rows.front().score.objective));  // failures off the chart
  }
  hi = std::max(hi, lo * (1.0 + 1e-9) + 1e-12);
  const double n = std::max<double>(1.0, static_cast<double>(rows.size()));
  const auto x = [&](double k) { return kLeft + (kW - kLeft - kRight) * (k - 1.0) / std::max(1.0, n - 1.0); };
  const auto y = [&](double v) { return kTop + (kH - kTop - kBottom) * (1.0 - (std::min(v, hi) - lo) / (hi - lo)); };
  svg += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"black\"/>\n", kLeft, kH - kBottom,
                     kW - kRight);
  svg += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"black\"/>\n", kLeft, kTop, kH - kBottom);
  for (int t = 0; t <= 4; ++t) {
    const double v = lo + (hi - lo) * t / 4.0;
    svg += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{:.3g}</text>\n", kLeft - 6, y(v) + 4, v);
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">evaluation (1 to {})</text>\n",
                     (kLeft + kW - kRight) / 2, kH - 15, rows.size());
  svg += fmt::format("<text x=\"16\" y=\"{:.1f}\" transform=\"rotate(-90 16 {:.1f})\" text-anchor=\"middle\">"
                     "objective</text>\n", (kTop + kH - kBottom) / 2, (kTop + kH - kBottom) / 2);
  for (const HistoryRow& r : rows) {
    const char* colour = r.stage == Stage::kLocal ? "#d62728" : r.stage == Stage::kGlobal ? "#1f77b4" : "black";
    svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" fill=\"{}\" fill-opacity=\"0.5\"/>\n",
                       x(r.evaluation), y(r.score.objective), colour);
  }
  std::string path;
  for (const HistoryRow& r : rows) path += fmt::format("{}{:.1f},{:.1f} ", path.empty() ? "M" : "L", x(r.evaluation), y(r.best_so_far));
  svg += "<path d=\"" + path + "\" fill=\"none\" stroke=\"black\" stroke-width=\"2\"/>\n";
  svg += fmt::format("<text x=\"{}\" y=\"{}\">line: best so far; dots: each evaluation (blue global, red local)"
                     "</text>\n</svg>\n", kLeft + 10, kTop + 14);
  return svg;
}

}  // namespace helitrack::tune
