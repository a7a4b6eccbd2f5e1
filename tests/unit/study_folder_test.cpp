// A study's folder is a result folder like any other (helitrack/study/journal.hpp, docs/output-safety.md): the
// journal is created through io::StagedResultDirectory and io::CheckOutputDirectory, holds the folder's
// io::OutputLock while the study writes, and is resumed only by the study that began it (its config hash). Every
// refusal touches nothing: each file that was there before is byte-identical afterwards.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "helitrack/io/results_io.hpp"
#include "helitrack/study/journal.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using study::StudyJournal;
using test::ReadFile;

const std::string kCli = HELITRACK_CLI;

// Every entry under `root` (relative path -> contents; folders as "<dir>"): equal snapshots mean that nothing was
// added, removed or changed by a single byte.
std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> tree;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string rel = fs::relative(entry.path(), root).string();
    tree[rel] = fs::is_directory(entry.symlink_status()) ? "<dir>" : ReadFile(entry.path());
  }
  return tree;
}

nlohmann::json Identity(int seed) {
  return {{"version", study::StudyVersion()},
          {"kind", "robustness"},
          {"settings", {{"seed", seed}, {"samples", 4}}},
          {"resolved", {{"pid", {{"duration_s", 6.0}}}}}};
}

study::FlightRecord Record(std::size_t index) {
  study::FlightRecord r;
  r.index = index;
  r.metrics.rms_pos_error_m = 0.1 * static_cast<double>(index + 1);
  return r;
}

template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Not a helitrack folder, a file, a folder holding an input, a folder that merely looks like a journal, a result of
// another kind: no study is started or resumed there, and nothing in them (or beside them) changes.
TEST(StudyFolder, IsNeverAFolderHelitrackDidNotWrite) {
  const test::ScratchDir dir("study_folder_foreign");
  dir.Write("mine/notes.txt", "a user's notes\n");
  dir.Write("a_file", "a user's file\n");
  const std::string input = dir.Write("configs/scenario.yaml", "duration_s: 6\n");
  dir.Write("lookalike/study.json", Identity(3).dump());  // a journal's files, without the marker
  dir.Write("lookalike/flights.jsonl", "");
  fs::create_directories(dir.path() / "run_result");
  io::WriteResultMarker(dir.path() / "run_result", {"run", "complete", ""});
  dir.Write("run_result/study.json", Identity(3).dump());
  io::WriteResultMarker(dir.path() / "configs", {"robustness", "complete", ""});
  const auto before = Snapshot(dir.path());

  const auto create = [&](const char* folder) {
    return ErrorOf([&] { StudyJournal::Create(dir.path() / folder, "robustness", Identity(3), {input}); });
  };
  const auto resume = [&](const char* folder) {
    return ErrorOf([&] { StudyJournal::Resume(dir.path() / folder, "robustness", Identity(3), {input}); });
  };
  EXPECT_NE(create("mine").find("is a folder helitrack did not write"), std::string::npos) << create("mine");
  EXPECT_NE(create("lookalike").find("is a folder helitrack did not write"), std::string::npos);
  EXPECT_NE(create("a_file").find("is an existing file"), std::string::npos) << create("a_file");
  EXPECT_NE(create("configs").find("contains the input file"), std::string::npos) << create("configs");
  EXPECT_NE(resume("mine").find("not a study folder"), std::string::npos) << resume("mine");
  EXPECT_NE(resume("lookalike").find("not a study folder"), std::string::npos) << resume("lookalike");
  EXPECT_NE(resume("a_file").find("not a study folder"), std::string::npos) << resume("a_file");
  EXPECT_NE(resume("run_result").find("not a robustness study folder"), std::string::npos) << resume("run_result");
  EXPECT_NE(resume("absent").find("not a study folder"), std::string::npos) << resume("absent");
  EXPECT_THROW(StudyJournal::Create(dir.path() / "mine", "robustness", Identity(3)), io::OutputError);
  EXPECT_EQ(Snapshot(dir.path()), before);
}

