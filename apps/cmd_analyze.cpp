// `helitrack analyze SCENARIO`: loop breaks measured on the nonlinear closed loop at hover trim, their margins, and
// the stability boundaries found by bisection on the nonlinear flight (docs/margins.md). Results written whole or
// not at all, like every other command's.
#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/analysis/loop_break.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "notes.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

// The default chirp amplitude at each break point: small against the hover trim and the limits (about 0.3 deg of
// rotor tilt, 1 % of the hover thrust), large against nothing (the simulation has no noise).
double DefaultMagnitude(InjectionPoint p) {
  switch (p) {
    case InjectionPoint::kActuatorThrustMain: return 0.8;
    case InjectionPoint::kActuatorThrustTail: return 0.1;
    case InjectionPoint::kActuatorTiltLon:
    case InjectionPoint::kActuatorTiltLat: return 0.005;
    default: return 0.005;
  }
}

std::string Margin(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string("none");
}

}  // namespace

int RunAnalyze(const AnalyzeCliOptions& o) {
  const io::Scenario loaded = io::LoadScenario(o.scenario_file, {o.overrides, ""});
  PrintNotes(loaded.notes);
  std::vector<InjectionPoint> breaks;
  for (const std::string& name : o.breaks) {
    const auto point = InjectionPointFromName(name);
    if (!point || !analysis::IsBreakPoint(*point))
      throw io::ConfigError("--break " + name +
                            ": not a break point (actuator.thrust_main_n, actuator.thrust_tail_n, actuator.tilt_lon_rad, "
                            "actuator.tilt_lat_rad, command.roll_rad, command.pitch_rad, command.yaw_rad)");
    breaks.push_back(*point);
  }
  if (breaks.empty())
    breaks = {InjectionPoint::kActuatorThrustMain, InjectionPoint::kActuatorThrustTail,
              InjectionPoint::kActuatorTiltLon, InjectionPoint::kActuatorTiltLat};
  if (!(o.sweep_s > 0.0) || !(o.from_hz > 0.0) || !(o.to_hz > o.from_hz))
    throw io::ConfigError(fmt::format("--from {} --to {} --sweep {}: need 0 < FROM < TO and a positive sweep", o.from_hz,
                                      o.to_hz, o.sweep_s));
  io::Scenario hover = analysis::HoverOperatingPoint(loaded);
  const double settle_s = 5.0, tail_s = 1.0;
  hover.simulation.duration_s = settle_s + o.sweep_s + tail_s;
  hover.resolved["duration_s"] = hover.simulation.duration_s;
  if (!o.allow_large_work) io::CheckWorkLimits(hover);
  const fs::path out = o.out_dir.empty() ? fs::path("results") / ("analyze_" + loaded.name) : fs::path(o.out_dir);
  io::StagedResultDirectory staged(out, "analyze", loaded.input_files);

  nlohmann::json doc;
  doc["scenario"] = hover.resolved;
  doc["operating_point"] = "hover trim at the initial position and heading, gust and turbulence off";
  doc["method"] = "loop breaks measured on the nonlinear closed loop: a logarithmic chirp at the break point, "
                  "L = -S_dc / S_du (CIFER composite of 2, 4, 8, 16 s windows), points with coherence >= 0.9";
  doc["requirements"] = {{"gain_margin_db", 6.0}, {"phase_margin_deg", 45.0}};  // MIL-F-9490D
  nlohmann::json loops = nlohmann::json::array();
  for (const InjectionPoint point : breaks) {
    analysis::SweepSettings sweep;
    sweep.point = point;
    sweep.chirp.magnitude = o.magnitude > 0.0 ? o.magnitude : DefaultMagnitude(point);
    sweep.chirp.start_frequency_hz = o.from_hz;
    sweep.chirp.stop_frequency_hz = o.to_hz;
    sweep.chirp.hold_s = 2.0 / o.from_hz > 0.25 * o.sweep_s ? 0.0 : 2.0 / o.from_hz;
    sweep.chirp.sweep_s = o.sweep_s - sweep.chirp.hold_s;
    sweep.chirp.start_time_s = settle_s;
    const analysis::LoopMeasurement m = analysis::MeasureLoopBreak(hover, sweep);
    nlohmann::json j = analysis::LoopMeasurementToJson(m);
    j["chirp"] = {{"magnitude", sweep.chirp.magnitude}, {"from_hz", o.from_hz}, {"to_hz", o.to_hz},
                  {"hold_s", sweep.chirp.hold_s}, {"sweep_s", sweep.chirp.sweep_s}};
    loops.push_back(j);
    if (!o.quiet) {
      const analysis::LoopMargins& g = m.margins;
      fmt::print("{:<24} GM +{} / {} dB, PM {} deg at {} Hz, DM {} s, disk {:.3f} (gain {:.2f}-{:.2f}, +-{:.1f} deg)\n",
                 InjectionPointName(point), Margin(g.gain_margin_up_db, "{:.1f}"),
                 Margin(g.gain_margin_down_db, "{:.1f}"), Margin(g.phase_margin_deg, "{:.1f}"),
                 Margin(g.crossover_hz, "{:.3f}"), Margin(g.delay_margin_s, "{:.4f}"), g.disk_alpha, g.disk_gain_low,
                 g.disk_gain_high, g.disk_phase_deg);
    }
  }
  doc["loops"] = loops;
  if (o.bisect) {
    // The boundaries on the nonlinear flight: a 12 s hover with a doublet, stable when its body rates decay.
    io::Scenario flight = hover;
    flight.simulation.duration_s = 12.0;
    analysis::StabilityTest test;
    const auto delay = analysis::DelayAtInstability(flight, test, o.max_delay_s);
    nlohmann::json b;
    b["delay_at_instability_s"] = delay ? nlohmann::json(*delay) : nlohmann::json();
    nlohmann::json gains = nlohmann::json::object();
    for (const InjectionPoint point : breaks) {
      const int channel = static_cast<int>(point) - static_cast<int>(InjectionPoint::kActuatorThrustMain);
      if (channel < 0 || channel > 3) continue;
      analysis::StabilityTest kick = test;
      kick.kick_point = point;
      kick.kick = DefaultMagnitude(point);
      const auto alone = analysis::DelayAtInstability(flight, kick, o.max_delay_s, channel);
      const auto up = analysis::EffectivenessAtInstability(flight, kick, channel, true, o.max_factor);
      const auto down = analysis::EffectivenessAtInstability(flight, kick, channel, false, o.max_factor);
      gains[std::string(InjectionPointName(point))] = {
          {"delay_at_instability_s", alone ? nlohmann::json(*alone) : nlohmann::json()},
          {"factor_up", up ? nlohmann::json(*up) : nlohmann::json()},
          {"factor_down", down ? nlohmann::json(*down) : nlohmann::json()},
          {"gain_margin_up_db", up ? nlohmann::json(20.0 * std::log10(*up)) : nlohmann::json()},
          {"gain_margin_down_db", down ? nlohmann::json(20.0 * std::log10(*down)) : nlohmann::json()}};
    }
    b["effectiveness_at_instability"] = gains;
    b["search"] = {{"max_delay_s", o.max_delay_s}, {"max_factor", o.max_factor}, {"flight_s", 12.0}};
    doc["nonlinear_boundaries"] = b;
    if (!o.quiet) {
      fmt::print("nonlinear flight: unstable from a transport delay of {}\n",
                 delay ? fmt::format("{:.4f} s", *delay) : std::string("beyond the search"));
    }
  }
  io::WriteTextFile(staged.path() / "analysis.json", doc.dump(2) + "\n");
  staged.Commit();
  if (!o.quiet) fmt::print("analyze: {}/analysis.json\n", out.string());
  return kExitOk;
}

}  // namespace helitrack::app
