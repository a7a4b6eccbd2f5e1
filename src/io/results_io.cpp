#include "helitrack/io/results_io.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <thread>
#include <utility>

#ifndef HELITRACK_VERSION
#define HELITRACK_VERSION "unknown"
#endif

namespace helitrack::io {
namespace fs = std::filesystem;

namespace {

nlohmann::json OptionalNumber(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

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

namespace {

std::string ErrnoText() { return std::strerror(errno); }

// fsync of one file or folder; a folder's entries (names) are durable only once the folder itself is synced.
void SyncPath(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "' to sync it: " + ErrnoText());
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (rc != 0) throw std::runtime_error("cannot sync '" + path.string() + "': " + std::strerror(saved));
}

// Every file and folder under `root`, and `root` itself, on disk before the rename that publishes it.
void SyncTree(const fs::path& root) {
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(root)) {
    const fs::file_status status = entry.symlink_status();
    if (fs::is_regular_file(status)) SyncPath(entry.path(), false);
    if (fs::is_directory(status)) SyncPath(entry.path(), true);
  }
  SyncPath(root, true);
}

// Test hook: HELITRACK_TEST_SLOW_WRITER_MS=N sleeps N ms at each step of a commit, so that the kill test can stop a
// run while it writes (tests/unit/output_safety_test.cpp). Unset in normal use.
void TestPause() {
  static const long pause_ms = [] {
    const char* text = std::getenv("HELITRACK_TEST_SLOW_WRITER_MS");
    return text ? std::strtol(text, nullptr, 10) : 0L;
  }();
  if (pause_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
}

fs::path ParentOf(const fs::path& target) { return target.parent_path(); }

// fmt rather than "." + name: GCC 12 warns falsely (-Wrestrict) on a literal + a temporary string.
std::string StagingPrefix(const fs::path& target) {
  return fmt::format(".{}.helitrack-staging-", target.filename().string());
}
std::string OldPrefix(const fs::path& target) { return fmt::format(".{}.helitrack-old-", target.filename().string()); }

// "PID-HEX" as the staging and old folders end: anything else beside the target is not ours and stays.
bool IsPidAndToken(const std::string& suffix) {
  const std::size_t dash = suffix.find('-');
  if (dash == 0 || dash == std::string::npos || dash + 1 == suffix.size()) return false;
  return std::all_of(suffix.begin(), suffix.begin() + static_cast<long>(dash), [](char c) { return c >= '0' && c <= '9'; }) &&
         std::all_of(suffix.begin() + static_cast<long>(dash) + 1, suffix.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

bool StartsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// Under the lock no other helitrack process writes this target, so every staging folder beside it is a dead run's.
// An old result parked by the two-rename fallback of a killed run is put back when the target is missing.
void RemoveStaleStaging(const fs::path& target) {
  const std::string staging_prefix = StagingPrefix(target), old_prefix = OldPrefix(target);
  std::error_code ec;
  std::vector<fs::path> stale, old;
  for (const fs::directory_entry& entry : fs::directory_iterator(ParentOf(target), ec)) {
    const std::string name = entry.path().filename().string();
    if (StartsWith(name, staging_prefix) && IsPidAndToken(name.substr(staging_prefix.size())))
      stale.push_back(entry.path());
    if (StartsWith(name, old_prefix) && IsPidAndToken(name.substr(old_prefix.size()))) old.push_back(entry.path());
  }
  if (!fs::exists(fs::symlink_status(target, ec)) && !old.empty() && ReadResultMarker(old.front())) {
    fs::rename(old.front(), target, ec);
    if (!ec) old.erase(old.begin());
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
  for (const fs::path& p : old) fs::remove_all(p, ec);
}

std::string RandomToken() {
  static thread_local std::mt19937_64 rng(std::random_device{}());
  return fmt::format("{:x}", rng());
}

// `folder` equals `path` or contains it (both absolute and normal).
bool Contains(const fs::path& folder, const fs::path& path) {
  const auto [f, p] = std::mismatch(folder.begin(), folder.end(), path.begin(), path.end());
  (void)p;
  if (f == folder.end()) return true;
  // "/a/b/" iterates with an empty last element: a trailing separator does not make a difference.
  return std::next(f) == folder.end() && f->empty();
}

fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

bool IsEmptyDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_empty(p, ec) && !ec;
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
  if (m.estimation) {  // sensing active (docs/sensing.md)
    const EstimationMetrics& e = *m.estimation;
    const EstimatorCounters& c = e.counters;
    j["estimation"] = {
        {"position_rms_ned_m", {e.position_rms_m.x(), e.position_rms_m.y(), e.position_rms_m.z()}},
        {"position_rms_m", e.position_rms_norm_m},
        {"position_rms_last10s_ned_m",
         {e.position_rms_last10s_m.x(), e.position_rms_last10s_m.y(), e.position_rms_last10s_m.z()}},
        {"velocity_rms_mps", e.velocity_rms_mps},
        {"attitude_rms_rad", e.attitude_rms_rad},
        {"raw_gnss_position_rms_ned_m",
         {e.raw_gnss_position_rms_m.x(), e.raw_gnss_position_rms_m.y(), e.raw_gnss_position_rms_m.z()}},
        {"dead_reckoning_fraction", e.dead_reckoning_fraction},
        {"gnss_position_fused", c.gnss_position_fused},
        {"gnss_position_rejected", c.gnss_position_rejected},
        {"gnss_velocity_fused", c.gnss_velocity_fused},
        {"gnss_velocity_rejected", c.gnss_velocity_rejected},
        {"heading_fused", c.heading_fused},
        {"heading_rejected", c.heading_rejected},
        {"baro_fused", c.baro_fused},
        {"baro_rejected", c.baro_rejected},
        {"late_dropped", c.late_dropped},
        {"resets", c.resets},
        {"imu_clipped", c.imu_clipped}};
  }
  return j;
}

namespace {

double NumberAt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number())
    throw std::runtime_error("record: '" + where + key + "' missing or not a number");
  return j[key].get<double>();
}

long CountAt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_integer())
    throw std::runtime_error("record: '" + where + key + "' missing or not an integer");
  return j[key].get<long>();
}

std::optional<double> OptionalNumberAt(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key)) throw std::runtime_error("record: '" + key + "' missing");
  if (j[key].is_null()) return std::nullopt;
  return NumberAt(j, key, "");
}