// While one study writes its folder, neither a second study nor a resumption nor a `run` may write it: each is
// refused at once, and the first study's files are untouched and it finishes as if alone.
TEST(StudyFolder, OneStudyAtATimeWritesAFolder) {
  const test::ScratchDir dir("study_folder_lock");
  const fs::path out = dir.path() / "study";
  {
    StudyJournal first = StudyJournal::Create(out, "robustness", Identity(3));
    first.Append(Record(0));
    const auto before = Snapshot(dir.path());
    for (const auto& second : {
             std::function<void()>([&] { StudyJournal::Create(out, "robustness", Identity(3)); }),
             std::function<void()>([&] { StudyJournal::Create(out, "robustness", Identity(4)); }),
             std::function<void()>([&] { StudyJournal::Resume(out, "robustness", Identity(3)); }),
             std::function<void()>([&] { io::WriteDirectoryAtomically(out, [](const fs::path&) {}); }),
         }) {
      const std::string error = ErrorOf(second);
      EXPECT_NE(error.find("another helitrack run is writing '" + out.string() + "'"), std::string::npos) << error;
    }
    EXPECT_EQ(Snapshot(dir.path()), before);
    first.Append(Record(1));
    first.Complete();
  }
  EXPECT_EQ(ReadFile(out / "flights.jsonl"), study::FlightRecordToJson(Record(0)).dump() + "\n" +
                                                 study::FlightRecordToJson(Record(1)).dump() + "\n");
  EXPECT_EQ(io::ReadResultMarker(out)->state, "complete");
  // Released with the journal: the lock file is gone, and the next study may replace the folder.
  EXPECT_FALSE(fs::exists(dir.path() / ".study.helitrack-lock"));
  EXPECT_NO_THROW(StudyJournal::Resume(out, "robustness", Identity(3)));
  EXPECT_NO_THROW(StudyJournal::Create(out, "robustness", Identity(4)));
  EXPECT_EQ(ReadFile(out / "flights.jsonl"), "");
}

// study.json records the config hash of the study that began the folder; only that study resumes it, and a
// study.json changed by hand since is refused too. One line each, and the folder is left as it was.
TEST(StudyFolder, IsResumedOnlyByTheStudyThatBeganIt) {
  const test::ScratchDir dir("study_folder_hash");
  const fs::path out = dir.path() / "study";
  StudyJournal::Create(out, "robustness", Identity(3)).Append(Record(0));  // then "killed": never completed
  const nlohmann::json recorded = nlohmann::json::parse(ReadFile(out / "study.json"));
  EXPECT_EQ(recorded["config_hash"], study::ConfigHash(Identity(3)));
  EXPECT_NE(study::ConfigHash(Identity(3)), study::ConfigHash(Identity(4)));
  const auto before = Snapshot(dir.path());

  const std::string other = ErrorOf([&] { StudyJournal::Resume(out, "robustness", Identity(4)); });
  EXPECT_NE(other.find("--resume " + out.string() + ": the study there has other settings (settings.seed: was 3, "
                       "now 4)"),
            std::string::npos)
      << other;
  EXPECT_EQ(other.find('\n'), std::string::npos) << other;
  EXPECT_EQ(Snapshot(dir.path()), before);

  // Edited to say seed 4, with the hash of seed 3 left in it: not the study that began the folder.
  nlohmann::json edited = recorded;
  edited["settings"]["seed"] = 4;
  std::ofstream(out / "study.json") << edited.dump(2) << "\n";
  const auto edited_before = Snapshot(dir.path());
  const std::string changed = ErrorOf([&] { StudyJournal::Resume(out, "robustness", Identity(4)); });
  EXPECT_NE(changed.find("study.json was changed after the study began"), std::string::npos) << changed;
  EXPECT_EQ(changed.find('\n'), std::string::npos) << changed;
  EXPECT_EQ(Snapshot(dir.path()), edited_before);

  std::ofstream(out / "study.json") << recorded.dump(2) << "\n";
  const StudyJournal same = StudyJournal::Resume(out, "robustness", Identity(3));
  ASSERT_EQ(same.Recorded().size(), 1u);
  EXPECT_EQ(same.Recorded()[0].index, 0u);
}

