// The closed loop as a steppable object (sim/closed_loop.hpp): stepped by hand it flies Simulate's flight; each
// injection point's signal arrives where it is named, by exactly its value; the transport delay delays by exactly
// its steps and the effectiveness scales by exactly its factor; a body force and torque act as Newton and Euler
// say; the design vehicle is apart from the world's.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "helitrack/control/cascaded_pid.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/model/trim.hpp"
#include "helitrack/sim/closed_loop.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

io::Scenario Load(const std::string& file, std::vector<std::string> overrides, const std::string& controller = "") {
  io::ScenarioLoadOptions options;
  options.overrides = std::move(overrides);
  options.controller_file = controller;
  return io::LoadScenario(file, options);
}

void ExpectSameSample(const SimulationSample& a, const SimulationSample& b) {
  ASSERT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.state.position_ned_m, b.state.position_ned_m) << "t = " << a.time_s;
  EXPECT_EQ(a.state.velocity_ned_mps, b.state.velocity_ned_mps) << "t = " << a.time_s;
  EXPECT_EQ(a.state.euler_rad, b.state.euler_rad) << "t = " << a.time_s;
  EXPECT_EQ(a.state.omega_body_radps, b.state.omega_body_radps) << "t = " << a.time_s;
  EXPECT_EQ(RotorInputsAsVector(a.output.inputs), RotorInputsAsVector(b.output.inputs)) << "t = " << a.time_s;
  EXPECT_EQ(a.estimate.measurement.position_ned_m, b.estimate.measurement.position_ned_m) << "t = " << a.time_s;
}

// Steps the loop by hand, in uneven chunks (single steps, AdvanceTo to odd times), and compares every logged
// sample with Simulate's flight of the same scenario: bit for bit.
void ExpectHandSteppedEqualsSimulate(const io::Scenario& sc) {
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.design_vehicle, sc.controller);
  const SimulationResult simulated = Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
  ASSERT_FALSE(simulated.failed) << simulated.failure_reason;

  io::ScenarioFlight flight(sc);
  ClosedLoop& loop = flight.loop();
  std::vector<SimulationSample> samples;
  loop.Subscribe([&](const SimulationSample& s) { samples.push_back(s); });
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(loop.Step());
  double t = 0.0;
  while (!loop.finished()) {
    t += 0.0137;
    loop.AdvanceTo(t);
    EXPECT_TRUE(loop.finished() || std::abs(loop.time_s() - t) <= 0.5 * loop.plant_step_s() + 1e-12);
    if (!loop.finished() && samples.size() % 5 == 0) loop.Step();
  }
  ASSERT_EQ(samples.size(), simulated.samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) ExpectSameSample(samples[k], simulated.samples[k]);
}

TEST(ClosedLoop, SteppedByHandFliesSimulatesFlightOnThePaperScenario) {
  ExpectHandSteppedEqualsSimulate(Load(test::kPaperScenario, {"duration_s=3"}));
}

TEST(ClosedLoop, SteppedByHandFliesSimulatesFlightWithServosTurbulenceAndDrag) {
  ExpectHandSteppedEqualsSimulate(Load(test::kFullWindScenario, {"duration_s=2"}, test::kPidController));
}

TEST(ClosedLoop, SteppedByHandFliesSimulatesFlightWithSensorsAndTheFilter) {
  ExpectHandSteppedEqualsSimulate(Load(test::kRtkScenario, {"duration_s=2"}));
}

TEST(ClosedLoop, ResetFliesTheSameFlightAgain) {
  const io::Scenario sc = Load(test::kRtkScenario, {"duration_s=1"});
  io::ScenarioFlight flight(sc);
  ClosedLoop& loop = flight.loop();
  std::vector<SimulationSample> first, second;
  std::vector<SimulationSample>* into = &first;
  loop.Subscribe([&](const SimulationSample& s) { into->push_back(s); });
  loop.Run();
  loop.Reset();
  into = &second;
  loop.Run();
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k) ExpectSameSample(first[k], second[k]);
}

InjectionSignal StepAt(double onset_s, double value) {
  return [=](double t) { return t >= onset_s ? value : 0.0; };
}

