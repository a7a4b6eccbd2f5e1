#pragma once
// Results of a run: DIR/timeseries.csv and DIR/summary.json, written whole or not at all.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::io {

/// The metrics as JSON (keys of the summary's "metrics" and "timing" objects).
nlohmann::json MetricsToJson(const RunMetrics& metrics);

/// The summary document: scenario as resolved, metrics, timing, failure.
nlohmann::json MakeSummary(const nlohmann::json& resolved_scenario, const RunMetrics& metrics,
                           const SimulationResult& result);

/// Writes the timeseries as CSV with a header naming each column and its unit.
void WriteTimeseriesCsv(const std::filesystem::path& file, const SimulationResult& result);

/// Replaces `directory` with a complete set of files produced by `write_files(tmp_dir)`: everything is written into
/// a fresh sibling directory first and swapped in by rename, so an existing folder is never left half overwritten.
/// Throws std::runtime_error (the old folder untouched) if anything fails before the swap.
template <class WriteFiles>
void WriteDirectoryAtomically(const std::filesystem::path& directory, WriteFiles&& write_files);

void ReplaceDirectory(const std::filesystem::path& directory, const std::filesystem::path& staged);
std::filesystem::path MakeStagingDirectory(const std::filesystem::path& directory);

template <class WriteFiles>
void WriteDirectoryAtomically(const std::filesystem::path& directory, WriteFiles&& write_files) {
  const std::filesystem::path staged = MakeStagingDirectory(directory);
  try {
    write_files(staged);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove_all(staged, ignored);
    throw;
  }
  ReplaceDirectory(directory, staged);
}

}  // namespace helitrack::io
