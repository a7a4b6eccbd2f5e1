// The gust by direction (docs/conventions.md, "Gust direction"): the velocity of a speed, azimuth and elevation
// against the compass points and a round trip, the scenario's two forms (exactly one; an override of one form
// replaces the other), the four suite scenarios of the gust_3x strength, and bad input named by its key.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kTight = 1e-12;

Vec3 VelocityOf(double speed, double azimuth, double elevation) {
  return GustVelocityOf(GustDirection{speed, azimuth, elevation});
}

// The oracle: azimuth toward which the air moves, from north (x) toward east (y); elevation up, so z (down) < 0.
TEST(GustDirection, CompassPointsAndElevationGiveTheNedVelocity) {
  const double s = 2.5;
  EXPECT_LT((VelocityOf(s, 0.0, 0.0) - Vec3(s, 0.0, 0.0)).norm(), kTight);           // toward north
  EXPECT_LT((VelocityOf(s, 0.5 * kPi, 0.0) - Vec3(0.0, s, 0.0)).norm(), kTight);     // toward east
  EXPECT_LT((VelocityOf(s, kPi, 0.0) - Vec3(-s, 0.0, 0.0)).norm(), kTight);          // toward south
  EXPECT_LT((VelocityOf(s, -0.5 * kPi, 0.0) - Vec3(0.0, -s, 0.0)).norm(), kTight);   // toward west
  EXPECT_LT((VelocityOf(s, 1.0, 0.5 * kPi) - Vec3(0.0, 0.0, -s)).norm(), kTight);    // straight up
  EXPECT_LT((VelocityOf(s, 1.0, -0.5 * kPi) - Vec3(0.0, 0.0, s)).norm(), kTight);    // straight down
  // The paper's gust (1, 1, 0.5) m/s: 1.5 m/s toward north-east, asin(1/3) below the horizontal.
  const GustDirection paper = GustDirectionOf(Vec3(1.0, 1.0, 0.5));
  EXPECT_NEAR(paper.speed_mps, 1.5, kTight);
  EXPECT_NEAR(paper.azimuth_rad, 0.25 * kPi, kTight);
  EXPECT_NEAR(paper.elevation_rad, -std::asin(1.0 / 3.0), kTight);
  // Still air and a vertical gust: azimuth 0 by definition.
  EXPECT_EQ(GustDirectionOf(Vec3::Zero()).speed_mps, 0.0);
  EXPECT_EQ(GustDirectionOf(Vec3(0.0, 0.0, -2.0)).azimuth_rad, 0.0);
  EXPECT_NEAR(GustDirectionOf(Vec3(0.0, 0.0, -2.0)).elevation_rad, 0.5 * kPi, kTight);
}

// A round trip through both functions, and the speed is the norm, for random directions.
TEST(GustDirection, DirectionOfTheVelocityIsTheDirection) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> speed(0.1, 10.0), azimuth(-kPi + 1e-9, kPi), elevation(-1.5, 1.5);
  for (int i = 0; i < 200; ++i) {
    const GustDirection d{speed(rng), azimuth(rng), elevation(rng)};
    const Vec3 v = GustVelocityOf(d);
    EXPECT_NEAR(v.norm(), d.speed_mps, 1e-12 * d.speed_mps);
    const GustDirection back = GustDirectionOf(v);
    EXPECT_NEAR(back.speed_mps, d.speed_mps, 1e-12 * d.speed_mps);
    EXPECT_NEAR(back.azimuth_rad, d.azimuth_rad, 1e-9);
    EXPECT_NEAR(back.elevation_rad, d.elevation_rad, 1e-9);
  }
}

std::string HoverScenario(const std::string& gust) {
  return "name: gust_form\nduration_s: 2.0\nvehicle: {file: " + test::SourcePath("config/vehicles/xcell60.yaml") +
         "}\ninitial_state: {position_ned_m: [0, 0, -2]}\ntrajectory: {type: hover, point_ned_m: [0, 0, -2]}\n"
         "wind: {gust: {" + gust + "}}\ncontroller: {file: " + test::kPidController + "}\n";
}

