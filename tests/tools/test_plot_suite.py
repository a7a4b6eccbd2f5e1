"""tools/plot_suite.py on a small suite result: the figures are written, bad input is named."""
import json
import os
import subprocess
import sys

import pytest

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "plot_suite.py")


def flight(scenario, controller, rms, gust):
    cost = {"rms_from_trim_rad": 0.01, "travel_rad_per_s": 0.2, "on_limit_fraction": 0.1}
    return {"scenario": scenario, "controller": controller,
            "metrics": {"rms_pos_error_m": rms, "max_pos_error_m": 3 * rms,
                        "max_pos_error_after_gust_m": 0.3 if gust else None,
                        "recovery_time_s": 1.0 if gust else None, "failed": False,
                        "input_cost": {"a": cost, "b": cost,
                                       "T_M": {"rms_from_trim_N": 1.0, "travel_N_per_s": 5.0, "on_limit_fraction": 0},
                                       "T_T": {"rms_from_trim_N": 0.1, "travel_N_per_s": 2.0,
                                               "on_limit_fraction": 0}}}}


def run(directory):
    return subprocess.run([sys.executable, TOOL, str(directory)], capture_output=True, text=True)


def test_writes_both_figures_for_a_small_suite(tmp_path):
    suite = {"flights": [flight("helix", "paper", 0.05, True), flight("helix", "pid", 0.02, True),
                         flight("orbit", "paper", 0.1, False), flight("orbit", "pid", 0.0, False)]}
    (tmp_path / "suite.json").write_text(json.dumps(suite))
    result = run(tmp_path)
    assert result.returncode == 0, result.stderr
    for name in ("suite_tracking", "suite_cost"):
        for ext in ("png", "pdf"):
            path = tmp_path / f"{name}.{ext}"
            assert path.is_file() and path.stat().st_size > 1000, path


def test_missing_result_is_named(tmp_path):
    result = run(tmp_path)
    assert result.returncode != 0
    assert "suite.json" in result.stderr


def test_empty_suite_is_refused(tmp_path):
    (tmp_path / "suite.json").write_text(json.dumps({"flights": []}))
    result = run(tmp_path)
    assert result.returncode != 0
    assert "no flights" in result.stderr


if __name__ == "__main__":
    sys.exit(pytest.main([__file__]))