// A path CSV is an input like the YAML files, but the resolved scenario holds its name, not its samples: study.json
// holds the hash of every input file's bytes, so a study is not resumed on a path that changed since it began; and
// no result may be written over the CSV's folder.
TEST(StudyFolder, IsNotResumedAfterAnInputFileChanged) {
  const test::ScratchDir dir("study_folder_csv");
  const std::string csv = "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,0.5,0,-2\n2,1,0,-2\n3,1.5,0,-2\n4,2,0,-2\n";
  dir.Write("paths/leg.csv", csv);
  const std::string scenario = dir.Write(
      "s.yaml", "duration_s: 2.0\n"
                "vehicle: {file: " + test::SourcePath("config/vehicles/xcell60.yaml") + "}\n"
                "initial_state: {position_ned_m: [0, 0, -2]}\n"
                "wind: {gust: {enabled: false}}\n"
                "trajectory: {type: file, path: paths/leg.csv}\n"
                "controller: {file: " + test::SourcePath("config/controllers/cascaded_pid.yaml") + "}\n");
  const fs::path out = dir.path() / "study";
  const std::string study = kCli + " robustness " + scenario + " --scale vehicle.mass_kg=0.9:1.1 --samples 2 --quiet";
  ASSERT_EQ(test::RunCommand(study + " --out " + out.string()).exit_code, 0);
  EXPECT_EQ(test::RunCommand(study + " --resume " + out.string()).exit_code, 0);  // the same files: resumed

  dir.Write("paths/leg.csv", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,0.5,0,-2\n2,1,0.1,-2\n3,1.5,0,-2\n4,2,0,-2\n");
  const auto before = Snapshot(dir.path());
  const test::CommandResult changed = test::RunCommand(study + " --resume " + out.string());
  EXPECT_EQ(changed.exit_code, 2) << changed.output;
  EXPECT_NE(changed.output.find("the study there has other settings (input file '" +
                                (dir.path() / "paths/leg.csv").string() + "' changed since the study began)"),
            std::string::npos)
      << changed.output;
  EXPECT_EQ(std::count(changed.output.begin(), changed.output.end(), '\n'), 1) << changed.output;
  EXPECT_EQ(Snapshot(dir.path()), before);

  for (const std::string& command : {kCli + " run " + scenario + " --quiet --out " + (dir.path() / "paths").string(),
                                     study + " --out " + (dir.path() / "paths").string()}) {
    io::WriteResultMarker(dir.path() / "paths", {});  // even a helitrack result may not swallow an input
    const auto with_marker = Snapshot(dir.path());
    const test::CommandResult r = test::RunCommand(command);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("contains the input file"), std::string::npos) << r.output;
    EXPECT_EQ(Snapshot(dir.path()), with_marker);
  }
}

// An empty folder holds nothing to lose: a study starts there (docs/output-safety.md).
TEST(StudyFolder, StartsInAnEmptyFolder) {
  const test::ScratchDir dir("study_folder_empty");
  fs::create_directories(dir.path() / "empty");
  StudyJournal::Create(dir.path() / "empty", "robustness", Identity(3)).Complete();
  EXPECT_EQ(io::ReadResultMarker(dir.path() / "empty")->kind, "robustness");
  dir.Write("hidden_only/.keep", "");  // not empty: a hidden file is a user's file too
  EXPECT_THROW(StudyJournal::Create(dir.path() / "hidden_only", "robustness", Identity(3)), io::OutputError);
  EXPECT_TRUE(fs::exists(dir.path() / "hidden_only/.keep"));
}

