#include "helitrack/io/sensor_log_csv.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/message_value.hpp"
#include "helitrack/io/path_csv.hpp"
#include "helitrack/io/results_io.hpp"

namespace helitrack::io {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kImuColumns = {"time_s",       "gyro_x_radps", "gyro_y_radps", "gyro_z_radps",
                                              "accel_x_mps2", "accel_y_mps2", "accel_z_mps2"};
const std::vector<std::string> kGnssColumns = {"time_s",
                                               "north_m",
                                               "east_m",
                                               "down_m",
                                               "velocity_north_mps",
                                               "velocity_east_mps",
                                               "velocity_down_mps"};
// What a receiver reports with each fix (UBX-NAV-PVT): optional in a user's log.
const std::vector<std::string> kGnssReportColumns = {"fix_type", "horizontal_accuracy_m", "vertical_accuracy_m",
                                                     "speed_accuracy_mps"};
const std::vector<std::string> kMagnetometerColumns = {"time_s", "field_x_t", "field_y_t", "field_z_t"};
const std::vector<std::string> kYawColumns = {"time_s", "yaw_rad"};
const std::vector<std::string> kBaroColumns = {"time_s", "altitude_m"};
const std::vector<std::string> kActuatorColumns = {"time_s",       "thrust_main_n", "thrust_tail_n",
                                                   "tilt_lon_rad", "tilt_lat_rad",  "roll_rad",
                                                   "pitch_rad",    "yaw_rad"};
constexpr const char* kExcitationPrefix = "excitation.";

// Rows of numbers, written with 17 significant digits (a double read back is the double written).
void WriteTable(const fs::path& file, const std::vector<std::string>& header,
                const std::vector<std::vector<double>>& rows) {
  WriteFileWhole(file, [&](const fs::path& temporary) {
    std::ofstream out(temporary);
    std::string line;
    for (std::size_t c = 0; c < header.size(); ++c) (line += c ? "," : "") += header[c];
    out << line << '\n';
    for (const std::vector<double>& row : rows) {
      line.clear();
      for (std::size_t c = 0; c < row.size(); ++c) {
        if (c) line += ',';
        line += fmt::format("{:.17g}", row[c]);
      }
      out << line << '\n';
    }
    out.flush();
    if (!out) throw OutputError("cannot write '" + file.string() + "'");
  });
}

/// A CSV of numbers: the columns by name, each a vector of rows.
struct Table {
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  std::size_t rows = 0;
  const std::vector<double>& operator[](const std::string& name) const { return columns.at(name); }
};

// Strict: the header must hold every `required` column and nothing else but the `optional` ones and columns
// starting with `extra_prefix` (when given); every value a finite number; time_s strictly increasing.
Table ReadTable(const fs::path& file, const std::vector<std::string>& required, const std::string& extra_prefix,
                const std::vector<std::string>& optional = {}) {
  const std::string name = file.string();
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw ConfigError("sensor log file '" + name + "' is missing");
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) throw ConfigError("sensor log file '" + name + "': cannot be read");
  if (size > kMaxSensorLogFileBytes)
    throw ConfigError("sensor log file '" + name + "' is " + std::to_string(size) + " bytes; at most " +
                      std::to_string(kMaxSensorLogFileBytes) + " are read (split or decimate the log)");
  std::ifstream in(file);
  if (!in) throw ConfigError("sensor log file '" + name + "': cannot be read");
  Table table;
  std::vector<std::vector<double>*> by_column;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const std::vector<std::string> fields = SplitCsvFields(line);
    const std::string where = name + " line " + std::to_string(line_number);
    if (table.names.empty()) {
      for (std::size_t c = 0; c < fields.size(); ++c) {
        const std::string& f = fields[c];
        const bool known = std::find(required.begin(), required.end(), f) != required.end() ||
                           std::find(optional.begin(), optional.end(), f) != optional.end() ||
                           (!extra_prefix.empty() && f.rfind(extra_prefix, 0) == 0 && f.size() > extra_prefix.size());
        if (!known)
          throw ConfigError(where + " column " + std::to_string(c + 1) + ": unknown column '" + CutValue(f) + "'");
        if (table.columns.count(f)) throw ConfigError(where + ": column '" + CutValue(f) + "' appears twice");
        table.columns[f];
      }
      for (const std::string& r : required)
        if (!table.columns.count(r)) throw ConfigError(where + ": the header lacks the column '" + r + "'");
      if (fields.front() != "time_s") throw ConfigError(where + ": the first column must be time_s");
      table.names = fields;
      for (const std::string& f : fields) by_column.push_back(&table.columns[f]);
      continue;
    }
    if (fields.size() != table.names.size())
      throw ConfigError(where + ": expected " + std::to_string(table.names.size()) + " values, got " +
                        std::to_string(fields.size()));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string& text = fields[c];
      const std::string at = where + " column " + table.names[c];
      double v = 0.0;
      std::size_t used = 0;
      try {
        v = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size()) throw ConfigError(at + ": expected a number, got '" + CutValue(text) + "'");
      if (!std::isfinite(v)) throw ConfigError(at + ": expected a finite number, got '" + CutValue(text) + "'");
      if (c == 0 && !by_column[0]->empty() && !(v > by_column[0]->back()))
        throw ConfigError(at + ": time " + FormatNumber(v) + " does not increase (previous row " +
                          FormatNumber(by_column[0]->back()) + ")");
      by_column[c]->push_back(v);
    }
    ++table.rows;
  }
  if (table.names.empty()) throw ConfigError("sensor log file '" + name + "': no header line");
  return table;
}

