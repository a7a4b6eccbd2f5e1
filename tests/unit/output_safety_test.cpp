// Output safety (docs/output-safety.md): helitrack replaces only a result folder it wrote itself, never an input, a
// file or a folder it does not own; a refused --out is exit 2 with one line naming the path and why, and every file
// that was there before is byte-identical afterwards. Replacement is atomic: a run killed with SIGKILL at any
// moment leaves the old result or the new one, whole, and the next run leaves no staging folder behind.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helitrack/io/results_io.hpp"
#include "test_util.hpp"

extern char** environ;

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;
using test::kPaperScenario;

using test::ReadFile;

// Every entry under `root` (relative path -> contents; folders as "<dir>"), symbolic links not followed: two equal
// snapshots mean nothing was added, removed or changed by a single byte.
std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> tree;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string rel = fs::relative(entry.path(), root).string();
    const fs::file_status st = entry.symlink_status();
    if (fs::is_symlink(st)) tree[rel] = "<link " + fs::read_symlink(entry.path()).string() + ">";
    else if (fs::is_directory(st)) tree[rel] = "<dir>";
    else tree[rel] = ReadFile(entry.path());
  }
  return tree;
}

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// A scratch folder holding a copy of config/ (so that scenario files can be inputs inside it) and a user's folder
// of their own files.
struct Workspace {
  test::ScratchDir dir;
  explicit Workspace(const std::string& name) : dir(name) {
    fs::copy(test::SourcePath("config"), dir.path() / "config", fs::copy_options::recursive);
    dir.Write("mine/notes.txt", "a user's notes\n");
    dir.Write("mine/data/flight.csv", "t,x\n0,1\n");
    dir.Write("file.txt", "a user's file\n");
  }
  fs::path Path(const std::string& rel) const { return dir.path() / rel; }
  std::string Scenario() const { return Path("config/paper_helix.yaml").string(); }
};

struct RefusedOut {
  const char* name;
  const char* out;      // relative to the workspace (run from there), or absolute
  const char* message;  // expected in the one line
  const char* marker_in = nullptr;  // make this workspace folder a helitrack result first
};

const RefusedOut kRefusedOuts[] = {
    {"existing_file", "file.txt", "output folder 'file.txt' is an existing file"},
    {"folder_without_marker", "mine", "output folder 'mine' is a folder helitrack did not write"},
    {"folder_without_marker_trailing_slash", "mine/", "output folder 'mine/' is a folder helitrack did not write"},
    {"nested_folder_without_marker", "mine/data", "output folder 'mine/data' is a folder helitrack did not write"},
    // Inputs are checked before the marker: even a helitrack result may not swallow the scenario it is made from.
    {"config_folder", "config", "output folder 'config' contains the input file", "config"},
    {"vehicle_folder", "config/vehicles", "contains the input file", "config/vehicles"},
    {"controller_folder", "config/controllers", "contains the input file", "config/controllers"},
    {"working_folder", ".", "output folder '.' is the working folder"},
    {"working_folder_slash", "./", "output folder './' is the working folder"},
    {"parent_folder", "..", "output folder '..' contains the working folder"},
    {"parent_via_dotdot", "config/../..", "contains the working folder"},
    {"root", "/", "output folder '/' is the root folder"},
    {"home", "users/me", "output folder 'users/me' is the home folder"},
    {"contains_home", "users", "output folder 'users' contains the home folder"},
};

class RefusedOutput : public ::testing::TestWithParam<RefusedOut> {};

TEST_P(RefusedOutput, RunExitsTwoNamingThePathAndTouchesNothing) {
  const Workspace ws(GetParam().name);
  fs::create_directories(ws.Path("users/me"));
  if (GetParam().marker_in) io::WriteResultMarker(ws.Path(GetParam().marker_in), {});
  const auto before = Snapshot(ws.dir.path());
  const test::CommandResult r =
      test::RunCommand("cd " + ws.dir.path().string() + " && HOME=" + ws.Path("users/me").string() + " " + kCli +
                       " run " + ws.Scenario() + " --set duration_s=1 --out " + GetParam().out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(GetParam().message), std::string::npos) << r.output;
  EXPECT_EQ(Lines(r.output), 1) << r.output;
  EXPECT_EQ(Snapshot(ws.dir.path()), before);
}

