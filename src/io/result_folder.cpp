// The one writer of result folders (docs/output-safety.md): files written whole or atomically, the marker, the
// lock, the staged folder swapped in with one rename; and a run's two files written into a folder.
#include "helitrack/io/results_io.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <thread>
#include <utility>

#ifndef HELITRACK_VERSION
#define HELITRACK_VERSION "unknown"
#endif

namespace helitrack::io {
namespace fs = std::filesystem;

namespace {

std::string ErrnoText() { return std::strerror(errno); }

// fsync of one file or folder; a folder's entries (names) are durable only once the folder itself is synced.
void SyncPath(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "' to sync it: " + ErrnoText());
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (rc != 0) throw std::runtime_error("cannot sync '" + path.string() + "': " + std::strerror(saved));
}

// Every file and folder under `root`, and `root` itself, on disk before the rename that publishes it.
void SyncTree(const fs::path& root) {
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(root)) {
    const fs::file_status status = entry.symlink_status();
    if (fs::is_regular_file(status)) SyncPath(entry.path(), false);
    if (fs::is_directory(status)) SyncPath(entry.path(), true);
  }
  SyncPath(root, true);
}

// Test hook: HELITRACK_TEST_SLOW_WRITER_MS=N sleeps N ms at each step of a commit, so that the kill test can stop a
// run while it writes (tests/unit/output_safety_test.cpp). Unset in normal use.
void TestPause() {
  static const long pause_ms = [] {
    const char* text = std::getenv("HELITRACK_TEST_SLOW_WRITER_MS");
    return text ? std::strtol(text, nullptr, 10) : 0L;
  }();
  if (pause_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
}

fs::path ParentOf(const fs::path& target) { return target.parent_path(); }

// fmt rather than "." + name: GCC 12 warns falsely (-Wrestrict) on a literal + a temporary string.
std::string StagingPrefix(const fs::path& target) {
  return fmt::format(".{}.helitrack-staging-", target.filename().string());
}
std::string OldPrefix(const fs::path& target) { return fmt::format(".{}.helitrack-old-", target.filename().string()); }

// "PID-HEX" as the staging and old folders end: anything else beside the target is not ours and stays.
bool IsPidAndToken(const std::string& suffix) {
  const std::size_t dash = suffix.find('-');
  if (dash == 0 || dash == std::string::npos || dash + 1 == suffix.size()) return false;
  return std::all_of(suffix.begin(), suffix.begin() + static_cast<long>(dash), [](char c) { return c >= '0' && c <= '9'; }) &&
         std::all_of(suffix.begin() + static_cast<long>(dash) + 1, suffix.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

bool StartsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// Under the lock no other helitrack process writes this target, so every staging folder beside it is a dead run's.
// An old result parked by the two-rename fallback of a killed run is put back when the target is missing.
void RemoveStaleStaging(const fs::path& target) {
  const std::string staging_prefix = StagingPrefix(target), old_prefix = OldPrefix(target);
  std::error_code ec;
  std::vector<fs::path> stale, old;
  for (const fs::directory_entry& entry : fs::directory_iterator(ParentOf(target), ec)) {
    const std::string name = entry.path().filename().string();
    if (StartsWith(name, staging_prefix) && IsPidAndToken(name.substr(staging_prefix.size())))
      stale.push_back(entry.path());
    if (StartsWith(name, old_prefix) && IsPidAndToken(name.substr(old_prefix.size()))) old.push_back(entry.path());
  }
  if (!fs::exists(fs::symlink_status(target, ec)) && !old.empty() && ReadResultMarker(old.front())) {
    fs::rename(old.front(), target, ec);
    if (!ec) old.erase(old.begin());
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
  for (const fs::path& p : old) fs::remove_all(p, ec);
}

std::string RandomToken() {
  static thread_local std::mt19937_64 rng(std::random_device{}());
  return fmt::format("{:x}", rng());
}

// `folder` equals `path` or contains it (both absolute and normal).
bool Contains(const fs::path& folder, const fs::path& path) {
  const auto [f, p] = std::mismatch(folder.begin(), folder.end(), path.begin(), path.end());
  (void)p;
  if (f == folder.end()) return true;
  // "/a/b/" iterates with an empty last element: a trailing separator does not make a difference.
  return std::next(f) == folder.end() && f->empty();
}

fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

bool IsEmptyDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_empty(p, ec) && !ec;
}

}  // namespace

void WriteTextFile(const fs::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + file.string() + "'");
}

void WriteFileAtomically(const fs::path& file, std::string_view contents) {
  const fs::path parent = file.has_parent_path() ? file.parent_path() : fs::path(".");
  const fs::path temp = parent / fmt::format(".{}.helitrack-tmp-{}-{}", file.filename().string(), ::getpid(),
                                             RandomToken());
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write '" + file.string() + "': " + ErrnoText());
  std::size_t written = 0;
  bool ok = true;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      break;
    }
    written += static_cast<std::size_t>(n);
  }
  const int saved = errno;
  ok = ok && ::fsync(fd) == 0;
  ok = (::close(fd) == 0) && ok;
  if (!ok || ::rename(temp.c_str(), file.c_str()) != 0) {
    const std::string why = std::strerror(ok ? errno : saved);
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot write '" + file.string() + "': " + why);
  }
  SyncPath(parent, true);
}

