"""The studies of the library from Python: compare and robustness equal the flights they are made of."""
import json

import pytest

import helitrack
from conftest import CONFIG_DIR, PAPER

CONTROLLERS = [str(CONFIG_DIR / "controllers" / name) for name in ("mpc_backstepping_paper.yaml", "cascaded_pid.yaml")]
SHORT = {"duration_s": 16.0}


def test_compare_equals_the_flights_of_each_controller(tmp_path):
    out = tmp_path / "compare"
    report = helitrack.compare(str(PAPER), CONTROLLERS, SHORT, out_dir=str(out), jobs=2)
    assert report["out_dir"] == str(out) and not report["any_failed"]
    assert list(report["metrics"]) == ["mpc_backstepping_paper", "cascaded_pid"]
    for name, file in zip(report["metrics"], CONTROLLERS):
        alone = helitrack.simulate(helitrack.load_scenario(str(PAPER), SHORT, controller_file=file))
        assert report["metrics"][name] == alone.metrics
        with open(out / name / "summary.json") as f:
            assert json.load(f)["metrics"] == alone.metrics
    assert report["comparison"] == json.loads((out / "comparison.json").read_text())


def test_robustness_is_reproducible_and_its_nominal_sample_is_the_nominal_flight(tmp_path):
    args = dict(scales=["vehicle.mass_kg=0.9:1.1"], samples=3, seed=5, overrides=SHORT)
    one = helitrack.robustness(str(PAPER), out_dir=str(tmp_path / "a"), jobs=1, **args)
    two = helitrack.robustness(str(PAPER), out_dir=str(tmp_path / "b"), jobs=2, **args)
    assert one["summary"] == two["summary"] and one["csv"] == two["csv"]
    assert one["summary"]["samples"] == 3 and len(one["csv"].splitlines()) == 1 + 3
    # One sample with the factor range [1, 1]: the study's flight is the nominal one.
    nominal = helitrack.robustness(str(PAPER), scales=["vehicle.mass_kg=1:1"], samples=1, overrides=SHORT,
                                   out_dir=str(tmp_path / "c"))
    median = nominal["summary"]["controllers"][0]["rms_pos_error_last10s_m"]["median"]
    assert median == helitrack.simulate(helitrack.load_scenario(str(PAPER), SHORT)).metrics["rms_pos_error_last10s_m"]


