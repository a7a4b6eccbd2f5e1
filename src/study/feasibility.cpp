#include "helitrack/study/feasibility.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <string>
#include <variant>
#include <vector>

#include "helitrack/io/config_reader.hpp"

namespace helitrack::study {

namespace {

// The fixed grid of CheckFeasibility [s].
constexpr double kGridStepS = 0.01;
// Samples per knot interval shorter than the grid spans (the grid alone gives every longer one at least this many).
constexpr int kSamplesPerShortInterval = 8;

// The knot times of a reference, where it may change fastest: a path file's rows, a route's waypoints, a yaw
// schedule's times. Rows closer than the grid step would fall between its samples.
std::vector<double> KnotTimes(const io::TrajectoryConfig& c) {
  std::vector<double> knots;
  if (const auto* path = std::get_if<io::PathFileSettings>(&c.settings)) knots = path->samples.times_s;
  if (const auto* route = std::get_if<WaypointSettings>(&c.settings))
    knots = WaypointTrajectory(*route).spline().knot_times_s();
  if (c.yaw.mode == YawMode::kSchedule)
    knots.insert(knots.end(), c.yaw.schedule_times_s.begin(), c.yaw.schedule_times_s.end());
  std::sort(knots.begin(), knots.end());
  return knots;
}

// `part` (another stretch of the same flight) folded into `whole`: the peaks of both, the earliest violation.
void Merge(const FeasibilityReport& part, FeasibilityReport* whole) {
  whole->peak_acceleration_mps2 = std::max(whole->peak_acceleration_mps2, part.peak_acceleration_mps2);
  whole->peak_tilt_rad = std::max(whole->peak_tilt_rad, part.peak_tilt_rad);
  whole->peak_thrust_n = std::max(whole->peak_thrust_n, part.peak_thrust_n);
  whole->min_thrust_n = std::min(whole->min_thrust_n, part.min_thrust_n);
  whole->peak_yaw_rate_radps = std::max(whole->peak_yaw_rate_radps, part.peak_yaw_rate_radps);
  whole->peak_yaw_acceleration_radps2 =
      std::max(whole->peak_yaw_acceleration_radps2, part.peak_yaw_acceleration_radps2);
  if (!part.feasible && (whole->feasible || part.violation_time_s < whole->violation_time_s)) {
    const double peak_acceleration = whole->peak_acceleration_mps2, peak_tilt = whole->peak_tilt_rad,
                 peak_thrust = whole->peak_thrust_n, min_thrust = whole->min_thrust_n,
                 peak_yaw_rate = whole->peak_yaw_rate_radps,
                 peak_yaw_acceleration = whole->peak_yaw_acceleration_radps2;
    *whole = part;
    whole->peak_acceleration_mps2 = peak_acceleration;
    whole->peak_tilt_rad = peak_tilt;
    whole->peak_thrust_n = peak_thrust;
    whole->min_thrust_n = min_thrust;
    whole->peak_yaw_rate_radps = peak_yaw_rate;
    whole->peak_yaw_acceleration_radps2 = peak_yaw_acceleration;
  }
}

}  // namespace

FeasibilityReport CheckReferenceFeasibility(const io::Scenario& scenario) {
  const auto trajectory = io::MakeTrajectory(scenario.trajectory);
  const FeasibilityLimits limits = scenario.controller.ReferenceLimits();
  const double end_s = scenario.simulation.duration_s;
  FeasibilityReport report = CheckFeasibility(*trajectory, scenario.vehicle, limits, 0.0, end_s, kGridStepS);
  // Every knot interval the grid would step over, sampled on a grid of its own (its ends included).
  const std::vector<double> knots = KnotTimes(scenario.trajectory);
  for (std::size_t i = 1; i < knots.size(); ++i) {
    const double from = std::max(knots[i - 1], 0.0), to = std::min(knots[i], end_s);
    const double span = to - from;
    if (!(span > 0.0) || span >= kSamplesPerShortInterval * kGridStepS) continue;
    Merge(CheckFeasibility(*trajectory, scenario.vehicle, limits, from, to, span / kSamplesPerShortInterval), &report);
  }
  return report;
}

FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible) {
  const FeasibilityReport report = CheckReferenceFeasibility(scenario);
  if (!report.feasible && !allow_infeasible) {
    const std::string& limit = report.violated_limit;
    const char* what = limit == "tilt_max_rad"                  ? "the tilt of the thrust vector it needs"
                       : limit == "yaw_rate_max_radps"          ? "the yaw rate it needs [rad/s]"
                       : limit == "yaw_acceleration_max_radps2" ? "the yaw acceleration it needs [rad/s^2]"
                                                                : "the main-rotor thrust it needs";
    throw io::ConfigError(io::LocateSettings(scenario, fmt::format(
        "trajectory: infeasible at t = {:.2f} s: {} ({:.4g}) breaks {} = {:.4g} (--allow-infeasible flies it "
        "anyway)",
        report.violation_time_s, what, report.violation_value, scenario.controller.ReferenceLimitKey(limit),
        report.limit_value)));
  }
  return report;
}

nlohmann::json FeasibilityToJson(const FeasibilityReport& r) {
  nlohmann::json j = {{"feasible", r.feasible},
                      {"peak_acceleration_mps2", r.peak_acceleration_mps2},
                      {"peak_tilt_rad", r.peak_tilt_rad},
                      {"peak_thrust_n", r.peak_thrust_n},
                      {"min_thrust_n", r.min_thrust_n},
                      {"peak_yaw_rate_radps", r.peak_yaw_rate_radps},
                     {"peak_yaw_acceleration_radps2", r.peak_yaw_acceleration_radps2}};
  if (!r.feasible) {
    j["flown_infeasible"] = true;
    j["violation"] = {{"time_s", r.violation_time_s},
                      {"limit", r.violated_limit},
                      {"value", r.violation_value},
                      {"limit_value", r.limit_value}};
  }
  return j;
}

}  // namespace helitrack::study