bool FlagAt(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_boolean())
    throw std::runtime_error("record: '" + key + "' missing or not a boolean");
  return j[key].get<bool>();
}

Vec3 Vec3At(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != 3)
    throw std::runtime_error("record: '" + where + key + "' missing or not three numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) throw std::runtime_error("record: '" + where + key + "' not three numbers");
    v[i] = j[key][i].get<double>();
  }
  return v;
}

InputCost InputCostAt(const nlohmann::json& costs, const std::string& input, const std::string& unit) {
  if (!costs.contains(input)) throw std::runtime_error("record: 'input_cost." + input + "' missing");
  const nlohmann::json& c = costs[input];
  const std::string where = "input_cost." + input + ".";
  InputCost cost;
  cost.rms_from_trim = NumberAt(c, "rms_from_trim_" + unit, where);
  cost.travel_per_s = NumberAt(c, "travel_" + unit + "_per_s", where);
  cost.on_limit_fraction = NumberAt(c, "on_limit_fraction", where);
  return cost;
}

}  // namespace

RunMetrics MetricsFromJson(const nlohmann::json& j) {
  RunMetrics m;
  m.rms_pos_error_m = NumberAt(j, "rms_pos_error_m", "");
  m.max_pos_error_m = NumberAt(j, "max_pos_error_m", "");
  m.rms_pos_error_last10s_m = NumberAt(j, "rms_pos_error_last10s_m", "");
  m.max_pos_error_after_gust_m = OptionalNumberAt(j, "max_pos_error_after_gust_m");
  m.recovery_time_s = OptionalNumberAt(j, "recovery_time_s");
  m.max_abs_a_rad = NumberAt(j, "max_abs_a_rad", "");
  m.max_abs_b_rad = NumberAt(j, "max_abs_b_rad", "");
  m.T_M_min_N = NumberAt(j, "T_M_min_N", "");
  m.T_M_max_N = NumberAt(j, "T_M_max_N", "");
  m.T_T_min_N = NumberAt(j, "T_T_min_N", "");
  m.T_T_max_N = NumberAt(j, "T_T_max_N", "");
  m.saturated_fraction = NumberAt(j, "saturated_fraction", "");
  if (!j.contains("input_cost") || !j["input_cost"].is_object())
    throw std::runtime_error("record: 'input_cost' missing");
  const nlohmann::json& costs = j["input_cost"];
  m.thrust_main = InputCostAt(costs, "T_M", "N");
  m.thrust_tail = InputCostAt(costs, "T_T", "N");
  m.tilt_lon = InputCostAt(costs, "a", "rad");
  m.tilt_lat = InputCostAt(costs, "b", "rad");
  m.inputs_within_limits = FlagAt(j, "inputs_within_limits");
  m.all_finite = FlagAt(j, "all_finite");
  m.failed = FlagAt(j, "failed");
  if (j.contains("estimation")) {
    const nlohmann::json& ej = j["estimation"];
    const std::string w = "estimation.";
    EstimationMetrics e;
    e.position_rms_m = Vec3At(ej, "position_rms_ned_m", w);
    e.position_rms_norm_m = NumberAt(ej, "position_rms_m", w);
    e.position_rms_last10s_m = Vec3At(ej, "position_rms_last10s_ned_m", w);
    e.velocity_rms_mps = NumberAt(ej, "velocity_rms_mps", w);
    e.attitude_rms_rad = NumberAt(ej, "attitude_rms_rad", w);
    e.raw_gnss_position_rms_m = Vec3At(ej, "raw_gnss_position_rms_ned_m", w);
    e.dead_reckoning_fraction = NumberAt(ej, "dead_reckoning_fraction", w);
    EstimatorCounters& c = e.counters;
    c.gnss_position_fused = CountAt(ej, "gnss_position_fused", w);
    c.gnss_position_rejected = CountAt(ej, "gnss_position_rejected", w);
    c.gnss_velocity_fused = CountAt(ej, "gnss_velocity_fused", w);
    c.gnss_velocity_rejected = CountAt(ej, "gnss_velocity_rejected", w);
    c.heading_fused = CountAt(ej, "heading_fused", w);
    c.heading_rejected = CountAt(ej, "heading_rejected", w);
    c.baro_fused = CountAt(ej, "baro_fused", w);
    c.baro_rejected = CountAt(ej, "baro_rejected", w);
    c.late_dropped = CountAt(ej, "late_dropped", w);
    c.resets = CountAt(ej, "resets", w);
    c.imu_clipped = CountAt(ej, "imu_clipped", w);
    m.estimation = e;
  }
  // A metric added to MetricsToJson must be read here too, or a resumed study would lose it.
  if (MetricsToJson(m) != j) throw std::runtime_error("record: metrics carry keys this version does not read");
  return m;
}