// A step on each actuator channel moves the command entering the servos by exactly the step, from the plant
// step at its onset on, and not before.
TEST(ClosedLoop, AnActuatorInjectionArrivesBeforeTheServosByExactlyItsValue) {
  const io::Scenario sc = Load(test::kFullWindScenario, {"duration_s=1"});
  const InjectionPoint points[] = {InjectionPoint::kActuatorThrustMain, InjectionPoint::kActuatorThrustTail,
                                   InjectionPoint::kActuatorTiltLon, InjectionPoint::kActuatorTiltLat};
  const double steps[] = {3.0, -0.5, 0.01, -0.02};
  for (int c = 0; c < 4; ++c) {
    io::ScenarioFlight flight(sc);
    ClosedLoop& loop = flight.loop();
    ASSERT_EQ(loop.Inject(points[c], StepAt(0.2505, steps[c])), InjectionError::kNone);
    int checked = 0;
    while (loop.Step() && !loop.finished()) {  // the last step logs the last sample and integrates nothing
      const double t = loop.time_s() - loop.plant_step_s();  // the step just taken
      const Vec4 held = RotorInputsAsVector(loop.controller_output().inputs);
      const Vec4 commanded = RotorInputsAsVector(loop.commanded_inputs());
      const Vec4 applied = RotorInputsAsVector(loop.applied_inputs());
      for (int i = 0; i < 4; ++i) {
        const double expected = held[i] + (i == c && t >= 0.2505 ? steps[c] : 0.0);
        ASSERT_EQ(commanded[i], expected) << "channel " << i << " at t = " << t;
      }
      ASSERT_EQ(applied, commanded);  // no delay, unit effectiveness
      ++checked;
    }
    EXPECT_GT(checked, 900);
  }
}

TEST(ClosedLoop, TheTransportDelayDelaysTheCommandsByExactlyItsSteps) {
  const int delay_steps = 7;
  const io::Scenario sc = Load(test::kFullWindScenario, {"duration_s=1", "plant.actuator_delay_s=0.007"});
  io::ScenarioFlight flight(sc);
  ClosedLoop& loop = flight.loop();
  ASSERT_EQ(loop.delay_steps(), delay_steps);
  const Vec4 trim = RotorInputsAsVector(SolveHoverTrim(sc.vehicle, sc.simulation.plant.force_model).inputs);
  std::vector<Vec4> commanded, applied;
  while (loop.Step() && !loop.finished()) {
    commanded.push_back(RotorInputsAsVector(loop.commanded_inputs()));
    applied.push_back(RotorInputsAsVector(loop.applied_inputs()));
  }
  ASSERT_GT(commanded.size(), 900u);
  for (std::size_t j = 0; j < applied.size(); ++j) {
    if (j < static_cast<std::size_t>(delay_steps)) {
      ASSERT_EQ(applied[j], trim) << "step " << j << ": before the delay has passed, the trim";
    } else {
      ASSERT_EQ(applied[j], commanded[j - delay_steps]) << "step " << j;
    }
  }
  // The commands did change over the second: the comparison is not between constants.
  EXPECT_GT((commanded.back() - commanded.front()).norm(), 1e-3);
}

TEST(ClosedLoop, AChannelsOwnDelayDelaysThatChannelAlone) {
  const io::Scenario sc =
      Load(test::kFullWindScenario, {"duration_s=1", "plant.actuator_channel_delay_s=[0,0.003,0.005,0]"});
  io::ScenarioFlight flight(sc);
  ClosedLoop& loop = flight.loop();
  ASSERT_EQ(loop.delay_steps(1), 3);
  ASSERT_EQ(loop.delay_steps(2), 5);
  ASSERT_EQ(loop.delay_steps(), 5);
  const Vec4 trim = RotorInputsAsVector(SolveHoverTrim(sc.vehicle, sc.simulation.plant.force_model).inputs);
  std::vector<Vec4> commanded, applied;
  while (loop.Step() && !loop.finished()) {
    commanded.push_back(RotorInputsAsVector(loop.commanded_inputs()));
    applied.push_back(RotorInputsAsVector(loop.applied_inputs()));
  }
  const int steps[4] = {0, 3, 5, 0};
  for (std::size_t j = 0; j < applied.size(); ++j)
    for (int c = 0; c < 4; ++c)
      ASSERT_EQ(applied[j][c], j < static_cast<std::size_t>(steps[c]) ? trim[c] : commanded[j - steps[c]][c])
          << "step " << j << " channel " << c;
}

