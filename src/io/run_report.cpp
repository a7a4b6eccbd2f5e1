// The HTML report of a run (run_report.hpp, docs/report.md): timeseries.csv and summary.json read back, the replay
// rows and the decimated plots written as JSON into the page template with the inlined libraries.
#include "helitrack/io/run_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <utility>

#include "helitrack/io/results_io.hpp"

namespace helitrack::io {
namespace fs = std::filesystem;

namespace {

constexpr std::string_view kGeneratorTag = R"(<meta name="generator" content="helitrack report">)";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Table = TimeseriesTable;

// The text columns of timeseries.csv (results_io.hpp): kept out of the numeric table.
bool IsTextColumn(std::string_view name) { return name == "status" || name == "estimator_status"; }

std::vector<std::string_view> SplitCsvLine(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

Table ReadTimeseriesTable(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ReportInputError("cannot read '" + file.string() + "'");
  std::string line;
  if (!std::getline(in, line) || line.empty())
    throw ReportInputError("'" + file.string() + "' is empty: no header line");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string_view> header_views = SplitCsvLine(line);
  const std::vector<std::string> header(header_views.begin(), header_views.end());
  Table table;
  std::vector<std::vector<double>*> target(header.size(), nullptr);
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c].empty()) throw ReportInputError("'" + file.string() + "': empty column name in the header");
    if (IsTextColumn(header[c])) continue;
    if (table.columns.count(header[c]))
      throw ReportInputError("'" + file.string() + "': column '" + header[c] + "' appears twice");
    target[c] = &table.columns[header[c]];
  }
  std::size_t line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string_view> fields = SplitCsvLine(line);
    if (fields.size() != header.size())
      throw ReportInputError(fmt::format("'{}' line {}: {} fields, the header has {} (a truncated or corrupt file?)",
                                         file.string(), line_number, fields.size(), header.size()));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      if (!target[c]) continue;
      const std::string_view f = fields[c];
      double v = kNaN;
      if (f != "nan" && f != "-nan" && f != "inf" && f != "-inf") {
        const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
        if (ec != std::errc() || end != f.data() + f.size() || f.empty())
          throw ReportInputError(fmt::format("'{}' line {}, column '{}': '{}' is not a number", file.string(),
                                             line_number, header[c], f));
      }
      target[c]->push_back(v);
    }
    ++table.rows;
  }
  if (table.rows == 0) throw ReportInputError("'" + file.string() + "' has a header but no rows");
  return table;
}

namespace {

// ---- compact JSON ----
void AppendNumber(std::string* out, double v, int digits) {
  if (!std::isfinite(v)) {
    out->append("null");
    return;
  }
  if (v == 0.0) v = 0.0;  // no "-0"
  fmt::format_to(std::back_inserter(*out), "{:.{}g}", v, digits);
}

void AppendArray(std::string* out, const std::vector<double>& values, int digits) {
  out->push_back('[');
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out->push_back(',');
    AppendNumber(out, values[i], digits);
  }
  out->push_back(']');
}

std::string JsonString(std::string_view text) { return nlohmann::json(std::string(text)).dump(); }

// Significant digits: the time to 0.1 ms over long flights, the rest to 6 (a micrometre at tens of metres).
constexpr int kTimeDigits = 9;
constexpr int kValueDigits = 6;

std::vector<double> Pick(const std::vector<double>& column, const std::vector<std::size_t>& rows) {
  std::vector<double> out;
  out.reserve(rows.size());
  for (std::size_t r : rows) out.push_back(column[r]);
  return out;
}