INSTANTIATE_TEST_SUITE_P(Cases, RefusedOutput, ::testing::ValuesIn(kRefusedOuts),
                         [](const auto& info) { return std::string(info.param.name); });

// compare and robustness follow the same rules (they share the writer and the check).
TEST(OutputSafety, CompareAndRobustnessRefuseAFolderTheyDidNotWrite) {
  const Workspace ws("compare_refused");
  const auto before = Snapshot(ws.dir.path());
  const std::string controller = ws.Path("config/controllers/cascaded_pid.yaml").string();
  for (const std::string& command :
       {kCli + " compare " + ws.Scenario() + " --set duration_s=1 --controllers " + controller + " --out " +
            ws.Path("mine").string(),
        kCli + " robustness " + ws.Scenario() + " --set duration_s=1 --samples 1 --scale vehicle.mass_kg=1:1 --out " +
            ws.Path("mine").string(),
        kCli + " compare " + ws.Scenario() + " --set duration_s=1 --controllers " + controller + " --out " +
            ws.Path("config/controllers").string()}) {
    const test::CommandResult r = test::RunCommand(command);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find("output folder '" + ws.Path("").string()), std::string::npos) << r.output;
    EXPECT_EQ(Lines(r.output), 1) << r.output;
  }
  EXPECT_EQ(Snapshot(ws.dir.path()), before);
}

// The scenario's name is the default folder results/<name>: a plain name only, refused before anything is made.
TEST(OutputSafety, ScenarioNameMustBeAPlainName) {
  const Workspace ws("plain_name");
  const auto before = Snapshot(ws.dir.path());
  for (const std::string& name : {ws.Path("mine").string(), std::string("../../x"), std::string("a/b"),
                                  std::string(".hidden"), std::string(".."), std::string(".")}) {
    const test::CommandResult r = test::RunCommand("cd " + ws.dir.path().string() + " && " + kCli + " run " +
                                                   ws.Scenario() + " --set duration_s=1 --set 'name=" + name + "'");
    EXPECT_EQ(r.exit_code, 2) << name << "\n" << r.output;
    EXPECT_NE(r.output.find("name: '" + name + "' must be a plain folder name"), std::string::npos) << r.output;
  }
  // In a file as well.
  ws.dir.Write("config/escape.yaml", "name: ../../escape\n");
  const test::CommandResult r = test::RunCommand(kCli + " run " + ws.Path("config/escape.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("name: '../../escape'"), std::string::npos) << r.output;
  auto after = Snapshot(ws.dir.path());
  after.erase("config/escape.yaml");
  EXPECT_EQ(after, before);
}

// A result written, then replaced by a second run: the marker names the kind, the folder holds exactly the new
// files, and nothing is left beside it (no staging folder, no lock file). `--out dir/` is `--out dir`.
TEST(OutputSafety, ReplacesItsOwnResultWholeAndLeavesNothingBeside) {
  const test::ScratchDir dir("replace_own");
  const fs::path out = dir.path() / "result";
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set duration_s=1 --out " + out.string() +
                             "/").exit_code, 0);
  const nlohmann::json marker = nlohmann::json::parse(ReadFile(out / ".helitrack-result"));
  EXPECT_EQ(marker["tool"], "helitrack");
  EXPECT_EQ(marker["kind"], "run");
  EXPECT_EQ(marker["state"], "complete");
  EXPECT_FALSE(marker["version"].get<std::string>().empty());
  std::ofstream(out / "figure_from_an_old_run.png") << "old";
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set duration_s=1.5 --out " + out.string())
                .exit_code, 0);
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(out)) files.insert(e.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{".helitrack-result", "summary.json", "timeseries.csv"}));
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(ReadFile(out / "summary.json"))["scenario"]["duration_s"].get<double>(), 1.5);
  std::set<std::string> beside;
  for (const auto& e : fs::directory_iterator(dir.path())) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside, (std::set<std::string>{"result"}));
}