def test_robustness_from_python_is_the_clis_study_for_the_same_seed(tmp_path, cli):
    import subprocess
    study = helitrack.robustness(str(PAPER), scales=["vehicle.mass_kg=0.9:1.1"], samples=2, seed=11,
                                 overrides={"duration_s": 12.0}, out_dir=str(tmp_path / "py"), jobs=1)
    r = subprocess.run([cli, "robustness", str(PAPER), "--scale", "vehicle.mass_kg=0.9:1.1", "--samples", "2",
                        "--seed", "11", "--set", "duration_s=12", "--quiet", "--jobs", "1", "--out",
                        str(tmp_path / "cli")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert study["csv"] == (tmp_path / "cli" / "robustness.csv").read_text()


def test_robustness_draws_as_the_cli_draws(tmp_path, cli):
    # --draw from Python: the CLI's study for the same seed, with the drawn azimuth as a column.
    import subprocess
    draw = "wind.gust.azimuth_rad=0:6.283185307179586"
    study = helitrack.robustness(str(PAPER), scales=[], draws=[draw], samples=2, seed=11,
                                 overrides={"duration_s": 4.0, "wind.gust.onset_s": 1.0}, out_dir=str(tmp_path / "py"),
                                 jobs=1)
    r = subprocess.run([cli, "robustness", str(PAPER), "--draw", draw, "--samples", "2", "--seed", "11", "--set",
                        "duration_s=4", "--set", "wind.gust.onset_s=1", "--quiet", "--jobs", "1", "--out",
                        str(tmp_path / "cli")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert study["csv"] == (tmp_path / "cli" / "robustness.csv").read_text()
    assert study["csv"].splitlines()[0].startswith("controller,sample,wind.gust.azimuth_rad_drawn,")
    assert study["summary"]["draws"][0]["key"] == "wind.gust.azimuth_rad"


def test_studies_reject_bad_input_with_config_error(tmp_path):
    with pytest.raises(helitrack.ConfigError, match="mass_kgg"):
        helitrack.robustness(str(PAPER), scales=["vehicle.mass_kgg=0.9:1.1"], samples=2, out_dir=str(tmp_path / "r"))
    with pytest.raises(helitrack.ConfigError, match="none.yaml"):
        helitrack.compare(str(PAPER), [str(CONFIG_DIR / "none.yaml")], out_dir=str(tmp_path / "c"))


def test_tune_equals_the_cli_and_writes_a_controller_that_loads(tmp_path, run_cli):
    # The same tuning from Python and from the CLI: the same history and the same best values; the tuned file loads.
    controller = CONTROLLERS[0]
    search = ["outer.horizontal.input_weight=1:200:log", "outer.horizontal.cost_horizon=6:14"]
    py_out = tmp_path / "py"
    report = helitrack.tune(controller, search, [str(PAPER)], budget=6, overrides={"duration_s": 12.0},
                            out_dir=str(py_out), jobs=2)
    assert report["tune"]["status"] == "finished" and report["tune"]["evaluations"] == 6
    assert report["best_values"] == report["tune"]["best"]["values"]
    cli_out = tmp_path / "cli"
    run_cli("tune", "--controller", controller, "--search", search[0], "--search", search[1], "--scenarios", PAPER,
            "--budget", "6", "--set", "duration_s=12", "--quiet", "--out", cli_out)
    assert (py_out / "history.csv").read_text() == (cli_out / "history.csv").read_text()
    tuned = helitrack.load_scenario(str(PAPER), SHORT, controller_file=str(py_out / "tuned.yaml"))
    assert tuned["controller.outer.horizontal.input_weight"] == report["best_values"][0]
    with pytest.raises(helitrack.ConfigError, match="no_such_weight"):
        helitrack.tune(controller, ["outer.horizontal.no_such_weight=1:2"], [str(PAPER)], out_dir=str(tmp_path / "x"))


def test_suite_equals_the_flights_it_is_made_of(tmp_path):
    # A two-scenario suite: each entry's metrics equal simulate() of that scenario with that controller.
    suite_dir = tmp_path / "mini_suite"
    suite_dir.mkdir()
    for name in ("paper_helix.yaml", "pirouette.yaml"):
        text = (CONFIG_DIR / "suite" / name).read_text().replace("../", str(CONFIG_DIR) + "/")
        (suite_dir / name).write_text(text)
    report = helitrack.suite(str(suite_dir), CONTROLLERS, {"duration_s": 12.0}, out_dir=str(tmp_path / "out"), jobs=2)
    assert not report["any_failed"]
    flights = report["suite"]["flights"]
    assert [(f["scenario"], f["controller"]) for f in flights] == [
        ("paper_helix", "mpc_backstepping_paper"), ("paper_helix", "cascaded_pid"),
        ("pirouette", "mpc_backstepping_paper"), ("pirouette", "cascaded_pid")]
    for f in flights:
        alone = helitrack.simulate(helitrack.load_scenario(str(suite_dir / (f["scenario"] + ".yaml")),
                                                           {"duration_s": 12.0},
                                                           controller_file=CONTROLLERS[0 if "mpc" in f["controller"] else 1]))
        assert f["metrics"] == alone.metrics
    assert report["markdown"] == (tmp_path / "out" / "suite.md").read_text()


def test_a_study_without_an_output_folder_writes_a_new_temporary_one_not_the_working_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    report = helitrack.compare(str(PAPER), CONTROLLERS[:1], {"duration_s": 1.0}, jobs=1)
    assert list(tmp_path.iterdir()) == []  # nothing in the working folder
    written = __import__("pathlib").Path(report["out_dir"])
    assert written.is_dir() and (written / "comparison.json").is_file()
    assert written.resolve().parent != tmp_path.resolve()


def test_a_negative_number_of_jobs_is_refused(tmp_path):
    with pytest.raises(ValueError, match="jobs must be 0"):
        helitrack.compare(str(PAPER), CONTROLLERS[:1], {"duration_s": 1.0}, out_dir=str(tmp_path / "c"), jobs=-1)


# The CLI's work limits hold from Python too (README, "Work limits"): refused at once, naming the key and the
# argument that lifts them; nothing written.
@pytest.mark.parametrize("overrides,key", [({"duration_s": 1e9}, "duration_s"),
                                           ({"plant.step_s": 1e-9, "controller.inner.sample_time_s": 0.005},
                                            "plant.step_s")])
def test_simulate_refuses_work_beyond_the_limits(overrides, key):
    scenario = helitrack.load_scenario(str(PAPER), overrides)
    with pytest.raises(helitrack.ConfigError, match=key) as error:
        helitrack.simulate(scenario)
    assert "allow_large_work=True" in str(error.value)


def test_the_studies_refuse_work_beyond_the_limits(tmp_path):
    huge = {"duration_s": 1e9}
    with pytest.raises(helitrack.ConfigError, match="duration_s"):
        helitrack.compare(str(PAPER), CONTROLLERS[:1], huge, out_dir=str(tmp_path / "c"))
    with pytest.raises(helitrack.ConfigError, match="samples 1000000000"):
        helitrack.robustness(str(PAPER), scales=["vehicle.mass_kg=0.9:1.1"], samples=10**9,
                             out_dir=str(tmp_path / "r"))
    with pytest.raises(helitrack.ConfigError, match="samples must be >= 1"):
        helitrack.robustness(str(PAPER), scales=["vehicle.mass_kg=0.9:1.1"], samples=0, out_dir=str(tmp_path / "r"))
    with pytest.raises(helitrack.ConfigError, match="duration_s"):
        helitrack.tune(CONTROLLERS[1], ["position_p[0]=0.5:2"], [str(PAPER)], budget=4, overrides=huge,
                       out_dir=str(tmp_path / "t"))
    assert list(tmp_path.iterdir()) == []


def test_a_python_sink_sees_every_nth_sample_of_the_flight_as_it_is_flown():
    scenario = helitrack.load_scenario(str(PAPER), {"duration_s": 1.0})
    rows = []
    result = helitrack.simulate(scenario, on_sample=rows.append, every=10)
    times = result["t_s"]
    assert len(rows) == (len(times) + 9) // 10
    for k, row in enumerate(rows):
        assert row["t_s"] == times[10 * k] and row["x_m"] == result["x_m"][10 * k]
        assert set(row) >= {"t_s", "x_m", "T_M_N", "pos_error_m", "saturated", "status"}

    def failing(row):
        raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        helitrack.simulate(scenario, on_sample=failing)
    with pytest.raises(ValueError, match="every"):
        helitrack.simulate(scenario, on_sample=rows.append, every=0)