std::string Base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], kAlphabet[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

std::string HtmlEscape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

std::string Lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// A script inlined into <script>...</script> ends at the first "</script"; "<!--" changes how the parser reads it.
void CheckInlinable(std::string_view name, std::string_view script) {
  const std::string lower = Lower(script);
  if (lower.find("</script") != std::string::npos || lower.find("<!--") != std::string::npos)
    throw std::logic_error(std::string("report asset ") + std::string(name) + " cannot be inlined into <script>");
}

// The template with each @@NAME@@ replaced once, in one pass (inserted text is not scanned again).
std::string FillTemplate(std::string_view html, const std::map<std::string, std::string_view>& slots) {
  std::string out;
  out.reserve(html.size() + 4000000);
  std::size_t pos = 0;
  while (true) {
    const std::size_t open = html.find("@@", pos);
    if (open == std::string_view::npos) break;
    const std::size_t close = html.find("@@", open + 2);
    if (close == std::string_view::npos) break;
    const std::string name(html.substr(open + 2, close - open - 2));
    const auto it = slots.find(name);
    if (it == slots.end()) throw std::logic_error("report template: unknown slot @@" + name + "@@");
    out.append(html.substr(pos, open - pos));
    out.append(it->second);
    pos = close + 2;
  }
  out.append(html.substr(pos));
  return out;
}

const nlohmann::json& Member(const nlohmann::json& object, const std::string& key, const fs::path& file,
                             const std::string& where) {
  if (!object.is_object() || !object.contains(key))
    throw ReportInputError("'" + file.string() + "' has no '" + where + key + "'");
  return object.at(key);
}

double NumberMember(const nlohmann::json& object, const std::string& key, const fs::path& file,
                    const std::string& where) {
  const nlohmann::json& v = Member(object, key, file, where);
  if (!v.is_number()) throw ReportInputError("'" + file.string() + "': '" + where + key + "' is not a number");
  return v.get<double>();
}

std::vector<double> Vec3Member(const nlohmann::json& object, const std::string& key, std::vector<double> fallback) {
  if (!object.is_object() || !object.contains(key)) return fallback;
  const nlohmann::json& v = object.at(key);
  if (!v.is_array() || v.size() != 3 || !std::all_of(v.begin(), v.end(), [](const auto& e) { return e.is_number(); }))
    return fallback;
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

struct SeriesSpec {
  std::string column;  ///< a column of timeseries.csv, or a derived one (the sigma band's edges)
  std::string label;
  std::string kind;  ///< truth | reference | estimate | sigma | error | input (the page's colours and dashes)
};

struct PlotSpec {
  std::string id, title, unit;
  std::vector<SeriesSpec> series;
  std::optional<std::pair<double, double>> limits;
};

// Samples within 1e-6 (relative) of a limit, as sim/metrics.cpp counts them: intervals [t_first, t_next).
std::vector<std::pair<double, double>> OnLimitIntervals(const std::vector<double>& t, const std::vector<double>& u,
                                                        double lower, double upper, double* seconds) {
  const double slack = 1e-6 * std::max(std::abs(lower), std::abs(upper));
  std::vector<std::pair<double, double>> intervals;
  *seconds = 0.0;
  const std::size_t n = t.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(u[i] <= lower + slack || u[i] >= upper - slack)) continue;
    const double end = i + 1 < n ? t[i + 1] : t[i] + (n > 1 ? t[i] - t[i - 1] : 0.0);
    *seconds += end - t[i];
    if (!intervals.empty() && intervals.back().second >= t[i]) {
      intervals.back().second = end;
    } else {
      intervals.emplace_back(t[i], end);
    }
  }
  return intervals;
}

