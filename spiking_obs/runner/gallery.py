"""Execute the notebooks and render them as an HTML gallery (``make notebooks``).

    python -m spiking_obs.runner.gallery                    # notebooks/ -> results/notebooks/, quick size
    python -m spiking_obs.runner.gallery --paper --target cython

Every ``*.ipynb`` of a folder is executed top to bottom in a fresh kernel of *this* interpreter.
Each notebook declares its parameters (``QUICK = True``, ``TARGET = None``) in one cell tagged
``parameters``; as papermill does, the gallery inserts a cell tagged ``injected-parameters`` after
it with the size and target asked for (:func:`inject_parameters`; ``$SPIKING_OBS_QUICK`` and
``$SPIKING_OBS_TARGET`` are set for the kernel too). Progress bars are off in these executions
(``$SPIKING_OBS_QUIET=1``: nobody watches them). Each notebook is written with its outputs as
``NAME.html``; its first figure becomes the thumbnail
``NAME.png``. ``index.html`` links every notebook with its thumbnail, title, run time and number of
figures, and ``gallery.json`` records the provenance. A notebook that fails is marked as failed in
the index (with the cell and the error) and the others are still rendered; the command then exits
with status 1.

The kernel imports the same ``spiking_obs``/``circuits``/``analysis`` as the caller (their folder
is put first on its ``PYTHONPATH``), and matplotlib's inline backend is forced so that figures are
captured even when ``MPLBACKEND`` is set (e.g. to ``Agg`` on a headless machine).

Rendering needs the ``notebooks`` extra (``pip install 'spiking-obs[notebooks]'``: nbclient,
nbconvert, ipykernel, JupyterLab).
"""

from __future__ import annotations

import argparse
import base64
import html
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from spiking_obs.errors import SpikingObsError
from spiking_obs.runner.results import atomic_path, provenance, write_json
from spiking_obs.runtime import TARGETS

__all__ = ["NotebookError", "Executed", "notebook_env", "inject_parameters", "execute_notebook",
           "figures", "render_html", "build_gallery", "make_gallery", "main"]

#: The folder holding the packages, put first on the kernel's PYTHONPATH.
SOURCE_ROOT = Path(__file__).resolve().parents[1]
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


class NotebookError(SpikingObsError, RuntimeError):
    """A notebook could not be executed or rendered (failing cell, missing front end)."""


@dataclass
class Executed:
    """One executed notebook: its name (file stem), the notebook with outputs (None if it could not
    be read), the wall time in seconds and the error message (None on success)."""

    name: str
    notebook: object
    seconds: float
    error: str | None = None


def _require(module: str):
    try:
        return __import__(module)
    except ImportError:
        raise NotebookError(f"{module} is not installed: pip install 'spiking-obs[notebooks]' "
                            "(or make lab / make notebooks)") from None


def notebook_env(quick: bool = True, target: str | None = None) -> dict[str, str]:
    """The kernel's environment: this process's, plus the size, the target and the import path.

    ``target=None`` keeps ``$SPIKING_OBS_TARGET`` (the notebooks then default to cython).
    """
    if target is not None and target not in TARGETS:
        raise NotebookError(f"target: expected one of {list(TARGETS)}, got {target!r}")
    env = dict(os.environ)
    env["SPIKING_OBS_QUICK"] = "1" if quick else "0"
    env["SPIKING_OBS_QUIET"] = "1"  # a bar drawn into a stored output is noise
    if target is not None:
        env["SPIKING_OBS_TARGET"] = target
    env["MPLBACKEND"] = INLINE_BACKEND
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(SOURCE_ROOT), env.get("PYTHONPATH")) if p)
    return env


def inject_parameters(nb, **values) -> int:
    """Insert a cell tagged ``injected-parameters`` assigning ``values`` after the notebook's cell
    tagged ``parameters`` (papermill's convention); return its index.

    Values are written with ``repr`` (``QUICK = False``, ``TARGET = 'numpy'``); ``None`` values are
    left out, so the notebook's own default stays. A notebook without a ``parameters`` cell gets
    the cell first.
    """
    nbformat = _require("nbformat")
    where = next((k + 1 for k, c in enumerate(nb.cells)
                  if "parameters" in c.get("metadata", {}).get("tags", [])), 0)
    lines = [f"{name} = {value!r}" for name, value in values.items() if value is not None]
    cell = nbformat.v4.new_code_cell("# Injected parameters\n" + "\n".join(lines))
    cell.metadata["tags"] = ["injected-parameters"]
    nb.cells.insert(where, cell)
    return where


