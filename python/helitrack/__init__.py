"""helitrack: trajectory tracking for small unmanned helicopters, the C++ library in Python.

The compiled module ``helitrack._helitrack`` (pybind11) holds the library; this package re-exports it and adds the
pure-Python conveniences (scenarios from dicts, pandas DataFrames). Units SI, angles in radians, NED inertial frame,
body x forward / y right / z down. See docs/python.md.

    import helitrack
    scenario = helitrack.load_scenario("config/paper_helix.yaml", {"duration_s": 20.0})
    result = helitrack.simulate(scenario)
    result.metrics["rms_pos_error_last10s_m"], result["x_m"]
"""
import json as _json
import os as _os

from . import _helitrack
from ._helitrack import *  # noqa: F401,F403
from ._helitrack import ConfigError, Scenario, SimulationResult, __version__  # noqa: F401

__all__ = [name for name in dir(_helitrack) if not name.startswith("_")] + [
    "scenario_from_dict",
    "to_dataframe",
]


def _jsonable(value):
    """NumPy arrays and scalars as plain Python values, for json.dumps."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot use a value of type {type(value).__name__} in a scenario")


def scenario_from_dict(settings, base_dir=None, name="scenario", overrides=None):
    """Builds a Scenario from a dict shaped like a scenario file.

    settings: the scenario's sections, e.g. {"duration_s": 10.0, "vehicle": {"file": "vehicles/xcell60.yaml"},
    "controller": {"file": "controllers/mpc_backstepping_paper.yaml"}, "trajectory": {"type": "hover"}}; values
    may be NumPy arrays. base_dir: the folder the "file" entries are relative to (default: the current folder).
    name: the scenario's name (a "name" key in settings wins). overrides: as for load_scenario.
    Raises ConfigError naming the first bad key.
    """
    if not isinstance(settings, dict):
        raise TypeError(f"settings: expected a dict, got {type(settings).__name__}")
    text = _json.dumps(settings, default=_jsonable, allow_nan=False)
    return _helitrack._scenario_from_text(text, _os.fspath(base_dir) if base_dir is not None else ".", name,
                                          overrides)


Scenario.from_dict = staticmethod(scenario_from_dict)


def to_dataframe(result):
    """The time series of a SimulationResult as a pandas DataFrame, one row per controller sample, with the
    columns of timeseries.csv (t_s, x_m, ..., status). Needs pandas."""
    try:
        import pandas
    except ImportError as error:  # pragma: no cover - depends on the installation
        raise ImportError("SimulationResult.to_dataframe() needs pandas (Debian: python3-pandas)") from error
    series = result.timeseries
    return pandas.DataFrame({name: series[name] for name in SimulationResult.columns})


SimulationResult.to_dataframe = to_dataframe