// An empty folder holds nothing to lose (e.g. made by mktemp -d): every command writes it. A folder holding only a
// hidden file is not empty, and is refused like any folder helitrack did not write.
TEST(OutputSafety, WritesIntoAnEmptyFolder) {
  const test::ScratchDir dir("empty_folder");
  const std::string controller = test::SourcePath("config/controllers/cascaded_pid.yaml");
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"run", kCli + " run " + kPaperScenario + " --quiet --set duration_s=1 --out "},
      {"compare", kCli + " compare " + kPaperScenario + " --quiet --set duration_s=1 --controllers " + controller +
                      " --out "},
      {"robustness", kCli + " robustness " + kPaperScenario +
                         " --quiet --set duration_s=1 --samples 1 --scale vehicle.mass_kg=1:1 --out "}};
  for (const auto& [kind, command] : commands) {
    const fs::path empty = dir.path() / ("empty_" + kind);
    fs::create_directories(empty);
    const test::CommandResult r = test::RunCommand(command + empty.string());
    ASSERT_EQ(r.exit_code, 0) << kind << "\n" << r.output;
    ASSERT_TRUE(io::ReadResultMarker(empty).has_value()) << kind;
    EXPECT_EQ(io::ReadResultMarker(empty)->kind, kind);
    EXPECT_EQ(io::ReadResultMarker(empty)->state, "complete");

    const fs::path hidden = dir.path() / ("hidden_" + kind);
    dir.Write(("hidden_" + kind) + "/.keep", "kept\n");
    const test::CommandResult refused = test::RunCommand(command + hidden.string());
    EXPECT_EQ(refused.exit_code, 2) << kind << "\n" << refused.output;
    EXPECT_NE(refused.output.find("is a folder helitrack did not write"), std::string::npos) << refused.output;
    EXPECT_EQ(ReadFile(hidden / ".keep"), "kept\n");
  }
  std::set<std::string> beside;
  for (const auto& e : fs::directory_iterator(dir.path())) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside.size(), 6u);  // the six folders, and nothing else (no staging, no lock)
}

// The empty folder is checked when the run starts and again just before the exchange, but a program that does not
// take helitrack's lock may put a file into it in between: the folder swapped out is then not empty, so it is
// swapped back as it is (the file kept) and the run refuses with exit 2. The writer is slowed (1 s at each step of
// the commit) and the file written in the middle of the pause between the last check and the exchange.
pid_t Spawn(const std::vector<std::string>& args, const std::vector<std::string>& extra_env);  // below

TEST(OutputSafety, AnEmptyFolderThatGetsAFileWhileARunWritesIsKeptAsItIs) {
  const test::ScratchDir dir("empty_race");
  const fs::path out = dir.path() / "empty";
  fs::create_directories(out);
  const pid_t pid = Spawn({kCli, "run", kPaperScenario, "--quiet", "--set", "duration_s=1", "--out", out.string()},
                          {"HELITRACK_TEST_SLOW_WRITER_MS=1000"});
  ASSERT_GT(pid, 0);
  // The commit begins with the marker in the staging folder; then pause, sync, pause, the last check, pause, exchange.
  const auto marker_written = [&] {
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename() != "empty" && fs::exists(e.path() / ".helitrack-result")) return true;
    return false;
  };
  int status = 0;
  bool exited = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!marker_written() && !exited && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    exited = waitpid(pid, &status, WNOHANG) == pid;
  }
  ASSERT_FALSE(exited) << "the run ended before it wrote (exit " << WEXITSTATUS(status) << ")";
  ASSERT_TRUE(marker_written());
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  std::ofstream(out / "written_meanwhile.txt") << "a user's file\n";
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_EQ(Snapshot(out), (std::map<std::string, std::string>{{"written_meanwhile.txt", "a user's file\n"}}));
  std::set<std::string> beside;
  for (const auto& e : fs::directory_iterator(dir.path())) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside, (std::set<std::string>{"empty"}));
}

// What a killed run leaves beside the result (a staging folder, a lock file) is removed by the next run on that
// path; a staging-like name that is not ours stays.
TEST(OutputSafety, NextRunRemovesWhatAKilledRunLeftBeside) {
  const test::ScratchDir dir("stale_staging");
  const fs::path out = dir.path() / "result";
  fs::create_directories(dir.path() / ".result.helitrack-staging-4194304-1f2e/sub");
  std::ofstream(dir.path() / ".result.helitrack-staging-4194304-1f2e/sub/timeseries.csv") << "partial";
  std::ofstream(dir.path() / ".result.helitrack-lock");
  fs::create_directories(dir.path() / ".result.helitrack-staging-user-folder");  // not of our pattern
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set duration_s=1 --out " + out.string())
                .exit_code, 0);
  std::set<std::string> beside;
  for (const auto& e : fs::directory_iterator(dir.path())) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside, (std::set<std::string>{"result", ".result.helitrack-staging-user-folder"}));
}

