// The generic tests every registered kind passes (docs/extending.md): each row of ControllerKinds(),
// TrajectoryKinds(), EstimatorKinds() and SensorProfiles() is built from its defaults and checked by the same
// properties, so a kind added as one row is tested without a line of its own here. Controllers: they hold a hover
// from trim in closed loop, Reset() returns them to their first-step state, and their settings carry no other kind's
// keys. Trajectories: finite samples whose derivatives agree with central differences of the lower ones.
// Estimators: in closed loop on RTK sensors they hold a hover and end usable, and carry no other kind's keys.
// Sensor profiles: a scenario naming one flies its numbers with its default estimator. All: an unknown type names
// the key and every row.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <variant>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/kind_table.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "helitrack/model/trim.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/sensor_profiles.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

// Hover held from trim for 3 s: the position error stays within this of the point (the paper's controller settles
// its 1.5 m initial error in ~10 s; from trim there is nothing to settle, only the sample-and-hold) [m].
constexpr double kHoverHoldToleranceM = 0.05;
constexpr double kHoverDurationS = 3.0;
// Relative tolerance of a central difference at step ~eps^(1/3): truncation and rounding both ~eps^(2/3) ~ 4e-11.
constexpr double kDerivativeTolerance = 1e-6;

HelicopterParameters Vehicle() { return io::LoadVehicleFile(test::SourcePath("config/vehicles/xcell60.yaml")); }

// The kind's settings as a section with only `type` reads them: the defaults every row must accept.
template <class Table, class Context>
auto ReadDefaults(const Table& table, const std::string& type, const Context& context, nlohmann::json* resolved) {
  YAML::Node section(YAML::NodeType::Map);
  section["type"] = type;
  io::ConfigReader reader(section, table.section(), resolved);
  return table.Read(reader, context);
}

// A hover at kHoverPoint from rest at the paper plant's trim, no gust.
const Vec3 kHoverPoint(0.0, 0.0, -1.0);
SimulationSettings HoverFromTrim(const HelicopterParameters& vehicle, double duration_s) {
  SimulationSettings sim;
  sim.duration_s = duration_s;
  sim.gust.enabled = false;
  const HoverTrim trim = SolveHoverTrim(vehicle, sim.plant.force_model);
  sim.initial_state.position_ned_m = kHoverPoint;
  sim.initial_state.euler_rad = Vec3(trim.roll_rad, trim.pitch_rad, 0.0);
  return sim;
}

class ControllerKind : public ::testing::TestWithParam<std::string> {};

TEST_P(ControllerKind, BuildsFromDefaultsAndHoldsAHoverFromTrim) {
  const HelicopterParameters vehicle = Vehicle();
  nlohmann::json resolved;
  io::ControllerConfig config;
  config.settings = ReadDefaults(io::ControllerKinds(), GetParam(), vehicle, &resolved);
  EXPECT_EQ(config.TypeName(), GetParam());
  EXPECT_EQ(resolved["type"], GetParam());  // the resolved settings say which kind flew
  const auto controller = io::MakeController(vehicle, config);
  ASSERT_NE(controller, nullptr);
  EXPECT_DOUBLE_EQ(controller->SamplePeriod(), config.SamplePeriod());
  ASSERT_GT(config.SamplePeriod(), 0.0);

  const Vec3 point = kHoverPoint;
  const SimulationSettings sim = HoverFromTrim(vehicle, kHoverDurationS);
  ASSERT_FALSE(ValidateSimulationSettings(sim, config.SamplePeriod()).has_value());
  const HoverTrajectory hover(point, 0.0);
  const SimulationResult result = Simulate(vehicle, sim, hover, *controller);
  ASSERT_FALSE(result.failed) << result.failure_reason;
  ASSERT_FALSE(result.samples.empty());
  double max_error_m = 0.0;
  for (const SimulationSample& s : result.samples) {
    ASSERT_TRUE(s.state.AllFinite()) << s.time_s;
    ASSERT_TRUE(std::isfinite(s.output.inputs.thrust_main_n) && std::isfinite(s.output.inputs.thrust_tail_n) &&
                std::isfinite(s.output.inputs.tilt_lon_rad) && std::isfinite(s.output.inputs.tilt_lat_rad))
        << s.time_s;
    EXPECT_LE(std::abs(s.output.inputs.tilt_lon_rad), vehicle.tilt_max_rad + 1e-12);
    EXPECT_LE(std::abs(s.output.inputs.tilt_lat_rad), vehicle.tilt_max_rad + 1e-12);
    EXPECT_LE(s.output.inputs.thrust_main_n, vehicle.thrust_main_max_n + 1e-9);
    max_error_m = std::max(max_error_m, (s.state.position_ned_m - point).norm());
  }
  EXPECT_LT(max_error_m, kHoverHoldToleranceM);
}

