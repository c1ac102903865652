"""The registry of reproducible figures/experiments and the runner that saves them.

A figure module (``analysis/figures/figXX.py``) registers itself::

    from spiking_obs.runner.reproduce import Outcome, reproduction

    @reproduction("fig05", "Basis torque fields of the motor primitives", order=5,
                  headline=(("n_fields", "=="),))
    def run(ctx):                      # ctx: RunContext (seed, quick, rng(...), target, settings)
        ...
        return Outcome(figure=fig, metrics={...}, paper={...}, params={...}, arrays={...})

and :func:`run_reproduction` writes ``ID.png``, ``ID.npz`` (and ``ID.nwb`` when asked to export and
the outcome has ``recordings``), then ``ID.json`` with provenance, timings and the SHA-256 of each
of those files (:mod:`spiking_obs.runner.results`). ``metrics`` must be a function of code, seed,
size and settings alone; wall-clock times go in ``Outcome.timing``. ``headline``
marks the metrics the sweep summary shows against the paper (:class:`spiking_obs.runner.summary.Headline`);
``settings`` declares the parameters ``spiking-obs sweep --set`` may override
(:class:`spiking_obs.runner.settings.Setting`), which the run reads with ``ctx.setting(name, default)``.
Modules are discovered by importing every module of the ``analysis.figures`` package (the engine
never imports them by name, so ``spiking_obs`` stays independent of ``analysis``).
"""

from __future__ import annotations

import contextlib
import datetime
import importlib
import os
import pkgutil
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spiking_obs import recording
from spiking_obs.errors import ReproductionError
from spiking_obs.runner.progress import progress, simulated_total
from spiking_obs.runner.results import (file_digests, provenance, read_record, require_finite,
                                        write_figure, write_json, write_npz)
from spiking_obs.runtime import DEFAULT_ENGINE, ENGINES, check_engine, rng_for, seed_everything, set_target
from spiking_obs.runner.settings import Setting, validate_settings
from spiking_obs.runner.summary import Headline, headline_record

__all__ = ["Outcome", "RunContext", "Reproduction", "reproduction", "registry", "run_reproduction",
           "refuse_engine", "size_conflict", "size_name", "FIGURE_PACKAGE", "ENGINES"]

FIGURE_PACKAGE = "analysis.figures"


@dataclass
class RunContext:
    """What a reproduction is run with.

    Attributes
    ----------
    seed : int
        The experiment's one seed (Brian2 is already seeded from it).
    quick : bool
        Reduced-size run (CI, smoke tests) instead of the paper's size.
    target : str
        Brian2 codegen target in force.
    settings : dict
        Overridden parameters (validated against the reproduction's declared ``settings``).
    engine : str
        The engine (:mod:`spiking_obs.engine`) the run uses: ``"runtime"`` or ``"standalone"``
        (only for a reproduction that declares it).
    """

    seed: int
    quick: bool
    target: str
    seed_sequence: np.random.SeedSequence = field(repr=False, default=None)
    settings: Mapping[str, Any] = field(default_factory=dict)
    engine: str = DEFAULT_ENGINE

    def rng(self, *key: int | str) -> np.random.Generator:
        """A generator for one component of the experiment, derived from the seed and ``key``."""
        return rng_for(self.seed_sequence, *key)

    def setting(self, name: str, default: Any) -> Any:
        """The overridden value of setting ``name``, else ``default``."""
        return self.settings.get(name, default)


@dataclass
class Outcome:
    """What a reproduction returns: the figure, its metrics, the paper's values and raw arrays.

    ``metrics`` must depend only on the code, the seed, the size and the settings (two runs give
    identical metrics); wall-clock measurements (seconds, real-time factors) go in ``timing``,
    which ``ID.json`` keeps apart (``"timing"``). ``recordings`` (optional) is what ``--export nwb``
    writes (see :func:`spiking_obs.runner.export.write_nwb`).
    """

    figure: Any
    metrics: Mapping[str, Any]
    paper: Mapping[str, Any] = field(default_factory=dict)
    params: Mapping[str, Any] = field(default_factory=dict)
    arrays: Mapping[str, Any] = field(default_factory=dict)
    recordings: Mapping[str, Any] = field(default_factory=dict)
    timing: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Reproduction:
    """One registry entry."""

    id: str
    title: str
    run: Callable[[RunContext], Outcome]
    order: int = 100
    headline: tuple[Headline, ...] = ()
    settings: Mapping[str, Setting] = field(default_factory=dict)
    engines: tuple[str, ...] = (DEFAULT_ENGINE,)
    engine_note: str = ""
    shares: str = ""


