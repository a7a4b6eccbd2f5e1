// `helitrack analyze SCENARIO`: loop breaks measured on the nonlinear closed loop at hover trim with the linear
// model's margins beside them, and the stability boundaries found by bisection on the nonlinear flight
// (docs/margins.md; the computation is analysis::Analyze). Results written whole or not at all, like every other
// command's.
#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/analysis/analyze.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "notes.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

std::string Margin(const nlohmann::json& margins, const char* key, const char* format) {
  const nlohmann::json& v = margins.contains(key) ? margins[key] : nlohmann::json();
  return v.is_number() ? fmt::format(fmt::runtime(format), v.get<double>()) : std::string("none");
}

// One line per loop: the measured margins, then the linear model's.
void PrintLoop(const nlohmann::json& loop) {
  const nlohmann::json g = loop["margins"].is_object() ? loop["margins"] : nlohmann::json::object();
  const nlohmann::json range = g.contains("disk_gain_range")
                                   ? nlohmann::json{{"low", g["disk_gain_range"][0]}, {"high", g["disk_gain_range"][1]}}
                                   : nlohmann::json::object();
  fmt::print("{:<24} GM +{} / {} dB, PM {} deg at {} Hz, DM {} s, disk {} (gain {}-{}, +-{} deg)\n",
             loop["break"].get<std::string>(), Margin(g, "gain_margin_up_db", "{:.1f}"),
             Margin(g, "gain_margin_down_db", "{:.1f}"), Margin(g, "phase_margin_deg", "{:.1f}"),
             Margin(g, "crossover_hz", "{:.3f}"), Margin(g, "delay_margin_s", "{:.4f}"),
             Margin(g, "disk_margin_alpha", "{:.3f}"), Margin(range, "low", "{:.2f}"), Margin(range, "high", "{:.2f}"),
             Margin(g, "disk_phase_deg", "{:.1f}"));
  if (!loop.contains("linear")) return;
  const nlohmann::json& k = loop["linear"]["margins"];
  fmt::print("{:<24} linear: GM +{} / {} dB, PM {} deg at {} Hz, DM {} s, disk {}\n", "",
             Margin(k, "gain_margin_up_db", "{:.1f}"), Margin(k, "gain_margin_down_db", "{:.1f}"),
             Margin(k, "phase_margin_deg", "{:.1f}"), Margin(k, "crossover_hz", "{:.3f}"),
             Margin(k, "delay_margin_s", "{:.4f}"), Margin(k, "disk_margin_alpha", "{:.3f}"));
}

}  // namespace

int RunAnalyze(const AnalyzeCliOptions& o) {
  const io::Scenario loaded = io::LoadScenario(o.scenario_file, {o.overrides, ""});
  PrintNotes(loaded.notes);
  analysis::AnalyzeSettings settings;
  settings.breaks = analysis::BreakPointsNamed(o.breaks);
  settings.from_hz = o.from_hz;
  settings.to_hz = o.to_hz;
  settings.sweep_s = o.sweep_s;
  settings.magnitude = o.magnitude;
  settings.bisect = o.bisect;
  settings.max_delay_s = o.max_delay_s;
  settings.max_factor = o.max_factor;
  if (!o.allow_large_work) io::CheckWorkLimits(analysis::AnalysisFlight(loaded, settings));
  const fs::path out = o.out_dir.empty() ? fs::path("results") / ("analyze_" + loaded.name) : fs::path(o.out_dir);
  io::StagedResultDirectory staged(out, "analyze", loaded.input_files);
  const nlohmann::json doc = analysis::Analyze(loaded, settings);
  if (!o.quiet) {
    for (const nlohmann::json& loop : doc["loops"]) PrintLoop(loop);
    if (doc.contains("nonlinear_boundaries")) {
      const nlohmann::json& delay = doc["nonlinear_boundaries"]["delay_at_instability_s"];
      fmt::print("nonlinear flight: unstable from a transport delay of {}\n",
                 delay.is_number() ? fmt::format("{:.4f} s", delay.get<double>()) : std::string("beyond the search"));
    }
  }
  io::WriteTextFile(staged.path() / "analysis.json", doc.dump(2) + "\n");
  staged.Commit();
  if (!o.quiet) fmt::print("analyze: {}/analysis.json\n", out.string());
  return kExitOk;
}

}  // namespace helitrack::app
