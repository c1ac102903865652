"""Every notebook in notebooks/ runs top to bottom at its quick size (SPIKING_OBS_QUICK=1).

Notebooks are stored without outputs; this executes a copy in memory and fails on any cell error.
"""

import os
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("*.ipynb"))


@pytest.mark.timeout(300)
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, monkeypatch, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        f"{path.name} is stored with outputs; clear them"
    monkeypatch.setenv("SPIKING_OBS_QUICK", "1")
    monkeypatch.setenv("SPIKING_OBS_TARGET", "numpy")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    client = nbclient.NotebookClient(nb, timeout=240, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    assert os.environ["SPIKING_OBS_QUICK"] == "1"