TEST(ClosedLoop, TheEffectivenessScalesEachChannelByExactlyItsFactor) {
  const io::Scenario sc = Load(test::kFullWindScenario, {"duration_s=0.5", "plant.actuator_effectiveness=[0.9,1,0.8,1.1]"});
  io::ScenarioFlight flight(sc);
  ClosedLoop& loop = flight.loop();
  const Vec4 factor(0.9, 1.0, 0.8, 1.1);
  while (loop.Step()) {
    ASSERT_EQ(RotorInputsAsVector(loop.applied_inputs()),
              factor.cwiseProduct(RotorInputsAsVector(loop.commanded_inputs())));
  }
  // And the vehicle feels it: a weaker rotor sinks a hover the controller does not yet know about.
  const io::Scenario nominal = Load(test::kFullWindScenario, {"duration_s=0.5"});
  io::ScenarioFlight reference(nominal);
  reference.loop().Run();
  EXPECT_NE(loop.state().position_ned_m, reference.loop().state().position_ned_m);
}

TEST(ClosedLoop, ActuatorPathSettingsThatAreNotPhysicalAreRefusedByKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"plant.actuator_delay_s=-0.001", "plant.actuator_delay_s"},
      {"plant.actuator_delay_s=0.0015", "plant.actuator_delay_s"},
      {"plant.actuator_effectiveness=[1,1,0,1]", "plant.actuator_effectiveness[2]"},
      {"plant.actuator_effectiveness=[1,-1,1,1]", "plant.actuator_effectiveness[1]"},
  };
  for (const auto& [assignment, key] : cases) {
    try {
      Load(test::kPaperScenario, {assignment});
      ADD_FAILURE() << assignment << " was accepted";
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

// The outer/inner interface: an offset on roll moves the attitude command the inner loop tracks by exactly the
// offset at the first sample of the injection (the states are still equal there), for both controller kinds.
TEST(ClosedLoop, ACommandInjectionOffsetsTheInnerLoopsAttitudeCommandByExactlyItsValue) {
  for (const std::string& controller : {test::kTunedController, test::kPidController}) {
    const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=0.6"}, controller);
    io::ScenarioFlight injected(sc), nominal(sc);
    ASSERT_EQ(injected.loop().Inject(InjectionPoint::kCommandRoll, StepAt(0.495, 0.05)), InjectionError::kNone);
    ASSERT_EQ(injected.loop().Inject(InjectionPoint::kCommandPitch, StepAt(0.495, -0.03)), InjectionError::kNone);
    std::vector<SimulationSample> a, b;
    injected.loop().Subscribe([&](const SimulationSample& s) { a.push_back(s); });
    nominal.loop().Subscribe([&](const SimulationSample& s) { b.push_back(s); });
    injected.loop().Run();
    nominal.loop().Run();
    ASSERT_EQ(a.size(), b.size());
    bool seen = false;
    for (std::size_t k = 0; k < a.size(); ++k) {
      const Vec3 delta = a[k].output.euler_desired_rad - b[k].output.euler_desired_rad;
      if (a[k].time_s < 0.495) {
        ASSERT_EQ(delta.norm(), 0.0) << controller << " t = " << a[k].time_s;
      } else if (!seen) {
        ASSERT_EQ(a[k].state.position_ned_m, b[k].state.position_ned_m);
        EXPECT_NEAR(delta.x(), 0.05, 1e-12) << controller;
        EXPECT_NEAR(delta.y(), -0.03, 1e-12) << controller;
        EXPECT_NEAR(delta.z(), 0.0, 1e-12) << controller;
        seen = true;
      }
    }
    EXPECT_TRUE(seen);
  }
}

TEST(ClosedLoop, AThrustCommandInjectionReachesTheMainRotorCommand) {
  for (const std::string& controller : {test::kTunedController, test::kPidController}) {
    const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=0.3"}, controller);
    io::ScenarioFlight injected(sc), nominal(sc);
    ASSERT_EQ(injected.loop().Inject(InjectionPoint::kCommandThrustMain, StepAt(0.195, 4.0)), InjectionError::kNone);
    std::vector<SimulationSample> a, b;
    injected.loop().Subscribe([&](const SimulationSample& s) { a.push_back(s); });
    nominal.loop().Subscribe([&](const SimulationSample& s) { b.push_back(s); });
    injected.loop().Run();
    nominal.loop().Run();
    // At the first injected sample (the states still equal) the main-rotor command differs by the offset.
    std::size_t k = 0;
    while (k < a.size() && a[k].time_s < 0.195) ++k;
    ASSERT_LT(k, a.size());
    ASSERT_EQ(a[k].state.position_ned_m, b[k].state.position_ned_m);
    EXPECT_NEAR(a[k].output.inputs.thrust_main_n - b[k].output.inputs.thrust_main_n, 4.0, 1e-9) << controller;
  }
}

TEST(ClosedLoop, AReferenceInjectionMovesThePositionTheControllerTracks) {
  const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=0.5"});
  io::ScenarioFlight flight(sc);
  ASSERT_EQ(flight.loop().Inject(InjectionPoint::kReferenceEast, StepAt(0.095, 0.3)), InjectionError::kNone);
  ASSERT_EQ(flight.loop().Inject(InjectionPoint::kReferenceDown, [](double t) { return 0.1 * t; }),
            InjectionError::kNone);
  int checked = 0;
  flight.loop().Subscribe([&](const SimulationSample& s) {
    const Vec3 p = flight.trajectory().Sample(s.time_s).position_ned_m;
    EXPECT_EQ(s.reference.position_ned_m.x(), p.x());
    EXPECT_EQ(s.reference.position_ned_m.y(), p.y() + (s.time_s >= 0.095 ? 0.3 : 0.0));
    EXPECT_EQ(s.reference.position_ned_m.z(), p.z() + 0.1 * s.time_s);
    ++checked;
  });
  flight.loop().Run();
  EXPECT_GT(checked, 40);
}

// The feedback point: the controller reads the true state plus the offset. A twin controller stepped by hand on
// the offset measurement gives the same output.
TEST(ClosedLoop, AFeedbackInjectionIsWhatTheControllerReads) {
  const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=0.1"});
  io::ScenarioFlight flight(sc);
  ClosedLoop& loop = flight.loop();
  ASSERT_EQ(loop.Inject(InjectionPoint::kFeedbackNorth, StepAt(0.0, 0.2)), InjectionError::kNone);
  ASSERT_EQ(loop.Inject(InjectionPoint::kFeedbackYaw, StepAt(0.0, -0.1)), InjectionError::kNone);
  const auto twin = io::MakeController(sc.design_vehicle, sc.controller);
  twin->Reset();
  const PlantState start = loop.state();
  loop.Step();
  Measurement m = MeasureState(start, WindAt(sc.simulation, 0.0), 0.0);
  m.position_ned_m.x() += 0.2;
  m.euler_rad.z() -= 0.1;
  ControllerOutput expected;
  twin->Step(m, flight.trajectory().Sample(0.0), &expected);
  EXPECT_EQ(RotorInputsAsVector(loop.controller_output().inputs), RotorInputsAsVector(expected.inputs));
}

// Newton and Euler over one plant step from the same state: dv = R F / m h and domega = I^-1 tau h to first order.
TEST(ClosedLoop, ABodyForceAndTorqueActAsNewtonAndEulerSay) {
  const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=0.1", "initial_state.euler_rad=[0.2,-0.1,0.5]"});
  io::ScenarioFlight pushed(sc), free(sc);
  const Vec3 force(3.0, -2.0, 1.0), torque(0.5, -0.4, 0.3);
  const InjectionPoint f[] = {InjectionPoint::kForceBodyX, InjectionPoint::kForceBodyY, InjectionPoint::kForceBodyZ};
  const InjectionPoint tq[] = {InjectionPoint::kTorqueBodyX, InjectionPoint::kTorqueBodyY,
                               InjectionPoint::kTorqueBodyZ};
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(pushed.loop().Inject(f[i], StepAt(0.0, force[i])), InjectionError::kNone);
    ASSERT_EQ(pushed.loop().Inject(tq[i], StepAt(0.0, torque[i])), InjectionError::kNone);
  }
  pushed.loop().Step();
  free.loop().Step();
  const double h = pushed.loop().plant_step_s();
  const Vec3 dv = pushed.loop().state().velocity_ned_mps - free.loop().state().velocity_ned_mps;
  const Vec3 dw = pushed.loop().state().omega_body_radps - free.loop().state().omega_body_radps;
  const Vec3 dv_expected = RotationBodyToNed(sc.simulation.initial_state.euler_rad) * force / sc.vehicle.mass_kg * h;
  const Vec3 dw_expected = torque.cwiseQuotient(sc.vehicle.inertia_diag_kgm2) * h;
  EXPECT_LT((dv - dv_expected).norm(), 1e-3 * dv_expected.norm());
  EXPECT_LT((dw - dw_expected).norm(), 1e-3 * dw_expected.norm());
}

// A GNSS position offset moves the estimate by about the offset (GNSS is its only absolute position), while the
// IMU-driven attitude is left where it was.
TEST(ClosedLoop, ASensorInjectionReachesTheEstimator) {
  const io::Scenario sc = Load(test::kRtkScenario, {"duration_s=6", "wind.gust.enabled=false"});
  io::ScenarioFlight offset(sc), nominal(sc);
  ASSERT_EQ(offset.loop().Inject(InjectionPoint::kGnssNorth, StepAt(1.0, 0.5)), InjectionError::kNone);
  offset.loop().Run();
  nominal.loop().Run();
  const EstimatorOutput& a = offset.loop().last_sample().estimate;
  const EstimatorOutput& b = nominal.loop().last_sample().estimate;
  // The controller follows the biased estimate, so the estimate's difference is the offset and the truth moves
  // the other way: the estimate minus the truth differs by the offset.
  const double estimate_error_shift = (a.measurement.position_ned_m.x() - offset.loop().state().position_ned_m.x()) -
                                      (b.measurement.position_ned_m.x() - nominal.loop().state().position_ned_m.x());
  EXPECT_NEAR(estimate_error_shift, 0.5, 0.05);
}

// A constant offset on the gyro, from before take-off, is what a gyro bias is: the filter aligns on the pad with
// it and estimates it as one (the offset is applied on the pad too). Added after the alignment, the same offset
// is learned only at the bias random walk's pace.
TEST(ClosedLoop, AGyroOffsetFromThePadIsEstimatedAsAGyroBias) {
  const io::Scenario sc = Load(test::kRtkScenario, {"duration_s=2", "wind.gust.enabled=false"});
  io::ScenarioFlight offset(sc), nominal(sc);
  ASSERT_EQ(offset.loop().Inject(InjectionPoint::kImuGyroZ, [](double) { return 0.002; }), InjectionError::kNone);
  offset.loop().Reset();  // align again, now with the offset on the pad
  offset.loop().Run();
  nominal.loop().Run();
  const Vec3 shift = offset.loop().last_sample().estimate.gyro_bias_radps -
                     nominal.loop().last_sample().estimate.gyro_bias_radps;
  EXPECT_NEAR(shift.z(), 0.002, 1e-4);
  EXPECT_LT(shift.head<2>().norm(), 1e-4);
}

// The IMU reads the acceleration under the input the rotor receives (after the delay and the effectiveness), not
// the command: with 20 % less main-rotor authority the filter, fed that IMU, still tracks the truth to centimetres.
TEST(ClosedLoop, TheImuReadsTheAccelerationOfTheInputTheRotorReceives) {
  const io::Scenario sc =
      Load(test::kRtkScenario, {"duration_s=4", "wind.gust.enabled=false", "plant.actuator_effectiveness=[0.8,1,1,1]",
                                "plant.actuator_delay_s=0.02"});
  io::ScenarioFlight flight(sc);
  double worst = 0.0;
  flight.loop().Subscribe([&](const SimulationSample& s) {
    if (s.time_s > 0.5) worst = std::max(worst, (s.estimate.measurement.position_ned_m - s.state.position_ned_m).norm());
  });
  flight.loop().Run();
  ASSERT_FALSE(flight.loop().failed()) << flight.loop().failure_reason();
  EXPECT_LT(worst, 0.05);
}

TEST(ClosedLoop, AnInjectionItCannotHonourIsRefusedAndNothingIsAdded) {
  const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=0.1"});
  io::ScenarioFlight flight(sc);
  EXPECT_EQ(flight.loop().Inject(InjectionPoint::kGnssNorth, StepAt(0.0, 1.0)), InjectionError::kNoSensing);
  EXPECT_EQ(flight.loop().Inject(InjectionPoint::kActuatorTiltLon, InjectionSignal{}), InjectionError::kEmptySignal);
  EXPECT_EQ(flight.loop().Inject(static_cast<InjectionPoint>(kInjectionPointCount), StepAt(0.0, 1.0)),
            InjectionError::kUnknownPoint);
  // A controller that is not a cascade has no outer/inner interface.
  struct Hover final : TrackingController {
    double SamplePeriod() const override { return 0.01; }
    void Reset() noexcept override {}
    ControlStatus Step(const Measurement&, const ReferenceSample&, ControllerOutput* out) noexcept override {
      out->inputs = RotorInputs{};
      return ControlStatus::kOk;
    }
  } hover;
  io::ScenarioFlightOptions options;
  options.controller = &hover;
  io::ScenarioFlight custom(sc, options);
  EXPECT_EQ(custom.loop().Inject(InjectionPoint::kCommandRoll, StepAt(0.0, 1.0)),
            InjectionError::kNotAtThisController);
}

TEST(ClosedLoop, EveryInjectionPointHasOneNameThatLeadsBackToIt) {
  ASSERT_EQ(InjectionPointNames().size(), static_cast<std::size_t>(kInjectionPointCount));
  for (int i = 0; i < kInjectionPointCount; ++i) {
    const auto point = static_cast<InjectionPoint>(i);
    const auto back = InjectionPointFromName(InjectionPointName(point));
    ASSERT_TRUE(back.has_value()) << InjectionPointName(point);
    EXPECT_EQ(*back, point);
  }
  EXPECT_FALSE(InjectionPointFromName("actuator.tilt").has_value());
}

TEST(ClosedLoop, SinksSubscribedAtTheirOwnRatesSeeEveryNthSample) {
  const io::Scenario sc = Load(test::kPaperScenario, {"duration_s=1"});
  io::ScenarioFlight flight(sc);
  std::vector<double> every, tenth;
  long plant_steps = 0;
  flight.loop().Subscribe([&](const SimulationSample& s) { every.push_back(s.time_s); });
  flight.loop().Subscribe([&](const SimulationSample& s) { tenth.push_back(s.time_s); }, 10);
  flight.loop().SubscribePlantSteps([&](const PlantStepView& v) {
    EXPECT_EQ(v.index, plant_steps);
    ++plant_steps;
  });
  flight.loop().Run();
  ASSERT_EQ(every.size(), static_cast<std::size_t>(flight.loop().sample_count()));
  ASSERT_EQ(tenth.size(), (every.size() + 9) / 10);
  for (std::size_t k = 0; k < tenth.size(); ++k) EXPECT_EQ(tenth[k], every[10 * k]);
  EXPECT_EQ(plant_steps, (static_cast<long>(every.size()) - 1) * flight.loop().steps_per_sample());
}

// The world and the design apart: the controller is designed on `design_vehicle`, the vehicle flown is `vehicle`.
TEST(ClosedLoop, TheControllerIsDesignedOnTheDesignVehicleAndFliesTheWorld) {
  const std::string scenario = test::ReadFile(test::kPaperScenario);
  const std::string config_dir = test::SourcePath("config");
  // (the text is loaded as a file: a second duration_s in it would be a key twice, so the flight is shortened by
  // an override)
  const io::Scenario same = io::LoadScenarioFromText(scenario, config_dir, "same", {{"duration_s=2.0"}, ""});
  EXPECT_EQ(same.design_vehicle.mass_kg, same.vehicle.mass_kg);
  const io::Scenario apart = io::LoadScenarioFromText(
      scenario + "\ndesign_vehicle: {file: vehicles/xcell60.yaml, mass_kg: 9.0}\n", config_dir, "apart",
      {{"duration_s=2.0"}, ""});
  EXPECT_EQ(apart.design_vehicle.mass_kg, 9.0);
  EXPECT_EQ(apart.vehicle.mass_kg, same.vehicle.mass_kg);
  // The same as flying by hand a controller designed on the 9 kg vehicle against the scenario's vehicle.
  HelicopterParameters design = same.vehicle;
  design.mass_kg = 9.0;
  const auto trajectory = io::MakeTrajectory(same.trajectory);
  const auto controller = io::MakeController(design, same.controller);
  const SimulationResult by_hand = Simulate(same.vehicle, same.simulation, *trajectory, *controller);
  SimulateOptions keep;
  const SimulationResult flown = io::FlyScenario(apart, keep);
  const SimulationResult nominal = io::FlyScenario(same, keep);
  ASSERT_EQ(flown.samples.size(), by_hand.samples.size());
  for (std::size_t k = 0; k < flown.samples.size(); ++k) ExpectSameSample(flown.samples[k], by_hand.samples[k]);
  EXPECT_NE(flown.samples.back().state.position_ned_m, nominal.samples.back().state.position_ned_m);
}

}  // namespace
}  // namespace helitrack
