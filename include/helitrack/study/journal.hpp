#pragma once
// A study folder written in place as a journal (docs/scale.md): the marker .helitrack-result from its creation,
// study.json (what the study is: version, settings, the resolved scenarios), and flights.jsonl, one finished
// flight's record per line, appended and flushed as each flight ends. A study killed part way (kill -9, a node
// lost, a time limit) is resumed from it: only the flights missing from the journal are flown.
#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "helitrack/io/config_reader.hpp"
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
  /// Starts a new study in `directory`: an existing helitrack result folder there is replaced, any other non-empty
  /// folder or a file is refused (StudyFolderError). Writes the marker (state in_progress), study.json and an
  /// empty journal.
  static StudyJournal Create(const std::filesystem::path& directory, const std::string& kind,
                             const nlohmann::json& identity);
  /// Reopens a study folder to finish it: refused (StudyFolderError naming the first setting that differs) unless
  /// its study.json equals `identity` (version, kind, settings, resolved scenarios). A last line cut short by a
  /// kill is dropped; every complete line is kept.
  static StudyJournal Resume(const std::filesystem::path& directory, const std::string& kind,
                             const nlohmann::json& identity);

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
  StudyJournal(std::filesystem::path directory, std::string kind);
  void Open();

  std::filesystem::path directory_;
  std::string kind_;
  int fd_ = -1;
  double last_sync_s_ = 0.0;
  std::vector<FlightRecord> recorded_;
};

/// The first difference between two study identities as "KEY: was A, now B", or nothing when equal.
std::optional<std::string> FirstDifference(const nlohmann::json& recorded, const nlohmann::json& current);

}  // namespace helitrack::study
