// `helitrack analyze SCENARIO`: loop breaks measured on the nonlinear closed loop at hover trim, their margins, and
// the stability boundaries found by bisection on the nonlinear flight (docs/margins.md). Results written whole or
// not at all, like every other command's.
#include <fmt/core.h>

#include <complex>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/analysis/linear_loop.hpp"
#include "helitrack/analysis/loop_break.hpp"
#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "notes.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

std::string Margin(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string("none");
}

// The actuator channel (0-3: T_M, T_T, a, b) of a break point, or -1 for the outer/inner interface.
int ActuatorChannel(InjectionPoint point) {
  const int channel = static_cast<int>(point) - static_cast<int>(InjectionPoint::kActuatorThrustMain);
  return channel >= 0 && channel < 4 ? channel : -1;
}

nlohmann::json PolesToJson(const std::vector<analysis::ClosedLoopPole>& poles) {
  nlohmann::json list = nlohmann::json::array();
  for (const analysis::ClosedLoopPole& p : poles) {
    const bool deadbeat = std::abs(p.z) == 0.0;
    list.push_back({{"z", {p.z.real(), p.z.imag()}},
                    {"s", deadbeat ? nlohmann::json() : nlohmann::json({p.s.real(), p.s.imag()})},
                    {"frequency_hz", p.frequency_hz},
                    {"damping", p.damping}});
  }
  return list;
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
  // The linear model of the same loop (analysis/linear_loop.hpp), where it can be built: perfect feedback, no delay.
  std::optional<analysis::LinearLoop> linear;
  nlohmann::json linear_doc;
  try {
    linear = analysis::LineariseLoop(hover);
    linear_doc["available"] = true;
    linear_doc["period_s"] = linear->period_s;
    linear_doc["schedule_length"] = linear->schedule_length;
    linear_doc["limits_active_at_point"] = linear->saturated_at_point;
    linear_doc["poles"] = PolesToJson(analysis::ClosedLoopPoles(*linear));
  } catch (const std::invalid_argument& e) {
    linear_doc = {{"available", false}, {"reason", e.what()}};
  }
  const std::vector<double> linear_grid = analysis::LogFrequencies(o.from_hz, o.to_hz, 200);
  nlohmann::json loops = nlohmann::json::array();
  for (const InjectionPoint point : breaks) {
    analysis::SweepSettings sweep;
    sweep.point = point;
    sweep.chirp.magnitude = o.magnitude > 0.0 ? o.magnitude : analysis::DefaultChirpMagnitude(point);
    sweep.chirp.start_frequency_hz = o.from_hz;
    sweep.chirp.stop_frequency_hz = o.to_hz;
    sweep.chirp.hold_s = 2.0 / o.from_hz > 0.25 * o.sweep_s ? 0.0 : 2.0 / o.from_hz;
    sweep.chirp.sweep_s = o.sweep_s - sweep.chirp.hold_s;
    sweep.chirp.start_time_s = settle_s;
    const analysis::LoopMeasurement m = analysis::MeasureLoopBreak(hover, sweep);
    nlohmann::json j = analysis::LoopMeasurementToJson(m);
    j["chirp"] = {{"magnitude", sweep.chirp.magnitude}, {"from_hz", o.from_hz}, {"to_hz", o.to_hz},
                  {"hold_s", sweep.chirp.hold_s}, {"sweep_s", sweep.chirp.sweep_s}};
    const int channel = ActuatorChannel(point);
    std::optional<analysis::LoopMargins> linear_margins;
    if (linear && channel >= 0) {
      const std::vector<std::complex<double>> l = analysis::BrokenLoopResponse(*linear, channel, linear_grid);
      linear_margins = analysis::MarginsOf(linear_grid, l);
      nlohmann::json lj;
      lj["margins"] = analysis::MarginsToJson(*linear_margins);
      lj["response"] = analysis::BodeToJson(linear_grid, l, linear_margins->crossover_hz);
      if (linear_margins->crossover_hz) {
        // Against the measurement at its own frequencies: the check of the model (docs/margins.md).
        const analysis::ResponseAgreement a = analysis::CompareOverCrossoverDecade(
            m.loop, analysis::BrokenLoopResponse(*linear, channel, m.loop.frequency_hz), *linear_margins->crossover_hz);
        lj["against_measurement"] = {{"max_db", a.max_db}, {"max_deg", a.max_deg}, {"points", a.points}};
      }
      j["linear"] = lj;
    }
    loops.push_back(j);
    if (!o.quiet) {
      const analysis::LoopMargins& g = m.margins;
      fmt::print("{:<24} GM +{} / {} dB, PM {} deg at {} Hz, DM {} s, disk {:.3f} (gain {:.2f}-{:.2f}, +-{:.1f} deg)\n",
                 InjectionPointName(point), Margin(g.gain_margin_up_db, "{:.1f}"),
                 Margin(g.gain_margin_down_db, "{:.1f}"), Margin(g.phase_margin_deg, "{:.1f}"),
                 Margin(g.crossover_hz, "{:.3f}"), Margin(g.delay_margin_s, "{:.4f}"), g.disk_alpha, g.disk_gain_low,
                 g.disk_gain_high, g.disk_phase_deg);
      if (linear_margins) {
        const analysis::LoopMargins& k = *linear_margins;
        fmt::print("{:<24} linear: GM +{} / {} dB, PM {} deg at {} Hz, DM {} s, disk {:.3f}\n", "",
                   Margin(k.gain_margin_up_db, "{:.1f}"), Margin(k.gain_margin_down_db, "{:.1f}"),
                   Margin(k.phase_margin_deg, "{:.1f}"), Margin(k.crossover_hz, "{:.3f}"),
                   Margin(k.delay_margin_s, "{:.4f}"), k.disk_alpha);
      }
    }
  }
  doc["loops"] = loops;
  doc["linear_model"] = linear_doc;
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
      const int channel = ActuatorChannel(point);
      if (channel < 0) continue;
      analysis::StabilityTest kick = test;
      kick.kick_point = point;
      kick.kick = analysis::DefaultChirpMagnitude(point);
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