def execute_notebook(source, *, quick: bool = True, target: str | None = None,
                     cwd: str | os.PathLike | None = None, timeout: int = 1800,
                     name: str | None = None):
    """Execute a notebook in a fresh ``python3`` kernel of this interpreter; return it with outputs.

    Parameters
    ----------
    source : path or nbformat.NotebookNode
        The notebook (a node is executed in place).
    quick, target
        The size and the codegen target, injected after the ``parameters`` cell
        (:func:`inject_parameters`; the injected cell is removed again after the run) and set in
        the kernel's environment (:func:`notebook_env`).
    cwd : path, optional
        The kernel's working directory (default: the notebook's folder, or the current one).
    timeout : int
        Seconds allowed per cell (30 min: a paper-size cell trains for minutes).
    name : str, optional
        Named in errors (default: the file's stem, or "notebook" for a node).

    Raises
    ------
    NotebookError
        A cell raised (the message names the notebook, the cell, counted from 1 with the markdown
        cells, and the error), a cell ran past ``timeout`` or the kernel died.
    """
    nbformat = _require("nbformat")
    nbclient = _require("nbclient")
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        nb = nbformat.read(path, as_version=4)
        cwd = path.parent if cwd is None else cwd
        name = name or path.stem
    else:
        nb, name = source, name or "notebook"
    injected = inject_parameters(nb, QUICK=bool(quick), TARGET=target)
    client = nbclient.NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                     resources={"metadata": {"path": str(cwd or Path.cwd())}})
    try:
        try:
            client.execute(env=notebook_env(quick, target))
        finally:  # cells are counted as stored; the size and target are in gallery.json
            nb.cells.pop(injected)
    except nbclient.exceptions.CellExecutionError as err:
        cell = next((k + 1 for k, c in enumerate(nb.cells) if any(
            o.get("output_type") == "error" for o in c.get("outputs", []))), "?")
        raise NotebookError(f"notebook {name}: cell {cell} of {len(nb.cells)} raised "
                            f"{err.ename}: {err.evalue}") from None
    except (nbclient.exceptions.CellTimeoutError, nbclient.exceptions.DeadKernelError) as err:
        raise NotebookError(f"notebook {name}: {type(err).__name__}: {err}") from None
    return nb


def figures(nb) -> list[bytes]:
    """The PNG images among a notebook's outputs, in order."""
    return [base64.b64decode(out["data"]["image/png"])
            for cell in nb.cells if cell.cell_type == "code"
            for out in cell.get("outputs", []) if "image/png" in out.get("data", {})]


def render_html(nb) -> str:
    """The executed notebook as one self-contained HTML page (JupyterLab template, images
    embedded)."""
    _require("nbconvert")
    from nbconvert import HTMLExporter

    body, _ = HTMLExporter(template_name="lab").from_notebook_node(nb)
    return body


def _title(item: Executed) -> str:
    for cell in getattr(item.notebook, "cells", []):
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return item.name


def _write(path: Path, data: str | bytes) -> None:
    with atomic_path(path) as tmp:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        else:
            tmp.write_bytes(data)
        tmp.chmod(0o644)   # a page to serve or share, not a private temporary file