// Reset() clears every internal state: after it, the same measurements give bit-identical outputs.
TEST_P(ControllerKind, ResetReturnsToTheFirstStepState) {
  const HelicopterParameters vehicle = Vehicle();
  io::ControllerConfig config;
  config.settings = ReadDefaults(io::ControllerKinds(), GetParam(), vehicle, nullptr);
  const auto controller = io::MakeController(vehicle, config);
  const HelixTrajectory helix(HelixSettings{});
  // A measurement off the reference, so integrators, holds and observers all move.
  auto measurement_at = [](int k) {
    Measurement m;
    m.time_s = 0.01 * k;
    m.position_ned_m = Vec3(1.5, 0.1 * std::sin(0.3 * k), -1.0);
    m.velocity_ned_mps = Vec3(0.0, 0.2, -0.1);
    m.euler_rad = Vec3(0.02, -0.01, 0.5);
    m.omega_body_radps = Vec3(0.1, 0.0, -0.05);
    return m;
  };
  constexpr int kSteps = 60;
  std::vector<ControllerOutput> first(kSteps), second(kSteps);
  controller->Reset();
  for (int k = 0; k < kSteps; ++k) controller->Step(measurement_at(k), helix.Sample(0.01 * k), &first[k]);
  controller->Reset();
  for (int k = 0; k < kSteps; ++k) controller->Step(measurement_at(k), helix.Sample(0.01 * k), &second[k]);
  bool outputs_moved = false;
  for (int k = 0; k < kSteps; ++k) {
    EXPECT_EQ(first[k].inputs.thrust_main_n, second[k].inputs.thrust_main_n) << k;
    EXPECT_EQ(first[k].inputs.thrust_tail_n, second[k].inputs.thrust_tail_n) << k;
    EXPECT_EQ(first[k].inputs.tilt_lon_rad, second[k].inputs.tilt_lon_rad) << k;
    EXPECT_EQ(first[k].inputs.tilt_lat_rad, second[k].inputs.tilt_lat_rad) << k;
    EXPECT_EQ(first[k].euler_desired_rad, second[k].euler_desired_rad) << k;
    outputs_moved = outputs_moved || first[k].inputs.tilt_lon_rad != first[0].inputs.tilt_lon_rad;
  }
  EXPECT_TRUE(outputs_moved) << "the test sequence must exercise the controller's state";
}

// A section of kind `type` with a key only another kind has: an unknown setting, not silently ignored.
template <class Table, class Context>
void ExpectKeysOfOtherKindsRejected(const Table& table, const std::string& type, const Context& context) {
  nlohmann::json own;
  ReadDefaults(table, type, context, &own);
  for (const auto& other : table.rows()) {
    if (other.name == type) continue;
    nlohmann::json theirs;
    ReadDefaults(table, other.name, context, &theirs);
    for (const auto& [key, value] : theirs.items()) {
      if (own.contains(key)) continue;
      YAML::Node section(YAML::NodeType::Map);
      section["type"] = type;
      section[key] = YAML::Load(value.dump());
      io::ConfigReader reader(section, table.section(), nullptr);
      try {
        table.Read(reader, context);
        ADD_FAILURE() << type << " accepted " << other.name << "'s key " << key;
      } catch (const io::ConfigError& e) {
        EXPECT_EQ(std::string(e.what()), "unknown setting '" + table.section() + "." + key + "'");
      }
    }
  }
}

TEST_P(ControllerKind, RejectsTheKeysOfEveryOtherKind) {
  ExpectKeysOfOtherKindsRejected(io::ControllerKinds(), GetParam(), Vehicle());
}

