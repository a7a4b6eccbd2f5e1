#pragma once
// Results of a run (DIR/timeseries.csv, DIR/summary.json) and the one writer of result folders.
//
// Output safety (docs/output-safety.md): helitrack replaces only a folder it wrote itself, recognised by the marker
// file DIR/.helitrack-result. A result folder is written into a staging folder beside it, under a lock held by one
// process at a time, and swapped in with one rename (renameat2 RENAME_EXCHANGE), so at every instant the path holds
// either the old result or the new one, whole; staging folders of killed runs are removed by the next run.
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::io {

/// An output path helitrack may not write: one line naming the path and why (the CLI's exit code 2).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The metrics as JSON (keys of the summary's "metrics" and "timing" objects).
nlohmann::json MetricsToJson(const RunMetrics& metrics);
/// The run's timing (controller step p50/p99, wall time, real-time factor): summary.json's "timing".
nlohmann::json TimingToJson(const RunMetrics& metrics);
/// The inverse of MetricsToJson (timing fields, not in it, stay zero). Throws std::runtime_error naming the first
/// key that is missing or of the wrong type, or when `json` holds keys MetricsToJson would not write.
RunMetrics MetricsFromJson(const nlohmann::json& json);

/// The summary document: scenario as resolved, metrics, timing, failure.
nlohmann::json MakeSummary(const nlohmann::json& resolved_scenario, const RunMetrics& metrics,
                           const SimulationResult& result);

/// A numeric column of timeseries.csv: its header name (with its unit), its value at a sample, and how it is
/// printed (`precision` significant digits, or decimals when `fixed`).
struct TimeseriesColumn {
  const char* name;
  double (*value)(const SimulationSample&);
  int precision = 9;
  bool fixed = false;
};
/// The truth's columns, in file order; `saturated` and `status` follow them.
std::span<const TimeseriesColumn> TimeseriesColumns();
/// The estimator's columns (sensing active), after `status`; `estimator_status` follows them.
std::span<const TimeseriesColumn> TimeseriesEstimateColumns();

/// timeseries.csv written row by row as the flight goes (memory stays flat however long the run): the header names
/// each column and its unit, one row per controller sample.
class TimeseriesCsvWriter {
 public:
  /// Creates (truncates) `file` and writes the header. `with_estimate`: the estimator's columns too (sensing active,
  /// docs/sensing.md). Throws std::runtime_error naming the file.
  explicit TimeseriesCsvWriter(const std::filesystem::path& file, bool with_estimate = false);
  ~TimeseriesCsvWriter();
  TimeseriesCsvWriter(const TimeseriesCsvWriter&) = delete;
  TimeseriesCsvWriter& operator=(const TimeseriesCsvWriter&) = delete;

  void Append(const SimulationSample& sample);
  /// Flushes and closes; throws std::runtime_error naming the file if any write failed (e.g. a full disk).
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the timeseries as CSV with a header naming each column and its unit.
void WriteTimeseriesCsv(const std::filesystem::path& file, const SimulationResult& result);

/// Writes `text` to `file` (created or truncated); throws std::runtime_error naming the file on failure. For files
/// inside a staging folder; a file that must be replaced in place uses WriteFileAtomically.
void WriteTextFile(const std::filesystem::path& file, std::string_view text);

/// Replaces `file` atomically: a temporary file beside it, written, fsync'ed, renamed over it, the folder fsync'ed.
/// A reader sees the old contents or the new ones, never a part. Throws std::runtime_error naming the file.
void WriteFileAtomically(const std::filesystem::path& file, std::string_view contents);

/// Writes `file` whole or not at all: `write` fills a temporary file beside it (the path it is given), which is
/// renamed into place once `write` returns; when `write` throws (a full disk) the temporary file is removed and
/// `file` keeps what it held, or stays absent. No fsync: for files a journal or a staged folder already makes safe
/// against a crash, written into a folder a reader may look at.
void WriteFileWhole(const std::filesystem::path& file, const std::function<void(const std::filesystem::path&)>& write);

/// The file that marks a folder as a helitrack result: JSON {"tool": "helitrack", "kind", "version", "state"}.
inline constexpr const char* kResultMarkerFile = ".helitrack-result";

struct ResultMarker {
  std::string kind = "run";        ///< run | compare | robustness | suite | tune | study
  std::string state = "complete";  ///< complete; a folder written in place as a journal says e.g. "in_progress"
  std::string version;             ///< the helitrack version that wrote it (empty: this one)
};

/// The version of helitrack written into markers.
std::string HelitrackVersion();

/// Writes (atomically replaces) `directory`/.helitrack-result.
void WriteResultMarker(const std::filesystem::path& directory, const ResultMarker& marker);

/// The marker of `directory`, or nothing when it has none (or a file of that name that helitrack did not write).
std::optional<ResultMarker> ReadResultMarker(const std::filesystem::path& directory);

/// The path as helitrack writes it: absolute, lexically normal, without a trailing separator (`--out dir/` is
/// `--out dir`).
std::filesystem::path NormalizeOutputPath(const std::filesystem::path& directory);

/// Throws OutputError (the path as given, and why) unless `directory` may be (re)written as a result folder: it
/// must not exist, be an empty folder, or be a folder holding the .helitrack-result marker. Refused: an existing
/// file or symbolic link; a non-empty folder without the marker; `/`, the home folder, the working folder (`.`)
/// and any folder containing one of them (`..`); a folder that equals or contains one of `inputs` (the files the
/// run reads). Touches nothing. Call it before flying, so that a bad --out costs no flight.
void CheckOutputDirectory(const std::filesystem::path& directory, const std::vector<std::string>& inputs = {});

/// The right to write the result folder `directory`: an exclusive flock on PARENT/.NAME.helitrack-lock, held by
/// one process (or one OutputLock object) at a time and removed on release. Throws OutputError
/// "another helitrack run is writing DIR" when it is held elsewhere (it does not wait).
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& directory);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::filesystem::path lock_file_;
  int fd_ = -1;
};

