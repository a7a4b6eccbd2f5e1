#include "helitrack/study/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

namespace helitrack::study {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMarkerFile = io::kResultMarkerFile;
constexpr const char* kIdentityFile = "study.json";
constexpr const char* kJournalFile = "flights.jsonl";
constexpr const char* kHashKey = "config_hash";

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string ReadWhole(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw StudyFolderError("cannot read '" + file.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Why `directory` is not a study folder of `kind` that Resume may reopen, or nothing when it is one.
std::optional<std::string> NotAStudyFolder(const fs::path& directory, const std::string& kind) {
  std::error_code ec;
  const std::string missing = std::string("not a study folder (no ") + kMarkerFile + " and " + kIdentityFile + ")";
  if (!fs::is_directory(directory, ec)) return missing;
  const std::optional<io::ResultMarker> marker = io::ReadResultMarker(directory);
  if (!marker || !fs::is_regular_file(directory / kIdentityFile, ec)) return missing;
  if (marker->kind != kind) return "not a " + kind + " study folder (its marker says '" + marker->kind + "')";
  return std::nullopt;
}

std::string Shown(const nlohmann::json& v) {
  std::string text = v.dump();
  return text.size() > 80 ? text.substr(0, 77) + "..." : text;
}

}  // namespace

std::string StudyVersion() { return HELITRACK_VERSION; }

std::optional<std::string> FirstDifference(const nlohmann::json& recorded, const nlohmann::json& current) {
  if (recorded == current) return std::nullopt;
  // The command line's settings first: a changed --set also changes the resolved scenarios, and the setting the
  // user typed is the one to name.
  for (const char* key : {"version", "kind", "settings", "resolved", "inputs"}) {
    if (recorded.is_object() && current.is_object() && recorded.contains(key) && current.contains(key) &&
        recorded[key] != current[key]) {
      if (std::string(key) == "inputs" && recorded[key].is_object() && current[key].is_object()) {
        for (const auto& [file, hash] : current[key].items()) {  // file -> ContentHash of its bytes
          if (!recorded[key].contains(file)) return "input file '" + file + "' was not an input when the study began";
          if (recorded[key][file] != hash) return "input file '" + file + "' changed since the study began";
        }
      }
      const auto inner = FirstDifference(recorded[key], current[key]);
      if (inner) return std::string(key) + (inner->front() == ':' ? "" : ".") + *inner;
    }
  }
  const nlohmann::json patch = nlohmann::json::diff(recorded, current);
  if (patch.empty()) return std::nullopt;
  const nlohmann::json& op = patch.front();
  const nlohmann::json::json_pointer pointer(op["path"].get<std::string>());
  // The key in the dotted form of --set (settings.seed, resolved.<controller>.vehicle.mass_kg).
  const std::string path = op["path"].get<std::string>();
  std::string key = path.empty() ? "" : path.substr(1);
  for (char& ch : key) ch = ch == '/' ? '.' : ch;
  const std::string was = recorded.contains(pointer) ? Shown(recorded.at(pointer)) : "absent";
  const std::string now = current.contains(pointer) ? Shown(current.at(pointer)) : "absent";
  return key + ": was " + was + ", now " + now;
}

std::string ContentHash(std::string_view bytes) {
  std::uint64_t hash = 14695981039346656037ULL;  // FNV-1a, 64 bit
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ULL;
  }
  return fmt::format("{:016x}", hash);
}

std::string ConfigHash(const nlohmann::json& identity) { return ContentHash(identity.dump()); }

StudyJournal::StudyJournal(fs::path directory, std::string kind, std::unique_ptr<io::OutputLock> lock)
    : directory_(std::move(directory)), kind_(std::move(kind)), lock_(std::move(lock)) {}

StudyJournal::StudyJournal(StudyJournal&& other) noexcept
    : directory_(std::move(other.directory_)),
      kind_(std::move(other.kind_)),
      lock_(std::move(other.lock_)),
      fd_(std::exchange(other.fd_, -1)),
      last_sync_s_(other.last_sync_s_),
      recorded_(std::move(other.recorded_)) {}

StudyJournal& StudyJournal::operator=(StudyJournal&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    directory_ = std::move(other.directory_);
    kind_ = std::move(other.kind_);
    lock_ = std::move(other.lock_);
    fd_ = std::exchange(other.fd_, -1);
    last_sync_s_ = other.last_sync_s_;
    recorded_ = std::move(other.recorded_);
  }
  return *this;
}

StudyJournal::~StudyJournal() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
}

