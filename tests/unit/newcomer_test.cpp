// What a new user tripped on, as tests: scenario and controller files named by a bare file name from the folder
// they are in; an unknown key that is one typo away from a known one is answered with that key; the cascaded PID
// logs its yaw command unwrapped, as the plant and the MPC log theirs.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "helitrack/control/cascaded_pid.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

using test::kCli;

// From inside config/, `paper_helix.yaml` and `controllers/cascaded_pid.yaml` are files like any other.
TEST(Newcomer, CompareTakesBareFileNamesFromTheScenariosFolder) {
  const test::ScratchDir out("bare_compare");
  const test::CommandResult r =
      test::RunCommand("cd " + test::SourcePath("config") + " && " + kCli +
                       " compare paper_helix.yaml --controllers controllers/cascaded_pid.yaml "
                       "controllers/mpc_backstepping_paper.yaml --set duration_s=0.5 --jobs 1 --out " +
                       (out.path() / "o").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("filesystem error"), std::string::npos) << r.output;
}

TEST(Newcomer, TuneTakesABareScenarioFileName) {
  const test::ScratchDir out("bare_tune");
  const test::CommandResult r = test::RunCommand(
      "cd " + test::SourcePath("config") + " && " + kCli +
      " tune --controller controllers/cascaded_pid.yaml --search 'position_p[0]=0.5:1.5' --scenarios paper_helix.yaml"
      " --set duration_s=16 --budget 2 --jobs 1 --out " + (out.path() / "o").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("filesystem error"), std::string::npos) << r.output;
}

TEST(Newcomer, TheLibraryLoadsABareScenarioNameWithAControllerFile) {
  const test::ScratchDir dir("bare_library");
  dir.Write("vehicles/xcell60.yaml", test::ReadFile(test::SourcePath("config/vehicles/xcell60.yaml")));
  dir.Write("controllers/pid.yaml", test::ReadFile(test::kPidController));
  dir.Write("s.yaml", "duration_s: 1.0\nvehicle: {file: vehicles/xcell60.yaml}\ntrajectory: {type: hover}\n"
                      "controller: {file: controllers/pid.yaml}\n");
  const test::CommandResult r = test::RunCommand("cd " + dir.path().string() + " && " + kCli +
                                                 " run s.yaml --set controller.file=controllers/pid.yaml --out o");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(Newcomer, ClosestKeyNamesTheKeyOneTypoAway) {
  const std::vector<std::string> keys = {"radius_m", "angular_rate_radps", "climb_rate_mps", "center_ned_m"};
  EXPECT_EQ(io::ClosestKey("climb_rate_mp", keys).value_or(""), "climb_rate_mps");  // a letter dropped
  EXPECT_EQ(io::ClosestKey("radius_mm", keys).value_or(""), "radius_m");            // one added
  EXPECT_EQ(io::ClosestKey("cetner_ned_m", keys).value_or(""), "center_ned_m");     // two swapped
  EXPECT_FALSE(io::ClosestKey("speed", keys).has_value());                          // nothing close
  EXPECT_FALSE(io::ClosestKey("ab", {"ac", "ad"}).has_value());                     // two equally close
}

TEST(Newcomer, AnUnknownKeyCloseToAKnownOneGetsADidYouMean) {
  try {
    io::LoadScenarioFromText(test::ReadFile(test::kPaperScenario) + "\n", test::SourcePath("config"), "typo",
                             {{"trajectory.climb_rate_mp=1"}, ""});
    FAIL() << "accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown setting 'trajectory.climb_rate_mp' (did you mean "
                                         "'trajectory.climb_rate_mps'?)"),
              std::string::npos)
        << e.what();
  }
}

// A reference yaw of 4 rad (past pi): the PID's logged psi_d is 4 rad too, not 4 - 2 pi.
TEST(Newcomer, ThePidLogsItsYawCommandUnwrapped) {
  const HelicopterParameters vehicle = io::LoadVehicleFile(test::SourcePath("config/vehicles/xcell60.yaml"));
  CascadedPid pid(vehicle, CascadedPidSettings{});
  for (const double yaw : {4.0, -4.0, 10.0, 0.5}) {
    pid.Reset();
    Measurement m;
    m.euler_rad = Vec3(0.0, 0.0, yaw);
    ReferenceSample ref;
    ref.yaw_rad = yaw;
    ControllerOutput out;
    pid.Step(m, ref, &out);
    EXPECT_NEAR(out.euler_desired_rad.z(), yaw, 1e-9);
  }
}

}  // namespace
}  // namespace helitrack