nlohmann::json TimingToJson(const RunMetrics& m) {
  return {{"controller_step_us_p50", m.controller_step_us_p50},
          {"controller_step_us_p99", m.controller_step_us_p99},
          {"wall_s", m.wall_s},
          {"realtime_factor", m.realtime_factor}};
}

nlohmann::json MakeSummary(const nlohmann::json& resolved, const RunMetrics& m, const SimulationResult& result) {
  nlohmann::json j;
  j["scenario"] = resolved;
  j["metrics"] = MetricsToJson(m);
  j["timing"] = TimingToJson(m);
  j["failure_reason"] = result.failure_reason;
  // A streamed run keeps no samples; it logged one controller step time per sample.
  j["samples"] = result.samples.empty() ? result.controller_step_us.size() : result.samples.size();
  return j;
}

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

void WriteTextFile(const fs::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + file.string() + "'");
}

void WriteFileAtomically(const fs::path& file, std::string_view contents) {
  const fs::path parent = file.has_parent_path() ? file.parent_path() : fs::path(".");
  const fs::path temp = parent / fmt::format(".{}.helitrack-tmp-{}-{}", file.filename().string(), ::getpid(),
                                             RandomToken());
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write '" + file.string() + "': " + ErrnoText());
  std::size_t written = 0;
  bool ok = true;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      break;
    }
    written += static_cast<std::size_t>(n);
  }
  const int saved = errno;
  ok = ok && ::fsync(fd) == 0;
  ok = (::close(fd) == 0) && ok;
  if (!ok || ::rename(temp.c_str(), file.c_str()) != 0) {
    const std::string why = std::strerror(ok ? errno : saved);
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot write '" + file.string() + "': " + why);
  }
  SyncPath(parent, true);
}

std::string HelitrackVersion() { return HELITRACK_VERSION; }

void WriteResultMarker(const fs::path& directory, const ResultMarker& marker) {
  const nlohmann::json j = {{"tool", "helitrack"},
                            {"kind", marker.kind},
                            {"version", marker.version.empty() ? HelitrackVersion() : marker.version},
                            {"state", marker.state}};
  WriteFileAtomically(directory / kResultMarkerFile, j.dump(2) + "\n");
}

