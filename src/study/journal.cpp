#include "helitrack/study/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

namespace helitrack::study {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMarkerFile = ".helitrack-result";
constexpr const char* kIdentityFile = "study.json";
constexpr const char* kJournalFile = "flights.jsonl";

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

void WriteAtomically(const fs::path& file, const std::string& text) {
  const fs::path temporary = fs::path(file).concat(".tmp");
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write '" + temporary.string() + "'");
  }
  std::error_code ec;
  fs::rename(temporary, file, ec);
  if (ec) throw std::runtime_error("cannot write '" + file.string() + "': " + ec.message());
}

void WriteMarker(const fs::path& directory, const std::string& kind, const std::string& state) {
  const nlohmann::json marker = {{"tool", "helitrack"}, {"kind", kind}, {"version", StudyVersion()}, {"state", state}};
  WriteAtomically(directory / kMarkerFile, marker.dump(2) + "\n");
}

bool HasMarker(const fs::path& directory) {
  std::error_code ec;
  if (!fs::is_regular_file(directory / kMarkerFile, ec)) return false;
  try {
    const nlohmann::json j = nlohmann::json::parse(ReadWhole(directory / kMarkerFile));
    return j.is_object() && j.value("tool", "") == "helitrack";
  } catch (const std::exception&) {
    return false;
  }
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
  for (const char* key : {"version", "kind", "settings"}) {
    if (recorded.is_object() && current.is_object() && recorded.contains(key) && current.contains(key) &&
        recorded[key] != current[key]) {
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

StudyJournal::StudyJournal(fs::path directory, std::string kind)
    : directory_(std::move(directory)), kind_(std::move(kind)) {}

StudyJournal::StudyJournal(StudyJournal&& other) noexcept
    : directory_(std::move(other.directory_)),
      kind_(std::move(other.kind_)),
      fd_(std::exchange(other.fd_, -1)),
      last_sync_s_(other.last_sync_s_),
      recorded_(std::move(other.recorded_)) {}

StudyJournal& StudyJournal::operator=(StudyJournal&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    directory_ = std::move(other.directory_);
    kind_ = std::move(other.kind_);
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

StudyJournal StudyJournal::Create(const fs::path& directory, const std::string& kind,
                                  const nlohmann::json& identity) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(directory, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      throw StudyFolderError("--out " + directory.string() + ": exists and is not a folder");
    }
    if (!fs::is_empty(directory, ec) && !HasMarker(directory)) {
      throw StudyFolderError("--out " + directory.string() + ": is a folder helitrack did not write (no " +
                             kMarkerFile + "); choose another");
    }
    fs::remove_all(directory, ec);  // a helitrack result: the user asked for it to be replaced
    if (ec) throw std::runtime_error("cannot replace '" + directory.string() + "': " + ec.message());
  }
  fs::create_directories(directory, ec);
  if (ec) throw std::runtime_error("cannot create '" + directory.string() + "': " + ec.message());
  WriteMarker(directory, kind, "in_progress");  // first: the folder is helitrack's from its creation
  WriteAtomically(directory / kIdentityFile, identity.dump(2) + "\n");
  StudyJournal journal(directory, kind);
  journal.Open();
  return journal;
}

StudyJournal StudyJournal::Resume(const fs::path& directory, const std::string& kind,
                                  const nlohmann::json& identity) {
  const std::string where = "--resume " + directory.string();
  std::error_code ec;
  if (!fs::is_directory(directory, ec) || !HasMarker(directory) || !fs::is_regular_file(directory / kIdentityFile)) {
    throw StudyFolderError(where + ": not a study folder (no " + kMarkerFile + " and " + kIdentityFile + ")");
  }
  nlohmann::json recorded;
  try {
    recorded = nlohmann::json::parse(ReadWhole(directory / kIdentityFile));
  } catch (const nlohmann::json::exception& e) {
    throw StudyFolderError(where + ": " + kIdentityFile + " is not JSON (" + e.what() + ")");
  }
  if (recorded.value("version", "") != identity.value("version", "")) {
    throw StudyFolderError(where + ": written by helitrack " + Shown(recorded.value("version", nlohmann::json())) +
                           ", this is " + StudyVersion() + "; start the study again");
  }
  if (const auto difference = FirstDifference(recorded, identity)) {
    throw StudyFolderError(where + ": the study there has other settings (" + *difference + ")");
  }
  StudyJournal journal(directory, kind);
  const fs::path file = directory / kJournalFile;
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
  WriteMarker(directory, kind, "in_progress");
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
  WriteAtomically(directory_ / name, text);
}

void StudyJournal::Complete() {
  if (fd_ >= 0) ::fdatasync(fd_);
  WriteMarker(directory_, kind_, "complete");
}

}  // namespace helitrack::study
