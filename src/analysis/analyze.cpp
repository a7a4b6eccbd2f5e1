#include "helitrack/analysis/analyze.hpp"

#include <cmath>
#include <complex>
#include <optional>
#include <utility>
#include <stdexcept>

#include "helitrack/analysis/linear_loop.hpp"
#include "helitrack/analysis/loop_break.hpp"
#include "helitrack/analysis/margins.hpp"
#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/range_option.hpp"

namespace helitrack::analysis {

namespace {

constexpr double kSettleS = 5.0, kTailS = 1.0, kBisectFlightS = 12.0;

// The actuator channel (0-3: T_M, T_T, a, b) of a break point, or -1 for the outer/inner interface.
int ActuatorChannel(InjectionPoint point) {
  const int channel = static_cast<int>(point) - static_cast<int>(InjectionPoint::kActuatorThrustMain);
  return channel >= 0 && channel < 4 ? channel : -1;
}

nlohmann::json Optional(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

nlohmann::json PolesToJson(const std::vector<ClosedLoopPole>& poles) {
  nlohmann::json list = nlohmann::json::array();
  for (const ClosedLoopPole& p : poles) {
    const bool deadbeat = std::abs(p.z) == 0.0;
    list.push_back({{"z", {p.z.real(), p.z.imag()}},
                    {"s", deadbeat ? nlohmann::json() : nlohmann::json({p.s.real(), p.s.imag()})},
                    {"frequency_hz", p.frequency_hz},
                    {"damping", p.damping}});
  }
  return list;
}

// The linear model of the loop at a break's actuator channel: margins, Bode on `grid`, and the agreement with the
// measurement at its own frequencies over the crossover decade (the check of the model).
nlohmann::json LinearBreak(const LinearLoop& linear, int channel, const std::vector<double>& grid,
                           const LoopMeasurement& measured) {
  const std::vector<std::complex<double>> l = BrokenLoopResponse(linear, channel, grid);
  const LoopMargins margins = MarginsOf(grid, l);
  nlohmann::json j;
  j["margins"] = MarginsToJson(margins);
  j["response"] = BodeToJson(grid, l, margins.crossover_hz);
  if (margins.crossover_hz) {
    const ResponseAgreement a = CompareOverCrossoverDecade(
        measured.loop, BrokenLoopResponse(linear, channel, measured.loop.frequency_hz), *margins.crossover_hz);
    j["against_measurement"] = {{"max_db", a.max_db}, {"max_deg", a.max_deg}, {"points", a.points}};
  }
  return j;
}

// The loop broken at all four actuator channels at once: the multiloop disk margin (independent disks in every
// channel), the coupled one (one full perturbation) and each channel's own disk margin with the others closed, which
// bound the multiloop one from above.
nlohmann::json ActuatorVectorMargins(const LinearLoop& linear, const std::vector<double>& grid) {
  const MultiloopDiskMargin m = MultiloopDiskMarginOf(grid, ActuatorVectorSensitivity(linear, grid));
  nlohmann::json each = nlohmann::json::array();
  for (int channel = 0; channel < 4; ++channel) {
    each.push_back(MarginsOf(grid, BrokenLoopResponse(linear, channel, grid)).disk_alpha);
  }
  const auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"channels", {"thrust_main_n", "thrust_tail_n", "tilt_lon_rad", "tilt_lat_rad"}},
          {"disk_alpha", finite(m.alpha)},
          {"disk_gain_low", m.gain_low},
          {"disk_gain_high", finite(m.gain_high)},
          {"disk_gain_db", {20.0 * std::log10(m.gain_low), finite(20.0 * std::log10(m.gain_high))}},
          {"disk_phase_deg", m.phase_deg},
          {"disk_frequency_hz", m.frequency_hz},
          {"coupled_disk_alpha", finite(m.coupled_alpha)},
          {"coupled_frequency_hz", m.coupled_frequency_hz},
          {"loop_at_a_time_disk_alpha", each}};
}

// The boundaries on the nonlinear flight: a 12 s hover with a doublet, stable when its body rates decay.
// With the linear model's actuator-vector disk, also the nonlinear flight with all four channels' effectiveness at
// its gain range's two ends (just inside), which the disk guarantees stable for the linearisation.
nlohmann::json NonlinearBoundaries(const io::Scenario& hover, const std::vector<InjectionPoint>& breaks,
                                   const AnalyzeSettings& s, const nlohmann::json& actuator_vector) {
  io::Scenario flight = hover;
  flight.simulation.duration_s = kBisectFlightS;
  const StabilityTest test;
  nlohmann::json b;
  b["delay_at_instability_s"] = Optional(DelayAtInstability(flight, test, s.max_delay_s));
  if (actuator_vector.is_object() && actuator_vector["disk_gain_high"].is_number()) {
    // The low end also with the main rotor nominal: a large cut of T_M's effectiveness asks more than the thrust
    // limit for hover (the trim leaves the actuator's range, which no small-signal margin describes).
    nlohmann::json edges = nlohmann::json::object();
    const double low = actuator_vector["disk_gain_low"].get<double>() * 1.001;
    const double high = std::min(actuator_vector["disk_gain_high"].get<double>(), s.max_factor) * 0.999;
    const std::pair<const char*, Vec4> ends[] = {{"gain_low", Vec4::Constant(low)},
                                                 {"gain_high", Vec4::Constant(high)},
                                                 {"gain_low_main_rotor_nominal", Vec4(1.0, low, low, low)}};
    for (const auto& [name, gains] : ends) {
      io::Scenario edge = flight;
      edge.simulation.actuators.effectiveness = gains;
      edges[name] = {{"effectiveness", {gains[0], gains[1], gains[2], gains[3]}},
                     {"stable", FlightIsStable(edge, test)}};
    }
    b["actuator_vector_disk_edges"] = edges;
  }
  nlohmann::json gains = nlohmann::json::object();
  for (const InjectionPoint point : breaks) {
    const int channel = ActuatorChannel(point);
    if (channel < 0) continue;
    StabilityTest kick = test;
    kick.kick_point = point;
    kick.kick = DefaultChirpMagnitude(point);
    const auto up = EffectivenessAtInstability(flight, kick, channel, true, s.max_factor);
    const auto down = EffectivenessAtInstability(flight, kick, channel, false, s.max_factor);
    gains[std::string(InjectionPointName(point))] = {
        {"delay_at_instability_s", Optional(DelayAtInstability(flight, kick, s.max_delay_s, channel))},
        {"factor_up", Optional(up)},
        {"factor_down", Optional(down)},
        {"gain_margin_up_db", up ? nlohmann::json(20.0 * std::log10(*up)) : nlohmann::json()},
        {"gain_margin_down_db", down ? nlohmann::json(20.0 * std::log10(*down)) : nlohmann::json()}};
  }
  b["effectiveness_at_instability"] = gains;
  b["search"] = {{"max_delay_s", s.max_delay_s}, {"max_factor", s.max_factor}, {"flight_s", kBisectFlightS}};
  return b;
}

}  // namespace