// Two runs on one --out at once: the lock is taken before flying, so one writes its result whole and the other
// stops at once with exit 2 and says why; nothing is left beside the result.
TEST(OutputSafety, TwoRunsOnOneFolderOneWinsTheOtherSaysSo) {
  const test::ScratchDir dir("concurrent");
  const fs::path out = dir.path() / "result";
  // Each run's commit is slowed to take seconds, so the second starts while the first holds the lock (whichever
  // of the two gets it first).
  const std::string run = "HELITRACK_TEST_SLOW_WRITER_MS=1000 " + kCli + " run " + kPaperScenario +
                          " --quiet --set duration_s=1 --out " + out.string();
  const auto log = [&](const char* name) { return (dir.path() / name).string(); };
  const std::string script = "(" + run + " > " + log("a.log") + " 2>&1; echo $? > " + log("a.rc") + ") & sleep 0.2; (" +
                             run + " > " + log("b.log") + " 2>&1; echo $? > " + log("b.rc") + "); wait";
  ASSERT_EQ(test::RunCommand(script).exit_code, 0);
  const std::string a = ReadFile(log("a.rc")), b = ReadFile(log("b.rc"));
  ASSERT_EQ(std::set<std::string>({a, b}), (std::set<std::string>{"0\n", "2\n"})) << ReadFile(log("a.log"))
                                                                                   << ReadFile(log("b.log"));
  const std::string loser = ReadFile(log(a == "2\n" ? "a.log" : "b.log"));
  EXPECT_NE(loser.find("another helitrack run is writing '" + out.string() + "'"), std::string::npos) << loser;
  EXPECT_TRUE(io::ReadResultMarker(out).has_value());
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".result."), std::string::npos) << e.path();
}

