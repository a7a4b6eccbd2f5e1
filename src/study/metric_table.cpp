#include "helitrack/study/metric_table.hpp"

#include <fmt/core.h>

namespace helitrack::study {

const std::vector<MetricColumn>& MetricColumns() {
  static const std::vector<MetricColumn> columns = {
      {"rms error [m]", "/metrics/rms_pos_error_m", 1.0, "{:.4f}"},
      {"rms last 10 s [m]", "/metrics/rms_pos_error_last10s_m", 1.0, "{:.4f}"},
      {"max error [m]", "/metrics/max_pos_error_m", 1.0, "{:.3f}"},
      {"max after gust [m]", "/metrics/max_pos_error_after_gust_m", 1.0, "{:.3f}"},
      {"recovery [s]", "/metrics/recovery_time_s", 1.0, "{:.2f}"},
      {"saturated [%]", "/metrics/saturated_fraction", 100.0, "{:.1f}"},
      {"T_M rms from trim [N]", "/metrics/input_cost/T_M/rms_from_trim_N", 1.0, "{:.2f}"},
      {"T_M travel [N/s]", "/metrics/input_cost/T_M/travel_N_per_s", 1.0, "{:.1f}"},
      {"T_T travel [N/s]", "/metrics/input_cost/T_T/travel_N_per_s", 1.0, "{:.1f}"},
      {"a travel [rad/s]", "/metrics/input_cost/a/travel_rad_per_s", 1.0, "{:.3f}"},
      {"b travel [rad/s]", "/metrics/input_cost/b/travel_rad_per_s", 1.0, "{:.3f}"},
      {"a on limit [%]", "/metrics/input_cost/a/on_limit_fraction", 100.0, "{:.1f}"},
      {"b on limit [%]", "/metrics/input_cost/b/on_limit_fraction", 100.0, "{:.1f}"},
      {"T_T on limit [%]", "/metrics/input_cost/T_T/on_limit_fraction", 100.0, "{:.1f}"},
      {"gust peak / bound", "/metrics/gust_peak_ratio", 1.0, "{:.2f}"},
  };
  return columns;
}

std::optional<double> ColumnValue(const nlohmann::json& entry, const MetricColumn& c) {
  const nlohmann::json::json_pointer pointer(c.pointer);
  if (!entry.contains(pointer) || entry.at(pointer).is_null()) return std::nullopt;
  return c.scale * entry.at(pointer).get<double>();
}

std::string ColumnCell(const std::optional<double>& v, const MetricColumn& c) {
  return v ? fmt::format(fmt::runtime(c.format), *v) : std::string("n/a");
}

std::string FormatCell(const nlohmann::json& v, const char* format) {
  if (v.is_null()) return "n/a";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return fmt::format(fmt::runtime(format), v.get<double>());
}

std::string ColumnHeaders() {
  std::string headers;
  for (const MetricColumn& c : MetricColumns()) headers += fmt::format(" {} |", c.header);
  return headers;
}

std::string ColumnRule() {
  std::string rule;
  for (std::size_t i = 0; i < MetricColumns().size(); ++i) rule += "---|";
  return rule;
}

std::string ColumnCells(const nlohmann::json& entry) {
  std::string cells;
  for (const MetricColumn& c : MetricColumns()) cells += fmt::format(" {} |", ColumnCell(ColumnValue(entry, c), c));
  return cells;
}

}  // namespace helitrack::study