Vec3 Row3(const Table& t, const std::string& x, const std::string& y, const std::string& z, std::size_t i) {
  return Vec3(t[x][i], t[y][i], t[z][i]);
}

}  // namespace

void WriteSensorLog(const fs::path& folder, const SensorLog& log) {
  std::vector<std::vector<double>> rows;
  rows.reserve(log.imu.size());
  for (const ImuSample& s : log.imu)
    rows.push_back({s.time_s, s.gyro_radps.x(), s.gyro_radps.y(), s.gyro_radps.z(), s.accel_mps2.x(),
                    s.accel_mps2.y(), s.accel_mps2.z()});
  WriteTable(folder / "imu.csv", kImuColumns, rows);
  rows.clear();
  for (const GnssSample& s : log.gnss)
    rows.push_back({s.time_s, s.position_ned_m.x(), s.position_ned_m.y(), s.position_ned_m.z(),
                    s.velocity_ned_mps.x(), s.velocity_ned_mps.y(), s.velocity_ned_mps.z(),
                    static_cast<double>(static_cast<int>(s.fix_type)), s.horizontal_accuracy_m, s.vertical_accuracy_m,
                    s.speed_accuracy_mps});
  std::vector<std::string> gnss_header = kGnssColumns;
  gnss_header.insert(gnss_header.end(), kGnssReportColumns.begin(), kGnssReportColumns.end());
  if (!rows.empty()) WriteTable(folder / "gnss.csv", gnss_header, rows);
  rows.clear();
  for (const MagnetometerSample& s : log.magnetometer)
    rows.push_back({s.time_s, s.field_body_t.x(), s.field_body_t.y(), s.field_body_t.z()});
  if (!rows.empty()) WriteTable(folder / "magnetometer.csv", kMagnetometerColumns, rows);
  rows.clear();
  for (const YawSample& s : log.yaw) rows.push_back({s.time_s, s.yaw_rad});
  if (!rows.empty()) WriteTable(folder / "yaw.csv", kYawColumns, rows);
  rows.clear();
  for (const BaroSample& s : log.baro) rows.push_back({s.time_s, s.altitude_m});
  if (!rows.empty()) WriteTable(folder / "baro.csv", kBaroColumns, rows);
  rows.clear();
  std::vector<std::string> header = kActuatorColumns;
  for (const std::string& point : log.excitation_points) header.push_back(kExcitationPrefix + point);
  for (std::size_t i = 0; i < log.actuator_time_s.size(); ++i) {
    const Vec4& u = log.actuator_command[i];
    const Vec3& e = log.estimate_euler_rad[i];
    std::vector<double> row = {log.actuator_time_s[i], u[0], u[1], u[2], u[3], e.x(), e.y(), e.z()};
    for (const std::vector<double>& signal : log.excitation) row.push_back(signal[i]);
    rows.push_back(std::move(row));
  }
  WriteTable(folder / "actuators.csv", header, rows);
}

