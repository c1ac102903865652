"""The notebook gallery (``make notebooks``) and ``make lab``, without starting a server.

The real notebooks' gallery is checked in test_notebooks.py, from the executions made there (each
notebook runs once per session); here the builder runs on two tiny notebooks, one of which fails.
"""

import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from spiking_obs.runner.gallery import NotebookError, figures, main, make_gallery

ROOT = Path(__file__).resolve().parents[2]

TINY = """import json, os, spiking_obs
import matplotlib.pyplot as plt
plt.plot([0, 1], [1, 0])
print("ENV" + json.dumps({"quick": os.environ["SPIKING_OBS_QUICK"],
                          "target": os.environ["SPIKING_OBS_TARGET"],
                          "package": spiking_obs.__file__}))"""


def _notebook(path: Path, *cells):
    nbformat = pytest.importorskip("nbformat")
    v4 = nbformat.v4
    nb = v4.new_notebook(cells=[v4.new_markdown_cell(c[2:]) if c.startswith("# ")
                                else v4.new_code_cell(c) for c in cells])
    nbformat.write(nb, path)


@pytest.mark.timeout(120)
def test_gallery_renders_each_notebook_and_marks_a_failure(tmp_path):
    pytest.importorskip("nbclient")
    pytest.importorskip("nbconvert")
    src, out = tmp_path / "nbs", tmp_path / "out"
    src.mkdir()
    _notebook(src / "a_tiny.ipynb", "# # A tiny notebook", TINY)
    _notebook(src / "b_broken.ipynb", "# # Broken", "x = 1", "1 / 0")
    lines = []
    index, executed = make_gallery(src, out, quick=False, target="numpy", log=lines.append)

    tiny, broken = executed
    env = json.loads(next(o["text"] for o in tiny.notebook.cells[1].outputs
                          if o.get("output_type") == "stream").split("ENV", 1)[1])
    # the paper size and the target reach the kernel, which imports the caller's package
    assert env["quick"] == "0" and env["target"] == "numpy"
    assert Path(env["package"]).resolve().parent == (ROOT / "spiking_obs").resolve()
    assert broken.notebook is None
    assert "b_broken: cell 3 of 3 raised ZeroDivisionError" in broken.error
    assert lines[1].startswith("b_broken: FAILED")

    page = index.read_text()
    assert '<a href="a_tiny.html"><img src="a_tiny.png"' in page and "A tiny notebook" in page
    assert "failed: notebook b_broken" in page and 'href="b_broken.html"' not in page
    png = (out / "a_tiny.png").read_bytes()
    assert png.startswith(b"\x89PNG") and png == figures(tiny.notebook)[0]
    assert "data:image/png;base64" in (out / "a_tiny.html").read_text()
    assert not (out / "b_broken.html").exists()
    record = json.loads((out / "gallery.json").read_text())
    assert record["quick"] is False and record["codegen_target"] == "numpy"
    assert record["notebooks"]["a_tiny"]["figures"] == 1


def test_gallery_command_line(tmp_path, capsys, monkeypatch):
    assert main(["--notebooks", str(tmp_path), "--out", str(tmp_path / "o")]) == 1
    assert "no *.ipynb" in capsys.readouterr().err
    seen = {}

    def fake(notebook_dir, out_dir, quick, target, log):
        seen.update(quick=quick, target=target)
        return Path(out_dir) / "index.html", [type("E", (), {"error": "boom"})()]

    monkeypatch.setattr("spiking_obs.runner.gallery.make_gallery", fake)
    assert main(["--paper", "--target", "numpy", "--out", str(tmp_path)]) == 1
    assert seen == {"quick": False, "target": "numpy"}
    with pytest.raises(NotebookError, match="target"):
        from spiking_obs.runner.gallery import notebook_env
        notebook_env(target="cpp_standalone")


def _make(*args, cwd=ROOT):
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    return subprocess.run(["make", *args], cwd=cwd, capture_output=True, text=True, check=True)


def test_make_lab_and_notebooks_dry_run():
    lab = _make("-n", "lab", "VENV=/nonexistent/venv").stdout
    assert "pip install --quiet -e '.[test,notebooks]'" in lab
    assert "ipykernel install --sys-prefix --name spiking-obs" in lab
    assert "-m jupyter lab --notebook-dir=notebooks" in lab
    quick = _make("-n", "notebooks", "VENV=/nonexistent/venv").stdout
    paper = _make("-n", "notebooks", "VENV=/nonexistent/venv", "QUICK=0", "TARGET=numpy").stdout
    assert "-m spiking_obs.runner.gallery --notebooks notebooks --out results/notebooks" in quick
    assert "--paper" not in quick and "--paper --target numpy" in paper
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]["notebooks"]
    names = {req.split(">")[0].split("=")[0].strip() for req in extra}
    assert {"jupyterlab", "nbconvert", "nbclient", "nbformat", "ipykernel"} <= names


def test_make_lab_registers_this_environment_as_the_kernel(tmp_path):
    """`make lab` with the install step taken as done and the server replaced by `true`."""
    venv = tmp_path / "venv"
    args = ("-o", f"{venv}/.notebooks", "-o", f"{venv}/.installed", "lab", f"VENV={venv}",
            f"PY={sys.executable}", f"KERNEL_INSTALL=--prefix {tmp_path / 'k'}", "LAB=true")
    # never let this test install into the interpreter running it
    assert "pip install" not in _make("-n", *args).stdout
    _make(*args)
    spec = json.loads((tmp_path / "k/share/jupyter/kernels/spiking-obs/kernel.json").read_text())
    assert spec["argv"][0] == sys.executable and spec["display_name"] == "Python (spiking-obs)"


@pytest.mark.timeout(120)
def test_the_parameters_cell_is_overridden_as_papermill_does(tmp_path):
    """The gallery injects the size and the target after the cell tagged ``parameters``; the
    notebook's own defaults are quick size and the environment's target."""
    nbformat = pytest.importorskip("nbformat")
    pytest.importorskip("nbclient")
    from spiking_obs.runner.gallery import execute_notebook

    v4 = nbformat.v4
    params = v4.new_code_cell("QUICK = True\nTARGET = None")
    params.metadata["tags"] = ["parameters"]
    nb = v4.new_notebook(cells=[params, v4.new_code_cell("print('SEEN', QUICK, TARGET)")])
    execute_notebook(nb, quick=False, target="numpy", cwd=tmp_path, timeout=60)
    assert len(nb.cells) == 2  # the injected cell is not left in the stored notebook
    assert "SEEN False numpy" in nb.cells[1].outputs[0]["text"]