std::string MakeData(const fs::path& directory, const ReportLimits& limits) {
  const fs::path csv_file = directory / "timeseries.csv";
  const fs::path summary_file = directory / "summary.json";
  std::error_code ec;
  if (!fs::is_regular_file(csv_file, ec)) throw ReportInputError("'" + csv_file.string() + "' is missing");
  if (!fs::is_regular_file(summary_file, ec)) throw ReportInputError("'" + summary_file.string() + "' is missing");
  nlohmann::json summary;
  {
    std::ifstream in(summary_file, std::ios::binary);
    summary = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (summary.is_discarded() || !summary.is_object())
      throw ReportInputError("'" + summary_file.string() + "' is not a JSON object (a truncated or corrupt file?)");
  }
  const nlohmann::json& scenario = Member(summary, "scenario", summary_file, "");
  const nlohmann::json& metrics = Member(summary, "metrics", summary_file, "");
  const nlohmann::json& vehicle = Member(scenario, "vehicle", summary_file, "scenario.");
  const nlohmann::json& vehicle_limits = Member(vehicle, "limits", summary_file, "scenario.vehicle.");
  const std::string where = "scenario.vehicle.limits.";
  const double thrust_main_max = NumberMember(vehicle_limits, "thrust_main_max_n", summary_file, where);
  const double thrust_tail_max = NumberMember(vehicle_limits, "thrust_tail_max_n", summary_file, where);
  const double tilt_max = NumberMember(vehicle_limits, "tilt_max_rad", summary_file, where);

  const Table table = ReadTimeseriesTable(csv_file);
  const char* required[] = {"t_s",       "x_m",        "y_m",        "z_m",        "x_ref_m",   "y_ref_m",
                            "z_ref_m",   "vx_mps",     "vy_mps",     "vz_mps",     "vx_ref_mps", "vy_ref_mps",
                            "vz_ref_mps", "phi_rad",   "theta_rad",  "psi_rad",    "phi_d_rad", "theta_d_rad",
                            "psi_d_rad", "T_M_N",      "T_T_N",      "a_rad",      "b_rad",     "pos_error_m"};
  for (const char* name : required)
    if (!table.Has(name)) throw ReportInputError("'" + csv_file.string() + "' has no column '" + name + "'");
  const bool has_estimate = table.Has("x_est_m") && table.Has("y_est_m") && table.Has("z_est_m");
  const bool has_wind = table.Has("wind_x_mps") && table.Has("wind_y_mps") && table.Has("wind_z_mps");
  const std::vector<double>& t = table.At("t_s");
  for (std::size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1]))
      throw ReportInputError(fmt::format("'{}': t_s does not increase at data row {}", csv_file.string(), i + 1));

  std::string data;
  data.reserve(3000000);
  const std::string name = scenario.value("name", std::string("run"));
  data += "{\"title\":" + JsonString(name);
  data += ",\"vehicle\":{\"main_rotor_hub_m\":";
  AppendArray(&data, Vec3Member(vehicle, "main_rotor_hub_m", {0.0, 0.0, -0.235}), kValueDigits);
  data += ",\"tail_rotor_hub_m\":";
  AppendArray(&data, Vec3Member(vehicle, "tail_rotor_hub_m", {-0.91, 0.0, -0.08}), kValueDigits);
  data += "}";

  // The replay: every k-th row and the last.
  std::vector<std::size_t> frames;
  const std::size_t max_frames = std::max<std::size_t>(2, limits.max_replay_frames);
  const std::size_t stride = (table.rows + max_frames - 2) / (max_frames - 1);
  for (std::size_t r = 0; r < table.rows; r += std::max<std::size_t>(1, stride)) frames.push_back(r);
  if (frames.back() != table.rows - 1) frames.push_back(table.rows - 1);
  std::vector<std::pair<const char*, const char*>> replay = {
      {"t", "t_s"},         {"x", "x_m"},         {"y", "y_m"},     {"z", "z_m"},     {"phi", "phi_rad"},
      {"theta", "theta_rad"}, {"psi", "psi_rad"}, {"a", "a_rad"},   {"b", "b_rad"},   {"x_ref", "x_ref_m"},
      {"y_ref", "y_ref_m"}, {"z_ref", "z_ref_m"}};
  if (has_estimate) {
    replay.insert(replay.end(), {{"x_est", "x_est_m"}, {"y_est", "y_est_m"}, {"z_est", "z_est_m"}});
  }
  if (has_wind) {
    replay.insert(replay.end(), {{"wind_x", "wind_x_mps"}, {"wind_y", "wind_y_mps"}, {"wind_z", "wind_z_mps"}});
  }
  data += ",\"replay\":{";
  for (std::size_t k = 0; k < replay.size(); ++k) {
    data += fmt::format("{}\"{}\":", k ? "," : "", replay[k].first);
    AppendArray(&data, Pick(table.At(replay[k].second), frames), k == 0 ? kTimeDigits : kValueDigits);
  }
  data += "}";

  // The plots.
  std::vector<PlotSpec> plots;
  // The estimate's 1-sigma band (docs/sensing.md): its edges, estimate -+ sigma, as derived columns.
  std::map<std::string, std::vector<double>> derived;
  const auto column_of = [&](const std::string& name) -> const std::vector<double>& {
    const auto it = derived.find(name);
    return it != derived.end() ? it->second : table.At(name);
  };
  const auto tracked = [&](const char* id, const char* title, const char* unit, const char* truth,
                           const char* reference, const char* reference_label, const char* estimate,
                           const char* sigma) {
    PlotSpec p{id, title, unit, {{truth, "flown", "truth"}, {reference, reference_label, "reference"}}, {}};
    if (table.Has(estimate)) {
      p.series.push_back({estimate, "estimate", "estimate"});
      if (table.Has(sigma)) {
        const std::vector<double>& e = table.At(estimate);
        const std::vector<double>& s = table.At(sigma);
        std::vector<double> lower(e.size()), upper(e.size());
        for (std::size_t i = 0; i < e.size(); ++i) {
          lower[i] = e[i] - s[i];
          upper[i] = e[i] + s[i];
        }
        const std::string lo = std::string(estimate) + "-" + sigma, hi = std::string(estimate) + "+" + sigma;
        derived[lo] = std::move(lower);
        derived[hi] = std::move(upper);
        p.series.push_back({lo, "estimate - 1 sigma", "sigma"});
        p.series.push_back({hi, "estimate + 1 sigma", "sigma"});
      }
    }
    plots.push_back(p);
  };
  tracked("x", "north x", "x [m]", "x_m", "x_ref_m", "reference", "x_est_m", "x_sigma_m");
  tracked("y", "east y", "y [m]", "y_m", "y_ref_m", "reference", "y_est_m", "y_sigma_m");
  tracked("z", "down z (altitude is -z)", "z [m]", "z_m", "z_ref_m", "reference", "z_est_m", "z_sigma_m");
  tracked("vx", "velocity north", "vx [m/s]", "vx_mps", "vx_ref_mps", "reference", "vx_est_mps", "vx_sigma_mps");
  tracked("vy", "velocity east", "vy [m/s]", "vy_mps", "vy_ref_mps", "reference", "vy_est_mps", "vy_sigma_mps");
  tracked("vz", "velocity down", "vz [m/s]", "vz_mps", "vz_ref_mps", "reference", "vz_est_mps", "vz_sigma_mps");
  tracked("phi", "roll phi", "phi [rad]", "phi_rad", "phi_d_rad", "desired", "phi_est_rad", "roll_sigma_rad");
  tracked("theta", "pitch theta", "theta [rad]", "theta_rad", "theta_d_rad", "desired", "theta_est_rad",
          "pitch_sigma_rad");
  tracked("psi", "yaw psi", "psi [rad]", "psi_rad", "psi_d_rad", "desired", "psi_est_rad", "yaw_sigma_rad");
  plots.push_back({"pos_error", "tracking error |P - P_ref|", "error [m]", {{"pos_error_m", "error", "error"}}, {}});
  plots.push_back({"T_M", "main-rotor thrust T_M", "T_M [N]", {{"T_M_N", "T_M", "input"}},
                   std::make_pair(0.0, thrust_main_max)});
  plots.push_back({"T_T", "tail-rotor thrust T_T", "T_T [N]", {{"T_T_N", "T_T", "input"}},
                   std::make_pair(-thrust_tail_max, thrust_tail_max)});
  plots.push_back({"a", "longitudinal flapping a", "a [rad]", {{"a_rad", "a", "input"}},
                   std::make_pair(-tilt_max, tilt_max)});
  plots.push_back({"b", "lateral flapping b", "b [rad]", {{"b_rad", "b", "input"}},
                   std::make_pair(-tilt_max, tilt_max)});

  const double duration = t.back() - t.front();
  data += ",\"plots\":[";
  for (std::size_t k = 0; k < plots.size(); ++k) {
    const PlotSpec& p = plots[k];
    std::vector<const std::vector<double>*> columns;
    for (const SeriesSpec& s : p.series) columns.push_back(&column_of(s.column));
    const DecimatedPlot d = DecimateEnvelope(t, columns, limits.max_plot_buckets);
    std::string title = p.title;
    std::string on_limit_json;
    if (p.limits) {
      double seconds = 0.0;
      const auto intervals = OnLimitIntervals(t, table.At(p.series.front().column), p.limits->first,
                                              p.limits->second, &seconds);
      title += fmt::format(" - limits [{:.6g}, {:.6g}], on a limit {:.3f} s ({:.2f} %)", p.limits->first,
                           p.limits->second, seconds, duration > 0 ? 100.0 * seconds / duration : 0.0);
      on_limit_json = ",\"limits\":[";
      AppendNumber(&on_limit_json, p.limits->first, 9);
      on_limit_json += ',';
      AppendNumber(&on_limit_json, p.limits->second, 9);
      on_limit_json += "],\"on_limit_s\":";
      AppendNumber(&on_limit_json, seconds, 9);
      on_limit_json += ",\"on_limit\":[";
      for (std::size_t i = 0; i < intervals.size(); ++i) {
        on_limit_json += i ? ",[" : "[";
        AppendNumber(&on_limit_json, intervals[i].first, kTimeDigits);
        on_limit_json += ',';
        AppendNumber(&on_limit_json, intervals[i].second, kTimeDigits);
        on_limit_json += ']';
      }
      on_limit_json += "]";
    }
    data += fmt::format("{}{{\"id\":{},\"title\":{},\"unit\":{},\"x\":", k ? "," : "", JsonString(p.id),
                        JsonString(title), JsonString(p.unit));
    AppendArray(&data, d.t, kTimeDigits);
    data += ",\"series\":[";
    for (std::size_t s = 0; s < p.series.size(); ++s) {
      data += fmt::format("{}{{\"label\":{},\"column\":{},\"kind\":{},\"values\":", s ? "," : "",
                          JsonString(p.series[s].label), JsonString(p.series[s].column), JsonString(p.series[s].kind));
      AppendArray(&data, d.series[s], kValueDigits);
      data += "}";
    }
    data += "]" + on_limit_json + "}";
  }
  data += "]";

  nlohmann::json table_json = {{"metrics", metrics}};
  if (summary.contains("timing")) table_json["timing"] = summary["timing"];
  if (summary.contains("reference_feasibility")) table_json["reference_feasibility"] = summary["reference_feasibility"];
  if (summary.contains("failure_reason")) table_json["failure_reason"] = summary["failure_reason"];
  data += ",\"metrics\":" + table_json.dump();
  data += ",\"scenario_text\":" + JsonString(scenario.dump(2));
  data += fmt::format(",\"rows\":{},\"frames\":{},\"has_estimate\":{},\"has_wind\":{}}}", table.rows, frames.size(),
                      has_estimate, has_wind);
  // Inside <script type="application/json">: no "<" at all ("</script>" or "<!--" in a string would end or change
  // the element); "<" occurs only inside JSON strings, where \u003c is the same character.
  std::string safe;
  safe.reserve(data.size());
  for (char c : data) {
    if (c == '<') {
      safe += "\\u003c";
    } else {
      safe.push_back(c);
    }
  }
  return safe;
}

