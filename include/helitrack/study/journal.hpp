#pragma once
// A study folder written in place as a journal (docs/scale.md): the marker .helitrack-result from its creation,
// study.json (what the study is: version, settings, the resolved scenarios, and their config hash), and
// flights.jsonl, one finished flight's record per line, appended and flushed as each flight ends. A study killed
// part way (kill -9, a node lost, a time limit) is resumed from it: only the flights missing from the journal are
// flown.
//
// The folder is a result folder like any other (helitrack/io/results_io.hpp, docs/output-safety.md): it is checked
// by io::CheckOutputDirectory, created by io::StagedResultDirectory (an old result there is exchanged for the new
// study in one rename), and the journal holds the same io::OutputLock as every other writer of that path from its
// creation (or resumption) to its destruction, so two studies, or a study and a `run`, never write it at once.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack::study {

/// The version of helitrack written into study.json and the marker.
std::string StudyVersion();

/// A study folder refused: one line naming the folder and why (bad input, like a ConfigError: exit 2).
class StudyFolderError : public io::ConfigError {
 public:
  using io::ConfigError::ConfigError;
};

/// The journal of one study folder. Not thread-safe: the runner's on_done serialises the appends.
class StudyJournal {
 public:
  /// Starts a new study in `directory` (io::StagedResultDirectory): refused with io::OutputError, touching nothing,
  /// where io::CheckOutputDirectory refuses (a file, a folder helitrack did not write, a folder holding one of
  /// `inputs`, `.`, home ...) or another helitrack run holds the folder's lock. An existing helitrack result there
  /// is replaced in one rename by a folder holding the marker (state in_progress), study.json and an empty journal.
  static StudyJournal Create(const std::filesystem::path& directory, const std::string& kind,
                             const nlohmann::json& identity, const std::vector<std::string>& inputs = {});
  /// Reopens a study folder to finish it, under its lock. Refused (StudyFolderError, one line) unless it is a study
  /// folder of `kind` (the marker and study.json), study.json is whole (its config hash matches its contents) and
  /// describes this study (its config hash equals ConfigHash(identity); the message names the first setting that
  /// differs); refused (io::OutputError) where io::CheckOutputDirectory refuses or another run holds the lock. A last
  /// line cut short by a kill is dropped; every complete line is kept.
  static StudyJournal Resume(const std::filesystem::path& directory, const std::string& kind,
                             const nlohmann::json& identity, const std::vector<std::string>& inputs = {});

  StudyJournal(StudyJournal&&) noexcept;
  StudyJournal& operator=(StudyJournal&&) noexcept;
  ~StudyJournal();

  /// The records already in the journal, in the order written.
  const std::vector<FlightRecord>& Recorded() const { return recorded_; }
  /// Appends one record (one line, one write, then flushed to the kernel; synced to disk at most once a second).
  void Append(const FlightRecord& record);
  /// Writes a final file of the study atomically (temporary file, then rename).
  void WriteFinal(const std::string& name, const std::string& text) const;
  /// Syncs the journal and marks the folder complete.
  void Complete();

  const std::filesystem::path& directory() const { return directory_; }

 private:
  StudyJournal(std::filesystem::path directory, std::string kind, std::unique_ptr<io::OutputLock> lock);
  void Open();

  std::filesystem::path directory_;
  std::string kind_;
  std::unique_ptr<io::OutputLock> lock_;  ///< held from Create/Resume to destruction
  int fd_ = -1;
  double last_sync_s_ = 0.0;
  std::vector<FlightRecord> recorded_;
};

/// 16 hex digits of FNV-1a (64 bit) over `bytes`: a fingerprint (not a defence against a forger).
std::string ContentHash(std::string_view bytes);

/// The config hash of a study identity: ContentHash of its JSON text (keys sorted). Written into study.json as
/// "config_hash"; a study folder is resumed only by a study of the same hash.
std::string ConfigHash(const nlohmann::json& identity);

/// The first difference between two study identities as "KEY: was A, now B" (the settings first, then the resolved
/// scenarios, then the input files' contents, "input file 'F' changed since the study began"), or nothing when
/// equal.
std::optional<std::string> FirstDifference(const nlohmann::json& recorded, const nlohmann::json& current);

}  // namespace helitrack::study
