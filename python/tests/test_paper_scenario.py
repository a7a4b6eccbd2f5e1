"""The paper's scenario flown from Python equals `helitrack run` of the same build: the summary.json metrics to the
last digit, the resolved scenario, and the time series to the precision the CSV prints."""
import csv
import json

import numpy as np
import pytest

import helitrack
from conftest import PAPER

# Digits of each CSV column (io::WriteTimeseriesCsv): t_s {:.4f}, wind {:.6g}, the other numbers {:.9g}.
CSV_RELATIVE = {"wind_x_mps": 1e-5, "wind_y_mps": 1e-5, "wind_z_mps": 1e-5}


@pytest.fixture(scope="module")
def paper_runs(run_cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "run"
    run_cli("run", PAPER, "--out", out, "--quiet")
    with open(out / "summary.json") as f:
        summary = json.load(f)
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    result = helitrack.simulate(helitrack.load_scenario(str(PAPER)))
    return summary, rows, result


def test_metrics_equal_the_cli_to_the_last_digit(paper_runs):
    summary, _, result = paper_runs
    assert result.metrics == summary["metrics"]
    assert not result.failed
    # The paper's figures of merit are there and not trivially zero.
    assert 0.0 < result.metrics["rms_pos_error_last10s_m"] < 0.5
    assert result.metrics["max_pos_error_after_gust_m"] is not None
    # The peak against the lower bound no controller can beat (docs/gust-bound.md): at least 1.
    assert result.metrics["gust_peak_ratio"] >= 1.0
    assert result.metrics["gust_peak_bound_m"] > 0.0


def test_resolved_scenario_and_summary_equal_the_cli(paper_runs):
    summary, _, result = paper_runs
    mine = result.summary
    assert mine["scenario"] == summary["scenario"]
    assert mine["samples"] == summary["samples"] == len(result)
    assert mine["failure_reason"] == summary["failure_reason"]
    assert set(mine["timing"]) == set(summary["timing"])


def test_columns_are_those_of_timeseries_csv(paper_runs):
    _, rows, result = paper_runs
    assert list(helitrack.SimulationResult.columns) == rows[0]
    assert len(rows) - 1 == len(result)


def test_time_series_equal_the_csv_to_its_printed_digits(paper_runs):
    _, rows, result = paper_runs
    header, body = rows[0], rows[1:]
    for j, name in enumerate(header):
        column = [row[j] for row in body]
        mine = result[name]
        assert mine.shape == (len(body),), name
        if name == "status":
            assert list(mine) == column
            continue
        printed = np.array(column, dtype=float)
        if name == "t_s":
            np.testing.assert_allclose(mine, printed, rtol=0, atol=5e-5, err_msg=name)
        elif name == "saturated":
            np.testing.assert_array_equal(mine, printed.astype(np.int64), err_msg=name)
        else:
            rtol = CSV_RELATIVE.get(name, 1e-8)
            np.testing.assert_allclose(mine, printed, rtol=rtol, atol=1e-300, err_msg=name)


def test_overrides_equal_the_cli_set(run_cli, tmp_path):
    out = tmp_path / "run"
    sets = {"duration_s": 12.0, "vehicle.mass_kg": 9.0, "controller.outer.sample_time_s": 0.1,
            "plant.fidelity": "full"}
    args = [x for key, value in sets.items() for x in ("--set", f"{key}={value}")]
    run_cli("run", PAPER, "--out", out, "--quiet", *args)
    with open(out / "summary.json") as f:
        summary = json.load(f)
    result = helitrack.simulate(helitrack.load_scenario(str(PAPER), sets))
    assert result.metrics == summary["metrics"]
    assert result.summary["scenario"] == summary["scenario"]


def test_dataframe_has_the_columns_and_rows(paper_runs):
    pandas = pytest.importorskip("pandas")
    _, _, result = paper_runs
    frame = result.to_dataframe()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == list(helitrack.SimulationResult.columns)
    assert len(frame) == len(result)
    np.testing.assert_array_equal(frame["pos_error_m"].to_numpy(), result["pos_error_m"])