_REGISTRY: dict[str, Reproduction] = {}


def reproduction(id: str, title: str, order: int = 100, headline=(),
                 settings: Mapping[str, Setting] | None = None,
                 engines: tuple[str, ...] = (DEFAULT_ENGINE,), engine_note: str = "",
                 shares: str = ""):
    """Decorator registering ``run(ctx) -> Outcome`` under ``id``.

    ``headline``: the metrics the sweep summary shows (see :class:`~spiking_obs.runner.summary.Headline`);
    ``settings``: name → :class:`~spiking_obs.runner.settings.Setting` the run accepts;
    ``engines``: the engines it runs on (``ctx.engine``; default the runtime engine only);
    ``engine_note``: what runs where when only part of the run moves to another engine
    (``spiking-obs list`` shows it after the engines; default none: all of it);
    ``shares``: the name of runs this figure makes with others in one process (Figs 18 and 19:
    ``"observation"``, one run set for both): a sweep runs the tasks of one seed and setting that
    share a name in one worker, one after the other (default none).
    """
    marks = tuple(Headline.of(h) for h in headline)
    engines = tuple(check_engine(e) for e in engines)

    def register(fn: Callable[[RunContext], Outcome]):
        existing = _REGISTRY.get(id)
        if existing is not None and existing.run.__module__ != fn.__module__:
            raise ReproductionError(f"reproduction id {id!r} registered twice "
                                    f"({existing.run.__module__} and {fn.__module__})")
        _REGISTRY[id] = Reproduction(id=id, title=title, run=fn, order=order, headline=marks,
                                     settings=dict(settings or {}), engines=engines,
                                     engine_note=str(engine_note), shares=str(shares))
        return fn

    return register


def registry() -> dict[str, Reproduction]:
    """All registered reproductions, in paper order (importing the figure modules on first use)."""
    try:
        package = importlib.import_module(FIGURE_PACKAGE)
    except ImportError:  # the engine used on its own, without the analysis package
        package = None
    if package is not None:
        for info in pkgutil.iter_modules(package.__path__):
            if not info.name.startswith("_"):
                importlib.import_module(f"{FIGURE_PACKAGE}.{info.name}")
    return dict(sorted(_REGISTRY.items(), key=lambda kv: (kv[1].order, kv[0])))


def refuse_engine(entry: Reproduction, engine: str) -> None:
    """ReproductionError (one line) if ``entry`` does not run on ``engine``."""
    if engine not in entry.engines:
        raise ReproductionError(f"{entry.id} does not run on the {engine} engine (it runs on: "
                                f"{', '.join(entry.engines)})")


