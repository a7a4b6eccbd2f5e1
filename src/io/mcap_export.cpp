// The MCAP export of a run (mcap_export.hpp): the records of the MCAP format (mcap.dev/spec: magic, Header,
// Schemas, Channels, Messages, DataEnd, Footer; no chunks and no summary section, which the format allows), each
// message a JSON document of a Foxglove schema, read back by @mcap/core in web/test/mcap_export_test.mjs.
#include "helitrack/io/mcap_export.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "helitrack/io/results_io.hpp"
#include "helitrack/io/run_report.hpp"
#include "helitrack/math/rotation.hpp"

namespace helitrack::io {
namespace fs = std::filesystem;

namespace {

constexpr std::string_view kMagic("\x89MCAP0\r\n", 8);

// Little-endian primitives of the format.
void Put(std::string* out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((value >> (8 * i)) & 0xff));
}
void PutString(std::string* out, std::string_view text) {
  Put(out, text.size(), 4);
  out->append(text);
}
void Record(std::string* out, std::uint8_t opcode, const std::string& content) {
  out->push_back(static_cast<char>(opcode));
  Put(out, content.size(), 8);
  out->append(content);
}

std::string Library() { return "helitrack " + HelitrackVersion(); }

// Schemas: JSON Schema documents for the JSON encoding, named as Foxglove's well-known types (docs/report.md).
const char* kVector3 = R"({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}})";
const char* kQuaternion =
    R"({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}})";
const char* kTime = R"({"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}})";

std::string FrameTransformSchema() {
  return fmt::format(
      R"({{"title":"foxglove.FrameTransform","type":"object","properties":{{"timestamp":{},"parent_frame_id":{{"type":"string"}},"child_frame_id":{{"type":"string"}},"translation":{},"rotation":{}}}}})",
      kTime, kVector3, kQuaternion);
}
std::string PoseInFrameSchema() {
  return fmt::format(
      R"({{"title":"foxglove.PoseInFrame","type":"object","properties":{{"timestamp":{},"frame_id":{{"type":"string"}},"pose":{{"type":"object","properties":{{"position":{},"orientation":{}}}}}}}}})",
      kTime, kVector3, kQuaternion);
}
std::string SceneUpdateSchema() {
  return fmt::format(
      R"({{"title":"foxglove.SceneUpdate","type":"object","properties":{{"deletions":{{"type":"array"}},"entities":{{"type":"array","items":{{"type":"object","properties":{{"timestamp":{},"frame_id":{{"type":"string"}},"id":{{"type":"string"}},"lines":{{"type":"array","items":{{"type":"object","properties":{{"type":{{"type":"integer"}},"thickness":{{"type":"number"}},"points":{{"type":"array","items":{}}}}}}}}}}}}}}}}}}})",
      kTime, kVector3);
}

nlohmann::json Time(double t_s) {
  const std::int64_t ns = std::llround(t_s * 1e9);
  return {{"sec", ns / 1000000000}, {"nsec", ns % 1000000000}};
}
nlohmann::json Vector(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
nlohmann::json Quaternion(const Eigen::Quaterniond& q) { return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}; }

struct Channel {
  std::uint16_t id;
  std::uint16_t schema_id;
  const char* topic;
};

class McapWriter {
 public:
  McapWriter() {
    out_.append(kMagic);
    std::string header;
    PutString(&header, "");  // profile: none (not ROS)
    PutString(&header, Library());
    Record(&out_, 0x01, header);
  }
  void Schema(std::uint16_t id, std::string_view name, const std::string& json_schema) {
    std::string c;
    Put(&c, id, 2);
    PutString(&c, name);
    PutString(&c, "jsonschema");
    PutString(&c, json_schema);  // uint32 length + bytes, as a string
    Record(&out_, 0x03, c);
  }
  void AddChannel(const Channel& ch) {
    std::string c;
    Put(&c, ch.id, 2);
    Put(&c, ch.schema_id, 2);
    PutString(&c, ch.topic);
    PutString(&c, "json");
    Put(&c, 0, 4);  // metadata: an empty map (its byte length)
    Record(&out_, 0x04, c);
  }
  void Message(std::uint16_t channel, double t_s, const nlohmann::json& json) {
    std::string c;
    Put(&c, channel, 2);
    Put(&c, sequence_[channel]++, 4);
    const std::uint64_t ns = static_cast<std::uint64_t>(std::llround(std::max(0.0, t_s) * 1e9));
    Put(&c, ns, 8);  // log time
    Put(&c, ns, 8);  // publish time
    c += json.dump();
    Record(&out_, 0x05, c);
  }
  std::string Finish() {
    std::string data_end;
    Put(&data_end, 0, 4);  // data section CRC: not computed (0, as the format allows)
    Record(&out_, 0x0F, data_end);
    std::string footer;
    Put(&footer, 0, 8);  // no summary section
    Put(&footer, 0, 8);
    Put(&footer, 0, 4);
    Record(&out_, 0x02, footer);
    out_.append(kMagic);
    return std::move(out_);
  }