std::vector<InjectionPoint> BreakPointsNamed(const std::vector<std::string>& names) {
  std::vector<InjectionPoint> breaks;
  for (const std::string& name : names) {
    const auto point = InjectionPointFromName(name);
    if (!point || !IsBreakPoint(*point))
      throw io::ConfigError("--break " + name +
                            ": not a break point (actuator.thrust_main_n, actuator.thrust_tail_n, actuator.tilt_lon_rad, "
                            "actuator.tilt_lat_rad, command.roll_rad, command.pitch_rad, command.yaw_rad)");
    breaks.push_back(*point);
  }
  return breaks;
}

io::Scenario AnalysisFlight(const io::Scenario& scenario, const AnalyzeSettings& s) {
  if (!(s.sweep_s > 0.0) || !(s.from_hz > 0.0) || !(s.to_hz > s.from_hz) || !std::isfinite(s.to_hz) ||
      !std::isfinite(s.sweep_s)) {
    throw io::ConfigError("--from " + io::FormatExactNumber(s.from_hz) + " --to " + io::FormatExactNumber(s.to_hz) +
                          " --sweep " + io::FormatExactNumber(s.sweep_s) +
                          ": need 0 < FROM < TO and a positive sweep");
  }
  io::Scenario hover = HoverOperatingPoint(scenario);
  hover.simulation.duration_s = kSettleS + s.sweep_s + kTailS;
  hover.resolved["duration_s"] = hover.simulation.duration_s;
  return hover;
}