/// A result folder being written. The constructor checks the target (CheckOutputDirectory), takes its OutputLock,
/// removes the staging folders that killed runs left beside it, and creates a fresh staging folder
/// PARENT/.NAME.helitrack-staging-PID-RANDOM. Files are written into path(); Commit() writes the marker, fsyncs
/// every file, and swaps the staging folder in with one rename (RENAME_EXCHANGE over an old result, a plain rename
/// when there is none), then removes the old result. Destroyed without Commit() (an exception, a failed write), the
/// staging folder is removed and the target is untouched. Create it before a long flight: the lock then keeps a
/// second run on the same path from flying for nothing.
class StagedResultDirectory {
 public:
  StagedResultDirectory(const std::filesystem::path& directory, std::string kind = "run",
                        const std::vector<std::string>& inputs = {});
  ~StagedResultDirectory();
  StagedResultDirectory(const StagedResultDirectory&) = delete;
  StagedResultDirectory& operator=(const StagedResultDirectory&) = delete;

  /// The staging folder: write the result's files here.
  const std::filesystem::path& path() const { return staging_; }
  /// The result folder, normalized.
  const std::filesystem::path& target() const { return target_; }
  /// Makes the staged files the result at target(). Throws std::runtime_error (target untouched) on failure.
  void Commit();
  /// Commit() for a folder that goes on being written in place (a study's journal, helitrack/study/journal.hpp):
  /// the marker says `state` (e.g. "in_progress"), and the lock is handed to the caller instead of released, so
  /// that no other helitrack run writes the folder while the caller does.
  std::unique_ptr<OutputLock> CommitAndKeepLock(const std::string& state);

 private:
  void Publish(const std::string& state);

  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::string kind_;
  std::unique_ptr<OutputLock> lock_;
  bool committed_ = false;
};

/// Replaces `directory` with a complete set of files produced by `write_files(staging_dir)` (StagedResultDirectory):
/// the old folder is never left half overwritten, and a folder helitrack did not write is never replaced
/// (OutputError). `kind` goes into the marker; `inputs` are the files the run read (the result may not contain them).
template <class WriteFiles>
void WriteDirectoryAtomically(const std::filesystem::path& directory, WriteFiles&& write_files,
                              const std::string& kind = "run", const std::vector<std::string>& inputs = {}) {
  StagedResultDirectory staged(directory, kind, inputs);
  write_files(staged.path());
  staged.Commit();
}

/// Writes timeseries.csv and summary.json of one run into an existing folder (a staging folder, or a study's folder
/// written in place), each whole or not at all (WriteFileWhole).
void WriteRunFiles(const std::filesystem::path& directory, const SimulationResult& result,
                   const nlohmann::json& summary);

}  // namespace helitrack::io