void StudyJournal::Open() {
  const fs::path file = directory_ / kJournalFile;
  fd_ = ::open(file.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open '" + file.string() + "': " + std::strerror(errno));
  last_sync_s_ = NowS();
}

StudyJournal StudyJournal::Create(const fs::path& directory, const std::string& kind, const nlohmann::json& identity,
                                  const std::vector<std::string>& inputs) {
  if (!identity.is_object()) throw std::logic_error("StudyJournal::Create: the identity must be a JSON object");
  // Checked, locked, and an old result exchanged for the new folder in one rename, as every result folder is.
  io::StagedResultDirectory staged(directory, kind, inputs);
  nlohmann::json recorded = identity;
  recorded[kHashKey] = ConfigHash(identity);
  io::WriteTextFile(staged.path() / kIdentityFile, recorded.dump(2) + "\n");
  io::WriteTextFile(staged.path() / kJournalFile, "");
  std::unique_ptr<io::OutputLock> lock = staged.CommitAndKeepLock("in_progress");
  StudyJournal journal(staged.target(), kind, std::move(lock));
  journal.Open();
  return journal;
}

StudyJournal StudyJournal::Resume(const fs::path& directory, const std::string& kind, const nlohmann::json& identity,
                                  const std::vector<std::string>& inputs) {
  const std::string where = "--resume " + directory.string();
  const auto check = [&] {
    if (const auto why = NotAStudyFolder(directory, kind)) throw StudyFolderError(where + ": " + *why);
    io::CheckOutputDirectory(directory, inputs);  // a symbolic link, a folder holding an input, '.', home ...
  };
  check();
  auto lock = std::make_unique<io::OutputLock>(directory);  // a study still writing it: refused, not joined
  check();  // again under the lock: what another run left there is checked too
  nlohmann::json recorded;
  try {
    recorded = nlohmann::json::parse(ReadWhole(directory / kIdentityFile));
  } catch (const nlohmann::json::exception& e) {
    throw StudyFolderError(where + ": " + kIdentityFile + " is not JSON (" + e.what() + ")");
  }
  if (!recorded.is_object()) throw StudyFolderError(where + ": " + kIdentityFile + " is not a JSON object");
  const auto version = [](const nlohmann::json& j) { return j.contains("version") ? j["version"] : nlohmann::json(); };
  if (version(recorded) != version(identity)) {
    throw StudyFolderError(where + ": written by helitrack " + Shown(version(recorded)) + ", this is " +
                           StudyVersion() + "; start the study again");
  }
  const auto hash = recorded.find(kHashKey);
  if (hash == recorded.end() || !hash->is_string()) {
    throw StudyFolderError(where + ": " + kIdentityFile + " has no " + kHashKey + "; start the study again");
  }
  const std::string recorded_hash = hash->get<std::string>();
  recorded.erase(kHashKey);
  if (ConfigHash(recorded) != recorded_hash) {
    throw StudyFolderError(where + ": " + kIdentityFile + " was changed after the study began (its " + kHashKey +
                           " " + recorded_hash + " is not that of its contents); start the study again");
  }
  if (const std::string current_hash = ConfigHash(identity); current_hash != recorded_hash) {
    const std::optional<std::string> difference = FirstDifference(recorded, identity);
    throw StudyFolderError(where + ": the study there has other settings (" +
                           difference.value_or("config hash " + recorded_hash + ", now " + current_hash) + ")");
  }
  StudyJournal journal(io::NormalizeOutputPath(directory), kind, std::move(lock));
  const fs::path file = directory / kJournalFile;
  std::error_code ec;
  std::string text = fs::exists(file) ? ReadWhole(file) : std::string();
  const std::size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (complete < text.size()) {  // the last line was cut short by the kill: drop it, the flight is flown again
    fs::resize_file(file, complete, ec);
    if (ec) throw std::runtime_error("cannot repair '" + file.string() + "': " + ec.message());
    text.resize(complete);
  }
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    try {
      journal.recorded_.push_back(FlightRecordFromJson(nlohmann::json::parse(line)));
    } catch (const std::exception& e) {
      throw StudyFolderError(where + ": " + kJournalFile + " line " + std::to_string(number) + ": " + e.what());
    }
  }
  io::WriteResultMarker(directory, io::ResultMarker{kind, "in_progress", ""});
  journal.Open();
  return journal;
}

void StudyJournal::Append(const FlightRecord& record) {
  const std::string line = FlightRecordToJson(record).dump() + "\n";
  const char* data = line.data();
  std::size_t left = line.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error("cannot append to '" + (directory_ / kJournalFile).string() +
                                        "': " + std::strerror(errno));
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  if (NowS() - last_sync_s_ > 1.0) {  // survives a lost machine up to the last second; a killed process loses nothing
    ::fdatasync(fd_);
    last_sync_s_ = NowS();
  }
}

void StudyJournal::WriteFinal(const std::string& name, const std::string& text) const {
  io::WriteFileAtomically(directory_ / name, text);
}

void StudyJournal::Complete() {
  if (fd_ >= 0) ::fdatasync(fd_);
  io::WriteResultMarker(directory_, io::ResultMarker{kind_, "complete", ""});
}

}  // namespace helitrack::study
