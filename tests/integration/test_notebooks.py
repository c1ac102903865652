"""Every notebook in notebooks/ runs top to bottom at its quick size, and the gallery of ``make
notebooks`` is built from those executions (each notebook is executed once).

Notebooks are stored without outputs. Each one is executed with :func:`spiking_obs.runner.gallery.
execute_notebook` (the code path of ``make notebooks``) plus one probe cell appended at the end that
reports what the notebook's own variables and Brian2 say: the quick size and the codegen target
must be in force there, not only in the environment the test set.

The target is numpy (no compile: these notebooks build small circuits of their own names, and
ran faster so, session 12: reaching 14 s against 19 s of kernel CPU on Cython with a warm
cache), except for :data:`ON_CYTHON`: the two notebooks that train Fig 16's quick policy and run
the trained agent, whose code objects are the figures' and the other tests' (compiled once for
the suite); measured warm, kernel CPU: higher_order 64 s numpy against 40 s Cython,
observational_learning 111 s against 48 s. They run last, and the module starts after the
suite's first minutes (tests/conftest.py ``SLOW_FIRST``), so that the policy's code objects are
compiled and its training made in one place (test_observation.py's), not in two at once.
"""

import json
from pathlib import Path

import pytest

#: The notebooks executed on the Cython target (the module docstring).
ON_CYTHON = ("higher_order", "observational_learning")
NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("*.ipynb"),
                   key=lambda p: (p.stem in ON_CYTHON, p.stem))
_EXECUTED: dict = {}   # name -> executed notebook, for the gallery test at the end

PROBE = """import json as _json, brian2 as _brian2
print("PROBE" + _json.dumps({"QUICK": globals().get("QUICK"), "TARGET": globals().get("TARGET"),
                             "codegen": str(_brian2.prefs.codegen.target)}))"""


def _probe_result(cell) -> dict:
    text = "".join(o.get("text", "") for o in cell.outputs if o.get("output_type") == "stream")
    line = next(l for l in text.splitlines() if l.startswith("PROBE"))
    return json.loads(line[len("PROBE"):])


@pytest.mark.timeout(300)
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_at_quick_size(path, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    pytest.importorskip("nbclient")
    from spiking_obs.runner.gallery import execute_notebook, figures

    nb = nbformat.read(path, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        f"{path.name} is stored with outputs; clear them"
    code = [c for c in nb.cells if c.cell_type == "code"]
    # one way to choose the size and the target: a papermill "parameters" cell, quick by
    # default, applied by the next cell and nowhere else; the kernel is the registered one
    assert code[0].metadata.get("tags") == ["parameters"], path.name
    assert "QUICK = True " in code[0].source and "TARGET = None " in code[0].source, path.name
    assert "TARGET = set_target(TARGET)" in code[1].source, path.name
    assert not any("codegen.target" in c.source or "set_target(" in c.source
                   or "SPIKING_OBS_QUICK" in c.source for c in code[2:]), \
        f"{path.name} chooses the size or the codegen target outside its first two code cells"
    assert nb.metadata.kernelspec.name == "spiking-obs", path.name

    nb.cells.append(nbformat.v4.new_code_cell(PROBE))
    target = "cython" if path.stem in ON_CYTHON else "numpy"
    execute_notebook(nb, quick=True, target=target, cwd=tmp_path, timeout=240, name=path.stem)
    assert _probe_result(nb.cells.pop()) == {"QUICK": True, "TARGET": target,
                                             "codegen": target}
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, f"{path.name}: error outputs {errors}"
    assert figures(nb), f"{path.name} produced no figure"
    _EXECUTED[path.stem] = nb


def test_gallery_of_the_executed_notebooks(tmp_path):
    """The gallery built from the runs above links every notebook with its first figure (those
    that failed above are reported there; those not selected are left out)."""
    pytest.importorskip("nbconvert")
    if not _EXECUTED:
        pytest.skip("no notebook was executed in this session")
    from spiking_obs.runner.gallery import Executed, build_gallery, figures

    index = build_gallery([Executed(name, nb, 0.0) for name, nb in sorted(_EXECUTED.items())],
                          tmp_path, quick=True,
                          target="numpy (cython: " + ", ".join(ON_CYTHON) + ")")
    page = index.read_text()
    for name in _EXECUTED:
        assert f'href="{name}.html"' in page and f'src="{name}.png"' in page
        assert (tmp_path / f"{name}.png").read_bytes() == figures(_EXECUTED[name])[0]
        assert (tmp_path / f"{name}.html").read_text().count("data:image/png;base64") >= 1
    record = json.loads((tmp_path / "gallery.json").read_text())
    assert sorted(record["notebooks"]) == sorted(_EXECUTED)
    assert all(v["figures"] >= 1 and v["error"] is None for v in record["notebooks"].values())
