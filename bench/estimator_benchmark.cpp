// Estimator benchmarks: one IMU propagation of the error-state EKF (nominal state + structured covariance step,
// plus the output's one-step prediction) and one GNSS update (position + velocity, gated, 3x3 each). Per-call
// times are collected inside the loop so the report gives the median and the 99th percentile of single calls.
// Targets (docs/sensing.md): propagation <= 3 us, update <= 5 us median.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/math/rotation.hpp"

namespace helitrack {
namespace {

ErrorStateEkf AlignedFilter(const ErrorStateEkfSettings& settings, int* k) {
  ErrorStateEkf ekf(settings);
  const Vec3 field_body = RotationBodyToNed(Vec3(0.0, 0.0, 0.3)).transpose() * settings.magnetic_field_ned_t;
  for (; *k < 600; ++*k) {
    const double t = *k * settings.imu_period_s;
    if (*k % 20 == 0) ekf.FeedGnss(GnssSample{t, Vec3(0.0, 0.0, -1.0), Vec3::Zero()});
    if (*k % 4 == 0) {
      ekf.FeedMagnetometer(MagnetometerSample{t, field_body});
      ekf.FeedBaro(BaroSample{t, 1.0});
    }
    ekf.FeedImu(ImuSample{t, Vec3(0.01, -0.02, 0.03), Vec3(0.05, 0.0, -9.81)});
  }
  return ekf;
}

void ReportPercentiles(benchmark::State& state, std::vector<double>* ns) {
  std::sort(ns->begin(), ns->end());
  if (ns->empty()) return;
  const auto at = [&](double q) { return (*ns)[static_cast<std::size_t>(q * static_cast<double>(ns->size() - 1))]; };
  state.counters["median_ns"] = at(0.5);
  state.counters["p99_ns"] = at(0.99);
}

void BM_EkfImuPropagation(benchmark::State& state) {
  ErrorStateEkfSettings settings;
  settings.fusion_horizon_s = 0.0;  // every sample steps the filter (nothing waits in the ring)
  int k = 0;
  ErrorStateEkf ekf = AlignedFilter(settings, &k);
  std::vector<double> ns;
  ns.reserve(1 << 20);
  for (auto _ : state) {
    const ImuSample imu{k * settings.imu_period_s, Vec3(0.01, -0.02, 0.03), Vec3(0.05, 0.0, -9.81)};
    const auto start = std::chrono::steady_clock::now();
    ekf.FeedImu(imu);
    const auto stop = std::chrono::steady_clock::now();
    ++k;
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(stop - start).count());
    benchmark::DoNotOptimize(ekf.filter_state());
  }
  ReportPercentiles(state, &ns);
}
BENCHMARK(BM_EkfImuPropagation);

void BM_EkfGnssUpdate(benchmark::State& state) {
  ErrorStateEkfSettings settings;
  settings.fusion_horizon_s = 0.0;
  settings.gate_probability = 0.999999;
  int k = 0;
  const ErrorStateEkf aligned = AlignedFilter(settings, &k);
  std::vector<double> ns;
  ns.reserve(1 << 20);
  ErrorStateEkf ekf = aligned;
  for (auto _ : state) {
    state.PauseTiming();
    ekf = aligned;  // the same prior every time: an update of a filter in steady state
    const double t = k * settings.imu_period_s;
    ekf.FeedGnss(GnssSample{t, Vec3(0.003, -0.002, -1.001), Vec3(0.01, 0.0, 0.0)});
    const ImuSample imu{t, Vec3(0.01, -0.02, 0.03), Vec3(0.05, 0.0, -9.81)};
    state.ResumeTiming();
    // FeedImu = one propagation + the due GNSS fusion; the propagation's share is subtracted in docs/sensing.md
    // from BM_EkfImuPropagation.
    const auto start = std::chrono::steady_clock::now();
    ekf.FeedImu(imu);
    const auto stop = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(stop - start).count());
    benchmark::DoNotOptimize(ekf.filter_state());
  }
  ReportPercentiles(state, &ns);
}
BENCHMARK(BM_EkfGnssUpdate);

}  // namespace
}  // namespace helitrack
