"""The tour notebook executed as ctest's python_notebook_helitrack_tour executes it (nbconvert's preprocessor, kernel
`python3`, in examples/python, with the environment of the run: MPLBACKEND=Agg under ctest): every cell runs and
every cell that draws a figure embeds it as a PNG. The notebook once forced the Agg backend, which ran headless but
left the executed notebook without a single image; ctest's own notebook test only checks that the cells run."""
import os
import pathlib

import pytest

from conftest import SOURCE_DIR

nbformat = pytest.importorskip("nbformat")
ExecutePreprocessor = pytest.importorskip("nbconvert.preprocessors").ExecutePreprocessor

NOTEBOOK = SOURCE_DIR / "examples" / "python" / "helitrack_tour.ipynb"


def test_tour_notebook_embeds_every_figure_it_draws(monkeypatch):
    # The kernel runs in examples/python: a relative PYTHONPATH (build/python, as conftest's command by hand gives
    # it) is made absolute so that it still finds the module.
    paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(str(pathlib.Path(p).resolve()) for p in paths))
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    ExecutePreprocessor(timeout=300, kernel_name="python3").preprocess(
        notebook, {"metadata": {"path": str(NOTEBOOK.parent)}})
    drawing = [cell for cell in notebook.cells if cell.cell_type == "code" and "plt.subplots(" in cell.source]
    assert len(drawing) == 2  # the paper's flight, the Python PD against the paper's controller
    for cell in drawing:
        images = [out for out in cell.outputs if "image/png" in out.get("data", {})]
        assert len(images) == 1, cell.source.splitlines()[0]