void WriteFileWhole(const fs::path& file, const std::function<void(const fs::path&)>& write) {
  const fs::path parent = file.has_parent_path() ? file.parent_path() : fs::path(".");
  const fs::path temp = parent / fmt::format(".{}.helitrack-tmp-{}-{}", file.filename().string(), ::getpid(),
                                             RandomToken());
  try {
    write(temp);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(temp, ec);
    // The message names the file the reader will look for, not the temporary name.
    std::string what = e.what();
    for (auto at = what.find(temp.string()); at != std::string::npos; at = what.find(temp.string(), at))
      what.replace(at, temp.string().size(), file.string());
    throw std::runtime_error(what);
  }
  if (::rename(temp.c_str(), file.c_str()) != 0) {
    const std::string why = ErrnoText();
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot write '" + file.string() + "': " + why);
  }
}

std::string HelitrackVersion() { return HELITRACK_VERSION; }

void WriteResultMarker(const fs::path& directory, const ResultMarker& marker) {
  const nlohmann::json j = {{"tool", "helitrack"},
                            {"kind", marker.kind},
                            {"version", marker.version.empty() ? HelitrackVersion() : marker.version},
                            {"state", marker.state}};
  WriteFileAtomically(directory / kResultMarkerFile, j.dump(2) + "\n");
}

std::optional<ResultMarker> ReadResultMarker(const fs::path& directory) {
  const fs::path file = directory / kResultMarkerFile;
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(file, ec))) return std::nullopt;
  if (fs::file_size(file, ec) > 65536 || ec) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || j.value("tool", nlohmann::json()) != "helitrack") return std::nullopt;
  ResultMarker m;
  const auto text = [&](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  m.kind = text("kind");
  m.state = text("state");
  m.version = text("version");
  return m;
}

fs::path NormalizeOutputPath(const fs::path& directory) {
  fs::path p = fs::absolute(directory).lexically_normal();
  while (!p.has_filename() && p.has_relative_path()) p = p.parent_path();  // "dir/" is "dir"
  return p;
}

