"""Progress bars for long runs (trials, training epochs, sweeps).

One context manager, :func:`progress`, wraps :mod:`tqdm`::

    from spiking_obs.runner.progress import progress
    with progress(total=n, desc="fig11 trials", unit="trial") as bar:
        for trial in range(n):
            net.run(1.5 * second)
            bar.advance(simulated_s=1.5)   # +1 step; postfix: simulated/wall time ratio

The bar is drawn when ``$SPIKING_OBS_QUIET`` is not ``"1"`` (the CLI's ``--quiet`` sets it) and
someone can see it: stderr is a terminal, or the code runs in a Jupyter kernel (JupyterLab, a
notebook; ``tqdm.auto`` then draws a widget, or text where ipywidgets is missing). When quiet,
:meth:`Progress.advance` still counts, so code does not branch on whether a bar is shown, and
nothing is written: logs and captured test output stay clean.

Every :meth:`Progress.advance` also adds its simulated seconds to a process-wide total
(:func:`simulated_total`), which :func:`~spiking_obs.runner.reproduce.run_reproduction` records as
``timing.simulated_s`` and a sweep's bar turns into a simulated/wall ratio.

A long ``Network.run`` reports into the innermost open bar with :func:`run_report`::

    net.run(duration, namespace={}, **run_report())   # Brian2 calls the bar every second

:func:`~spiking_obs.runner.reproduce.run_reproduction` opens a bar for every figure (drawn only once
simulated time is reported), so an experiment that passes ``**run_report()`` shows its simulated
seconds and the simulated/wall ratio without a bar of its own.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Iterator

__all__ = ["QUIET_ENV", "is_quiet", "in_jupyter", "simulated_total", "run_report", "Progress",
           "progress"]

QUIET_ENV = "SPIKING_OBS_QUIET"
_SIMULATED = [0.0]  # simulated seconds advanced in this process, every bar together
_OPEN: list = []    # the open bars, innermost last
#: Wall-clock seconds between Brian2's calls of a bar's :meth:`Progress.report`.
REPORT_PERIOD_S = 1.0


def run_report() -> dict:
    """``Network.run`` keyword arguments that report into the innermost open bar (``{}``: none)."""
    if not _OPEN:
        return {}
    from brian2 import second

    return {"report": _OPEN[-1].report, "report_period": REPORT_PERIOD_S * second}


def simulated_total() -> float:
    """Simulated seconds reported to every :class:`Progress` of this process so far."""
    return _SIMULATED[0]


def in_jupyter() -> bool:
    """True inside a Jupyter kernel (JupyterLab, classic notebook, nbclient), where stderr is no
    terminal but a bar is shown to the user."""
    shell = sys.modules.get("IPython")
    get = getattr(shell, "get_ipython", None)
    ip = get() if callable(get) else None
    return ip is not None and getattr(ip, "kernel", None) is not None


def is_quiet() -> bool:
    """True when no bar should be drawn: ``$SPIKING_OBS_QUIET=1``, or neither a terminal nor a
    Jupyter kernel shows stderr."""
    if os.environ.get(QUIET_ENV, "0") == "1":
        return True
    if in_jupyter():
        return False
    isatty = getattr(sys.stderr, "isatty", None)
    return not (callable(isatty) and isatty())


class Progress:
    """A step counter that drives a tqdm bar when one is shown.

    Parameters
    ----------
    total : int or None
        Expected number of steps (``None``: unknown, the bar shows the count only).
    desc : str
        Label in front of the bar, e.g. ``"fig11 trials"``.
    unit : str
        Name of one step, e.g. ``"trial"`` or ``"epoch"``.
    quiet : bool
        Draw nothing; only count.
    lazy : bool
        Draw the bar only from the first :meth:`advance` (a figure that simulates nothing shows
        none).
    """

    def __init__(self, total: int | None, desc: str, unit: str, quiet: bool, lazy: bool = False):
        self.count = 0
        self.simulated_s = 0.0
        self._start = time.perf_counter()
        self._bar = None
        self._in_run = 0.0
        self._spec = None if quiet else (total, desc, unit)
        if not (quiet or lazy):
            self._open_bar()

    def _open_bar(self) -> None:
        from tqdm.auto import tqdm

        total, desc, unit = self._spec
        self._bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True,
                         leave=False)

    def report(self, elapsed, completed, start, duration) -> None:
        """Brian2's ``Network.run(report=...)`` callback: advance by the simulated seconds of the
        run since its last call (see :func:`run_report`)."""
        from brian2 import second

        done = float(completed) * float(duration / second)
        step, self._in_run = max(done - self._in_run, 0.0), done
        if completed >= 1.0:
            self._in_run = 0.0
        if step > 0:
            self.advance(n=0, simulated_s=step)

    @property
    def wall_s(self) -> float:
        """Wall-clock seconds since the bar was opened."""
        return time.perf_counter() - self._start

    @property
    def ratio(self) -> float:
        """Simulated seconds per wall-clock second so far (``0.0`` before any simulated time)."""
        wall = self.wall_s
        return self.simulated_s / wall if wall > 0 else 0.0

    def advance(self, n: int = 1, simulated_s: float = 0.0) -> None:
        """Count ``n`` more steps that together simulated ``simulated_s`` seconds of model time."""
        self.count += int(n)
        self.simulated_s += float(simulated_s)
        _SIMULATED[0] += float(simulated_s)
        if self._bar is None and self._spec is not None and (n or simulated_s):
            self._open_bar()
        if self._bar is not None:
            parts = [f"{self.count} done"] if self.count else []
            if self.simulated_s > 0:
                parts.append(f"{self.simulated_s:.1f} s simulated, sim/wall {self.ratio:.2f}")
            postfix = ", ".join(parts)
            self._bar.set_postfix_str(postfix, refresh=False)
            self._bar.update(int(n))

    def close(self) -> None:
        """Remove the bar from the terminal (idempotent)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


@contextlib.contextmanager
def progress(total: int | None = None, desc: str = "", unit: str = "it",
             quiet: bool | None = None, lazy: bool = False) -> Iterator[Progress]:
    """Open a :class:`Progress` for a loop and close it on exit (also on an exception).

    Parameters
    ----------
    total, desc, unit, lazy
        See :class:`Progress`.
    quiet : bool or None
        ``None`` (default) decides by :func:`is_quiet`; ``True``/``False`` forces it.
    """
    bar = Progress(total, desc, unit, is_quiet() if quiet is None else bool(quiet), lazy=lazy)
    _OPEN.append(bar)
    try:
        yield bar
    finally:
        _OPEN.remove(bar)
        bar.close()