std::string LoadError(const std::string& file, const std::vector<std::string>& overrides = {}) {
  try {
    (void)io::LoadScenario(file, {overrides, ""});
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(GustScenario, ByDirectionFliesTheVelocityOfTheDirection) {
  const test::ScratchDir dir("gust_form");
  const std::string file =
      dir.Write("a.yaml", HoverScenario("speed_mps: 3.0, azimuth_rad: 1.5707963267948966, elevation_rad: 0.5"));
  const io::Scenario sc = io::LoadScenario(file);
  EXPECT_LT((sc.simulation.gust.velocity_ned_mps - Vec3(0.0, 3.0 * std::cos(0.5), -3.0 * std::sin(0.5))).norm(),
            kTight);
  EXPECT_EQ(sc.resolved["wind"]["gust"]["speed_mps"].get<double>(), 3.0);
  EXPECT_FALSE(sc.resolved["wind"]["gust"].contains("velocity_ned_mps"));
  // elevation_rad is optional: 0, a horizontal gust.
  const io::Scenario flat = io::LoadScenario(dir.Write("b.yaml", HoverScenario("speed_mps: 2.0, azimuth_rad: 0")));
  EXPECT_LT((flat.simulation.gust.velocity_ned_mps - Vec3(2.0, 0.0, 0.0)).norm(), kTight);
}

TEST(GustScenario, BothFormsOrAnIncompleteDirectionIsRefusedNamingTheKeys) {
  const test::ScratchDir dir("gust_bad");
  struct Case {
    std::string gust, expected_a, expected_b;
  };
  const Case cases[] = {
      {"velocity_ned_mps: [1, 1, 0], azimuth_rad: 1.0, speed_mps: 1.0", "wind.gust.velocity_ned_mps",
       "wind.gust.azimuth_rad"},
      {"azimuth_rad: 1.0", "wind.gust.speed_mps is missing", "wind.gust.azimuth_rad"},
      {"speed_mps: 2.0, elevation_rad: 0.1", "wind.gust.azimuth_rad is missing", "wind.gust.speed_mps"},
      {"speed_mps: -1.0, azimuth_rad: 0", "wind.gust.speed_mps must be non-negative", "got -1"},
      {"speed_mps: 1.0, azimuth_rad: 0, elevation_rad: 1.6", "wind.gust.elevation_rad must be within [-pi/2, pi/2]",
       "got 1.6"},
  };
  for (const Case& c : cases) {
    const std::string file = dir.Write("bad.yaml", HoverScenario(c.gust));
    const std::string message = LoadError(file);
    EXPECT_NE(message.find(c.expected_a), std::string::npos) << c.gust << ": " << message;
    EXPECT_NE(message.find(c.expected_b), std::string::npos) << c.gust << ": " << message;
    EXPECT_NE(message.find(file), std::string::npos) << c.gust << ": the file and line: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  // Through the CLI: exit 2, one line naming both keys.
  const std::string file = dir.Write("both.yaml", HoverScenario("velocity_ned_mps: [1, 1, 0], speed_mps: 1.0, "
                                                                "azimuth_rad: 0"));
  const test::CommandResult r = test::RunCommand(test::kCli + " run " + file + " --out " +
                                                 (dir.path() / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("wind.gust.velocity_ned_mps and wind.gust.speed_mps and wind.gust.azimuth_rad"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out"));
}

// An override of one form replaces the other: the paper's (1, 1, 0.5) m/s turned toward east keeps its 1.5 m/s and
// its elevation, so it becomes (0, sqrt 2, 0.5); a vector over a direction drops the direction.
TEST(GustScenario, AnOverrideOfOneFormReplacesTheOther) {
  const io::Scenario east = io::LoadScenario(test::kPaperScenario, {{"wind.gust.azimuth_rad=1.5707963267948966"}, ""});
  EXPECT_LT((east.simulation.gust.velocity_ned_mps - Vec3(0.0, std::sqrt(2.0), 0.5)).norm(), 1e-12);
  const io::Scenario faster = io::LoadScenario(test::kPaperScenario, {{"wind.gust.speed_mps=3"}, ""});
  EXPECT_LT((faster.simulation.gust.velocity_ned_mps - Vec3(2.0, 2.0, 1.0)).norm(), 1e-12);
  const io::Scenario back = io::LoadScenario(
      test::kPaperScenario, {{"wind.gust.azimuth_rad=0", "wind.gust.velocity_ned_mps=[0, 0, 1]"}, ""});
  EXPECT_LT((back.simulation.gust.velocity_ned_mps - Vec3(0.0, 0.0, 1.0)).norm(), kTight);
  EXPECT_FALSE(back.resolved["wind"]["gust"].contains("azimuth_rad"));
}

// config/suite/gust_3x_from_*.yaml: gust_3x's 4.5 m/s with its 1.5 m/s down, the horizontal 3 sqrt 2 m/s blowing
// from the named side (toward the opposite one).
TEST(GustScenario, TheSuiteGustsFromFourSidesHaveTheStrengthOfGust3x) {
  const Vec3 gust_3x = io::LoadScenario(test::SourcePath("config/suite/gust_3x.yaml")).simulation.gust.velocity_ned_mps;
  const double horizontal = 3.0 * std::sqrt(2.0);
  const std::pair<const char*, Vec3> sides[] = {{"north", Vec3(-horizontal, 0.0, 1.5)},
                                                {"east", Vec3(0.0, -horizontal, 1.5)},
                                                {"south", Vec3(horizontal, 0.0, 1.5)},
                                                {"west", Vec3(0.0, horizontal, 1.5)}};
  for (const auto& [side, expected] : sides) {
    const io::Scenario sc =
        io::LoadScenario(test::SourcePath(std::string("config/suite/gust_3x_from_") + side + ".yaml"));
    const Vec3 v = sc.simulation.gust.velocity_ned_mps;
    EXPECT_LT((v - expected).norm(), 1e-12) << side << ": " << v.transpose();
    EXPECT_NEAR(v.norm(), gust_3x.norm(), 1e-12) << side;
    EXPECT_EQ(sc.simulation.gust.onset_s, 15.0);
  }
}

}  // namespace
}  // namespace helitrack
