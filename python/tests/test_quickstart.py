"""examples/python/quickstart.py without --out: the figure goes to a new temporary folder, which it prints, and
nothing into the working folder (it used to write quickstart_position.png wherever it was started, the repository
included). ctest's python_example_quickstart runs it with --out."""
import os
import pathlib
import subprocess
import sys

from conftest import SOURCE_DIR

QUICKSTART = SOURCE_DIR / "examples" / "python" / "quickstart.py"


def test_quickstart_without_out_writes_into_a_new_temporary_folder(tmp_path):
    cwd, tmp = tmp_path / "cwd", tmp_path / "tmp"
    cwd.mkdir()
    tmp.mkdir()
    # The module's folder made absolute, as the example runs in another folder; TMPDIR keeps its folder in tmp_path.
    paths = [str(pathlib.Path(p).resolve()) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env = dict(os.environ, TMPDIR=str(tmp), PYTHONPATH=os.pathsep.join(paths), MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(QUICKSTART), "--duration", "16"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert list(cwd.iterdir()) == []
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith("figure: ") and "temporary folder" in last, last
    figure = pathlib.Path(last.split()[1])
    assert figure.is_file() and figure.stat().st_size > 1000
    assert figure.parent.parent == tmp and figure.parent.name.startswith("helitrack_quickstart_")