// The library writer directly: a writer that throws leaves the old result untouched and no staging folder; the
// lock refuses a second writer of the same path; a single file is replaced atomically.
TEST(OutputSafety, FailedWriteLeavesTheOldResultAndNoStaging) {
  const test::ScratchDir dir("writer_throws");
  const fs::path out = dir.path() / "result";
  io::WriteDirectoryAtomically(out, [](const fs::path& d) { io::WriteTextFile(d / "a.txt", "old\n"); });
  const auto before = Snapshot(dir.path());
  EXPECT_THROW(io::WriteDirectoryAtomically(out,
                                            [](const fs::path& d) {
                                              io::WriteTextFile(d / "a.txt", "new\n");
                                              throw std::runtime_error("disk full");
                                            }),
               std::runtime_error);
  EXPECT_EQ(Snapshot(dir.path()), before);
  {
    const io::OutputLock held(out);
    try {
      io::WriteDirectoryAtomically(out, [](const fs::path&) {}, "run");
      ADD_FAILURE() << "a second writer of a locked folder was let in";
    } catch (const io::OutputError& e) {
      EXPECT_NE(std::string(e.what()).find("another helitrack run is writing"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(Snapshot(dir.path()), before);
  io::WriteFileAtomically(dir.path() / "single.json", "{\"a\": 1}\n");
  io::WriteFileAtomically(dir.path() / "single.json", "{\"a\": 2}\n");
  EXPECT_EQ(ReadFile(dir.path() / "single.json"), "{\"a\": 2}\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 2);  // result/ and single.json: no temporary file left
}

// The check the CLI runs before flying, on its own.
TEST(OutputSafety, CheckOutputDirectoryAcceptsOnlyWhatMayBeReplaced) {
  const test::ScratchDir dir("check_output");
  dir.Write("user/file.txt", "x");
  dir.Write("a_file", "x");
  fs::create_directories(dir.path() / "result");
  io::WriteResultMarker(dir.path() / "result", {"robustness", "in_progress", ""});
  fs::create_symlink(dir.path() / "result", dir.path() / "link");
  EXPECT_NO_THROW(io::CheckOutputDirectory(dir.path() / "absent/deeper"));
  EXPECT_NO_THROW(io::CheckOutputDirectory(dir.path() / "result"));  // a journal in progress is still ours
  EXPECT_EQ(io::ReadResultMarker(dir.path() / "result")->state, "in_progress");
  EXPECT_THROW(io::CheckOutputDirectory(dir.path() / "user"), io::OutputError);
  EXPECT_THROW(io::CheckOutputDirectory(dir.path() / "a_file"), io::OutputError);
  EXPECT_THROW(io::CheckOutputDirectory(dir.path() / "link"), io::OutputError);
  EXPECT_THROW(io::CheckOutputDirectory(""), io::OutputError);
  EXPECT_THROW(io::CheckOutputDirectory(dir.path() / "result", {(dir.path() / "result/s.yaml").string()}),
               io::OutputError);
  // A marker that is not helitrack's does not make a folder replaceable.
  dir.Write("fake/.helitrack-result", "{\"tool\": \"other\"}");
  dir.Write("fake/data.txt", "x");
  EXPECT_THROW(io::CheckOutputDirectory(dir.path() / "fake"), io::OutputError);
}

// SIGKILL at many moments of a run on a path that holds an earlier result, with the writer slowed down
// (HELITRACK_TEST_SLOW_WRITER_MS) so that kills land during staging, syncing, the exchange and the removal of the
// old folder: every time, the path holds the old result or the new one, whole (marker, summary.json and
// timeseries.csv parse, and the rows agree with the summary); the next run leaves nothing beside the result.
pid_t Spawn(const std::vector<std::string>& args, const std::vector<std::string>& extra_env) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> env_storage(extra_env);
  for (char** e = environ; *e; ++e) env_storage.emplace_back(*e);
  std::vector<char*> envp;
  for (std::string& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// The result at `out` is whole: returns its duration_s, or a failure message.
::testing::AssertionResult WholeResult(const fs::path& out, double* duration_s) {
  const auto marker = io::ReadResultMarker(out);
  if (!marker || marker->kind != "run" || marker->state != "complete")
    return ::testing::AssertionFailure() << "no complete marker in " << out;
  const nlohmann::json summary = nlohmann::json::parse(ReadFile(out / "summary.json"), nullptr, false);
  if (summary.is_discarded()) return ::testing::AssertionFailure() << "summary.json does not parse";
  std::ifstream csv(out / "timeseries.csv");
  std::string header;
  std::getline(csv, header);
  if (header.rfind("t_s,x_m", 0) != 0) return ::testing::AssertionFailure() << "timeseries.csv has no header";
  long rows = 0;
  for (std::string line; std::getline(csv, line);) {
    if (std::count(line.begin(), line.end(), ',') != std::count(header.begin(), header.end(), ','))
      return ::testing::AssertionFailure() << "a cut row in timeseries.csv";
    ++rows;
  }
  if (rows != summary["samples"].get<long>())
    return ::testing::AssertionFailure() << rows << " rows, summary says " << summary["samples"];
  *duration_s = summary["scenario"]["duration_s"].get<double>();
  return ::testing::AssertionSuccess();
}

TEST(OutputSafety, KilledAtAnyMomentLeavesTheOldOrTheNewResultWhole) {
  const test::ScratchDir dir("kill");
  const fs::path out = dir.path() / "result";
  const auto args = [&](double duration_s) {
    return std::vector<std::string>{kCli, "run", kPaperScenario, "--quiet", "--set",
                                    "duration_s=" + std::to_string(duration_s), "--out", out.string()};
  };
  const std::vector<std::string> slow = {"HELITRACK_TEST_SLOW_WRITER_MS=150"};
  // The length of a whole slowed run, so that the kills spread over it in any build (optimized or sanitized).
  const auto start = std::chrono::steady_clock::now();
  const pid_t first = Spawn(args(1.0), slow);
  ASSERT_GT(first, 0);
  int status = 0;
  ASSERT_EQ(waitpid(first, &status, 0), first);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const double whole_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double duration = 0.0;
  ASSERT_TRUE(WholeResult(out, &duration));

  constexpr int kKills = 10;
  int old_seen = 0, new_seen = 0, killed_while_committing = 0;
  for (int k = 0; k < kKills; ++k) {
    const double new_duration = 1.5 + 0.5 * (k % 2);  // the new result differs from the old one
    const pid_t pid = Spawn(args(new_duration), slow);
    ASSERT_GT(pid, 0);
    // Delays from 30 % to 100 % of a whole run: the flight, the staging, the commit's steps.
    std::this_thread::sleep_for(std::chrono::duration<double>(whole_s * (0.3 + 0.7 * k / (kKills - 1))));
    kill(pid, SIGKILL);
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    // A staging folder with a marker in it is a run killed inside Commit (the marker is written first).
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename() != "result" && fs::exists(e.path() / ".helitrack-result")) ++killed_while_committing;
    double found = 0.0;
    ASSERT_TRUE(WholeResult(out, &found)) << "kill " << k;
    if (found == duration) {
      ++old_seen;
    } else {
      ASSERT_EQ(found, new_duration) << "kill " << k;
      ++new_seen;
      duration = found;
    }
  }
  std::printf("kills: %d left the old result, %d the new one, %d landed inside the commit\n", old_seen, new_seen,
              killed_while_committing);
  EXPECT_GT(killed_while_committing, 0) << "no kill landed while the result was being written";
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set duration_s=1 --out " + out.string())
                .exit_code, 0);
  ASSERT_TRUE(WholeResult(out, &duration));
  std::set<std::string> beside;
  for (const auto& e : fs::directory_iterator(dir.path())) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside, (std::set<std::string>{"result"}));
}

// `run` streams timeseries.csv row by row and keeps no samples: a flight 100 times longer needs no more memory
// (the 80 001 samples of 400 s would hold 80 001 x sizeof(SimulationSample) = 33 MB), and its metrics are those of
// the same flight with every sample kept (`compare` keeps them and computes the metrics over the whole vector).
long PeakMemoryKb(const std::vector<std::string>& args) {
  const pid_t pid = Spawn(args, {});
  if (pid <= 0) return -1;
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return -1;
  return usage.ru_maxrss;
}

TEST(OutputSafety, RunStreamsItsTimeseriesSoMemoryDoesNotGrowWithTheFlight) {
  const test::ScratchDir dir("streaming");
  const auto run = [&](const std::string& duration, const std::string& name) {
    return std::vector<std::string>{kCli, "run", kPaperScenario, "--quiet", "--set", "duration_s=" + duration,
                                    "--out", (dir.path() / name).string()};
  };
  const long short_kb = PeakMemoryKb(run("4", "short"));
  const long long_kb = PeakMemoryKb(run("400", "long"));
  ASSERT_GT(short_kb, 0);
  ASSERT_GT(long_kb, 0);
  const double held_samples_kb = 80001.0 * static_cast<double>(sizeof(SimulationSample)) / 1024.0;
  EXPECT_LT(static_cast<double>(long_kb - short_kb), 0.25 * held_samples_kb)
      << "peak memory " << short_kb << " kB for 4 s, " << long_kb << " kB for 400 s";
  std::ifstream csv(dir.path() / "long" / "timeseries.csv");
  long rows = -1;  // the header
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 80001);  // 400 s at 200 Hz, both ends
}

TEST(OutputSafety, StreamedRunHasTheMetricsOfARunThatKeepsItsSamples) {
  const test::ScratchDir dir("streamed_metrics");
  const std::string set = " --set duration_s=25 --set wind.gust.onset_s=12";  // the gust and the last 10 s
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet" + set + " --out " +
                             (dir.path() / "run").string()).exit_code, 0);
  ASSERT_EQ(test::RunCommand(kCli + " compare " + kPaperScenario + set + " --controllers " +
                             test::SourcePath("config/controllers/mpc_backstepping_paper.yaml") + " --out " +
                             (dir.path() / "compare").string()).exit_code, 0);
  const nlohmann::json streamed = nlohmann::json::parse(ReadFile(dir.path() / "run/summary.json"));
  const nlohmann::json kept = nlohmann::json::parse(ReadFile(dir.path() / "compare/comparison.json"));
  EXPECT_EQ(streamed["metrics"], kept["controllers"][0]["metrics"]);
  EXPECT_FALSE(streamed["metrics"]["recovery_time_s"].is_null());
  EXPECT_EQ(streamed["samples"], 5001);
}

}  // namespace
}  // namespace helitrack