std::optional<ResultMarker> ReadResultMarker(const fs::path& directory) {
  const fs::path file = directory / kResultMarkerFile;
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(file, ec))) return std::nullopt;
  if (fs::file_size(file, ec) > 65536 || ec) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || j.value("tool", nlohmann::json()) != "helitrack") return std::nullopt;
  ResultMarker m;
  const auto text = [&](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  m.kind = text("kind");
  m.state = text("state");
  m.version = text("version");
  return m;
}

fs::path NormalizeOutputPath(const fs::path& directory) {
  fs::path p = fs::absolute(directory).lexically_normal();
  while (!p.has_filename() && p.has_relative_path()) p = p.parent_path();  // "dir/" is "dir"
  return p;
}

void CheckOutputDirectory(const fs::path& directory, const std::vector<std::string>& inputs) {
  const std::string shown = directory.string();
  const auto refuse = [&](const std::string& why) {
    throw OutputError("output folder '" + shown + "' " + why + "; nothing was written");
  };
  if (directory.empty()) throw OutputError("output folder: the path is empty; nothing was written");
  const fs::path target = NormalizeOutputPath(directory);
  if (!target.has_relative_path()) refuse("is the root folder");
  const fs::path resolved = Resolved(target);
  if (!resolved.has_relative_path()) refuse("is the root folder");
  std::error_code ec;
  const fs::path cwd = Resolved(fs::current_path(ec));
  if (!ec && Contains(resolved, cwd))
    refuse(resolved == cwd ? "is the working folder" : "contains the working folder");
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    const fs::path home_path = Resolved(home);
    if (Contains(resolved, home_path))
      refuse(resolved == home_path ? "is the home folder" : "contains the home folder");
  }
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    if (Contains(resolved, Resolved(input)))
      refuse(Resolved(input) == resolved ? "is the input file '" + input + "'"
                                         : "contains the input file '" + input + "'");
  }
  const fs::file_status status = fs::symlink_status(target, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) refuse("cannot be inspected: " + ec.message());
  if (!fs::exists(status)) return;
  if (fs::is_symlink(status)) refuse("is a symbolic link (give the folder it points to)");
  if (!fs::is_directory(status)) refuse("is an existing file, not a result folder");
  if (ReadResultMarker(target) || IsEmptyDirectory(target)) return;
  refuse(std::string("is a folder helitrack did not write (it has no ") + kResultMarkerFile +
         " marker), so it is not replaced");
}

OutputLock::OutputLock(const fs::path& directory) {
  const fs::path target = NormalizeOutputPath(directory);
  lock_file_ = ParentOf(target) / fmt::format(".{}.helitrack-lock", target.filename().string());
  // The holder removes the lock file on release, so a lock taken on a file that has meanwhile been removed (or
  // replaced) is retried on the file now at the path.
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(lock_file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw OutputError("output folder '" + directory.string() + "': cannot create the lock file '" +
                        lock_file_.string() + "': " + ErrnoText());
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int saved = errno;
      ::close(fd_);
      fd_ = -1;
      if (saved == EWOULDBLOCK)
        throw OutputError("another helitrack run is writing '" + directory.string() + "'; nothing was written");
      throw OutputError("output folder '" + directory.string() + "': cannot lock '" + lock_file_.string() +
                        "': " + std::strerror(saved));
    }
    struct stat held {}, at_path {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock_file_.c_str(), &at_path) == 0 && held.st_dev == at_path.st_dev &&
        held.st_ino == at_path.st_ino)
      return;
    ::close(fd_);
    fd_ = -1;
  }
  throw OutputError("output folder '" + directory.string() + "': cannot take the lock '" + lock_file_.string() + "'");
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(lock_file_.c_str());  // while still held: see the constructor
  ::close(fd_);
}

StagedResultDirectory::StagedResultDirectory(const fs::path& directory, std::string kind,
                                             const std::vector<std::string>& inputs)
    : kind_(std::move(kind)) {
  CheckOutputDirectory(directory, inputs);
  target_ = NormalizeOutputPath(directory);
  std::error_code ec;
  fs::create_directories(ParentOf(target_), ec);
  if (ec)
    throw OutputError("output folder '" + directory.string() + "': cannot create its parent folder '" +
                      ParentOf(target_).string() + "': " + ec.message());
  lock_ = std::make_unique<OutputLock>(directory);
  CheckOutputDirectory(directory, inputs);  // again under the lock: what another run left is checked too
  RemoveStaleStaging(target_);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate =
        ParentOf(target_) / fmt::format("{}{}-{}", StagingPrefix(target_), ::getpid(), RandomToken());
    if (fs::create_directory(candidate, ec)) {
      staging_ = candidate;
      return;
    }
  }
  throw OutputError("output folder '" + directory.string() + "': cannot create a staging folder beside it" +
                    (ec ? ": " + ec.message() : std::string()));
}