 private:
  std::string out_;
  std::uint32_t sequence_[16] = {};
};

}  // namespace

std::string MakeRunMcap(const fs::path& directory) {
  const fs::path csv_file = directory / "timeseries.csv";
  std::error_code ec;
  if (!fs::is_regular_file(csv_file, ec)) throw ReportInputError("'" + csv_file.string() + "' is missing");
  const TimeseriesTable table = ReadTimeseriesTable(csv_file);
  const char* required[] = {"t_s",     "x_m",     "y_m",     "z_m",      "phi_rad",     "theta_rad", "psi_rad",
                            "x_ref_m", "y_ref_m", "z_ref_m", "phi_d_rad", "theta_d_rad", "psi_d_rad"};
  for (const char* name : required)
    if (!table.Has(name)) throw ReportInputError("'" + csv_file.string() + "' has no column '" + name + "'");
  const auto& t = table.At("t_s");
  const auto col = [&](const char* name, std::size_t i) { return table.At(name)[i]; };

  McapWriter w;
  w.Schema(1, "foxglove.FrameTransform", FrameTransformSchema());
  w.Schema(2, "foxglove.PoseInFrame", PoseInFrameSchema());
  w.Schema(3, "foxglove.SceneUpdate", SceneUpdateSchema());
  std::string row_schema = R"({"title":"helitrack.TimeseriesRow","type":"object","properties":{)";
  bool first = true;
  for (const auto& [name, values] : table.columns) {
    row_schema += fmt::format("{}{}:{{\"type\":\"number\"}}", first ? "" : ",", nlohmann::json(name).dump());
    first = false;
  }
  row_schema += "}}";
  w.Schema(4, "helitrack.TimeseriesRow", row_schema);
  const Channel tf{1, 1, "/tf"}, vehicle{2, 2, "/vehicle/pose"}, reference{3, 2, "/reference/pose"},
      paths{4, 3, "/paths"}, rows{5, 4, "/timeseries"};
  for (const Channel& ch : {tf, vehicle, reference, paths, rows}) w.AddChannel(ch);

  // world: x east, y north, z up (what a 3D view shows with altitude up); ned below it, rotated by pi about
  // (1, 1, 0)/sqrt(2): x_world = y_ned, y_world = x_ned, z_world = -z_ned.
  const double h = std::sqrt(0.5);
  w.Message(tf.id, t.front(),
            {{"timestamp", Time(t.front())}, {"parent_frame_id", "world"}, {"child_frame_id", "ned"},
             {"translation", Vector(0, 0, 0)}, {"rotation", {{"x", h}, {"y", h}, {"z", 0.0}, {"w", 0.0}}}});

  // The paths once, at most 2000 points each.
  const std::size_t stride = std::max<std::size_t>(1, (table.rows + 1999) / 2000);
  const auto strip = [&](const char* x, const char* y, const char* z, nlohmann::json color) {
    nlohmann::json points = nlohmann::json::array();
    for (std::size_t i = 0; i < table.rows; i += stride) points.push_back(Vector(col(x, i), col(y, i), col(z, i)));
    points.push_back(Vector(col(x, table.rows - 1), col(y, table.rows - 1), col(z, table.rows - 1)));
    return nlohmann::json{{"type", 0},  // LINE_STRIP
                          {"pose", {{"position", Vector(0, 0, 0)}, {"orientation", {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}}}}},
                          {"thickness", 0.04},
                          {"scale_invariant", false},
                          {"points", points},
                          {"color", color},
                          {"colors", nlohmann::json::array()},
                          {"indices", nlohmann::json::array()}};
  };
  nlohmann::json lines = nlohmann::json::array();
  lines.push_back(strip("x_ref_m", "y_ref_m", "z_ref_m", {{"r", 0.18}, {"g", 0.64}, {"b", 0.31}, {"a", 1.0}}));
  lines.push_back(strip("x_m", "y_m", "z_m", {{"r", 0.12}, {"g", 0.44}, {"b", 0.92}, {"a", 1.0}}));
  const nlohmann::json empty = nlohmann::json::array();
  w.Message(paths.id, t.front(),
            {{"deletions", empty},
             {"entities",
              {{{"timestamp", Time(t.front())}, {"frame_id", "ned"}, {"id", "paths"},
                {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", true}, {"metadata", empty},
                {"arrows", empty}, {"cubes", empty}, {"spheres", empty}, {"cylinders", empty}, {"lines", lines},
                {"triangles", empty}, {"texts", empty}, {"models", empty}}}}});

  for (std::size_t i = 0; i < table.rows; ++i) {
    const Eigen::Quaterniond q(RotationBodyToNed(Vec3(col("phi_rad", i), col("theta_rad", i), col("psi_rad", i))));
    const Eigen::Quaterniond qd(
        RotationBodyToNed(Vec3(col("phi_d_rad", i), col("theta_d_rad", i), col("psi_d_rad", i))));
    const nlohmann::json p = Vector(col("x_m", i), col("y_m", i), col("z_m", i));
    w.Message(tf.id, t[i],
              {{"timestamp", Time(t[i])}, {"parent_frame_id", "ned"}, {"child_frame_id", "base_link"},
               {"translation", p}, {"rotation", Quaternion(q)}});
    w.Message(vehicle.id, t[i],
              {{"timestamp", Time(t[i])}, {"frame_id", "ned"}, {"pose", {{"position", p}, {"orientation", Quaternion(q)}}}});
    w.Message(reference.id, t[i],
              {{"timestamp", Time(t[i])},
               {"frame_id", "ned"},
               {"pose",
                {{"position", Vector(col("x_ref_m", i), col("y_ref_m", i), col("z_ref_m", i))},
                 {"orientation", Quaternion(qd)}}}});
    nlohmann::json row = nlohmann::json::object();
    for (const auto& [name, values] : table.columns) {
      if (std::isfinite(values[i])) {
        row[name] = values[i];
      } else {
        row[name] = nullptr;
      }
    }
    w.Message(rows.id, t[i], row);
  }
  return w.Finish();
}

