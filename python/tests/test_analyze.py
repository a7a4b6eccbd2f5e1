"""helitrack.analyze: the margins at hover trim from Python, the measured and the linear model's, as the CLI writes
them (docs/margins.md)."""
import json
import subprocess

import pytest

import helitrack
from conftest import CONFIG_DIR

HOVER = CONFIG_DIR / "analysis" / "hover_paper.yaml"
SHORT = dict(breaks=["actuator.tilt_lon_rad"], from_hz=0.3, to_hz=20.0, sweep_s=40.0)


def test_the_linear_and_the_measured_tilt_loop_agree_and_the_loop_is_stable(tmp_path):
    doc = helitrack.analyze(str(HOVER), out_dir=str(tmp_path / "a"), **SHORT)
    (loop,) = doc["loops"]
    measured, linear = loop["margins"], loop["linear"]["margins"]
    # The paper's MPC + backstepping: 74 deg at 3.2 Hz (docs/margins.md), measured and linear within 5 deg.
    assert abs(measured["phase_margin_deg"] - linear["phase_margin_deg"]) < 5.0
    assert 60.0 < linear["phase_margin_deg"] < 90.0
    assert loop["linear"]["against_measurement"]["max_db"] < 1.0
    assert all(abs(complex(*p["z"])) < 1.0 for p in doc["linear_model"]["poles"])
    # All four actuator channels at once: the multiloop disk margin is at most each channel's own (1.15 for the
    # tilt loops, docs/margins.md) and at least the coupled one.
    vector = doc["linear_model"]["actuator_vector"]
    assert vector["coupled_disk_alpha"] <= vector["disk_alpha"] <= min(vector["loop_at_a_time_disk_alpha"]) + 1e-9
    assert 1.0 < vector["disk_alpha"] < 1.3
    assert doc["out_dir"] == str(tmp_path / "a")
    on_disk = json.loads((tmp_path / "a" / "analysis.json").read_text())
    assert on_disk["loops"][0]["linear"]["margins"] == linear


def _same(a, b):
    """Equal documents, numbers to 1e-12 relative: the Python process may resolve libm's atan2 to another build of it
    (seen: the last digit of a phase difference)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-12, abs=1e-300)
    return a == b


def test_python_writes_what_the_cli_writes(tmp_path, cli):
    doc = helitrack.analyze(str(HOVER), out_dir=str(tmp_path / "py"), **SHORT)
    subprocess.run([cli, "analyze", str(HOVER), "--break", "actuator.tilt_lon_rad", "--from", "0.3", "--to", "20",
                    "--sweep", "40", "--quiet", "--out", str(tmp_path / "cli")], check=True)
    by_cli = json.loads((tmp_path / "cli" / "analysis.json").read_text())
    assert _same(by_cli["loops"], doc["loops"]) and _same(by_cli["linear_model"], doc["linear_model"])


def test_an_unknown_break_point_is_refused_naming_it(tmp_path):
    with pytest.raises(helitrack.ConfigError, match="reference.north_m"):
        helitrack.analyze(str(HOVER), breaks=["reference.north_m"], out_dir=str(tmp_path / "x"))
    assert not (tmp_path / "x").exists()
