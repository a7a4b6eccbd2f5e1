// summary.json: the metrics and the timing as JSON, both ways, and the run's summary document (results_io.hpp).
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "helitrack/io/results_io.hpp"

namespace helitrack::io {

namespace {

nlohmann::json OptionalNumber(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

}  // namespace

nlohmann::json MetricsToJson(const RunMetrics& m) {
  nlohmann::json j;
  j["rms_pos_error_m"] = m.rms_pos_error_m;
  j["max_pos_error_m"] = m.max_pos_error_m;
  j["rms_pos_error_last10s_m"] = m.rms_pos_error_last10s_m;
  j["max_pos_error_after_gust_m"] = OptionalNumber(m.max_pos_error_after_gust_m);
  j["recovery_time_s"] = OptionalNumber(m.recovery_time_s);
  j["gust_peak_bound_m"] = OptionalNumber(m.gust_peak_bound_m);
  j["gust_peak_ratio"] = OptionalNumber(m.gust_peak_ratio);
  j["max_abs_a_rad"] = m.max_abs_a_rad;
  j["max_abs_b_rad"] = m.max_abs_b_rad;
  j["T_M_min_N"] = m.T_M_min_N;
  j["T_M_max_N"] = m.T_M_max_N;
  j["T_T_min_N"] = m.T_T_min_N;
  j["T_T_max_N"] = m.T_T_max_N;
  j["saturated_fraction"] = m.saturated_fraction;
  // Tracking cost per input (sim/metrics.hpp InputCost), in the input's unit.
  const auto cost = [](const InputCost& c, const char* unit) {
    return nlohmann::json{{std::string("rms_from_trim_") + unit, c.rms_from_trim},
                          {std::string("travel_") + unit + "_per_s", c.travel_per_s},
                          {"on_limit_fraction", c.on_limit_fraction}};
  };
  j["input_cost"] = {{"T_M", cost(m.thrust_main, "N")},
                     {"T_T", cost(m.thrust_tail, "N")},
                     {"a", cost(m.tilt_lon, "rad")},
                     {"b", cost(m.tilt_lat, "rad")}};
  j["inputs_within_limits"] = m.inputs_within_limits;
  j["all_finite"] = m.all_finite;
  j["failed"] = m.failed;
  if (m.estimation) {  // sensing active (docs/sensing.md)
    const EstimationMetrics& e = *m.estimation;
    const EstimatorCounters& c = e.counters;
    j["estimation"] = {
        {"position_rms_ned_m", {e.position_rms_m.x(), e.position_rms_m.y(), e.position_rms_m.z()}},
        {"position_rms_m", e.position_rms_norm_m},
        {"position_rms_last10s_ned_m",
         {e.position_rms_last10s_m.x(), e.position_rms_last10s_m.y(), e.position_rms_last10s_m.z()}},
        {"velocity_rms_mps", e.velocity_rms_mps},
        {"attitude_rms_rad", e.attitude_rms_rad},
        {"raw_gnss_position_rms_ned_m",
         {e.raw_gnss_position_rms_m.x(), e.raw_gnss_position_rms_m.y(), e.raw_gnss_position_rms_m.z()}},
        {"dead_reckoning_fraction", e.dead_reckoning_fraction},
        {"failsafe_fraction", e.failsafe_fraction},
        {"failsafe_engagements", e.failsafe_engagements},
        {"gnss_position_fused", c.gnss_position_fused},
        {"gnss_position_rejected", c.gnss_position_rejected},
        {"gnss_velocity_fused", c.gnss_velocity_fused},
        {"gnss_velocity_rejected", c.gnss_velocity_rejected},
        {"heading_fused", c.heading_fused},
        {"heading_rejected", c.heading_rejected},
        {"baro_fused", c.baro_fused},
        {"baro_rejected", c.baro_rejected},
        {"late_dropped", c.late_dropped},
        {"resets", c.resets},
        {"imu_clipped", c.imu_clipped},
        {"position_error_max_m", e.position_error_max_m},
        {"position_normalised_error_max", e.position_normalised_error_max},
        {"dead_reckoning_normalised_error_max", e.dead_reckoning_normalised_error_max},
        {"heading_rms_from_20s_rad", e.heading_rms_from_20s_rad},
        {"dead_reckoning_first_s", OptionalNumber(e.dead_reckoning_first_s)},
        {"failsafe_first_s", OptionalNumber(e.failsafe_first_s)},
        {"failsafe_max_deviation_m", e.failsafe_max_deviation_m},
        {"gnss_recovery_s", OptionalNumber(e.gnss_recovery_s)},
        {"gnss_recovery_tilt_step_max_rad", e.gnss_recovery_tilt_step_max_rad},
        {"gnss_recovery_thrust_step_max_n", e.gnss_recovery_thrust_step_max_n}};
  }
  return j;
}

namespace {

double NumberAt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number())
    throw std::runtime_error("record: '" + where + key + "' missing or not a number");
  return j[key].get<double>();
}

long CountAt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_integer())
    throw std::runtime_error("record: '" + where + key + "' missing or not an integer");
  return j[key].get<long>();
}