def _card(item: Executed, thumb: bool) -> str:
    name, title = html.escape(item.name), html.escape(_title(item))
    if item.error is not None:
        picture = f'<div class="failed">failed: {html.escape(item.error)}</div>'
    elif thumb:
        picture = f'<a href="{name}.html"><img src="{name}.png" alt="{title}"></a>'
    else:
        picture = '<div class="failed">no figure</div>'
    n_fig = len(figures(item.notebook)) if item.notebook is not None else 0
    link = f'<a href="{name}.html">{title}</a>' if item.error is None else title
    return (f'<div class="card">{picture}<h2>{link}</h2>'
            f'<p>{name}.ipynb · {item.seconds:.0f} s · {n_fig} figure(s)</p></div>')


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>spiking-obs notebooks</title>
<style>
body {{ font-family: sans-serif; margin: 2em; }}
.grid {{ display: flex; flex-wrap: wrap; gap: 1.5em; }}
.card {{ width: 340px; border: 1px solid #ccc; border-radius: 6px; padding: 0.8em; }}
.card img {{ width: 100%; }}
.card h2 {{ font-size: 1.05em; }}
.failed {{ color: #a00; min-height: 4em; }}
footer {{ margin-top: 2em; color: #666; font-size: 0.85em; }}
</style></head><body>
<h1>spiking-obs notebooks</h1>
<p>Executed at the {size} size with the {target} target. Open a notebook to see every cell with
its output; run them yourself with <code>make lab</code>.</p>
<div class="grid">
{cards}
</div>
<footer>{footer}</footer>
</body></html>
"""


def build_gallery(executed: Sequence[Executed], out_dir: str | os.PathLike, *,
                  quick: bool = True, target: str | None = None) -> Path:
    """Write ``NAME.html`` and ``NAME.png`` per executed notebook, then ``index.html`` and
    ``gallery.json`` into ``out_dir`` (created); return the index's path.

    ``quick`` and ``target`` are only reported (the notebooks were executed with them).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cards, record = [], {}
    for item in executed:
        thumb = False
        if item.error is None:
            _write(out / f"{item.name}.html", render_html(item.notebook))
            images = figures(item.notebook)
            if images:
                _write(out / f"{item.name}.png", images[0])
                thumb = True
        cards.append(_card(item, thumb))
        record[item.name] = {"seconds": round(item.seconds, 1), "error": item.error,
                             "figures": len(figures(item.notebook)) if item.notebook else 0}
    target = target or os.environ.get("SPIKING_OBS_TARGET") or "default (cython)"
    info = provenance(None, target, wall_time_s=sum(i.seconds for i in executed), quick=quick,
                      notebooks=record)
    write_json(out / "gallery.json", info)
    footer = html.escape(" · ".join(f"{k} {info[k]}" for k in
                                    ("package_version", "brian2", "numpy", "python")))
    index = out / "index.html"
    _write(index, _PAGE.format(size="quick" if quick else "paper", target=html.escape(target),
                                    cards="\n".join(cards), footer=footer))
    return index


def make_gallery(notebook_dir: str | os.PathLike = "notebooks",
                 out_dir: str | os.PathLike = "results/notebooks", *, quick: bool = True,
                 target: str | None = None, log=print) -> tuple[Path, list[Executed]]:
    """Execute every notebook of ``notebook_dir`` (sorted by name) and build the gallery.

    ``log`` receives one line per notebook. Returns the index path and the executions.
    """
    paths = sorted(Path(notebook_dir).glob("*.ipynb"))
    if not paths:
        raise NotebookError(f"notebook_dir: no *.ipynb in {str(notebook_dir)!r}")
    executed = []
    for path in paths:
        start = time.perf_counter()
        try:
            nb, error = execute_notebook(path, quick=quick, target=target), None
        except NotebookError as err:
            nb, error = None, str(err)
        item = Executed(path.stem, nb, time.perf_counter() - start, error)
        executed.append(item)
        log(f"{item.name}: {'FAILED ' + error if error else 'ok'} ({item.seconds:.0f} s)")
    return build_gallery(executed, out_dir, quick=quick, target=target), executed


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m spiking_obs.runner.gallery``: exit 0 when every notebook ran, 1 otherwise."""
    parser = argparse.ArgumentParser(prog="python -m spiking_obs.runner.gallery",
                                     description="Execute the notebooks; write an HTML gallery.")
    parser.add_argument("--notebooks", default="notebooks", help="folder of *.ipynb (notebooks)")
    parser.add_argument("--out", default="results/notebooks",
                        help="output folder (results/notebooks)")
    parser.add_argument("--paper", action="store_true",
                        help="paper size (default: quick size, SPIKING_OBS_QUICK=1)")
    parser.add_argument("--target", choices=TARGETS, default=None,
                        help="Brian2 codegen target (default: $SPIKING_OBS_TARGET or cython)")
    args = parser.parse_args(argv)
    try:
        index, executed = make_gallery(args.notebooks, args.out, quick=not args.paper,
                                       target=args.target, log=lambda s: print(s, flush=True))
    except (NotebookError, OSError) as err:
        print(f"spiking_obs.runner.gallery: {err}", file=sys.stderr)
        return 1
    print(f"gallery: {index}")
    return 1 if any(item.error for item in executed) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