nlohmann::json Analyze(const io::Scenario& scenario, const AnalyzeSettings& s) {
  std::vector<InjectionPoint> breaks = s.breaks;
  if (breaks.empty()) {
    breaks = {InjectionPoint::kActuatorThrustMain, InjectionPoint::kActuatorThrustTail,
              InjectionPoint::kActuatorTiltLon, InjectionPoint::kActuatorTiltLat};
  }
  const io::Scenario hover = AnalysisFlight(scenario, s);
  nlohmann::json doc;
  doc["scenario"] = hover.resolved;
  doc["operating_point"] = "hover trim at the initial position and heading, gust and turbulence off";
  doc["method"] = "loop breaks measured on the nonlinear closed loop: a logarithmic chirp at the break point, "
                  "L = -S_dc / S_du (CIFER composite of 2, 4, 8, 16 s windows), points with coherence >= 0.9; "
                  "beside them the linear model (plant Jacobians, zero-order hold, the controller's multirate "
                  "schedule linearised)";
  doc["requirements"] = {{"gain_margin_db", 6.0}, {"phase_margin_deg", 45.0}};  // MIL-F-9490D
  // The linear model of the same loop (analysis/linear_loop.hpp), where it can be built (perfect feedback).
  std::optional<LinearLoop> linear;
  nlohmann::json linear_doc;
  const std::vector<double> linear_grid = LogFrequencies(s.from_hz, s.to_hz, 200);
  try {
    linear = LineariseLoop(hover);
    linear_doc = {{"available", true},
                  {"period_s", linear->period_s},
                  {"schedule_length", linear->schedule_length},
                  {"limits_active_at_point", linear->saturated_at_point},
                  {"poles", PolesToJson(ClosedLoopPoles(*linear))},
                  {"actuator_vector", ActuatorVectorMargins(*linear, linear_grid)}};
  } catch (const std::invalid_argument& e) {
    linear_doc = {{"available", false}, {"reason", e.what()}};
  }
  nlohmann::json loops = nlohmann::json::array();
  for (const InjectionPoint point : breaks) {
    SweepSettings sweep;
    sweep.point = point;
    sweep.chirp.magnitude = s.magnitude > 0.0 ? s.magnitude : DefaultChirpMagnitude(point);
    sweep.chirp.start_frequency_hz = s.from_hz;
    sweep.chirp.stop_frequency_hz = s.to_hz;
    sweep.chirp.hold_s = 2.0 / s.from_hz > 0.25 * s.sweep_s ? 0.0 : 2.0 / s.from_hz;
    sweep.chirp.sweep_s = s.sweep_s - sweep.chirp.hold_s;
    sweep.chirp.start_time_s = kSettleS;
    const LoopMeasurement m = MeasureLoopBreak(hover, sweep);
    nlohmann::json j = LoopMeasurementToJson(m);
    j["chirp"] = {{"magnitude", sweep.chirp.magnitude}, {"from_hz", s.from_hz}, {"to_hz", s.to_hz},
                  {"hold_s", sweep.chirp.hold_s}, {"sweep_s", sweep.chirp.sweep_s}};
    const int channel = ActuatorChannel(point);
    if (linear && channel >= 0) j["linear"] = LinearBreak(*linear, channel, linear_grid, m);
    loops.push_back(j);
  }
  doc["loops"] = loops;
  doc["linear_model"] = linear_doc;
  if (s.bisect) {
    doc["nonlinear_boundaries"] =
        NonlinearBoundaries(hover, breaks, s, linear ? linear_doc["actuator_vector"] : nlohmann::json());
  }
  return doc;
}

}  // namespace helitrack::analysis