std::vector<std::string> RowNames(const auto& table) {
  std::vector<std::string> names;
  for (const auto& row : table.rows()) names.push_back(row.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(EveryRow, ControllerKind, ::testing::ValuesIn(RowNames(io::ControllerKinds())),
                         [](const auto& info) { return info.param; });

class TrajectoryKind : public ::testing::TestWithParam<std::string> {};

double WrappedDifference(double a, double b) { return std::atan2(std::sin(a - b), std::cos(a - b)); }

TEST_P(TrajectoryKind, BuildsFromDefaultsWithConsistentDerivatives) {
  nlohmann::json resolved;
  io::TrajectoryConfig config;
  // Every kind from its defaults; a path file has no default, so `file` reads the shipped example.
  YAML::Node section(YAML::NodeType::Map);
  section["type"] = GetParam();
  if (GetParam() == "file") section["path"] = "paths/survey_leg.csv";
  io::ConfigReader reader(section, "trajectory", &resolved);
  config.settings = io::TrajectoryKinds().Read(reader, io::TrajectoryReadContext{test::SourcePath("config")});
  EXPECT_EQ(config.TypeName(), GetParam());
  EXPECT_EQ(resolved["type"], GetParam());
  const auto trajectory = io::MakeTrajectory(config);
  ASSERT_NE(trajectory, nullptr);
  for (double t = 0.0; t <= 30.0; t += 1.7) {
    const ReferenceSample r = trajectory->Sample(t);
    ASSERT_TRUE(r.position_ned_m.allFinite() && r.velocity_ned_mps.allFinite() && r.acceleration_ned_mps2.allFinite() &&
                r.jerk_ned_mps3.allFinite() && std::isfinite(r.yaw_rad) && std::isfinite(r.yaw_rate_radps))
        << t;
    const double h = test::FiniteDifferenceStep(t);
    const ReferenceSample ahead = trajectory->Sample(t + h), behind = trajectory->Sample(t - h);
    auto expect_derivative = [&](const Vec3& derivative, const Vec3& up, const Vec3& down, const char* what) {
      const Vec3 central = (up - down) / (2.0 * h);
      EXPECT_LE((derivative - central).norm(), kDerivativeTolerance * std::max(1.0, derivative.norm()))
          << what << " at t = " << t << ": " << derivative.transpose() << " vs " << central.transpose();
    };
    expect_derivative(r.velocity_ned_mps, ahead.position_ned_m, behind.position_ned_m, "velocity");
    expect_derivative(r.acceleration_ned_mps2, ahead.velocity_ned_mps, behind.velocity_ned_mps, "acceleration");
    expect_derivative(r.jerk_ned_mps3, ahead.acceleration_ned_mps2, behind.acceleration_ned_mps2, "jerk");
    EXPECT_NEAR(r.yaw_rate_radps, WrappedDifference(ahead.yaw_rad, behind.yaw_rad) / (2.0 * h), kDerivativeTolerance)
        << "yaw rate at t = " << t;
  }
}

INSTANTIATE_TEST_SUITE_P(EveryRow, TrajectoryKind, ::testing::ValuesIn(RowNames(io::TrajectoryKinds())),
                         [](const auto& info) { return info.param; });

// ---- estimators ------------------------------------------------------------------------------------------------

// A hover from rest at trim for 4 s with the tuned controller on the RTK sensors: what every estimator kind must fly
// within (the RTK position error is ~1 cm; the tuned controller from trim holds within a few mm on the truth) [m].
constexpr double kEstimatedHoverToleranceM = 0.05;
constexpr double kEstimatedHoverDurationS = 4.0;

io::EstimatorReadContext RtkContext() {
  io::EstimatorReadContext context;
  context.sensors.profile = "rtk";
  context.sensors.settings = RtkSensorProfile();
  context.sensors.datasheet = RtkSensorProfile();
  context.gravity_mps2 = Vehicle().gravity_mps2;
  return context;
}

class EstimatorKind : public ::testing::TestWithParam<std::string> {};

TEST_P(EstimatorKind, BuildsFromDefaultsAndHoldsAHoverOnRtkSensors) {
  const HelicopterParameters vehicle = Vehicle();
  nlohmann::json resolved;
  io::EstimatorConfig config;
  config.settings = ReadDefaults(io::EstimatorKinds(), GetParam(), RtkContext(), &resolved);
  EXPECT_EQ(config.TypeName(), GetParam());
  EXPECT_EQ(resolved["type"], GetParam());
  ASSERT_NE(io::EstimatorKinds().Make(config.settings), nullptr);

  const Vec3 point = kHoverPoint;
  SimulationSettings sim = HoverFromTrim(vehicle, kEstimatedHoverDurationS);
  sim.sensing.sensors = RtkSensorProfile();
  sim.sensing.make_estimator = io::MakeEstimatorFactory(config);
  // Only the perfect estimator bypasses the sensors (the true state, as before estimators existed).
  EXPECT_EQ(sim.sensing.Active(), GetParam() != "perfect");
  io::ControllerConfig controller_config;
  YAML::Node section = io::LoadYamlFile(test::kTunedController);
  io::ConfigReader reader(section, "controller", nullptr);
  controller_config.settings = io::ControllerKinds().Read(reader, vehicle);
  const auto controller = io::MakeController(vehicle, controller_config);
  ASSERT_FALSE(ValidateSimulationSettings(sim, controller->SamplePeriod()).has_value());
  const SimulationResult result = Simulate(vehicle, sim, HoverTrajectory(point, 0.0), *controller);
  ASSERT_FALSE(result.failed) << result.failure_reason;
  double max_error_m = 0.0;
  for (const SimulationSample& s : result.samples) max_error_m = std::max(max_error_m, (s.state.position_ned_m - point).norm());
  EXPECT_LT(max_error_m, kEstimatedHoverToleranceM);
  EXPECT_TRUE(ComputeMetrics(vehicle, sim, result).inputs_within_limits);
  EXPECT_EQ(result.sensing.active, sim.sensing.Active());
  if (sim.sensing.Active()) {
    EXPECT_TRUE(IsUsable(result.samples.back().estimate.status));
  }
}

TEST_P(EstimatorKind, RejectsTheKeysOfEveryOtherKind) {
  ExpectKeysOfOtherKindsRejected(io::EstimatorKinds(), GetParam(), RtkContext());
}

INSTANTIATE_TEST_SUITE_P(EveryRow, EstimatorKind, ::testing::ValuesIn(RowNames(io::EstimatorKinds())),
                         [](const auto& info) { return info.param; });

// ---- sensor profiles -------------------------------------------------------------------------------------------

class SensorProfileRow : public ::testing::TestWithParam<std::string> {};

// The paper's scenario with `sensors.profile` set and no estimator named: it flies the profile's numbers with the
// profile's default estimator, for 3 s of the helix without failing, the inputs inside their limits.
TEST_P(SensorProfileRow, AScenarioNamingItFliesItsNumbersWithItsDefaultEstimator) {
  const io::SensorProfile& row = *io::SensorProfiles().Find(GetParam());
  const io::Scenario sc =
      io::LoadScenario(test::kPaperScenario, {{"sensors.profile=" + GetParam(), "duration_s=3"}, ""});
  EXPECT_EQ(sc.sensor_profile, GetParam());
  EXPECT_EQ(sc.resolved["sensors"]["profile"], GetParam());
  EXPECT_EQ(sc.estimator.TypeName(), row.default_estimator);
  EXPECT_EQ(sc.resolved["estimator"]["type"], row.default_estimator);
  const SensorSettings expected = row.numbers();
  const SensorSettings& flown = sc.simulation.sensing.sensors;
  EXPECT_EQ(flown.imu.gyro_noise_density_radps_rthz, expected.imu.gyro_noise_density_radps_rthz);
  EXPECT_EQ(flown.imu.accel_bias_turn_on_sigma_mps2, expected.imu.accel_bias_turn_on_sigma_mps2);
  EXPECT_EQ(flown.gnss.position_sigma_m, expected.gnss.position_sigma_m);
  EXPECT_EQ(flown.gnss.latency_s, expected.gnss.latency_s);
  EXPECT_EQ(flown.heading.magnetometer_noise_t, expected.heading.magnetometer_noise_t);
  EXPECT_EQ(flown.baro.noise_m, expected.baro.noise_m);
  EXPECT_EQ(sc.simulation.sensing.Active(), row.default_estimator != "perfect");
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult result = Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
  ASSERT_FALSE(result.failed) << result.failure_reason;
  EXPECT_TRUE(ComputeMetrics(sc.vehicle, sc.simulation, result).inputs_within_limits);
}

std::vector<std::string> ProfileNames() {
  std::vector<std::string> names;
  for (const io::SensorProfile& row : io::SensorProfiles().rows()) names.push_back(row.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(EveryRow, SensorProfileRow, ::testing::ValuesIn(ProfileNames()),
                         [](const auto& info) { return info.param; });

// An unknown type: one message naming the key and every row, decided by the table.
template <class Table, class Context>
void ExpectUnknownTypeNamesEveryRow(const Table& table, const Context& context) {
  YAML::Node section(YAML::NodeType::Map);
  section["type"] = "no_such_kind";
  io::ConfigReader reader(section, table.section(), nullptr);
  try {
    table.Read(reader, context);
    ADD_FAILURE() << table.section() << " accepted an unknown type";
  } catch (const io::ConfigError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(table.section() + ".type must be one of ", 0), 0u) << message;
    EXPECT_NE(message.find("got 'no_such_kind'"), std::string::npos) << message;
    for (const auto& row : table.rows()) EXPECT_NE(message.find(row.name), std::string::npos) << row.name;
  }
}

TEST(KindTable, UnknownTypeNamesTheKeyAndEveryRow) {
  ExpectUnknownTypeNamesEveryRow(io::ControllerKinds(), Vehicle());
  ExpectUnknownTypeNamesEveryRow(io::TrajectoryKinds(), io::TrajectoryReadContext{});
  ExpectUnknownTypeNamesEveryRow(io::EstimatorKinds(), RtkContext());
  // The profiles: the same message for their key.
  YAML::Node section(YAML::NodeType::Map);
  section["profile"] = "no_such_profile";
  try {
    io::ReadSensors(io::ConfigReader(section, "sensors", nullptr), 0.001);
    ADD_FAILURE() << "an unknown sensor profile was accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "sensors.profile must be one of " + io::SensorProfiles().Names() +
                                         ", got 'no_such_profile'");
    for (const auto& row : io::SensorProfiles().rows()) EXPECT_NE(std::string(e.what()).find(row.name), std::string::npos);
  }
}

TEST(KindTable, EveryShippedScenarioFliesAKindOfTheTable) {
  std::set<std::string> estimator_types;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourcePath("config"))) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string file = entry.path().filename().string();
    const io::Scenario s = io::LoadScenario(entry.path().string());
    EXPECT_EQ(s.resolved["controller"]["type"], s.controller.TypeName()) << file;
    EXPECT_EQ(s.resolved["trajectory"]["type"], s.trajectory.TypeName()) << file;
    EXPECT_EQ(s.resolved["estimator"]["type"], s.estimator.TypeName()) << file;
    EXPECT_EQ(s.resolved["sensors"]["profile"], s.sensor_profile) << file;
    EXPECT_EQ(s.simulation.sensing.Active(), s.estimator.TypeName() != "perfect") << file;
    estimator_types.insert(s.estimator.TypeName());
  }
  EXPECT_EQ(estimator_types, (std::set<std::string>{"perfect", "ekf"}));  // the shipped files fly both kinds
}

