// Identification (docs/identification.md): the instrumental-variable responses against a two-input loop under
// feedback whose responses are known exactly, the excitation signals' shapes and spectra, the sensor log's files,
// the scenario's excitation section, and the parameters of a helicopter that is not the start file's recovered from
// its logged closed-loop flight: within 5 % of the truth, inside their 95 % bounds over seeds, the same from starts
// 30 % off, what the log cannot separate held and said so, and the controller designed on the result flying the
// truth as the one designed on the truth does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "helitrack/analysis/spectral.hpp"
#include "helitrack/identify/identification.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/sensor_log_csv.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "helitrack/sim/excitation.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/sensor_log.hpp"
#include "test_util.hpp"


namespace helitrack::identify {
namespace {

namespace fs = std::filesystem;
using C = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;

std::string Source(const std::string& relative) { return std::string(test::SourceDir()) + "/" + relative; }

// A scenario's flight with its sensor log recorded, as `run --sensor-log` records it.
SensorLog FlyLogged(const io::Scenario& scenario) {
  SensorLog log;
  SimulateOptions sinks;
  sinks.keep_samples = false;
  const SimulationResult result = io::FlyScenarioLogged(scenario, sinks, &log);
  EXPECT_FALSE(result.failed) << result.failure_reason;
  return log;
}

// The world of the identification examples and its truth as a model.
VehicleModel UnknownTruth() {
  VehicleModel m;
  m.vehicle = io::LoadVehicleFile(Source("config/identify/unknown_vehicle.yaml"));
  m.actuator_delay_s = 0.015;  // hover_chirps_rtk.yaml's plant.actuator_delay_s
  return m;
}

// The start: the X-Cell file, what the user of the unknown helicopter has.
VehicleModel XcellStart() {
  VehicleModel m;
  m.vehicle = io::LoadVehicleFile(Source("config/vehicles/xcell60.yaml"));
  return m;
}

// The paper's scenario flown on the unknown vehicle (its 15 ms delay included) by the tuned MPC + backstepping
// designed on `design`.
RunMetrics FlyPaperHelixOnTheUnknownVehicle(const HelicopterParameters& design) {
  io::Scenario s = io::LoadScenario(
      Source("config/paper_helix.yaml"),
      {{"plant.actuator_delay_s=0.015", "controller.file=controllers/mpc_backstepping_tuned.yaml"}, ""});
  s.vehicle = UnknownTruth().vehicle;
  s.design_vehicle = design;
  const SimulationResult result = io::FlyScenario(s, SimulateOptions{});
  EXPECT_FALSE(result.failed) << result.failure_reason;
  return ComputeMetrics(s.vehicle, s.simulation, result);
}

const SensorLog& ChirpLog(int seed) {
  static std::map<int, SensorLog> logs;
  auto it = logs.find(seed);
  if (it == logs.end())
    it = logs.emplace(seed, FlyLogged(io::LoadScenario(Source("config/identify/hover_chirps_rtk.yaml"),
                                                       {{"sensors.seed=" + std::to_string(seed)}, ""})))
             .first;
  return it->second;
}

// --- The instrumental-variable responses ------------------------------------------------------------------------

// Two first-order channels with cross-coupling, y = G u + w, under a feedback u = d - K y that mixes both outputs
// into both inputs. G is known: y_i(z) = sum_j b_ij / (z - a_i) u_j.
TEST(InstrumentalResponses, RecoverEveryChannelUnderFeedbackWhereOneExcitationsRatioIsBiased) {
  const double a[2] = {0.9, 0.8};
  const double b[2][2] = {{0.1, 0.08}, {0.03, 0.2}};
  const double k[2][2] = {{0.5, 0.3}, {0.6, 0.4}};
  const std::size_t n = 1 << 18;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<double> d1(n), d2(n), u1(n), u2(n), y1(n), y2(n);
  double x1 = 0.0, x2 = 0.0;
  for (std::size_t t = 0; t < n; ++t) {
    d1[t] = unit(rng);
    d2[t] = unit(rng);
    y1[t] = x1 + 0.2 * unit(rng);  // measurement noise, fed back: u correlates with it
    y2[t] = x2 + 0.2 * unit(rng);
    u1[t] = d1[t] - k[0][0] * y1[t] - k[0][1] * y2[t];
    u2[t] = d2[t] - k[1][0] * y1[t] - k[1][1] * y2[t];
    x1 = a[0] * x1 + b[0][0] * u1[t] + b[0][1] * u2[t];
    x2 = a[1] * x2 + b[1][0] * u1[t] + b[1][1] * u2[t];
  }
  const double dt = 0.01;
  const analysis::InstrumentalResponses r =
      analysis::InstrumentalResponsesOf({d1, d2}, {u1, u2}, {y1, y2}, dt, 1024);
  const analysis::FrequencyResponse single = analysis::FrequencyResponseOf(d1, y1, dt, 1024);
  const analysis::FrequencyResponse single_u = analysis::FrequencyResponseOf(d1, u1, dt, 1024);
  double worst_iv = 0.0, worst_single = 0.0;
  // The bins up to a quarter of the Nyquist frequency, where both outputs' coherence is above 0.5.
  for (std::size_t bin = 4; bin < r.frequency_hz.size() / 4; bin += 10) {
    if (r.coherence[0][bin] < 0.5 || r.coherence[1][bin] < 0.5) continue;
    const C z = std::exp(C(0.0, 2.0 * kPi * r.frequency_hz[bin] * dt));
    // Each error relative to the output's larger channel: a weak cross-coupling's own scale is the noise's.
    for (int o = 0; o < 2; ++o) {
      const double scale = std::max(std::abs(b[o][0]), std::abs(b[o][1])) / std::abs(z - a[o]);
      for (int i = 0; i < 2; ++i)
        worst_iv = std::max(worst_iv, std::abs(r.response[o][i][bin] - b[o][i] / (z - a[o])) / scale);
    }
    const C exact11 = b[0][0] / (z - a[0]);
    worst_single = std::max(worst_single, std::abs(single.response[bin] / single_u.response[bin] / exact11 - 1.0));
  }
  // Every channel within 8 % (magnitude and phase together; the noise is 20 % of the outputs), where the least-
  // squares MIMO estimate with the inputs as their own regressors (H1) is off by 15 %.
  EXPECT_LT(worst_iv, 0.08);
  EXPECT_GT(worst_single, 0.20);  // one excitation's ratio credits u1 with u2's effect
}

// --- Excitation signals -----------------------------------------------------------------------------------------

TEST(Excitation, TheMultisineHasItsHarmonicsAtOneAmplitudeWithALowPeakAndDisjointAxes) {
  MultisineSettings s;
  s.magnitude = 0.02;
  s.low_frequency_hz = 0.2;
  s.high_frequency_hz = 4.0;
  s.period_s = 10.0;
  s.duration_s = 10.0;
  s.fade_in_s = s.fade_out_s = 0.0;
  s.axis_count = 2;
  ASSERT_FALSE(ValidateMultisine(s).has_value());
  const Multisine first(s);
  s.axis_index = 1;
  const Multisine second(s);
  // Harmonics k = 2 .. 40 dealt out: even to axis 0, odd to axis 1, none twice.
  std::vector<double> all = first.frequencies_hz();
  all.insert(all.end(), second.frequencies_hz().begin(), second.frequencies_hz().end());
  std::sort(all.begin(), all.end());
  ASSERT_EQ(all.size(), 39u);
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_NEAR(all[i], 0.1 * static_cast<double>(i + 2), 1e-12);
  // Over one period: the peak is the magnitude; each harmonic's Fourier amplitude is the component amplitude and
  // nothing lies between them; Schroeder's phases keep the crest factor (peak / rms) below 2 where equal phases
  // give sqrt(2 K) = 6.2.
  const int samples = 20000;
  double peak = 0.0, sum_sq = 0.0;
  for (int j = 0; j < samples; ++j) {
    const double v = first(10.0 * j / samples);
    peak = std::max(peak, std::abs(v));
    sum_sq += v * v;
  }
  EXPECT_NEAR(peak, 0.02, 2e-4);
  EXPECT_LT(peak / std::sqrt(sum_sq / samples), 2.0);
  for (const double f : {0.2, 0.3, 0.4, 1.1, 4.0}) {
    C c = 0.0;
    for (int j = 0; j < samples; ++j) {
      const double t = 10.0 * j / samples;
      c += first(t) * std::exp(C(0.0, -2.0 * kPi * f * t));
    }
    const double amplitude = 2.0 * std::abs(c) / samples;
    const bool own = std::abs(std::fmod(f * 10.0 + 1e-9, 2.0)) < 1e-6;
    EXPECT_NEAR(amplitude, own ? first.component_amplitude() : 0.0, 1e-6) << f;
  }
}

TEST(Excitation, PulseTrainsHaveTheirShapes) {
  PulseTrainSettings s;
  s.type = PulseTrainType::kThreeTwoOneOne;
  s.magnitude = 2.0;
  s.pulse_s = 0.5;
  s.start_time_s = 1.0;
  const PulseTrain p(s);
  EXPECT_DOUBLE_EQ(p.DurationS(), 3.5);
  const double expected[] = {0, 2, 2, 2, 2, 2, 2, -2, -2, -2, -2, 2, 2, -2, -2, 0};  // every 0.25 s from 0.9 s
  for (int i = 0; i < 16; ++i) EXPECT_DOUBLE_EQ(p(0.9 + 0.25 * i), expected[i]) << i;
  s.type = PulseTrainType::kDoublet;
  const PulseTrain doublet(s);
  EXPECT_DOUBLE_EQ(doublet(1.2), 2.0);
  EXPECT_DOUBLE_EQ(doublet(1.7), -2.0);
  EXPECT_DOUBLE_EQ(doublet(2.1), 0.0);
  s.pulse_s = 0.0;
  EXPECT_TRUE(ValidatePulseTrain(s).has_value());
}

// --- The scenario's excitation section --------------------------------------------------------------------------

io::Scenario LoadWith(const std::string& excitation) {
  return io::LoadScenarioFromText(
      "name: t\nduration_s: 10\nvehicle: {file: ../vehicles/xcell60.yaml}\ntrajectory: {type: hover, point_ned_m: "
      "[0, 0, -5]}\ninitial_state: {position_ned_m: [0, 0, -5]}\ncontroller: {file: "
      "../controllers/mpc_backstepping_paper.yaml}\nexcitation:\n" +
          excitation,
      Source("config/identify"), "scenario.yaml");
}

TEST(ScenarioExcitation, ReadsEachTypeAndRefusesWhatCannotFly) {
  const io::Scenario ok = LoadWith(
      "  - {point: actuator.tilt_lat_rad, type: log_chirp, magnitude: 0.01, sweep_s: 5, start_time_s: 1}\n"
      "  - {point: actuator.tilt_lon_rad, type: multisine, period_s: 5, duration_s: 5}\n"
      "  - {point: command.roll_rad, type: '3211', pulse_s: 0.2, start_time_s: 2}\n");
  ASSERT_EQ(ok.excitation.size(), 3u);
  EXPECT_EQ(ok.excitation[0].point, InjectionPoint::kActuatorTiltLat);
  // Held at the controller's period by default: a flight computer injects at its loop rate.
  EXPECT_DOUBLE_EQ(std::get<LogChirpSettings>(ok.excitation[0].signal).hold_period_s, ok.controller.SamplePeriod());
  const auto refuses = [](const std::string& text, const std::string& named) {
    try {
      (void)LoadWith(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
    }
  };
  refuses("  - {point: actuator.tilt_sideways, type: log_chirp}\n", "excitation[0].point");
  refuses("  - {point: actuator.tilt_lat_rad, type: chirp}\n", "excitation[0].type");
  refuses("  - {point: actuator.tilt_lat_rad, sweep_s: 8, start_time_s: 5}\n", "excitation[0].start_time_s");
  refuses("  - {point: actuator.tilt_lat_rad, magnitude: -1}\n", "excitation[0].magnitude");
  refuses("  - {point: sensor.imu.gyro_x_radps, sweep_s: 5}\n", "excitation[0].point");
  refuses("  - {point: actuator.tilt_lat_rad, sweep_s: 5, pulse_s: 1}\n", "excitation[0].pulse_s");
}

// --- The sensor log's files -------------------------------------------------------------------------------------

TEST(SensorLogCsv, RoundTripsBitForBitAndRefusesBrokenLogsNamingFileLineAndColumn) {
  const io::Scenario scenario = io::LoadScenario(
      Source("config/identify/hover_chirps_rtk.yaml"),
      {{"duration_s=6", "excitation=[{point: actuator.tilt_lat_rad, sweep_s: 2, start_time_s: 1}]"}, ""});
  const SensorLog log = FlyLogged(scenario);
  const test::ScratchDir dir("sensor_log");
  io::WriteSensorLog(dir.path(), log);
  const SensorLog back = io::ReadSensorLog(dir.path());
  ASSERT_EQ(back.imu.size(), log.imu.size());
  ASSERT_EQ(back.gnss.size(), log.gnss.size());
  ASSERT_EQ(back.actuator_time_s.size(), log.actuator_time_s.size());
  ASSERT_EQ(back.excitation_points, log.excitation_points);
  for (std::size_t i = 0; i < log.imu.size(); ++i) {
    EXPECT_EQ(back.imu[i].time_s, log.imu[i].time_s);
    EXPECT_EQ(back.imu[i].gyro_radps, log.imu[i].gyro_radps);
    EXPECT_EQ(back.imu[i].accel_mps2, log.imu[i].accel_mps2);
  }
  for (std::size_t i = 0; i < log.gnss.size(); ++i) {
    EXPECT_EQ(back.gnss[i].velocity_ned_mps, log.gnss[i].velocity_ned_mps);
    EXPECT_EQ(back.gnss[i].fix_type, log.gnss[i].fix_type);
    EXPECT_EQ(back.gnss[i].horizontal_accuracy_m, log.gnss[i].horizontal_accuracy_m);
  }
  EXPECT_GT(log.gnss.back().horizontal_accuracy_m, 0.0);  // the receiver reports it (rtk profile)
  for (std::size_t i = 0; i < log.actuator_time_s.size(); ++i) {
    EXPECT_EQ(back.actuator_command[i], log.actuator_command[i]);
    EXPECT_EQ(back.excitation[0][i], log.excitation[0][i]);
  }
  // A copy of the log with one file broken.
  const auto broken = [&](const std::string& file, const std::function<std::string(std::string)>& edit,
                          const std::vector<std::string>& named) {
    const test::ScratchDir copy("sensor_log_broken");
    for (const auto& entry : fs::directory_iterator(dir.path())) fs::copy(entry.path(), copy.path() / entry.path().filename());
    std::ifstream in(copy.path() / file);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    std::ofstream(copy.path() / file) << edit(text);
    try {
      (void)io::ReadSensorLog(copy.path());
      ADD_FAILURE() << "accepted a broken " << file;
    } catch (const io::ConfigError& e) {
      for (const std::string& n : named) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
    }
  };
  const auto replace_first = [](const std::string& from, const std::string& to) {
    return [from, to](std::string text) {
      const auto at = text.find(from);
      if (at != std::string::npos) text.replace(at, from.size(), to);
      return text;
    };
  };
  broken("imu.csv", replace_first("gyro_y_radps", "gyro_q_radps"), {"imu.csv", "line 1", "gyro_q_radps"});
  broken("imu.csv", replace_first("\n0.01", "\nnan"), {"imu.csv", "line", "time_s"});
  broken("actuators.csv", [](std::string text) { return text + "0,1,2,3,4,5,6,7,8\n"; },
         {"actuators.csv", "does not increase"});
  broken("actuators.csv", replace_first("excitation.actuator.tilt_lat_rad", "excitation.actuator.tilt_rad"),
         {"actuators.csv", "excitation.actuator.tilt_rad"});
  broken("gnss.csv", [](std::string text) { return text.substr(0, text.find('\n', 200)) + "\n1,2\n"; },
         {"gnss.csv", "expected 11 values"});
  broken("gnss.csv", replace_first(",2,", ",7,"), {"gnss.csv", "fix_type"});
  const test::ScratchDir empty("sensor_log_empty");
  EXPECT_THROW((void)io::ReadSensorLog(empty.path()), io::ConfigError);
}

// --- Identification ---------------------------------------------------------------------------------------------

TEST(Identification, RecoversAVehicleThatIsNotTheStartFileFromItsClosedLoopLog) {
  const VehicleModel truth = UnknownTruth();
  const IdentificationResult r = Identify({ChirpLog(1)}, XcellStart());
  ASSERT_EQ(r.parameters.size(), DefaultParameters(truth).size());
  for (const IdentifiedParameter& p : r.parameters) {
    EXPECT_TRUE(p.identified) << p.key << ": " << p.note;
    const double exact = ParameterValue(truth, p.key);
    EXPECT_NEAR(p.estimate, exact, 0.05 * std::abs(exact)) << p.key;  // within 5 % of the truth
    EXPECT_GT(std::abs(p.prior - exact), 0.1 * std::abs(exact)) << p.key;  // and the start 10 % or more away
  }
  EXPECT_LE(r.average_cost, 100.0);  // Tischler's guideline for a good fit
  for (const PairFit& f : r.pairs) EXPECT_GE(f.points, 20) << f.pair.output << " from " << f.pair.input;
  // Started 30 % off in every parameter (alternating sides), the fit lands on the same answer.
  VehicleModel far = XcellStart();
  int side = 1;
  for (const std::string& key : DefaultParameters(far)) {
    const double exact = ParameterValue(truth, key);
    SetParameterValue(&far, key, key == "plant.actuator_delay_s" ? 0.0 : exact * (1.0 + 0.3 * side));
    side = -side;
  }
  const IdentificationResult again = Identify({ChirpLog(1)}, far);
  for (std::size_t i = 0; i < r.parameters.size(); ++i)
    EXPECT_NEAR(again.parameters[i].estimate, r.parameters[i].estimate, 1e-3 * std::abs(r.parameters[i].estimate))
        << r.parameters[i].key;
}

TEST(Identification, EachParameterLiesInsideItsNinetyFivePercentBoundOverSeeds) {
#if defined(HELITRACK_TEST_SANITIZED)
  const int seeds = 1;  // the instrumented build checks the code (the shared seed-1 log); the claim is the release build's 20
#else
  const int seeds = 20;
#endif
  const VehicleModel truth = UnknownTruth();
  std::map<std::string, int> inside;
  for (int seed = 1; seed <= seeds; ++seed) {
    const IdentificationResult r = Identify({ChirpLog(seed)}, XcellStart());
    for (const IdentifiedParameter& p : r.parameters)
      if (p.identified && std::abs(p.estimate - ParameterValue(truth, p.key)) <= 1.96 * p.sigma) ++inside[p.key];
  }
  for (const std::string& key : DefaultParameters(truth))
    EXPECT_GE(inside[key], static_cast<int>(std::ceil(0.9 * seeds))) << key << ": " << inside[key] << " of " << seeds;
}

TEST(Identification, HoldsWhatTheLogCannotSeparateAndReportsTheCombination) {
  // With the tail rotor's arm free too, the yaw inertia, that arm and the rotor torque coefficient enter the yaw
  // rate only as two ratios (arm / Izz from the tail thrust, C^M / Izz from the main thrust): one of the three is
  // held at its prior, said so, and the combination the responses determine still comes out right.
  IdentificationSettings settings;
  settings.parameters = DefaultParameters(XcellStart());
  settings.parameters.emplace_back("tail_rotor_hub_m[0]");
  const IdentificationResult r = Identify({ChirpLog(1)}, XcellStart(), settings);
  std::vector<std::string> held;
  for (const IdentifiedParameter& p : r.parameters)
    if (!p.identified) {
      held.push_back(p.key);
      EXPECT_NE(p.note.find("Cramer-Rao"), std::string::npos) << p.note;
      EXPECT_EQ(p.estimate, p.prior);
    }
  ASSERT_EQ(held.size(), 1u);
  EXPECT_TRUE(held[0] == "inertia_diag_kgm2[2]" || held[0] == "tail_rotor_hub_m[0]" ||
              held[0] == "rotor_torque_coeff_m_per_sqrt_n")
      << held[0];
  const VehicleModel truth = UnknownTruth();
  const double yaw = -truth.vehicle.tail_rotor_hub_m[0] / truth.vehicle.inertia_diag_kgm2[2];
  const auto combination = std::find_if(r.combinations.begin(), r.combinations.end(),
                                        [](const auto& c) { return c.name == "yaw_moment_per_tail_thrust_over_izz"; });
  ASSERT_NE(combination, r.combinations.end());
  EXPECT_NEAR(combination->estimate, yaw, 0.02 * yaw);
  EXPECT_LT(std::abs(combination->estimate - yaw), 3.0 * combination->sigma + 1e-3 * yaw);
}

TEST(Identification, RefusesALogWithoutExcitation) {
  const SensorLog log =
      FlyLogged(io::LoadScenario(Source("config/identify/hover_chirps_rtk.yaml"), {{"duration_s=8", "excitation=[]"}, ""}));
  try {
    (void)Identify({log}, XcellStart());
    ADD_FAILURE() << "identified from a log without excitation";
  } catch (const IdentificationError& e) {
    EXPECT_NE(std::string(e.what()).find("no excitation"), std::string::npos) << e.what();
  }
}

TEST(Identification, TheControllerDesignedOnTheIdentifiedFileFliesTheTruthAsTheOneDesignedOnTheTruth) {
  // The paper's scenario on the unknown vehicle (its 15 ms delay included) with the tuned MPC + backstepping, designed
  // on the identified file, on the truth, and on the start file. (The paper's own MPC has no offset-free action: its
  // last-10-s error moves by half with the 0.05 % mass error of the estimate; docs/identification.md.)
  const IdentificationResult r = Identify({ChirpLog(1)}, XcellStart());
  const VehicleModel truth = UnknownTruth();
  const RunMetrics on_truth = FlyPaperHelixOnTheUnknownVehicle(truth.vehicle), on_identified = FlyPaperHelixOnTheUnknownVehicle(r.model.vehicle),
                   on_start = FlyPaperHelixOnTheUnknownVehicle(XcellStart().vehicle);
  EXPECT_NEAR(on_identified.rms_pos_error_last10s_m, on_truth.rms_pos_error_last10s_m,
              0.10 * on_truth.rms_pos_error_last10s_m);
  ASSERT_TRUE(on_truth.max_pos_error_after_gust_m && on_identified.max_pos_error_after_gust_m);
  EXPECT_NEAR(*on_identified.max_pos_error_after_gust_m, *on_truth.max_pos_error_after_gust_m,
              0.10 * *on_truth.max_pos_error_after_gust_m);
  // The start file's design is an order worse: the identification is what closes the gap.
  EXPECT_GT(on_start.rms_pos_error_last10s_m, 5.0 * on_truth.rms_pos_error_last10s_m);
}

TEST(Identification, TheIdentifiedModelPredictsAFlightItWasNotFittedTo) {
  // hover_doublets_rtk.yaml: 3-2-1-1 inputs on each channel, other sensor noise; Theil's coefficient of the linear
  // model driven by the logged commands (a good model: below 0.25). The longitudinal velocity is the exception the
  // docs state: the loop holds it within the GNSS velocity noise (rms 0.05 m/s measured, noise sigma 0.042 m/s).
  const IdentificationResult r = Identify({ChirpLog(1)}, XcellStart());
  const SensorLog validation = FlyLogged(io::LoadScenario(Source("config/identify/hover_doublets_rtk.yaml")));
  const ValidationResult v = Validate(r.model, validation);
  EXPECT_EQ(v.windows, 4);
  std::map<std::string, double> theil;
  for (const ValidationOutput& o : v.outputs) theil[o.output] = o.theil;
  for (const char* output : {"gyro.x_radps", "gyro.y_radps", "gyro.z_radps", "accel.z_mps2",
                             "gnss.velocity_east_mps", "gnss.velocity_down_mps"}) {
    ASSERT_TRUE(theil.count(output)) << output;
    EXPECT_LE(theil[output], 0.25) << output;
  }
  // The start file's model does not predict it: the check can fail.
  const ValidationResult start = Validate(XcellStart(), validation);
  for (const ValidationOutput& o : start.outputs)
    if (o.output == "gyro.x_radps") {
      EXPECT_GT(o.theil, 0.1);
    }
}

TEST(Identification, TheControllerDependsOnTheMomentPerTiltNotOnlyOnTheRatioTheRollRateDetermines) {
  // The roll rate's response determines (c_m - T_M z_m) / I_xx. The controller designed on the file needs more
  // than that ratio: backstepping maps the wanted moment to a tilt through the moment per tilt (c_m - T_M z_m,
  // eq 13), and the hover trim's tilts come from it. A design vehicle with I_xx and c_m moved together, the ratio
  // kept, flies the unknown vehicle measurably worse; I_xx moved alone by as much hardly matters. So the lever that
  // separates them (the tail hub's height, measured) is what makes the identified file usable.
  const VehicleModel truth = UnknownTruth();
  HelicopterParameters ratio_kept = truth.vehicle, inertia_only = truth.vehicle;
  const double lever = -truth.vehicle.WeightN() * truth.vehicle.main_rotor_hub_m[2];
  ratio_kept.inertia_diag_kgm2[0] *= 1.2;
  ratio_kept.hub_stiffness_nm_per_rad = 1.2 * (truth.vehicle.hub_stiffness_nm_per_rad + lever) - lever;
  inertia_only.inertia_diag_kgm2[0] *= 1.2;
  const RunMetrics on_truth = FlyPaperHelixOnTheUnknownVehicle(truth.vehicle), on_ratio = FlyPaperHelixOnTheUnknownVehicle(ratio_kept), on_inertia = FlyPaperHelixOnTheUnknownVehicle(inertia_only);
  EXPECT_GT(std::abs(on_ratio.rms_pos_error_m / on_truth.rms_pos_error_m - 1.0), 0.10);
  EXPECT_LT(std::abs(on_inertia.rms_pos_error_m / on_truth.rms_pos_error_m - 1.0), 0.02);
}

TEST(IdentifyCli, WritesTheIdentifiedFilesAndRefusesWhatItCannotUse) {
  const test::ScratchDir dir("identify_cli");
  const std::string log_dir = (dir.path() / "log").string();
  fs::create_directories(log_dir);
  io::WriteSensorLog(log_dir, ChirpLog(1));
  const std::string out = (dir.path() / "out").string();
  const test::CommandResult ok = test::RunCommand(test::kCli + " identify " + log_dir + " --vehicle " +
                                                  Source("config/vehicles/xcell60.yaml") + " --out " + out);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const HelicopterParameters identified = io::LoadVehicleFile(out + "/vehicle.yaml");  // every command loads it
  EXPECT_NEAR(identified.inertia_diag_kgm2[2], UnknownTruth().vehicle.inertia_diag_kgm2[2], 0.01 * 0.378);
  EXPECT_TRUE(fs::exists(out + "/identify.json") && fs::exists(out + "/plant.yaml"));
  const auto refused = [&](const std::string& args, const std::string& named) {
    const test::CommandResult r = test::RunCommand(test::kCli + " identify " + args + " --out " + out + "_bad");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out + "_bad")) << args;  // nothing written
  };
  const std::string vehicle = " --vehicle " + Source("config/vehicles/xcell60.yaml");
  refused(log_dir + "_missing" + vehicle, "is not a folder");
  refused(log_dir + vehicle + " --parameters inertia_xx", "inertia_xx");
  refused(log_dir, "--vehicle");
  const std::string quiet_dir = (dir.path() / "quiet").string();
  fs::create_directories(quiet_dir);
  io::WriteSensorLog(quiet_dir, FlyLogged(io::LoadScenario(Source("config/identify/hover_chirps_rtk.yaml"),
                                                           {{"duration_s=8", "excitation=[]"}, ""})));
  refused(quiet_dir + vehicle, "no excitation");
}

}  // namespace
}  // namespace helitrack::identify
