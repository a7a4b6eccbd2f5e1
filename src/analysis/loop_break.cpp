#include "helitrack/analysis/loop_break.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "helitrack/io/scenario_flight.hpp"

namespace helitrack::analysis {
namespace {

using P = InjectionPoint;

// The value the rest of the loop sends at the break point, before the injection, at a logged sample.
double SentAt(const SimulationSample& s, P point, double injected) {
  switch (point) {
    case P::kActuatorThrustMain: return s.output.inputs.thrust_main_n;
    case P::kActuatorThrustTail: return s.output.inputs.thrust_tail_n;
    case P::kActuatorTiltLon: return s.output.inputs.tilt_lon_rad;
    case P::kActuatorTiltLat: return s.output.inputs.tilt_lat_rad;
    // The logged attitude command is the one the inner loop tracked, the injection included.
    case P::kCommandRoll: return s.output.euler_desired_rad.x() - injected;
    case P::kCommandPitch: return s.output.euler_desired_rad.y() - injected;
    case P::kCommandYaw: return s.output.euler_desired_rad.z() - injected;
    default: return 0.0;
  }
}

}  // namespace

io::Scenario HoverOperatingPoint(const io::Scenario& scenario) {
  io::Scenario s = scenario;
  io::HoverSettings hover;
  hover.point_ned_m = s.simulation.initial_state.position_ned_m;
  hover.yaw_rad = s.simulation.initial_state.euler_rad.z();
  s.trajectory = io::TrajectoryConfig{};
  s.trajectory.settings = hover;
  s.simulation.gust.enabled = false;
  s.simulation.turbulence.enabled = false;
  s.resolved["trajectory"] = {{"type", "hover"},
                              {"point_ned_m", {hover.point_ned_m.x(), hover.point_ned_m.y(), hover.point_ned_m.z()}},
                              {"yaw_rad", hover.yaw_rad}};
  s.resolved["wind"]["gust"]["enabled"] = false;
  s.resolved["wind"]["turbulence"]["severity"] = "none";
  return s;
}

bool IsBreakPoint(InjectionPoint point) {
  switch (point) {
    case P::kActuatorThrustMain:
    case P::kActuatorThrustTail:
    case P::kActuatorTiltLon:
    case P::kActuatorTiltLat:
    case P::kCommandRoll:
    case P::kCommandPitch:
    case P::kCommandYaw:
      return true;
    default:
      return false;
  }
}

LoopMeasurement MeasureLoopBreak(const io::Scenario& scenario, const SweepSettings& settings) {
  if (!IsBreakPoint(settings.point))
    throw std::invalid_argument("sweep: " + std::string(InjectionPointName(settings.point)) + " is not a break point");
  if (const auto error = ValidateLogChirp(settings.chirp)) throw std::invalid_argument("sweep.chirp." + *error);
  io::ScenarioFlight flight(scenario);
  ClosedLoop& loop = flight.loop();
  const double period = flight.controller().SamplePeriod();
  LogChirpSettings chirp_settings = settings.chirp;
  chirp_settings.hold_period_s = period;  // injected at the loop rate, held over each controller period
  const LogChirp chirp(chirp_settings);
  const double begin = chirp_settings.start_time_s, end = begin + chirp.DurationS();
  if (begin < 0.0 || end > scenario.simulation.duration_s + 1e-9)
    throw std::invalid_argument("sweep: the chirp (" + std::to_string(begin) + " to " + std::to_string(end) +
                                " s) lies outside the flight (duration_s " +
                                std::to_string(scenario.simulation.duration_s) + ")");
  const InjectionError refused = loop.Inject(settings.point, [&chirp](double t) { return chirp(t); });
  if (refused != InjectionError::kNone)
    throw std::invalid_argument("sweep: the flight's controller cannot be broken at " +
                                std::string(InjectionPointName(settings.point)));
  std::vector<double> d, u, c;
  loop.Subscribe([&](const SimulationSample& s) {
    if (s.time_s < begin - 1e-9 || s.time_s > end + 1e-9) return;
    const double injected = chirp(s.time_s);
    const double sent = SentAt(s, settings.point, injected);
    d.push_back(injected);
    c.push_back(sent);
    u.push_back(sent + injected);
  });
  loop.Run();
  LoopMeasurement m;
  m.point = settings.point;
  m.flight_failed = loop.failed();
  m.failure_reason = loop.failure_reason();
  if (m.flight_failed) return m;
  std::vector<FrequencyResponse> windows;
  for (const double w : settings.windows_s) {
    const int segment = static_cast<int>(std::lround(w / period));
    if (segment < 8 || static_cast<std::size_t>(segment) > d.size())
      throw std::invalid_argument("sweep: a window of " + std::to_string(w) + " s does not fit the record of " +
                                  std::to_string(d.size() * period) + " s");
    windows.push_back(BrokenLoopResponseOf(d, u, c, period, segment));
  }
  m.loop = CompositeResponse(windows, LogFrequencies(chirp_settings.start_frequency_hz,
                                                     chirp_settings.stop_frequency_hz, settings.frequencies));
  std::vector<double> f;
  std::vector<std::complex<double>> l;
  for (std::size_t k = 0; k < m.loop.size(); ++k) {
    if (m.loop.coherence[k] < settings.min_coherence) continue;
    f.push_back(m.loop.frequency_hz[k]);
    l.push_back(m.loop.response[k]);
  }
  m.coherent_points = static_cast<int>(f.size());
  if (f.size() >= 2) m.margins = MarginsOf(f, l);
  return m;
}

bool FlightIsStable(const io::Scenario& scenario, const StabilityTest& test) {
  io::ScenarioFlight flight(scenario);
  ClosedLoop& loop = flight.loop();
  const double t0 = test.kick_time_s, half = 0.5 * test.kick_length_s;
  // A doublet: +kick then -kick, zero mean, so the kick moves the vehicle little.
  loop.Inject(test.kick_point, [=](double t) {
    if (t < t0 || t >= t0 + 2.0 * half) return 0.0;
    return t < t0 + half ? test.kick : -test.kick;
  });
  const double duration = scenario.simulation.duration_s;
  double mid = 0.0, late = 0.0;
  loop.Subscribe([&](const SimulationSample& s) {
    const double rate = s.state.omega_body_radps.norm();
    if (s.time_s >= 0.25 * duration && s.time_s < 0.5 * duration) mid = std::max(mid, rate);
    if (s.time_s >= 0.75 * duration) late = std::max(late, rate);
  });
  loop.Run();
  if (loop.failed()) return false;
  // Decaying, not merely not growing: past the boundary the nonlinear loop settles into a limit cycle of constant
  // amplitude (the tilt loop with one channel delayed 70 ms: 2.2 rad/s peaks from 5 s to 30 s), whose peaks a bare
  // late < mid would call stable.
  return late < test.quiet_radps || late < test.decay_ratio * mid;
}

std::optional<double> DelayAtInstability(const io::Scenario& scenario, const StabilityTest& test, double max_delay_s,
                                         int channel) {
  if (channel > 3) throw std::invalid_argument("delay: channel must be 0 to 3, or negative for all");
  const double h = scenario.simulation.plant_step_s;
  const auto stable_at = [&](long steps) {
    io::Scenario s = scenario;
    (channel < 0 ? s.simulation.actuators.delay_s : s.simulation.actuators.channel_delay_s[channel]) =
        static_cast<double>(steps) * h;
    return FlightIsStable(s, test);
  };
  long lo = 0, hi = std::lround(max_delay_s / h);
  if (!stable_at(lo) || stable_at(hi)) return std::nullopt;
  while (hi - lo > 1) {  // invariant: stable at lo, unstable at hi
    const long mid = lo + (hi - lo) / 2;
    (stable_at(mid) ? lo : hi) = mid;
  }
  return static_cast<double>(hi) * h;
}

std::optional<double> EffectivenessAtInstability(const io::Scenario& scenario, const StabilityTest& test, int channel,
                                                 bool up, double max_factor, double relative_tol) {
  if (channel < 0 || channel > 3) throw std::invalid_argument("effectiveness: channel must be 0 to 3");
  const auto stable_at = [&](double factor) {
    io::Scenario s = scenario;
    s.simulation.actuators.effectiveness[channel] *= factor;
    return FlightIsStable(s, test);
  };
  // Bisection on log(factor): stable at lo (1), unstable at hi.
  double lo = 0.0, hi = (up ? 1.0 : -1.0) * std::log(max_factor);
  if (!stable_at(1.0) || stable_at(std::exp(hi))) return std::nullopt;
  while (std::abs(hi - lo) > relative_tol) {
    const double mid = 0.5 * (lo + hi);
    (stable_at(std::exp(mid)) ? lo : hi) = mid;
  }
  return std::exp(hi);
}

namespace {

nlohmann::json Optional(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

}  // namespace

nlohmann::json MarginsToJson(const LoopMargins& m) {
  return {{"gain_margin_up_db", Optional(m.gain_margin_up_db)},
          {"gain_margin_up_hz", Optional(m.gain_margin_up_hz)},
          {"gain_margin_down_db", Optional(m.gain_margin_down_db)},
          {"gain_margin_down_hz", Optional(m.gain_margin_down_hz)},
          {"phase_margin_deg", Optional(m.phase_margin_deg)},
          {"crossover_hz", Optional(m.crossover_hz)},
          {"delay_margin_s", Optional(m.delay_margin_s)},
          {"disk_margin_alpha", m.disk_alpha},
          {"disk_gain_range", {m.disk_gain_low, m.disk_gain_high}},
          {"disk_phase_deg", m.disk_phase_deg},
          {"disk_frequency_hz", m.disk_frequency_hz},
          {"peak_sensitivity", m.peak_sensitivity},
          {"peak_complementary_sensitivity", m.peak_complementary},
          {"sensitivity_bandwidth_hz", Optional(m.sensitivity_bandwidth_hz)},
          {"complementary_bandwidth_hz", Optional(m.complementary_bandwidth_hz)}};
}

double DefaultChirpMagnitude(InjectionPoint point) {
  switch (point) {
    case P::kActuatorThrustMain: return 0.8;  // N: 1 % of the hover thrust
    case P::kActuatorThrustTail: return 0.1;  // N
    default: return 0.005;                    // rad: 0.3 deg of rotor tilt or of the attitude command
  }
}

nlohmann::json BodeToJson(const std::vector<double>& frequency_hz, const std::vector<std::complex<double>>& loop,
                          const std::optional<double>& crossover_hz) {
  std::vector<double> phase = UnwrappedPhase(loop);
  // Unwrapped from wherever the grid starts; shifted by whole turns so that the phase at the gain crossover (or at
  // the first point) lies in (-360, 0] deg, where a Bode or Nichols chart reads its margins against -180.
  if (!phase.empty()) {
    double at = phase.front();
    if (crossover_hz) {
      for (std::size_t k = 0; k + 1 < loop.size(); ++k)
        if (frequency_hz[k + 1] >= *crossover_hz) {
          at = phase[k];
          break;
        }
    }
    const double turns = std::ceil(at / (2.0 * kPi));
    for (double& p : phase) p -= turns * 2.0 * kPi;
  }
  nlohmann::json mag = nlohmann::json::array(), ph = nlohmann::json::array();
  for (std::size_t k = 0; k < loop.size(); ++k) {
    mag.push_back(20.0 * std::log10(std::abs(loop[k])));
    ph.push_back(phase[k] * 180.0 / kPi);
  }
  return {{"frequency_hz", frequency_hz}, {"magnitude_db", mag}, {"phase_deg", ph}};
}

nlohmann::json LoopMeasurementToJson(const LoopMeasurement& m) {
  nlohmann::json j;
  j["break"] = std::string(InjectionPointName(m.point));
  j["flight_failed"] = m.flight_failed;
  j["failure_reason"] = m.failure_reason;
  j["coherent_points"] = m.coherent_points;
  j["margins"] = m.coherent_points >= 2 ? MarginsToJson(m.margins) : nlohmann::json();
  j["response"] = BodeToJson(m.loop.frequency_hz, m.loop.response, m.margins.crossover_hz);
  j["response"]["coherence"] = m.loop.coherence;
  return j;
}

}  // namespace helitrack::analysis
