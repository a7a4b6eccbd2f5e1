#include "helitrack/io/results_io.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <stdexcept>

namespace helitrack::io {
namespace fs = std::filesystem;

namespace {

nlohmann::json OptionalNumber(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

void WriteTextFile(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + file.string() + "'");
}

}  // namespace

nlohmann::json MetricsToJson(const RunMetrics& m) {
  nlohmann::json j;
  j["rms_pos_error_m"] = m.rms_pos_error_m;
  j["max_pos_error_m"] = m.max_pos_error_m;
  j["rms_pos_error_last10s_m"] = m.rms_pos_error_last10s_m;
  j["max_pos_error_after_gust_m"] = OptionalNumber(m.max_pos_error_after_gust_m);
  j["recovery_time_s"] = OptionalNumber(m.recovery_time_s);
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
  return j;
}

nlohmann::json MakeSummary(const nlohmann::json& resolved, const RunMetrics& m, const SimulationResult& result) {
  nlohmann::json j;
  j["scenario"] = resolved;
  j["metrics"] = MetricsToJson(m);
  j["timing"] = {{"controller_step_us_p50", m.controller_step_us_p50},
                 {"controller_step_us_p99", m.controller_step_us_p99},
                 {"wall_s", m.wall_s},
                 {"realtime_factor", m.realtime_factor}};
  j["failure_reason"] = result.failure_reason;
  j["samples"] = result.samples.size();
  return j;
}

void WriteTimeseriesCsv(const fs::path& file, const SimulationResult& result) {
  std::string text =
      "t_s,x_m,y_m,z_m,x_ref_m,y_ref_m,z_ref_m,vx_mps,vy_mps,vz_mps,vx_ref_mps,vy_ref_mps,vz_ref_mps,"
      "phi_rad,theta_rad,psi_rad,phi_d_rad,theta_d_rad,psi_d_rad,p_radps,q_radps,r_radps,"
      "T_M_N,T_T_N,a_rad,b_rad,wind_x_mps,wind_y_mps,wind_z_mps,pos_error_m,saturated,status\n";
  text.reserve(text.size() + result.samples.size() * 420);
  for (const SimulationSample& s : result.samples) {
    const PlantState& x = s.state;
    const Vec3& v = s.ground_velocity_ned_mps;
    const ReferenceSample& r = s.reference;
    const RotorInputs& u = s.output.inputs;
    const Vec3& ed = s.output.euler_desired_rad;
    const double error = (x.position_ned_m - r.position_ned_m).norm();
    text += fmt::format(
        "{:.4f},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},"
        "{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},"
        "{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.9g},{},{}\n",
        s.time_s, x.position_ned_m.x(), x.position_ned_m.y(), x.position_ned_m.z(), r.position_ned_m.x(),
        r.position_ned_m.y(), r.position_ned_m.z(), v.x(), v.y(), v.z(), r.velocity_ned_mps.x(),
        r.velocity_ned_mps.y(), r.velocity_ned_mps.z(), x.euler_rad.x(), x.euler_rad.y(), x.euler_rad.z(), ed.x(),
        ed.y(), ed.z(), x.omega_body_radps.x(), x.omega_body_radps.y(), x.omega_body_radps.z(), u.thrust_main_n,
        u.thrust_tail_n, u.tilt_lon_rad, u.tilt_lat_rad, s.wind_ned_mps.x(), s.wind_ned_mps.y(), s.wind_ned_mps.z(),
        error, s.output.saturated ? 1 : 0, ToString(s.output.status));
  }
  WriteTextFile(file, text);
}

fs::path MakeStagingDirectory(const fs::path& directory) {
  const fs::path parent = directory.has_parent_path() ? directory.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error("cannot create '" + parent.string() + "': " + ec.message());
  std::mt19937_64 rng(std::random_device{}());
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path staged = parent / fmt::format(".{}.partial-{}-{:x}", directory.filename().string(), getpid(), rng());
    if (fs::create_directory(staged, ec)) return staged;
  }
  throw std::runtime_error("cannot create a staging directory beside '" + directory.string() + "'");
}

void ReplaceDirectory(const fs::path& directory, const fs::path& staged) {
  std::error_code ec;
  fs::path old;
  if (fs::exists(directory)) {
    old = staged;
    old += ".old";
    fs::rename(directory, old, ec);
    if (ec) {
      fs::remove_all(staged, ec);
      throw std::runtime_error("cannot replace '" + directory.string() + "'");
    }
  }
  fs::rename(staged, directory, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, directory, ec);  // put the old results back
    throw std::runtime_error("cannot move results into '" + directory.string() + "'");
  }
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace helitrack::io