std::optional<double> OptionalNumberAt(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key)) throw std::runtime_error("record: '" + key + "' missing");
  if (j[key].is_null()) return std::nullopt;
  return NumberAt(j, key, "");
}

bool FlagAt(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_boolean())
    throw std::runtime_error("record: '" + key + "' missing or not a boolean");
  return j[key].get<bool>();
}

Vec3 Vec3At(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != 3)
    throw std::runtime_error("record: '" + where + key + "' missing or not three numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) throw std::runtime_error("record: '" + where + key + "' not three numbers");
    v[i] = j[key][i].get<double>();
  }
  return v;
}

InputCost InputCostAt(const nlohmann::json& costs, const std::string& input, const std::string& unit) {
  if (!costs.contains(input)) throw std::runtime_error("record: 'input_cost." + input + "' missing");
  const nlohmann::json& c = costs[input];
  const std::string where = "input_cost." + input + ".";
  InputCost cost;
  cost.rms_from_trim = NumberAt(c, "rms_from_trim_" + unit, where);
  cost.travel_per_s = NumberAt(c, "travel_" + unit + "_per_s", where);
  cost.on_limit_fraction = NumberAt(c, "on_limit_fraction", where);
  return cost;
}

}  // namespace

RunMetrics MetricsFromJson(const nlohmann::json& j) {
  RunMetrics m;
  m.rms_pos_error_m = NumberAt(j, "rms_pos_error_m", "");
  m.max_pos_error_m = NumberAt(j, "max_pos_error_m", "");
  m.rms_pos_error_last10s_m = NumberAt(j, "rms_pos_error_last10s_m", "");
  m.max_pos_error_after_gust_m = OptionalNumberAt(j, "max_pos_error_after_gust_m");
  m.recovery_time_s = OptionalNumberAt(j, "recovery_time_s");
  // Added after the other metrics: a record written before them (a journal resumed across the change) has none.
  for (const auto& [key, field] : {std::pair{"gust_peak_bound_m", &m.gust_peak_bound_m},
                                   std::pair{"gust_peak_ratio", &m.gust_peak_ratio}}) {
    if (j.is_object() && j.contains(key)) *field = OptionalNumberAt(j, key);
  }
  m.max_abs_a_rad = NumberAt(j, "max_abs_a_rad", "");
  m.max_abs_b_rad = NumberAt(j, "max_abs_b_rad", "");
  m.T_M_min_N = NumberAt(j, "T_M_min_N", "");
  m.T_M_max_N = NumberAt(j, "T_M_max_N", "");
  m.T_T_min_N = NumberAt(j, "T_T_min_N", "");
  m.T_T_max_N = NumberAt(j, "T_T_max_N", "");
  m.saturated_fraction = NumberAt(j, "saturated_fraction", "");
  if (!j.contains("input_cost") || !j["input_cost"].is_object())
    throw std::runtime_error("record: 'input_cost' missing");
  const nlohmann::json& costs = j["input_cost"];
  m.thrust_main = InputCostAt(costs, "T_M", "N");
  m.thrust_tail = InputCostAt(costs, "T_T", "N");
  m.tilt_lon = InputCostAt(costs, "a", "rad");
  m.tilt_lat = InputCostAt(costs, "b", "rad");
  m.inputs_within_limits = FlagAt(j, "inputs_within_limits");
  m.all_finite = FlagAt(j, "all_finite");
  m.failed = FlagAt(j, "failed");
  if (j.contains("estimation")) {
    const nlohmann::json& ej = j["estimation"];
    const std::string w = "estimation.";
    EstimationMetrics e;
    e.position_rms_m = Vec3At(ej, "position_rms_ned_m", w);
    e.position_rms_norm_m = NumberAt(ej, "position_rms_m", w);
    e.position_rms_last10s_m = Vec3At(ej, "position_rms_last10s_ned_m", w);
    e.velocity_rms_mps = NumberAt(ej, "velocity_rms_mps", w);
    e.attitude_rms_rad = NumberAt(ej, "attitude_rms_rad", w);
    e.raw_gnss_position_rms_m = Vec3At(ej, "raw_gnss_position_rms_ned_m", w);
    e.dead_reckoning_fraction = NumberAt(ej, "dead_reckoning_fraction", w);
    e.failsafe_fraction = NumberAt(ej, "failsafe_fraction", w);
    e.failsafe_engagements = CountAt(ej, "failsafe_engagements", w);
    EstimatorCounters& c = e.counters;
    c.gnss_position_fused = CountAt(ej, "gnss_position_fused", w);
    c.gnss_position_rejected = CountAt(ej, "gnss_position_rejected", w);
    c.gnss_velocity_fused = CountAt(ej, "gnss_velocity_fused", w);
    c.gnss_velocity_rejected = CountAt(ej, "gnss_velocity_rejected", w);
    c.heading_fused = CountAt(ej, "heading_fused", w);
    c.heading_rejected = CountAt(ej, "heading_rejected", w);
    c.baro_fused = CountAt(ej, "baro_fused", w);
    c.baro_rejected = CountAt(ej, "baro_rejected", w);
    c.late_dropped = CountAt(ej, "late_dropped", w);
    c.resets = CountAt(ej, "resets", w);
    c.imu_clipped = CountAt(ej, "imu_clipped", w);
    e.position_error_max_m = NumberAt(ej, "position_error_max_m", w);
    e.position_normalised_error_max = NumberAt(ej, "position_normalised_error_max", w);
    e.dead_reckoning_normalised_error_max = NumberAt(ej, "dead_reckoning_normalised_error_max", w);
    e.heading_rms_from_20s_rad = NumberAt(ej, "heading_rms_from_20s_rad", w);
    e.dead_reckoning_first_s = OptionalNumberAt(ej, "dead_reckoning_first_s");
    e.failsafe_first_s = OptionalNumberAt(ej, "failsafe_first_s");
    e.failsafe_max_deviation_m = NumberAt(ej, "failsafe_max_deviation_m", w);
    e.gnss_recovery_s = OptionalNumberAt(ej, "gnss_recovery_s");
    e.gnss_recovery_tilt_step_max_rad = NumberAt(ej, "gnss_recovery_tilt_step_max_rad", w);
    e.gnss_recovery_thrust_step_max_n = NumberAt(ej, "gnss_recovery_thrust_step_max_n", w);
    m.estimation = e;
  }
  // A metric added to MetricsToJson must be read here too, or a resumed study would lose it.
  if (MetricsToJson(m) != j) throw std::runtime_error("record: metrics carry keys this version does not read");
  return m;
}

nlohmann::json TimingToJson(const RunMetrics& m) {
  return {{"controller_step_us_p50", m.controller_step_us_p50},
          {"controller_step_us_p99", m.controller_step_us_p99},
          {"wall_s", m.wall_s},
          {"realtime_factor", m.realtime_factor}};
}

nlohmann::json MakeSummary(const nlohmann::json& resolved, const RunMetrics& m, const SimulationResult& result) {
  nlohmann::json j;
  j["scenario"] = resolved;
  j["metrics"] = MetricsToJson(m);
  j["timing"] = TimingToJson(m);
  j["failure_reason"] = result.failure_reason;
  // A streamed run keeps no samples; it logged one controller step time per sample.
  j["samples"] = result.samples.empty() ? result.controller_step_us.size() : result.samples.size();
  return j;
}

}  // namespace helitrack::io
