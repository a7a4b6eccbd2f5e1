// The linear model of the closed loop (docs/margins.md, "The linear model"): the four actuator loop breaks at 200
// frequencies each (target: under 50 ms), the linearisation itself (a 5 s settling flight and the controller's
// central differences), and, as the peer measured in the same run, one break measured by analyze's default sweep on
// the nonlinear loop (a 126 s flight and its spectra).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "helitrack/analysis/linear_loop.hpp"
#include "helitrack/analysis/loop_break.hpp"
#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/scenario_io.hpp"

namespace helitrack::analysis {
namespace {

io::Scenario Hover() {
  return HoverOperatingPoint(io::LoadScenario(std::string(HELITRACK_SOURCE_DIR) + "/config/analysis/hover_paper.yaml"));
}

void BM_LinearFourBreaksAt200Frequencies(benchmark::State& state) {
  const LinearLoop loop = LineariseLoop(Hover());
  const std::vector<double> f = LogFrequencies(0.05, 20.0, 200);
  for (auto _ : state) {
    for (int channel = 0; channel < 4; ++channel) benchmark::DoNotOptimize(BrokenLoopResponse(loop, channel, f));
  }
}
BENCHMARK(BM_LinearFourBreaksAt200Frequencies)->Unit(benchmark::kMillisecond);

void BM_LineariseLoop(benchmark::State& state) {
  const io::Scenario hover = Hover();
  for (auto _ : state) benchmark::DoNotOptimize(LineariseLoop(hover));
}
BENCHMARK(BM_LineariseLoop)->Unit(benchmark::kMillisecond);

void BM_SweepOneBreakOnTheNonlinearLoop(benchmark::State& state) {
  io::Scenario hover = Hover();
  hover.simulation.duration_s = 126.0;
  SweepSettings sweep;
  sweep.point = InjectionPoint::kActuatorTiltLon;
  sweep.chirp.magnitude = DefaultChirpMagnitude(sweep.point);
  sweep.chirp.start_frequency_hz = 0.05;
  sweep.chirp.stop_frequency_hz = 20.0;
  sweep.chirp.sweep_s = 120.0;
  sweep.chirp.start_time_s = 5.0;
  for (auto _ : state) benchmark::DoNotOptimize(MeasureLoopBreak(hover, sweep));
}
BENCHMARK(BM_SweepOneBreakOnTheNonlinearLoop)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace helitrack::analysis