// Two `helitrack robustness` processes on one --out: while the first (100 flights) flies, a second study and a
// --resume (of one sample each: were they let in, they would be done long before the first) are refused with exit 2
// and one line; the first finishes with the files of a study run alone.
TEST(StudyFolder, TwoStudiesOnOneOutTheSecondIsRefusedTheFirstIsWhole) {
  const test::ScratchDir dir("study_folder_concurrent");
  const fs::path out = dir.path() / "shared", alone = dir.path() / "alone";
  const std::string study = kCli + " robustness " + test::SourcePath("config/paper_helix.yaml") +
                            " --scale vehicle.mass_kg=0.9:1.1 --set duration_s=6 --set wind.gust.onset_s=2"
                            " --controllers " + test::SourcePath("config/controllers/mpc_backstepping_tuned.yaml") +
                            " " + test::SourcePath("config/controllers/cascaded_pid.yaml") + " --jobs 1 --quiet";
  const std::string first_study = study + " --samples 50 --seed 5";
  const pid_t first = fork();
  ASSERT_GE(first, 0);
  if (first == 0) {
    const std::string command = "exec " + first_study + " --out " + out.string() + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (ReadFile(out / "flights.jsonl").empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const test::CommandResult second = test::RunCommand(study + " --samples 1 --seed 6 --out " + out.string());
  const test::CommandResult resumed = test::RunCommand(study + " --samples 1 --seed 5 --resume " + out.string());
  int status = 0;
  const bool first_still_flying = waitpid(first, &status, WNOHANG) == 0;
  if (first_still_flying) waitpid(first, &status, 0);
  if (!first_still_flying) GTEST_SKIP() << "the first study finished before the second one tried";
  for (const test::CommandResult* r : {&second, &resumed}) {
    EXPECT_EQ(r->exit_code, 2) << r->output;
    EXPECT_NE(r->output.find("another helitrack run is writing '" + out.string() + "'"), std::string::npos)
        << r->output;
    EXPECT_EQ(std::count(r->output.begin(), r->output.end(), '\n'), 1) << r->output;
  }
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  ASSERT_EQ(test::RunCommand(first_study + " --out " + alone.string()).exit_code, 0);
  for (const char* file : {"robustness.csv", "robustness.json", "study.json"}) {
    EXPECT_EQ(ReadFile(out / file), ReadFile(alone / file)) << file;
  }
  const std::string journal = ReadFile(out / "flights.jsonl");
  EXPECT_EQ(std::count(journal.begin(), journal.end(), '\n'), 100);  // one whole line per flight, none twice
  for (const auto& e : fs::directory_iterator(dir.path())) {  // nothing left beside: no staging, no lock
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "shared" || name == "alone") << name;
  }
}

}  // namespace
}  // namespace helitrack

namespace helitrack {
namespace {

// A full disk while the flights' time series are written in place (robustness --timeseries): a file size limit makes
// every write beyond 32 kB fail (EFBIG; SIGXFSZ ignored), as a full disk fails one. Each timeseries.csv is written
// under a temporary name and renamed when whole, so the study folder shows none of them cut, and no temporary file.
TEST(StudyFolder, TimeseriesOnAFullDiskLeaveNoPartialFile) {
  const test::ScratchDir dir("timeseries_full_disk");
  const fs::path out = dir.path() / "study";
  const std::string command = "trap '' XFSZ; ulimit -f 64; " + test::kCli + " robustness " + test::kPaperScenario +
                              " --scale vehicle.mass_kg=0.9:1.1 --samples 2 --jobs 1 --set duration_s=2 --timeseries "
                              "--quiet --out " +
                              out.string();
  const test::CommandResult r = test::RunCommand(command);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("cannot write"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::is_directory(out)) << r.output;
  int timeseries = 0;
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find("helitrack-tmp"), std::string::npos) << entry.path();
    if (name == "timeseries.csv") ++timeseries;
  }
  EXPECT_EQ(timeseries, 0);  // each is larger than the limit: none can be whole
  // The same study with room: the files are there, larger than the limit (so the limit cut them above).
  const fs::path roomy = dir.path() / "roomy";
  const test::CommandResult whole = test::RunCommand(
      test::kCli + " robustness " + test::kPaperScenario +
      " --scale vehicle.mass_kg=0.9:1.1 --samples 2 --jobs 1 --set duration_s=2 --timeseries --quiet --out " +
      roomy.string());
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  int larger = 0;
  for (const auto& entry : fs::recursive_directory_iterator(roomy))
    if (entry.path().filename() == "timeseries.csv" && fs::file_size(entry.path()) > 64u * 1024u) ++larger;
  EXPECT_EQ(larger, 2);
}

}  // namespace
}  // namespace helitrack