def _check_out_dir(out_dir: str | os.PathLike) -> Path:
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReproductionError(f"--out: cannot create directory {str(out)!r}: {exc.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ReproductionError(f"--out: directory {str(out)!r} is not writable")
    return out


def size_name(quick: bool) -> str:
    """``"quick"`` or ``"paper-size"``: how messages name a run's size."""
    return "quick" if quick else "paper-size"


def size_conflict(json_path: str | os.PathLike, quick: bool) -> str | None:
    """Why writing a ``quick`` result over ``json_path`` would replace the other size, or None.

    A quick result and a paper-size one never silently overwrite each other: the caller refuses
    unless forced (``--force``). An unreadable or malformed json is no conflict (it is no result).
    """
    record, _ = read_record(json_path)
    if record is None or not isinstance(record.get("quick"), bool) or record["quick"] == quick:
        return None
    return (f"{json_path} holds a {size_name(record['quick'])} result; this {size_name(quick)} "
            f"run would overwrite it: pass --force, or choose another --out")


def run_reproduction(id: str, out_dir: str | os.PathLike = "results", *, seed: int = 0,
                     quick: bool = False, target: str | None = None,
                     settings: Mapping[str, Any] | None = None,
                     export: tuple[str, ...] = (), engine: str | None = None,
                     force: bool = False) -> dict[str, Path]:
    """Run one reproduction and write ``ID.png``, ``ID.npz`` (``ID.nwb``), then ``ID.json``.

    Parameters
    ----------
    id : str
        The reproduction (see :func:`registry`).
    out_dir : path
        Where the files go (default ``results``).
    seed : int
        The experiment's seed (default 0).
    quick : bool
        Reduced size instead of the paper's (default False).
    target : str or None
        Brian2 codegen target (default ``$SPIKING_OBS_TARGET`` or ``cython``).
    settings : mapping or None
        Overrides of the parameters the reproduction declares (unknown names: ConfigError).
    export : tuple of str
        ``("nwb",)`` also writes ``ID.nwb`` when the outcome has recordings.
    engine : str or None
        :mod:`spiking_obs.engine`'s ``"runtime"`` (default) or ``"standalone"``; it must be one
        the reproduction declares (else ReproductionError, before anything runs); recorded in
        provenance.
    force : bool
        Overwrite a result of the other size (quick vs paper) in ``out_dir`` (default False:
        refuse, so the two never replace each other silently).

    Returns
    -------
    dict
        ext → path of each file written. Nothing is written if the run raises; an earlier
        ``ID.json`` is removed before the new files are written, so a run killed part-way leaves
        no json that describes other arrays.
    """
    entry, engine, settings, out = _checked_request(id, out_dir, quick, settings, export, engine,
                                                    force)
    import brian2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    target = set_target(target)
    brian2.defaultclock.dt = 0.1 * brian2.ms
    seq = seed_everything(seed)
    ctx = RunContext(seed=seed, quick=quick, target=target, seed_sequence=seq, settings=settings,
                     engine=engine)
    started_at = datetime.datetime.now(datetime.UTC)
    simulated0 = simulated_total()
    start = time.perf_counter()
    with recording.session() if "nwb" in export else contextlib.nullcontext() as rec, \
            progress(desc=f"{id} (seed {seed})", unit="it", lazy=True):  # experiments' run_report
        outcome = entry.run(ctx)
    timing = {"wall_time_s": round(time.perf_counter() - start, 3),
              "simulated_s": round(simulated_total() - simulated0, 6), **dict(outcome.timing)}
    # what the figure exposes, else what the engine gathered (every substrate, arm, actor-critic)
    recordings = outcome.recordings or (rec.recordings() if rec is not None else {})
    record = {
        "id": id,
        "title": entry.title,
        "order": entry.order,
        "quick": quick,
        "settings": settings,
        "metrics": dict(outcome.metrics),
        "paper": dict(outcome.paper),
        "headline": headline_record(entry.headline, outcome.metrics, outcome.paper),
        "params": dict(outcome.params),
        "provenance": provenance(seed=seed, target=target, engine=engine, started_at=started_at),
        "timing": timing,
    }
    paths = _write_results(out, id, outcome, record, recordings, export)
    plt.close(outcome.figure)
    return paths


def _checked_request(id, out_dir, quick, settings, export, engine, force) -> tuple:
    """:func:`run_reproduction`'s arguments checked before anything runs: the registry entry,
    the engine, the validated settings and the output folder (a ReproductionError or
    ConfigError names what is wrong)."""
    entries = registry()
    if id not in entries:
        raise ReproductionError(f"unknown reproduction {id!r}; known: {', '.join(entries) or 'none'}")
    entry = entries[id]
    engine = check_engine(engine)
    refuse_engine(entry, engine)
    settings = validate_settings(id, entry.settings, settings)
    unknown = [e for e in export if e != "nwb"]
    if unknown:
        raise ReproductionError(f"export: unknown format(s) {unknown}; known: ['nwb']")
    if export:
        from spiking_obs.runner.export import require_pynwb

        require_pynwb()  # before the run, not after it
    out = _check_out_dir(out_dir)
    conflict = None if force else size_conflict(out / f"{id}.json", quick)
    if conflict:
        raise ReproductionError(f"--out: {conflict}")
    return entry, engine, settings, out


def _write_results(out: Path, id: str, outcome, record: dict, recordings, export) -> dict:
    """Write ``ID.png``, ``ID.npz`` (and ``ID.nwb``), then ``ID.json`` last, so that a json on
    disk always describes the files beside it; returns ext → path."""
    require_finite(record, ("metrics",), f"{id} metrics")  # before any file is replaced
    (out / f"{id}.json").unlink(missing_ok=True)  # from here on no json describes other files
    paths = {
        "png": write_figure(out / f"{id}.png", outcome.figure),
        "npz": write_npz(out / f"{id}.npz", outcome.arrays),
    }
    if "nwb" in export:  # the json says what was exported, so a resumed sweep can tell
        record["export"] = {"nwb": "written" if recordings else "no recordings"}
        if recordings:
            from spiking_obs.runner.export import write_nwb

            paths["nwb"] = write_nwb(out / f"{id}.nwb", recordings, record=record)
    if "nwb" not in paths:
        (out / f"{id}.nwb").unlink(missing_ok=True)  # an earlier run's: it is not this result's
    record["files"] = file_digests(paths)
    paths["json"] = write_json(out / f"{id}.json", record)  # last: its presence means "complete"
    return paths
