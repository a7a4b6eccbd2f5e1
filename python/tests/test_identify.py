"""helitrack.identify: the vehicle's parameters from its sensor logs, from Python, as the CLI writes them
(docs/identification.md)."""
import json
import subprocess

import pytest

import helitrack
from conftest import CONFIG_DIR

CHIRPS = CONFIG_DIR / "identify" / "hover_chirps_rtk.yaml"
XCELL = CONFIG_DIR / "vehicles" / "xcell60.yaml"


@pytest.fixture(scope="module")
def chirp_log(tmp_path_factory, cli):
    folder = tmp_path_factory.mktemp("chirps")
    subprocess.run([cli, "run", str(CHIRPS), "--sensor-log", "--quiet", "--out", str(folder / "flight")], check=True)
    return folder / "flight" / "sensor_log"


def _same(a, b):
    """Equal documents, numbers to 1e-9 relative (the Python process may resolve libm to another build)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-9, abs=1e-300)
    return a == b


def test_identifies_the_unknown_vehicle_as_the_cli_does(tmp_path, cli, chirp_log):
    doc = helitrack.identify([str(chirp_log)], vehicle_file=str(XCELL), out_dir=str(tmp_path / "py"))
    estimates = {p["key"]: p["estimate"] for p in doc["parameters"]}
    # config/identify/unknown_vehicle.yaml: Izz 0.378, hub stiffness 35.1 (the X-Cell start: 0.28, 52).
    assert estimates["inertia_diag_kgm2[2]"] == pytest.approx(0.378, rel=0.02)
    assert estimates["hub_stiffness_nm_per_rad"] == pytest.approx(35.1, rel=0.05)
    assert doc["out_dir"] == str(tmp_path / "py")
    subprocess.run([cli, "identify", str(chirp_log), "--vehicle", str(XCELL), "--quiet", "--out", str(tmp_path / "cli")],
                   check=True)
    by_cli = json.loads((tmp_path / "cli" / "identify.json").read_text())
    assert _same(by_cli["parameters"], doc["parameters"]) and _same(by_cli["responses"], doc["responses"])
    assert (tmp_path / "py" / "vehicle.yaml").read_text() == (tmp_path / "cli" / "vehicle.yaml").read_text()


def test_an_unknown_parameter_is_refused_naming_it(tmp_path, chirp_log):
    with pytest.raises(helitrack.ConfigError, match="inertia_xx"):
        helitrack.identify([str(chirp_log)], vehicle_file=str(XCELL), parameters=["inertia_xx"],
                           out_dir=str(tmp_path / "x"))
    assert not (tmp_path / "x").exists()