void CheckOutputDirectory(const fs::path& directory, const std::vector<std::string>& inputs) {
  const std::string shown = directory.string();
  const auto refuse = [&](const std::string& why) {
    throw OutputError("output folder '" + shown + "' " + why + "; nothing was written");
  };
  if (directory.empty()) throw OutputError("output folder: the path is empty; nothing was written");
  const fs::path target = NormalizeOutputPath(directory);
  if (!target.has_relative_path()) refuse("is the root folder");
  const fs::path resolved = Resolved(target);
  if (!resolved.has_relative_path()) refuse("is the root folder");
  std::error_code ec;
  const fs::path cwd = Resolved(fs::current_path(ec));
  if (!ec && Contains(resolved, cwd))
    refuse(resolved == cwd ? "is the working folder" : "contains the working folder");
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    const fs::path home_path = Resolved(home);
    if (Contains(resolved, home_path))
      refuse(resolved == home_path ? "is the home folder" : "contains the home folder");
  }
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    if (Contains(resolved, Resolved(input)))
      refuse(Resolved(input) == resolved ? "is the input file '" + input + "'"
                                         : "contains the input file '" + input + "'");
  }
  const fs::file_status status = fs::symlink_status(target, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) refuse("cannot be inspected: " + ec.message());
  if (!fs::exists(status)) return;
  if (fs::is_symlink(status)) refuse("is a symbolic link (give the folder it points to)");
  if (!fs::is_directory(status)) refuse("is an existing file, not a result folder");
  if (ReadResultMarker(target) || IsEmptyDirectory(target)) return;
  refuse(std::string("is a folder helitrack did not write (it has no ") + kResultMarkerFile +
         " marker), so it is not replaced");
}

OutputLock::OutputLock(const fs::path& directory) {
  const fs::path target = NormalizeOutputPath(directory);
  lock_file_ = ParentOf(target) / fmt::format(".{}.helitrack-lock", target.filename().string());
  // The holder removes the lock file on release, so a lock taken on a file that has meanwhile been removed (or
  // replaced) is retried on the file now at the path.
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(lock_file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw OutputError("output folder '" + directory.string() + "': cannot create the lock file '" +
                        lock_file_.string() + "': " + ErrnoText());
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int saved = errno;
      ::close(fd_);
      fd_ = -1;
      if (saved == EWOULDBLOCK)
        throw OutputError("another helitrack run is writing '" + directory.string() + "'; nothing was written");
      throw OutputError("output folder '" + directory.string() + "': cannot lock '" + lock_file_.string() +
                        "': " + std::strerror(saved));
    }
    struct stat held {}, at_path {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock_file_.c_str(), &at_path) == 0 && held.st_dev == at_path.st_dev &&
        held.st_ino == at_path.st_ino)
      return;
    ::close(fd_);
    fd_ = -1;
  }
  throw OutputError("output folder '" + directory.string() + "': cannot take the lock '" + lock_file_.string() + "'");
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(lock_file_.c_str());  // while still held: see the constructor
  ::close(fd_);
}

StagedResultDirectory::StagedResultDirectory(const fs::path& directory, std::string kind,
                                             const std::vector<std::string>& inputs)
    : kind_(std::move(kind)) {
  CheckOutputDirectory(directory, inputs);
  target_ = NormalizeOutputPath(directory);
  std::error_code ec;
  fs::create_directories(ParentOf(target_), ec);
  if (ec)
    throw OutputError("output folder '" + directory.string() + "': cannot create its parent folder '" +
                      ParentOf(target_).string() + "': " + ec.message());
  lock_ = std::make_unique<OutputLock>(directory);
  CheckOutputDirectory(directory, inputs);  // again under the lock: what another run left is checked too
  RemoveStaleStaging(target_);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate =
        ParentOf(target_) / fmt::format("{}{}-{}", StagingPrefix(target_), ::getpid(), RandomToken());
    if (fs::create_directory(candidate, ec)) {
      staging_ = candidate;
      return;
    }
  }
  throw OutputError("output folder '" + directory.string() + "': cannot create a staging folder beside it" +
                    (ec ? ": " + ec.message() : std::string()));
}

StagedResultDirectory::~StagedResultDirectory() {
  std::error_code ec;
  if (!committed_ && !staging_.empty()) fs::remove_all(staging_, ec);
}