// The table itself refuses a settings alternative without a row, a duplicate name and a default that is no row:
// the guarantees that make "one row per kind" hold.
struct KindA {};
struct KindB {};
struct Product {
  virtual ~Product() = default;
};
void ReadA(io::ConfigReader&, const io::NoContext&, KindA*) {}
void ReadB(io::ConfigReader&, const io::NoContext&, KindB*) {}
std::unique_ptr<Product> MakeA(const KindA&) { return std::make_unique<Product>(); }
std::unique_ptr<Product> MakeB(const KindB&) { return std::make_unique<Product>(); }
using TwoKinds = io::KindTable<std::variant<KindA, KindB>, io::NoContext, Product>;

TEST(KindTable, RefusesAnIncompleteOrAmbiguousTable) {
  EXPECT_NO_THROW(TwoKinds("thing", "a", {TwoKinds::MakeRow("a", &ReadA, &MakeA), TwoKinds::MakeRow("b", &ReadB, &MakeB)}));
  EXPECT_THROW(TwoKinds("thing", "a", {TwoKinds::MakeRow("a", &ReadA, &MakeA)}), std::logic_error);
  EXPECT_THROW(TwoKinds("thing", "a", {TwoKinds::MakeRow("a", &ReadA, &MakeA), TwoKinds::MakeRow("a", &ReadB, &MakeB)}),
               std::logic_error);
  EXPECT_THROW(TwoKinds("thing", "a",
                        {TwoKinds::MakeRow("a", &ReadA, &MakeA), TwoKinds::MakeRow("b", &ReadB, &MakeB),
                         TwoKinds::MakeRow("c", &ReadB, &MakeB)}),
               std::logic_error);
  EXPECT_THROW(TwoKinds("thing", "z", {TwoKinds::MakeRow("a", &ReadA, &MakeA), TwoKinds::MakeRow("b", &ReadB, &MakeB)}),
               std::logic_error);
  // A name table (the sensor profiles): unique names, a default that is a row.
  struct Named {
    std::string name;
  };
  using Names = io::NameTable<Named>;
  EXPECT_NO_THROW(Names("thing", "kind", "a", {{"a"}, {"b"}}));
  EXPECT_THROW(Names("thing", "kind", "a", {{"a"}, {"a"}}), std::logic_error);
  EXPECT_THROW(Names("thing", "kind", "z", {{"a"}, {"b"}}), std::logic_error);
}

}  // namespace
}  // namespace helitrack
