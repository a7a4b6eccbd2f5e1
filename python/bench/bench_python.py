"""Costs of using helitrack from Python (docs/python.md): the per-call overhead of a controller step called from
Python against the same step in C++, a Python controller flown by the C++ simulator, and a 40 s flight from Python
against the CLI. Writes JSON. Medians of repeated measurements of CPU time (time.process_time, and the children's
user time for the CLI); the C++ step times are the simulator's own wall-clock measurement of each step.

    PYTHONPATH=build/python /usr/bin/python3 python/bench/bench_python.py --cli build/bin/helitrack \
        --out build/python/bench.json
"""
import argparse
import json
import pathlib
import os
import platform
import resource
import statistics
import subprocess
import tempfile
import time

import helitrack

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAPER = ROOT / "config" / "paper_helix.yaml"


class Delegating(helitrack.TrackingController):
    """A Python controller that forwards to a C++ one: the trampoline's cost alone."""

    def __init__(self, inner):
        super().__init__()
        self.inner = inner

    def sample_period(self):
        return self.inner.sample_period()

    def reset(self):
        self.inner.reset()

    def step(self, measurement, reference):
        return self.inner.step(measurement, reference)


def median_time(function, repeats):
    """Median CPU time [s] of this process and its children (the machine may be shared: wall time is inflated by
    the load, CPU time much less)."""
    times = []
    for _ in range(repeats):
        start = time.process_time() + resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
        function()
        times.append(time.process_time() + resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - start)
    return statistics.median(times)


def controller_step_from_python(calls, repeats):
    """The paper's controller stepped from a Python loop along its own closed-loop trajectory's first sample."""
    scenario = helitrack.load_scenario(str(PAPER))
    controller, trajectory = scenario.make_controller(), scenario.make_trajectory()
    measurement = helitrack.measure_state(scenario.initial_state)
    reference = trajectory.sample(0.0)
    controller.reset()

    def loop():
        for _ in range(calls):
            controller.step(measurement, reference)

    def empty_loop():
        for _ in range(calls):
            controller.sample_period()

    def cpp_loop():
        helitrack._helitrack._step_loop(controller, measurement, reference, calls)

    return {"calls": calls,
            "step_from_python_cpu_us": 1e6 * median_time(loop, repeats) / calls,
            "step_from_cpp_loop_cpu_us": 1e6 * median_time(cpp_loop, repeats) / calls,
            "trivial_call_from_python_cpu_us": 1e6 * median_time(empty_loop, repeats) / calls}


def flights(repeats, cli):
    scenario = helitrack.load_scenario(str(PAPER))
    results = {}
    runs = []

    def fly():
        runs.append(helitrack.simulate(scenario))

    results["flight_40s_python_cpu_s"] = median_time(fly, repeats)
    results["samples"] = len(runs[-1])
    results["controller_step_cpp_us_p50"] = statistics.median(r.timing["controller_step_us_p50"] for r in runs)
    # The mean counts the outer-loop MPC solve every Delta t / inner period steps, as a loop of step() calls does.
    results["controller_step_cpp_us_mean"] = statistics.median(float(r.controller_step_us.mean()) for r in runs)
    results["flight_40s_cpp_loop_wall_s"] = statistics.median(r.timing["wall_s"] for r in runs)

    python_runs = []

    def fly_python_controller():
        python_runs.append(helitrack.simulate(scenario, Delegating(scenario.make_controller())))

    results["flight_40s_python_controller_cpu_s"] = median_time(fly_python_controller, repeats)
    assert python_runs[-1].metrics == runs[-1].metrics
    results["python_controller_overhead_per_step_us"] = 1e6 * (
        results["flight_40s_python_controller_cpu_s"] - results["flight_40s_python_cpu_s"]) / results["samples"]
    if cli:
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "run"
            results["flight_40s_cli_process_cpu_s"] = median_time(
                lambda: subprocess.run([cli, "run", str(PAPER), "--out", str(out), "--quiet"], check=True), repeats)
            with open(out / "summary.json") as f:
                results["flight_40s_cli_loop_wall_s"] = json.load(f)["timing"]["wall_s"]
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("python-bench.json"))
    parser.add_argument("--cli", help="the helitrack CLI, for the flight from the command line")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args()
    report = {"machine": {"python": platform.python_version(), "helitrack": helitrack.__version__,
                          "cpus": os.cpu_count(), "load_average": os.getloadavg()}}
    report["controller_step"] = controller_step_from_python(args.calls, args.repeats)
    report["flight"] = flights(args.repeats, args.cli)
    step = report["controller_step"]
    step["overhead_per_call_us"] = step["step_from_python_cpu_us"] - step["step_from_cpp_loop_cpu_us"]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