void StagedResultDirectory::Commit() {
  Publish("complete");
  lock_.reset();
}

std::unique_ptr<OutputLock> StagedResultDirectory::CommitAndKeepLock(const std::string& state) {
  Publish(state);
  return std::move(lock_);
}

void StagedResultDirectory::Publish(const std::string& state) {
  if (committed_) throw std::logic_error("StagedResultDirectory::Commit called twice");
  WriteResultMarker(staging_, ResultMarker{kind_, state, ""});
  TestPause();
  SyncTree(staging_);
  TestPause();
  const fs::path parent = ParentOf(target_);
  std::error_code ec;
  // The old folder is removed whole only when it is a helitrack result; an empty folder only while it is empty.
  bool old_is_result = false, replaced = false;
  if (fs::exists(fs::symlink_status(target_, ec))) {
    // Only helitrack writers respect the lock: whatever else may have appeared there meanwhile is checked again.
    old_is_result = ReadResultMarker(target_).has_value();
    if (!old_is_result && !(fs::is_directory(fs::symlink_status(target_, ec)) && IsEmptyDirectory(target_)))
      throw OutputError("output folder '" + target_.string() + "' was changed by another program; not replaced");
    TestPause();
    replaced = true;
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      if (errno != EINVAL && errno != ENOSYS)
        throw std::runtime_error("cannot replace '" + target_.string() + "': " + ErrnoText());
      // A file system without RENAME_EXCHANGE: park the old result, move the new one in. A kill between the two
      // renames leaves the old one parked, and the next run on this path puts it back (RemoveStaleStaging).
      const fs::path old = parent / fmt::format("{}{}-{}", OldPrefix(target_), ::getpid(), RandomToken());
      if (::rename(target_.c_str(), old.c_str()) != 0)
        throw std::runtime_error("cannot replace '" + target_.string() + "': " + ErrnoText());
      if (::rename(staging_.c_str(), target_.c_str()) != 0) {
        const std::string why = ErrnoText();
        ::rename(old.c_str(), target_.c_str());
        throw std::runtime_error("cannot replace '" + target_.string() + "': " + why);
      }
      fs::rename(old, staging_, ec);
      if (ec) staging_ = old;
    }
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) != 0) {
    if (errno != EINVAL && errno != ENOSYS)
      throw std::runtime_error("cannot move the results into '" + target_.string() + "': " + ErrnoText());
    if (::rename(staging_.c_str(), target_.c_str()) != 0)
      throw std::runtime_error("cannot move the results into '" + target_.string() + "': " + ErrnoText());
  }
  if (replaced && !old_is_result && ::rmdir(staging_.c_str()) != 0 && errno != ENOENT) {
    // The empty folder was given something between the check and the exchange (another program, which does not
    // take the lock): it is put back as it is, and the new result, now at the staging name, is dropped.
    const int saved = errno;
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      const fs::path kept = staging_;
      staging_.clear();  // it holds the other program's files: not removed
      throw std::runtime_error("output folder '" + target_.string() + "' was changed by another program while it " +
                               "was replaced (" + std::strerror(saved) + "); its contents are in '" + kept.string() +
                               "'");
    }
    throw OutputError("output folder '" + target_.string() + "' was changed by another program; not replaced");
  }
  committed_ = true;  // from here on staging_ holds the old result (or nothing)
  SyncPath(parent, true);
  TestPause();
  fs::remove_all(staging_, ec);
}

void WriteRunFiles(const fs::path& directory, const SimulationResult& result, const nlohmann::json& summary) {
  WriteFileWhole(directory / "timeseries.csv", [&](const fs::path& temp) { WriteTimeseriesCsv(temp, result); });
  WriteFileWhole(directory / "summary.json",
                 [&](const fs::path& temp) { WriteTextFile(temp, summary.dump(2) + "\n"); });
}

}  // namespace helitrack::io
