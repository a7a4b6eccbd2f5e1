#pragma once
// A run's flight as an MCAP file (docs/report.md, "MCAP export"): the log format of Foxglove and of ROS 2
// (mcap.dev/spec), with Foxglove's well-known message types in JSON so that its 3D panel replays the flight with
// no configuration: /tf (foxglove.FrameTransform: world -> ned, fixed, and ned -> base_link per sample),
// /vehicle/pose and /reference/pose (foxglove.PoseInFrame), /paths (foxglove.SceneUpdate: the reference and flown
// paths as line strips, once) and /timeseries (every numeric column of a timeseries.csv row, as one JSON object).
#include <filesystem>
#include <string>

namespace helitrack::io {

/// The file name of the export inside a result folder.
inline constexpr const char* kMcapFile = "flight.mcap";

/// The MCAP bytes of the run in `directory` (its timeseries.csv and summary.json). Throws ReportInputError
/// (run_report.hpp) naming a missing or malformed file.
std::string MakeRunMcap(const std::filesystem::path& directory);

/// `helitrack export DIR --format mcap`: as WriteRunReport (run_report.hpp) for DIR/flight.mcap: a complete run
/// result only, under the folder's lock, written atomically, and never over a flight.mcap helitrack did not write.
std::filesystem::path ExportRunMcap(const std::filesystem::path& directory);

/// True when `file` is an MCAP file whose header names helitrack as the library that wrote it.
bool IsHelitrackMcap(const std::filesystem::path& file);

}  // namespace helitrack::io