bool IsHelitrackMcap(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string head(64, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  // magic, opcode 0x01, uint64 length, profile (uint32 length + text), library (uint32 length + text)
  if (head.size() < 8 + 1 + 8 + 4 || head.compare(0, 8, kMagic) != 0 || head[8] != 0x01) return false;
  std::size_t pos = 17;
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(head[at + static_cast<std::size_t>(i)]);
    return v;
  };
  const std::uint32_t profile = u32(pos);
  pos += 4 + profile;
  if (pos + 4 > head.size()) return false;
  const std::uint32_t library = u32(pos);
  pos += 4;
  return library >= 9 && pos + 9 <= head.size() && head.compare(pos, 9, "helitrack") == 0;
}

fs::path ExportRunMcap(const fs::path& directory) {
  CheckRunResultFolder(directory);
  const fs::path file = directory / kMcapFile;
  const auto check = [&] {
    std::error_code ec;
    const fs::file_status status = fs::symlink_status(file, ec);
    if (fs::exists(status) && (!fs::is_regular_file(status) || !IsHelitrackMcap(file)))
      throw ReportInputError("'" + file.string() + "' exists and helitrack did not write it; it is not replaced");
  };
  check();
  const OutputLock lock(directory);
  const std::string bytes = MakeRunMcap(directory);
  check();
  WriteFileAtomically(file, bytes);
  return file;
}

}  // namespace helitrack::io
