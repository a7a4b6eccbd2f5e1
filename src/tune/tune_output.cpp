// The tuning's history as CSV and its convergence as an SVG chart.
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
namespace {

using detail::FormatValue;

}  // namespace

std::string HistoryCsv(const TunePlan& plan, const std::vector<HistoryRow>& rows) {
  std::string csv = "evaluation,stage";
  for (const SearchParameter& p : plan.parameters) {
    csv.push_back(',');
    csv.append(p.text, 0, p.text.find('='));
  }
  const bool margins = plan.settings.margins.Any();  // the measured margins' columns, with requirements only
  csv += ",objective,mean,tail,failed_flights,cached,best_so_far,rejected";
  csv += margins ? ",gain_margin_db,phase_margin_deg,delay_margin_s,margin_shortfall\n" : "\n";
  const auto optional = [](const std::optional<double>& v) { return v ? fmt::format("{}", *v) : std::string(); };
  for (const HistoryRow& r : rows) {
    csv += fmt::format("{},{}", r.evaluation, StageName(r.stage));
    for (std::size_t i = 0; i < r.values.size(); ++i) {
      csv.push_back(',');
      csv.append(FormatValue(r.values[i], plan.parameters[i].integer));
    }
    std::string rejected = r.score.rejected;
    std::replace(rejected.begin(), rejected.end(), '"', '\'');
    std::replace(rejected.begin(), rejected.end(), '\n', ' ');
    csv += fmt::format(",{},{},{},{},{},{},\"{}\"", r.score.objective, r.score.mean, r.score.tail,
                       r.score.failed_flights, r.cached ? 1 : 0, r.best_so_far, rejected);
    if (margins) {
      csv += fmt::format(",{},{},{},{}", optional(r.score.gain_margin_db), optional(r.score.phase_margin_deg),
                         optional(r.score.delay_margin_s), r.score.margin_shortfall);
    }
    csv.push_back('\n');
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