StagedResultDirectory::~StagedResultDirectory() {
  std::error_code ec;
  if (!committed_ && !staging_.empty()) fs::remove_all(staging_, ec);
}

void StagedResultDirectory::Commit() {
  Publish("complete");
  lock_.reset();
}

std::unique_ptr<OutputLock> StagedResultDirectory::CommitAndKeepLock(const std::string& state) {
  Publish(state);
  return std::move(lock_);
}

void StagedResultDirectory::Publish(const std::string& state) {
  if (committed_) throw std::logic_error("StagedResultDirectory::Commit called twice");
  WriteResultMarker(staging_, ResultMarker{kind_, state, ""});
  TestPause();
  SyncTree(staging_);
  TestPause();
  const fs::path parent = ParentOf(target_);
  std::error_code ec;
  // The old folder is removed whole only when it is a helitrack result; an empty folder only while it is empty.
  bool old_is_result = false, replaced = false;
  if (fs::exists(fs::symlink_status(target_, ec))) {
    // Only helitrack writers respect the lock: whatever else may have appeared there meanwhile is checked again.
    old_is_result = ReadResultMarker(target_).has_value();
    if (!old_is_result && !(fs::is_directory(fs::symlink_status(target_, ec)) && IsEmptyDirectory(target_)))
      throw OutputError("output folder '" + target_.string() + "' was changed by another program; not replaced");
    TestPause();
    replaced = true;
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      if (errno != EINVAL && errno != ENOSYS)
        throw std::runtime_error("cannot replace '" + target_.string() + "': " + ErrnoText());
      // A file system without RENAME_EXCHANGE: park the old result, move the new one in. A kill between the two
      // renames leaves the old one parked, and the next run on this path puts it back (RemoveStaleStaging).
      const fs::path old = parent / fmt::format("{}{}-{}", OldPrefix(target_), ::getpid(), RandomToken());
      if (::rename(target_.c_str(), old.c_str()) != 0)
        throw std::runtime_error("cannot replace '" + target_.string() + "': " + ErrnoText());
      if (::rename(staging_.c_str(), target_.c_str()) != 0) {
        const std::string why = ErrnoText();
        ::rename(old.c_str(), target_.c_str());
        throw std::runtime_error("cannot replace '" + target_.string() + "': " + why);
      }
      fs::rename(old, staging_, ec);
      if (ec) staging_ = old;
    }
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) != 0) {
    if (errno != EINVAL && errno != ENOSYS)
      throw std::runtime_error("cannot move the results into '" + target_.string() + "': " + ErrnoText());
    if (::rename(staging_.c_str(), target_.c_str()) != 0)
      throw std::runtime_error("cannot move the results into '" + target_.string() + "': " + ErrnoText());
  }
  if (replaced && !old_is_result && ::rmdir(staging_.c_str()) != 0 && errno != ENOENT) {
    // The empty folder was given something between the check and the exchange (another program, which does not
    // take the lock): it is put back as it is, and the new result, now at the staging name, is dropped.
    const int saved = errno;
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      const fs::path kept = staging_;
      staging_.clear();  // it holds the other program's files: not removed
      throw std::runtime_error("output folder '" + target_.string() + "' was changed by another program while it " +
                               "was replaced (" + std::strerror(saved) + "); its contents are in '" + kept.string() +
                               "'");
    }
    throw OutputError("output folder '" + target_.string() + "' was changed by another program; not replaced");
  }
  committed_ = true;  // from here on staging_ holds the old result (or nothing)
  SyncPath(parent, true);
  TestPause();
  fs::remove_all(staging_, ec);
}

void WriteRunFiles(const fs::path& directory, const SimulationResult& result, const nlohmann::json& summary) {
  WriteTimeseriesCsv(directory / "timeseries.csv", result);
  WriteTextFile(directory / "summary.json", summary.dump(2) + "\n");
}

}  // namespace helitrack::io
