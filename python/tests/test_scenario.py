"""Scenarios from Python: settings read and changed by the dotted keys of --set, scenarios built from dicts, and
bad input as helitrack.ConfigError (the C++ one-line message naming the key), never a crash."""
import copy

import numpy as np
import pytest

import helitrack
from conftest import CONFIG_DIR, PAPER


def test_get_reads_resolved_settings_by_dotted_key():
    s = helitrack.load_scenario(str(PAPER))
    assert s["vehicle.mass_kg"] == 8.2
    assert s.get("duration_s") == 40.0
    assert s["initial_state.position_ned_m"] == [1.5, 0.0, -1.0]
    assert s["controller.outer.sample_time_s"] == 0.1
    assert "vehicle.mass_kg" in s.keys() and "wind.gust.onset_s" in s.keys()
    assert s.name == "paper_helix" and s.duration_s == 40.0
    assert s.vehicle.mass_kg == 8.2


def test_set_re_resolves_like_the_cli_set():
    s = helitrack.load_scenario(str(PAPER))
    s["vehicle.mass_kg"] = 9.1
    s.set("duration_s", 12.5)
    s["initial_state.euler_rad"] = np.array([0.0, 0.1, 0.5])
    s["plant.fidelity"] = "full"
    s["wind.gust.enabled"] = False
    assert s["vehicle.mass_kg"] == 9.1 and s.vehicle.mass_kg == 9.1
    assert s.duration_s == 12.5
    assert s["initial_state.euler_rad"] == [0.0, 0.1, 0.5]
    assert s.plant_options.force_model == helitrack.ForceModel.full
    assert s["wind.gust.enabled"] is False
    # Setting a key again replaces its earlier value; the order of the others is kept.
    s["vehicle.mass_kg"] = 8.0
    assert s.overrides == ["duration_s=12.5", "initial_state.euler_rad=[0.0, 0.1, 0.5]", "plant.fidelity=full",
                           "wind.gust.enabled=false", "vehicle.mass_kg=8.0"]
    assert helitrack.load_scenario(str(PAPER), s.overrides).to_dict() == s.to_dict()


def test_numbers_round_trip_exactly():
    s = helitrack.load_scenario(str(PAPER))
    for value in (0.1, 1.0 / 3.0, 8.200000000000001, 1e-05):
        s["trajectory.angular_rate_radps"] = value
        assert s["trajectory.angular_rate_radps"] == value


def test_copies_are_independent():
    s = helitrack.load_scenario(str(PAPER))
    t = s.copy()
    u = copy.deepcopy(s)
    t["vehicle.mass_kg"] = 9.0
    assert s["vehicle.mass_kg"] == 8.2 and u["vehicle.mass_kg"] == 8.2 and t["vehicle.mass_kg"] == 9.0


def test_scenario_from_its_resolved_dict_flies_the_same():
    """to_dict() holds every setting used: a scenario built from it (without the file references) is the same."""
    s = helitrack.load_scenario(str(PAPER), {"duration_s": 16.0})
    settings = s.to_dict()
    del settings["vehicle"]["file"], settings["controller"]["file"]
    rebuilt = helitrack.scenario_from_dict(settings)
    assert rebuilt.to_dict() == {k: v for k, v in settings.items()} | {
        "vehicle": settings["vehicle"], "controller": settings["controller"]}
    assert helitrack.simulate(rebuilt).metrics == helitrack.simulate(s).metrics


def test_scenario_from_dict_resolves_files_against_base_dir():
    settings = {"vehicle": {"file": "vehicles/xcell60.yaml", "mass_kg": 9.0},
                "controller": {"file": "controllers/cascaded_pid.yaml"}, "duration_s": np.float64(5.0),
                "initial_state": {"position_ned_m": np.array([1.0, 0.0, -1.0])}}
    s = helitrack.Scenario.from_dict(settings, base_dir=CONFIG_DIR, name="pid")
    assert s.name == "pid" and s["vehicle.mass_kg"] == 9.0 and s["controller.type"] == "cascaded_pid"
    assert s["initial_state.position_ned_m"] == [1.0, 0.0, -1.0]
    with pytest.raises(helitrack.ConfigError, match="vehicle.file"):
        helitrack.scenario_from_dict(settings)  # relative to the current folder: not found


@pytest.mark.parametrize("overrides, key", [
    ({"vehicle.mass_kgg": 9.0}, "vehicle.mass_kgg"),
    (["controller.outer.horizon=3"], "controller.outer.horizon"),
    ({"duration_s": "soon"}, "duration_s"),
    ({"vehicle.mass_kg": -1.0}, "mass_kg"),
    ({"trajectory.type": "spiral"}, "trajectory.type"),
    ({"initial_state.position_ned_m": [1.0, 2.0]}, "initial_state.position_ned_m"),
])
def test_bad_settings_raise_config_error_naming_the_key(overrides, key):
    with pytest.raises(helitrack.ConfigError, match=key.replace(".", r"\.")):
        helitrack.load_scenario(str(PAPER), overrides)


def test_a_bad_set_leaves_the_scenario_unchanged():
    s = helitrack.load_scenario(str(PAPER))
    before = s.to_dict()
    with pytest.raises(helitrack.ConfigError, match=r"vehicle\.mass_kgg"):
        s["vehicle.mass_kgg"] = 9.0
    with pytest.raises(helitrack.ConfigError, match=r"duration_s"):
        s["duration_s"] = -1.0
    with pytest.raises(helitrack.ConfigError, match=r"vehicle\.mass_kg"):
        s["vehicle.mass_kg"] = {"a": 1}
    assert s.to_dict() == before and s.overrides == []
    assert isinstance(helitrack.ConfigError("x"), ValueError)


def test_unknown_key_on_read_and_missing_files_raise_config_error():
    s = helitrack.load_scenario(str(PAPER))
    with pytest.raises(helitrack.ConfigError, match=r"no setting 'vehicle\.mass'.*mass_kg"):
        s["vehicle.mass"]
    with pytest.raises(helitrack.ConfigError, match="no_such.yaml"):
        helitrack.load_scenario(str(CONFIG_DIR / "no_such.yaml"))
    with pytest.raises(helitrack.ConfigError, match="controllers/none.yaml"):
        helitrack.load_scenario(str(PAPER), controller_file=str(CONFIG_DIR / "controllers" / "none.yaml"))
    with pytest.raises(TypeError, match="overrides"):
        helitrack.load_scenario(str(PAPER), "duration_s=3")


def test_controller_file_replaces_the_controller_section():
    s = helitrack.load_scenario(str(PAPER), controller_file=str(CONFIG_DIR / "controllers" / "cascaded_pid.yaml"))
    assert s["controller.type"] == "cascaded_pid"
