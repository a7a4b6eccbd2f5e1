#include "helitrack/io/path_csv.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/message_value.hpp"

namespace helitrack::io {
namespace {

std::string text_of(double x) {
  std::ostringstream out;
  out.precision(9);
  out << x;
  return out.str();
}

}  // namespace

std::vector<std::string> SplitCsvFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto first = field.find_first_not_of(" \t\r");
    const auto last = field.find_last_not_of(" \t\r");
    fields.push_back(first == std::string::npos ? std::string() : field.substr(first, last - first + 1));
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

PathSamples ReadPathCsv(const std::string& file) {
  // A device, a FIFO or a huge file would read without end or fill the memory: refused before reading.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw ConfigError("path file '" + file + "': not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw ConfigError("path file '" + file + "': cannot be read");
  if (size > kMaxPathFileBytes)
    throw ConfigError("path file '" + file + "' is " + std::to_string(size) + " bytes; a path file may hold at most " +
                      std::to_string(kMaxPathFileBytes) + " (decimate the log)");
  std::ifstream in(file);
  if (!in) throw ConfigError("path file '" + file + "': cannot be read");
  const std::array<std::string, 5> known = {"time_s", "x_m", "y_m", "z_m", "yaw_rad"};
  std::array<int, 5> column{-1, -1, -1, -1, -1};
  std::vector<std::string> header;
  PathSamples samples;
  std::string line;
  int line_number = 0, header_line = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const std::vector<std::string> fields = SplitCsvFields(line);
    const std::string where = file + " line " + std::to_string(line_number);
    if (header.empty()) {
      header = fields;
      header_line = line_number;
      for (std::size_t c = 0; c < fields.size(); ++c) {
        std::size_t k = 0;
        while (k < known.size() && known[k] != fields[c]) ++k;
        if (k == known.size())
          throw ConfigError(where + " column " + std::to_string(c + 1) + ": unknown column '" + CutValue(fields[c]) +
                            "' (expected time_s, x_m, y_m, z_m and optionally yaw_rad)");
        if (column[k] >= 0) throw ConfigError(where + ": column '" + CutValue(fields[c]) + "' appears twice");
        column[k] = static_cast<int>(c);
      }
      for (std::size_t k = 0; k < 4; ++k)
        if (column[k] < 0) throw ConfigError(where + ": the header lacks the column '" + known[k] + "'");
      continue;
    }
    if (fields.size() != header.size())
      throw ConfigError(where + ": expected " + std::to_string(header.size()) + " values, got " +
                        std::to_string(fields.size()));
    std::array<double, 5> v{};
    for (std::size_t k = 0; k < known.size(); ++k) {
      if (column[k] < 0) continue;
      const std::string& text = fields[static_cast<std::size_t>(column[k])];
      const std::string at = where + " column " + known[k];
      std::size_t used = 0;
      try {
        v[k] = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size()) throw ConfigError(at + ": expected a number, got '" + CutValue(text) + "'");
      if (!std::isfinite(v[k])) throw ConfigError(at + ": expected a finite number, got '" + CutValue(text) + "'");
    }
    if (!(std::abs(v[0]) <= kMaxPathTimeS))
      throw ConfigError(where + " column time_s: time " + text_of(v[0]) + " is outside [-" + text_of(kMaxPathTimeS) +
                        ", " + text_of(kMaxPathTimeS) + "] s (shift the log's clock to start near 0)");
    if (!samples.times_s.empty() && !(v[0] > samples.times_s.back()))
      throw ConfigError(where + " column time_s: time " + text_of(v[0]) + " does not increase (previous row " +
                        text_of(samples.times_s.back()) + ")");
    // (the bound less rounding: rows written at exactly 10 kHz differ by 1e-4 s up to the last digit)
    if (!samples.times_s.empty() && !(v[0] - samples.times_s.back() >= kMinPathRowIntervalS * (1.0 - 1e-9)))
      throw ConfigError(where + " column time_s: time " + text_of(v[0]) + " is " +
                        text_of(v[0] - samples.times_s.back()) + " s after the previous row; rows must be at least " +
                        text_of(kMinPathRowIntervalS) + " s apart (decimate the log)");
    samples.times_s.push_back(v[0]);
    samples.positions_ned_m.emplace_back(v[1], v[2], v[3]);
    if (column[4] >= 0) samples.yaws_rad.push_back(v[4]);
  }
  if (header.empty()) throw ConfigError("path file '" + file + "': no header line (time_s,x_m,y_m,z_m[,yaw_rad])");
  if (samples.times_s.size() < 4)
    throw ConfigError("path file '" + file + "': " + std::to_string(samples.times_s.size()) +
                      " data rows after the header on line " + std::to_string(header_line) +
                      ", at least 4 are needed");
  return samples;
}

}  // namespace helitrack::io
