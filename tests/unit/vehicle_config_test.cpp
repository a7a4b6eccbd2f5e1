// Vehicle files and the `helitrack trim` command: good input gives the trim, bad input one line naming the field.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "helitrack/io/vehicle_io.hpp"
#include "helitrack/model/trim.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

using test::kCli;

TEST(VehicleFile, ShippedFileEqualsThePaperDefaults) {
  const HelicopterParameters loaded = io::LoadVehicleFile(test::SourcePath("config/vehicles/xcell60.yaml"));
  const HelicopterParameters paper;
  EXPECT_EQ(loaded.mass_kg, paper.mass_kg);
  EXPECT_EQ(loaded.inertia_diag_kgm2, paper.inertia_diag_kgm2);
  EXPECT_EQ(loaded.main_rotor_hub_m, paper.main_rotor_hub_m);
  EXPECT_EQ(loaded.tail_rotor_hub_m, paper.tail_rotor_hub_m);
  EXPECT_EQ(loaded.hub_stiffness_nm_per_rad, paper.hub_stiffness_nm_per_rad);
  EXPECT_EQ(loaded.rotor_torque_coeff_m_per_sqrt_n, paper.rotor_torque_coeff_m_per_sqrt_n);
  EXPECT_EQ(loaded.rotor_torque_offset_nm, paper.rotor_torque_offset_nm);
  EXPECT_EQ(loaded.thrust_main_max_n, paper.thrust_main_max_n);
}

struct BadVehicleCase {
  const char* name;
  const char* yaml;
  const char* expected_message;
};

const BadVehicleCase kBadVehicles[] = {
    {"negative_mass", "mass_kg: -1.0\n", "mass_kg must be positive, got -1"},
    {"zero_mass", "mass_kg: 0\n", "mass_kg must be positive"},
    {"zero_inertia", "inertia_diag_kgm2: [0.18, 0.0, 0.28]\n", "inertia_diag_kgm2[1] must be positive"},
    {"non_physical_inertia", "inertia_diag_kgm2: [0.1, 0.1, 0.5]\n", "inertia_diag_kgm2 must be a physical inertia"},
    {"nan_mass", "mass_kg: .nan\n", "mass_kg must be a finite number"},
    {"infinite_stiffness", "hub_stiffness_nm_per_rad: .inf\n", "hub_stiffness_nm_per_rad must be a finite number"},
    {"unknown_key", "mass_kgg: 8.2\n", "unknown setting 'mass_kgg'"},
    {"unknown_nested_key", "limits:\n  tilt_max: 0.2\n", "unknown setting 'limits.tilt_max'"},
    {"wrong_type", "mass_kg: heavy\n", "mass_kg must be a number, got 'heavy'"},
    {"wrong_length", "inertia_diag_kgm2: [0.18, 0.34]\n", "inertia_diag_kgm2 must be a list of 3 numbers"},
    {"thrust_below_weight", "limits:\n  thrust_main_max_n: 50\n", "limits.thrust_main_max_n must be greater than the weight"},
    {"negative_torque_coeff", "rotor_torque_coeff_m_per_sqrt_n: -0.1\n", "rotor_torque_coeff_m_per_sqrt_n must be non-negative"},
};

class BadVehicle : public ::testing::TestWithParam<BadVehicleCase> {};

TEST_P(BadVehicle, LibraryRejectsWithMessageNamingTheField) {
  const test::ScratchDir dir(GetParam().name);
  const std::string file = dir.Write("vehicle.yaml", GetParam().yaml);
  try {
    io::LoadVehicleFile(file);
    FAIL() << "accepted " << GetParam().yaml;
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().expected_message), std::string::npos) << e.what();
  }
}

TEST_P(BadVehicle, CliExitsNonZeroWithOneLine) {
  const test::ScratchDir dir(std::string("cli_") + GetParam().name);
  const std::string file = dir.Write("vehicle.yaml", GetParam().yaml);
  const test::CommandResult r = test::RunCommand(kCli + " trim --vehicle " + file);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(GetParam().expected_message), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

INSTANTIATE_TEST_SUITE_P(Cases, BadVehicle, ::testing::ValuesIn(kBadVehicles),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(TrimCli, MissingVehicleFileIsNamed) {
  const test::CommandResult r = test::RunCommand(kCli + " trim --vehicle /nonexistent/vehicle.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent/vehicle.yaml"), std::string::npos) << r.output;
}

TEST(TrimCli, UnknownFidelityIsRejected) {
  const test::CommandResult r = test::RunCommand(kCli + " trim --fidelity exact");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("exact"), std::string::npos) << r.output;
}

TEST(TrimCli, JsonHasExactlyTheSixTrimKeysForBothFidelities) {
  for (const std::string fidelity : {"paper", "full"}) {
    const test::CommandResult r = test::RunCommand(kCli + " trim --json --fidelity " + fidelity);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(r.output);
    std::set<std::string> keys;
    for (const auto& [k, v] : j.items()) keys.insert(k);
    EXPECT_EQ(keys, (std::set<std::string>{"T_M", "T_T", "a", "b", "phi", "theta"}));
    const HoverTrim trim = SolveHoverTrim(HelicopterParameters{}, fidelity == "full" ? ForceModel::kFull : ForceModel::kPaper);
    EXPECT_DOUBLE_EQ(j["T_M"].get<double>(), trim.inputs.thrust_main_n);
    EXPECT_DOUBLE_EQ(j["phi"].get<double>(), trim.roll_rad);
  }
}

TEST(TrimCli, VehicleFileChangesTheTrim) {
  const test::ScratchDir dir("heavier");
  const std::string file = dir.Write("vehicle.yaml", "mass_kg: 10.0\n");
  const test::CommandResult r = test::RunCommand(kCli + " trim --json --vehicle " + file);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(nlohmann::json::parse(r.output)["T_M"].get<double>(), 10.0 * 9.81, 1e-9);
}

}  // namespace
}  // namespace helitrack