std::string Subtitle(const fs::path& directory) {
  std::ifstream in(directory / "summary.json", std::ios::binary);
  const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
  std::string controller = "?";
  double duration = 0.0;
  if (summary.is_object() && summary.contains("scenario") && summary["scenario"].is_object()) {
    const nlohmann::json& s = summary["scenario"];
    if (s.contains("controller") && s["controller"].is_object())
      controller = s["controller"].value("type", std::string("?"));
    if (s.contains("duration_s") && s["duration_s"].is_number()) duration = s["duration_s"].get<double>();
  }
  return fmt::format("helitrack {} run report: {} s flown, controller {}", HelitrackVersion(), duration, controller);
}

}  // namespace

DecimatedPlot DecimateEnvelope(const std::vector<double>& t, const std::vector<const std::vector<double>*>& series,
                               std::size_t max_buckets) {
  DecimatedPlot out;
  out.series.resize(series.size());
  const std::size_t n = t.size();
  max_buckets = std::max<std::size_t>(1, max_buckets);
  if (n <= 2 * max_buckets) {
    out.t = t;
    for (std::size_t s = 0; s < series.size(); ++s) out.series[s] = *series[s];
    return out;
  }
  const std::size_t bucket = (n + max_buckets - 1) / max_buckets;
  for (std::size_t start = 0; start < n; start += bucket) {
    const std::size_t end = std::min(n, start + bucket);
    const bool single = end - start == 1;
    out.t.push_back(t[start]);
    if (!single) out.t.push_back(t[end - 1]);
    for (std::size_t s = 0; s < series.size(); ++s) {
      const std::vector<double>& v = *series[s];
      std::size_t lo = end, hi = end;
      for (std::size_t i = start; i < end; ++i) {
        if (!std::isfinite(v[i])) continue;
        if (lo == end || v[i] < v[lo]) lo = i;
        if (hi == end || v[i] > v[hi]) hi = i;
      }
      const double first = lo == end ? kNaN : v[std::min(lo, hi)];
      const double second = lo == end ? kNaN : v[std::max(lo, hi)];
      out.series[s].push_back(first);
      if (!single) out.series[s].push_back(second);
    }
  }
  return out;
}

