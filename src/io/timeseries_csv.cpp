// timeseries.csv: its columns, each written once, and the streaming writer (results_io.hpp).
#include <fmt/format.h>

#include <fstream>
#include <iterator>
#include <string>

#include "helitrack/io/results_io.hpp"

namespace helitrack::io {
namespace fs = std::filesystem;

namespace {

// The columns of timeseries.csv, each once: the header, the CSV writer and Python's SimulationResult read these.
// Precision: 9 significant digits (a float's round trip and more), the wind 6, the time 4 decimals (a 0.1 ms grid).
using S = const SimulationSample&;
double PositionError(S s) { return (s.state.position_ned_m - s.reference.position_ned_m).norm(); }
constexpr TimeseriesColumn kColumns[] = {
    {"t_s", [](S s) { return s.time_s; }, 4, true},
    {"x_m", [](S s) { return s.state.position_ned_m.x(); }},
    {"y_m", [](S s) { return s.state.position_ned_m.y(); }},
    {"z_m", [](S s) { return s.state.position_ned_m.z(); }},
    {"x_ref_m", [](S s) { return s.reference.position_ned_m.x(); }},
    {"y_ref_m", [](S s) { return s.reference.position_ned_m.y(); }},
    {"z_ref_m", [](S s) { return s.reference.position_ned_m.z(); }},
    {"vx_mps", [](S s) { return s.ground_velocity_ned_mps.x(); }},
    {"vy_mps", [](S s) { return s.ground_velocity_ned_mps.y(); }},
    {"vz_mps", [](S s) { return s.ground_velocity_ned_mps.z(); }},
    {"vx_ref_mps", [](S s) { return s.reference.velocity_ned_mps.x(); }},
    {"vy_ref_mps", [](S s) { return s.reference.velocity_ned_mps.y(); }},
    {"vz_ref_mps", [](S s) { return s.reference.velocity_ned_mps.z(); }},
    {"phi_rad", [](S s) { return s.state.euler_rad.x(); }},
    {"theta_rad", [](S s) { return s.state.euler_rad.y(); }},
    {"psi_rad", [](S s) { return s.state.euler_rad.z(); }},
    {"phi_d_rad", [](S s) { return s.output.euler_desired_rad.x(); }},
    {"theta_d_rad", [](S s) { return s.output.euler_desired_rad.y(); }},
    {"psi_d_rad", [](S s) { return s.output.euler_desired_rad.z(); }},
    {"p_radps", [](S s) { return s.state.omega_body_radps.x(); }},
    {"q_radps", [](S s) { return s.state.omega_body_radps.y(); }},
    {"r_radps", [](S s) { return s.state.omega_body_radps.z(); }},
    {"T_M_N", [](S s) { return s.output.inputs.thrust_main_n; }},
    {"T_T_N", [](S s) { return s.output.inputs.thrust_tail_n; }},
    {"a_rad", [](S s) { return s.output.inputs.tilt_lon_rad; }},
    {"b_rad", [](S s) { return s.output.inputs.tilt_lat_rad; }},
    {"wind_x_mps", [](S s) { return s.wind_ned_mps.x(); }, 6},
    {"wind_y_mps", [](S s) { return s.wind_ned_mps.y(); }, 6},
    {"wind_z_mps", [](S s) { return s.wind_ned_mps.z(); }, 6},
    {"pos_error_m", PositionError},
};
// With sensing active (docs/sensing.md): the estimate the controller flew on and its 1-sigma, beside the truth.
constexpr TimeseriesColumn kEstimateColumns[] = {
    {"x_est_m", [](S s) { return s.estimate.measurement.position_ned_m.x(); }},
    {"y_est_m", [](S s) { return s.estimate.measurement.position_ned_m.y(); }},
    {"z_est_m", [](S s) { return s.estimate.measurement.position_ned_m.z(); }},
    {"vx_est_mps", [](S s) { return s.estimate.measurement.velocity_ned_mps.x(); }},
    {"vy_est_mps", [](S s) { return s.estimate.measurement.velocity_ned_mps.y(); }},
    {"vz_est_mps", [](S s) { return s.estimate.measurement.velocity_ned_mps.z(); }},
    {"phi_est_rad", [](S s) { return s.estimate.measurement.euler_rad.x(); }},
    {"theta_est_rad", [](S s) { return s.estimate.measurement.euler_rad.y(); }},
    {"psi_est_rad", [](S s) { return s.estimate.measurement.euler_rad.z(); }},
    {"x_sigma_m", [](S s) { return s.estimate.position_sigma_m.x(); }, 6},
    {"y_sigma_m", [](S s) { return s.estimate.position_sigma_m.y(); }, 6},
    {"z_sigma_m", [](S s) { return s.estimate.position_sigma_m.z(); }, 6},
    {"vx_sigma_mps", [](S s) { return s.estimate.velocity_sigma_mps.x(); }, 6},
    {"vy_sigma_mps", [](S s) { return s.estimate.velocity_sigma_mps.y(); }, 6},
    {"vz_sigma_mps", [](S s) { return s.estimate.velocity_sigma_mps.z(); }, 6},
    {"roll_sigma_rad", [](S s) { return s.estimate.attitude_sigma_rad.x(); }, 6},
    {"pitch_sigma_rad", [](S s) { return s.estimate.attitude_sigma_rad.y(); }, 6},
    {"yaw_sigma_rad", [](S s) { return s.estimate.attitude_sigma_rad.z(); }, 6},
    {"gnss_innov_x_m", [](S s) { return s.estimate.gnss_position_innovation_m.x(); }, 6},
    {"gnss_innov_y_m", [](S s) { return s.estimate.gnss_position_innovation_m.y(); }, 6},
    {"gnss_innov_z_m", [](S s) { return s.estimate.gnss_position_innovation_m.z(); }, 6},
};

std::string TimeseriesHeader(bool with_estimate) {
  std::string header;
  for (const TimeseriesColumn& c : kColumns) header += std::string(header.empty() ? "" : ",") + c.name;
  header += ",saturated,status";
  if (with_estimate) {
    for (const TimeseriesColumn& c : kEstimateColumns) header += std::string(",") + c.name;
    header += ",estimator_status";
  }
  return header;
}

void AppendValues(std::string* text, std::span<const TimeseriesColumn> columns, const SimulationSample& s) {
  for (const TimeseriesColumn& c : columns) {
    if (c.fixed) {
      fmt::format_to(std::back_inserter(*text), "{:.{}f},", c.value(s), c.precision);
    } else {
      fmt::format_to(std::back_inserter(*text), "{:.{}g},", c.value(s), c.precision);
    }
  }
}

void AppendTimeseriesRow(std::string* text, const SimulationSample& s, bool with_estimate) {
  AppendValues(text, kColumns, s);
  fmt::format_to(std::back_inserter(*text), "{},{}", s.output.saturated ? 1 : 0, ToString(s.output.status));
  if (with_estimate) {
    text->push_back(',');
    AppendValues(text, kEstimateColumns, s);
    text->append(ToString(s.estimate.status));
  }
  text->push_back('\n');
}

}  // namespace

std::span<const TimeseriesColumn> TimeseriesColumns() { return kColumns; }
std::span<const TimeseriesColumn> TimeseriesEstimateColumns() { return kEstimateColumns; }

struct TimeseriesCsvWriter::Impl {
  fs::path file;
  std::ofstream out;
  std::string buffer;
  bool closed = false;
  bool with_estimate = false;
  void Flush() {
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    buffer.clear();
  }
};

TimeseriesCsvWriter::TimeseriesCsvWriter(const fs::path& file, bool with_estimate) : impl_(std::make_unique<Impl>()) {
  impl_->file = file;
  impl_->with_estimate = with_estimate;
  impl_->out.open(file, std::ios::binary | std::ios::trunc);
  if (!impl_->out) throw std::runtime_error("cannot write '" + file.string() + "'");
  impl_->buffer.reserve(1 << 20);
  impl_->buffer = TimeseriesHeader(with_estimate);
  impl_->buffer += "\n";
}

TimeseriesCsvWriter::~TimeseriesCsvWriter() = default;

void TimeseriesCsvWriter::Append(const SimulationSample& sample) {
  AppendTimeseriesRow(&impl_->buffer, sample, impl_->with_estimate);
  if (impl_->buffer.size() >= (1u << 20)) impl_->Flush();  // bounded buffer: memory stays flat
}

void TimeseriesCsvWriter::Close() {
  if (impl_->closed) return;
  impl_->closed = true;
  impl_->Flush();
  impl_->out.close();
  if (!impl_->out) throw std::runtime_error("cannot write '" + impl_->file.string() + "'");
}

void WriteTimeseriesCsv(const fs::path& file, const SimulationResult& result) {
  TimeseriesCsvWriter writer(file, result.sensing.active);
  for (const SimulationSample& s : result.samples) writer.Append(s);
  writer.Close();
}

}  // namespace helitrack::io