SensorLog ReadSensorLog(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw ConfigError("sensor log '" + folder.string() + "' is not a folder");
  SensorLog log;
  {
    const Table t = ReadTable(folder / "imu.csv", kImuColumns, "");
    for (std::size_t i = 0; i < t.rows; ++i) {
      ImuSample s;
      s.time_s = t["time_s"][i];
      s.gyro_radps = Row3(t, "gyro_x_radps", "gyro_y_radps", "gyro_z_radps", i);
      s.accel_mps2 = Row3(t, "accel_x_mps2", "accel_y_mps2", "accel_z_mps2", i);
      log.imu.push_back(s);
    }
  }
  if (fs::exists(folder / "gnss.csv", ec)) {
    const fs::path file = folder / "gnss.csv";
    const Table t = ReadTable(file, kGnssColumns, "", kGnssReportColumns);
    const auto has = [&](const std::string& c) { return t.columns.count(c) > 0; };
    for (std::size_t i = 0; i < t.rows; ++i) {
      GnssSample s;
      s.time_s = t["time_s"][i];
      s.position_ned_m = Row3(t, "north_m", "east_m", "down_m", i);
      s.velocity_ned_mps = Row3(t, "velocity_north_mps", "velocity_east_mps", "velocity_down_mps", i);
      if (has("fix_type")) {
        const double code = t["fix_type"][i];
        if (code != 0.0 && code != 1.0 && code != 2.0)
          throw ConfigError(file.string() + " row " + std::to_string(i + 1) + " column fix_type: expected 0 (3d), 1 "
                            "(rtk_float) or 2 (rtk_fixed), got " + FormatNumber(code));
        s.fix_type = static_cast<GnssFixType>(static_cast<int>(code));
      }
      for (const auto& [column, member] : {std::pair{"horizontal_accuracy_m", &GnssSample::horizontal_accuracy_m},
                                           {"vertical_accuracy_m", &GnssSample::vertical_accuracy_m},
                                           {"speed_accuracy_mps", &GnssSample::speed_accuracy_mps}}) {
        if (!has(column)) continue;
        const double v = t[column][i];
        if (v < 0.0)
          throw ConfigError(file.string() + " row " + std::to_string(i + 1) + " column " + column +
                            ": expected an accuracy >= 0 (0: not reported), got " + FormatNumber(v));
        s.*member = v;
      }
      log.gnss.push_back(s);
    }
  }
  if (fs::exists(folder / "magnetometer.csv", ec)) {
    const Table t = ReadTable(folder / "magnetometer.csv", kMagnetometerColumns, "");
    for (std::size_t i = 0; i < t.rows; ++i)
      log.magnetometer.push_back({t["time_s"][i], Row3(t, "field_x_t", "field_y_t", "field_z_t", i)});
  }
  if (fs::exists(folder / "yaw.csv", ec)) {
    const Table t = ReadTable(folder / "yaw.csv", kYawColumns, "");
    for (std::size_t i = 0; i < t.rows; ++i) log.yaw.push_back({t["time_s"][i], t["yaw_rad"][i]});
  }
  if (fs::exists(folder / "baro.csv", ec)) {
    const Table t = ReadTable(folder / "baro.csv", kBaroColumns, "");
    for (std::size_t i = 0; i < t.rows; ++i) log.baro.push_back({t["time_s"][i], t["altitude_m"][i]});
  }
  const Table t = ReadTable(folder / "actuators.csv", kActuatorColumns, kExcitationPrefix);
  log.actuator_time_s = t["time_s"];
  for (std::size_t i = 0; i < t.rows; ++i) {
    log.actuator_command.emplace_back(t["thrust_main_n"][i], t["thrust_tail_n"][i], t["tilt_lon_rad"][i],
                                      t["tilt_lat_rad"][i]);
    log.estimate_euler_rad.push_back(Row3(t, "roll_rad", "pitch_rad", "yaw_rad", i));
  }
  const std::string prefix = kExcitationPrefix;
  for (const std::string& column : t.names) {
    if (column.rfind(prefix, 0) != 0) continue;
    const std::string point = column.substr(prefix.size());
    if (!InjectionPointFromName(point))
      throw ConfigError((folder / "actuators.csv").string() + ": column '" + CutValue(column) +
                        "' names no injection point");
    log.excitation_points.push_back(point);
    log.excitation.push_back(t[column]);
  }
  return log;
}

}  // namespace helitrack::io