std::string MakeRunReportHtml(const fs::path& directory, const ReportAssets& assets, const ReportLimits& limits) {
  CheckInlinable("uPlot", assets.uplot_js);
  CheckInlinable("report.js", assets.report_js);
  const std::string data = MakeData(directory, limits);
  std::string title = "run";
  {
    std::ifstream in(directory / "summary.json", std::ios::binary);
    const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
    if (summary.is_object() && summary.contains("scenario") && summary["scenario"].is_object())
      title = summary["scenario"].value("name", title);
  }
  const std::string escaped_title = HtmlEscape(title);
  const std::string subtitle = HtmlEscape(Subtitle(directory));
  const std::string three = Base64(assets.three_module_js);
  const std::string html = FillTemplate(assets.template_html, {{"TITLE", escaped_title},
                                                               {"SUBTITLE", subtitle},
                                                               {"UPLOT_CSS", assets.uplot_css},
                                                               {"REPORT_CSS", assets.report_css},
                                                               {"DATA", data},
                                                               {"UPLOT_JS", assets.uplot_js},
                                                               {"THREE_BASE64", three},
                                                               {"REPORT_JS", assets.report_js}});
  if (html.find(kGeneratorTag) == std::string::npos || html.find(kGeneratorTag) > 4000)
    throw std::logic_error("report template: the generator tag is missing from its head");
  return html;
}

bool IsHelitrackReport(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head.find(kGeneratorTag) != std::string::npos;
}

namespace {

void CheckReportReplaceable(const fs::path& file) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(file, ec);
  if (!fs::exists(status)) return;
  if (!fs::is_regular_file(status) || !IsHelitrackReport(file))
    throw ReportInputError("'" + file.string() + "' exists and helitrack did not write it; it is not replaced");
}

}  // namespace

void CheckRunResultFolder(const fs::path& directory) {
  const std::string shown = directory.string();
  std::error_code ec;
  const fs::file_status status = fs::status(directory, ec);
  if (!fs::exists(status)) throw ReportInputError("'" + shown + "' does not exist");
  if (!fs::is_directory(status)) throw ReportInputError("'" + shown + "' is not a folder");
  const std::optional<ResultMarker> marker = ReadResultMarker(directory);
  if (!marker)
    throw ReportInputError("'" + shown + "' is not a helitrack result folder (it has no " +
                           std::string(kResultMarkerFile) + " marker)");
  if (marker->kind != "run")
    throw ReportInputError("'" + shown + "' is a " + marker->kind +
                           " result, not a run result folder (helitrack run --out DIR)");
  if (marker->state != "complete")
    throw ReportInputError("'" + shown + "' is an unfinished result (state " + marker->state + ")");
}

fs::path WriteRunReport(const fs::path& directory, const ReportAssets& assets, const ReportLimits& limits) {
  CheckRunResultFolder(directory);
  const fs::path file = directory / kReportFile;
  CheckReportReplaceable(file);
  const OutputLock lock(directory);  // no helitrack run replaces the folder while its report is written
  const std::string html = MakeRunReportHtml(directory, assets, limits);
  CheckReportReplaceable(file);  // again: another program may have put a file there meanwhile
  WriteFileAtomically(file, html);
  return file;
}

}  // namespace helitrack::io
