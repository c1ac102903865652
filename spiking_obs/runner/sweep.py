"""``spiking-obs sweep``: every (figure, seed, setting) as its own task, resumable, local or on Dask.

    spiking-obs sweep fig12 fig13 --seeds 0-4 --quick --jobs 2
    spiking-obs sweep fig13 --seeds 0,2 --set noise_levels=0.001,0.02 --set noise_levels=0.05
    spiking-obs sweep all --seeds 0-4 --scheduler tcp://head:8786
    spiking-obs summary sweep/

Each task writes what ``reproduce`` writes, into ``DIR/<setting>/seed-N/ID.{png,json,npz}``
(``<setting>`` is ``default`` or the overridden names and values, e.g. ``noise_levels=0.05``;
names longer than :data:`MAX_SETTING_DIR` characters are cut and end in a hash of the whole).
A task runs in a worker (the current process, a local process pool, or a Dask worker) into a
private temporary directory; the worker sends the files back and this process writes them
atomically, ``ID.json`` last, so the sweep's directory needs no shared file system and a task
killed at any point leaves no ``ID.json`` (only hidden ``.ID.*.tmp*`` files, removed on the rerun).

A rerun skips every task whose result is whole and current (:func:`stale_reason`): ``ID.json``
parses, has the required keys, names the same id, seed, settings, size (``--quick``), codegen
target, engine and code version (:func:`~spiking_obs.runner.results.code_version`), lists every
``--export`` asked for, and every file it lists matches its SHA-256. It runs the rest.
A failed task, in the run or in writing its files, is reported with its error and does not stop
the others; the exit status is 1 if any failed. After every sweep ``DIR/summary.{md,json}`` is
regenerated from the files (:mod:`spiking_obs.runner.summary`).

One sweep at a time writes into a directory: :func:`run_sweep` holds ``DIR/.sweep.lock``
(:mod:`filelock`) and a second sweep on the same ``DIR`` fails at once (:class:`SweepLocked`).
A quick task never replaces a paper-size result (or the reverse) unless ``force``.

``--set name=value`` overrides a parameter that the selected figures declare
(:class:`spiking_obs.runner.settings.Setting`); repeating a name sweeps its values (every combination of
the names a figure declares is its own setting). A figure that declares none of the names runs
once, in ``default``.

Workers compile Brian2's Cython code once each: every pool or Dask worker has a fixed name
(``0``, ``1``, ... or its Dask name) and its own Cython cache directory,
``<cache root>/worker-<name>``, which a later sweep's worker of the same name reuses. Tasks within
one worker run one at a time (Brian2's state is per process).
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import os
import re
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spiking_obs.errors import ConfigError, SpikingObsError
from spiking_obs.runner.results import atomic_path, check_result, code_version, to_jsonable
from spiking_obs.runner.settings import format_value
from spiking_obs.runner.summary import DEFAULT_SETTING, collect, load_summary, markdown_table, write_summary
from spiking_obs.runtime import DEFAULT_ENGINE, ENGINES, TARGETS, check_engine, check_target

__all__ = ["Task", "parse_seeds", "setting_dir", "plan", "is_complete", "stale_reason",
           "execute", "store", "run_sweep", "SweepReport", "SweepLocked", "add_sweep_parser",
           "run_sweep_command", "EXPORTS", "MAX_SEEDS", "MAX_SETTING_DIR", "LOCK_NAME"]

EXPORTS = ("nwb",)
#: More seeds than this are refused unless confirmed (``--yes``): 0-1000000 would run for a month.
MAX_SEEDS = 100
#: Longest setting directory name; longer ones keep a prefix and end in ``~`` + 12 hex of a hash
#: (file systems allow 255 bytes a name; ``seed-N/ID.json`` and temporary names need room too).
MAX_SETTING_DIR = 100
#: The lock file in a sweep's output directory.
LOCK_NAME = ".sweep.lock"
_FILE_ORDER = ("png", "npz", "nwb", "json")  # json last: its presence means "complete"
_SAFE = re.compile(r"[^A-Za-z0-9._,=+-]")


class SweepLocked(ConfigError):
    """Another sweep is writing into the same output directory."""


def parse_seeds(text: str, cap: int | None = MAX_SEEDS) -> list[int]:
    """Seeds from ``"0-4"``, ``"0,2,5"`` or a mix (``"0-2,7"``), in order, without repeats.

    Parameters
    ----------
    text : str
        The ``--seeds`` value.
    cap : int or None
        Most seeds accepted (default :data:`MAX_SEEDS`); ``None``: no cap (``--yes``).

    Raises
    ------
    ConfigError
        Not of that form, a range that runs backwards, or more than ``cap`` seeds.
    """
    ranges = []
    for part in str(text).split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if m is None or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
            raise ConfigError(f"--seeds: expected non-negative integers like '0-4' or '0,2,5', "
                              f"got {text!r}")
        lo = int(m.group(1))
        ranges.append((lo, lo if m.group(2) is None else int(m.group(2))))
    count = sum(hi - lo + 1 for lo, hi in ranges)  # an upper bound, counted before expanding
    if cap is not None and count > cap:
        raise ConfigError(f"--seeds: {text!r} is up to {count} seeds, more than the cap of {cap} "
                          "(each seed runs every figure once); pass --yes to run them anyway")
    return list(dict.fromkeys(s for lo, hi in ranges for s in range(lo, hi + 1)))


def setting_dir(settings: Mapping[str, Any]) -> str:
    """The directory name of a setting: ``default``, or ``name=value+name2=value2`` (sorted).

    Names longer than :data:`MAX_SETTING_DIR` characters keep their first characters and end in
    ``~`` and 12 hex digits of the SHA-256 of the whole name, so they stay distinct and valid.
    """
    if not settings:
        return DEFAULT_SETTING
    text = _SAFE.sub("_", "+".join(f"{k}={format_value(settings[k])}" for k in sorted(settings)))
    if len(text) <= MAX_SETTING_DIR:
        return text
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    return f"{text[:MAX_SETTING_DIR - 13]}~{digest}"


@dataclass(frozen=True)
class Task:
    """One reproduction to run: figure ``id`` at ``seed`` with ``settings`` overridden."""

    id: str
    seed: int
    settings: tuple[tuple[str, Any], ...] = ()
    quick: bool = False
    target: str | None = None
    export: tuple[str, ...] = ()
    engine: str = DEFAULT_ENGINE

    @property
    def setting(self) -> str:
        """The directory name of this task's setting."""
        return setting_dir(dict(self.settings))

    @property
    def label(self) -> str:
        """``<setting>/seed-N/ID``: how the task is named in messages."""
        return f"{self.setting}/seed-{self.seed}/{self.id}"

    def out_dir(self, root: str | os.PathLike) -> Path:
        """Where the task's files go."""
        return Path(root) / self.setting / f"seed-{self.seed}"


def _known_settings(entries: Mapping, ids: Sequence[str]) -> str:
    known = {}
    for rid in ids:
        for name, spec in entries[rid].settings.items():
            known.setdefault(name, (spec, []))[1].append(rid)
    if not known:
        return "none (the selected figures declare no settings)"
    return "; ".join(f"{n} ({s.accepted()}; {', '.join(f)})" for n, (s, f) in known.items())


def _parse_pairs(pairs: Sequence[str]) -> dict[str, list[str]]:
    values: dict[str, list[str]] = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or not name.strip():
            raise ConfigError(f"--set: expected name=value, got {pair!r}")
        values.setdefault(name.strip(), []).append(text)
    return values


def setting_grid(entries: Mapping, ids: Sequence[str], pairs: Sequence[str]) -> dict[str, list[dict]]:
    """Each figure's settings to run: the combinations of the ``--set`` values it declares."""
    values = _parse_pairs(pairs)
    declared = {n for rid in ids for n in entries[rid].settings}
    unknown = [n for n in values if n not in declared]
    if unknown:
        raise ConfigError(f"--set: unknown setting(s) {', '.join(unknown)}; known: "
                          f"{_known_settings(entries, ids)}")
    grid = {}
    for rid in ids:
        specs = entries[rid].settings
        names = [n for n in values if n in specs]
        choices = [[specs[n].parse(n, v) for v in values[n]] for n in names]
        grid[rid] = [dict(zip(names, combo)) for combo in itertools.product(*choices)]
    return grid


def plan(ids: Sequence[str], seeds: Sequence[int], pairs: Sequence[str] = (), *,
         quick: bool = False, target: str | None = None,
         export: Sequence[str] = (), engine: str | None = None,
         fallback: bool = False) -> list[Task]:
    """Every task of a sweep, by setting, then seed, then figure (registry order).

    ``engine``: every figure must run on it (ReproductionError naming the first that does not),
    unless ``fallback`` (``sweep all``: every figure): then a figure without that engine's
    coupling runs on the runtime engine, its task and provenance say so
    (:func:`engine_fallbacks` lists them).
    """
    from spiking_obs.runner.reproduce import refuse_engine, registry
    from spiking_obs.runtime import default_target, set_target

    entries = registry()
    engine = check_engine(engine)
    engines = {rid: engine if engine in entries[rid].engines or not fallback else DEFAULT_ENGINE
               for rid in ids}
    for rid in ids:
        refuse_engine(entries[rid], engines[rid])
    grid = setting_grid(entries, ids, pairs)
    target = default_target() if target is None else target
    if target not in TARGETS:
        set_target(target)  # raises the one error naming the accepted targets
    tasks = {}
    for rid in ids:
        for settings in grid[rid]:
            for seed in seeds:
                task = Task(rid, int(seed), tuple(sorted(settings.items())), quick, target,
                            tuple(export), engines[rid])
                tasks[(task.setting, task.seed, rid)] = task
    order = {rid: k for k, rid in enumerate(entries)}
    return [tasks[k] for k in sorted(tasks, key=lambda k: (k[0] != DEFAULT_SETTING, k[0], k[1],
                                                            order[k[2]]))]


def engine_fallbacks(tasks: Sequence[Task], engine: str) -> list[str]:
    """The figures of ``tasks`` that run on another engine than ``engine`` (``sweep all``'s
    runtime fallback, :func:`plan`), in order."""
    return list(dict.fromkeys(t.id for t in tasks if t.engine != engine))


def stale_reason(task: Task, root: str | os.PathLike) -> str | None:
    """Why ``task`` has no whole, current result under ``root`` (``None``: it has one).

    Current means: the same id, seed, settings, size, codegen target, engine and code version,
    every ``--export`` asked for, and every file listed in ``ID.json`` matching its SHA-256.
    """
    from spiking_obs.runtime import default_target

    path = task.out_dir(root) / f"{task.id}.json"
    if not path.exists():
        return "no result"
    record, problem = check_result(path)
    if problem:
        return f"{path.name}: {problem}"
    prov = record["provenance"]
    wanted = {"id": (record["id"], task.id), "size": (record["quick"], task.quick),
              "seed": (prov["seed"], task.seed),
              "settings": (record["settings"], to_jsonable(dict(task.settings))),
              "codegen target": (prov["codegen_target"], task.target or default_target()),
              "engine": (prov["engine"], task.engine),
              "code version": (prov["code_version"], code_version())}
    for what, (have, want) in wanted.items():
        if have != want:
            return f"{what} {have!r} != {want!r}"
    missing = [fmt for fmt in task.export if fmt not in (record.get("export") or {})]
    return f"not exported as {', '.join(missing)}" if missing else None


def is_complete(task: Task, root: str | os.PathLike) -> bool:
    """Whether ``task`` already has a whole, current result under ``root`` (so a rerun skips
    it); see :func:`stale_reason`."""
    return stale_reason(task, root) is None


# --- the worker side ----------------------------------------------------------------------------

_WORKER = {"name": None, "cache_root": None}
_LOCK = threading.Lock()  # Brian2's state is per process: one task at a time per worker


def _init_pool_worker(names, cache_root: str | None) -> None:
    """Process-pool initializer: take a fixed worker name and set up its Cython cache."""
    _WORKER["name"] = str(names.get())
    _WORKER["cache_root"] = cache_root
    code_version()      # the code this worker imports, labelled as it is now (cli.main)


def default_cache_root() -> str:
    """Where per-worker Cython caches live by default: beside Brian2's own cache."""
    from brian2.codegen.runtime.cython_rt.extension_manager import get_cython_cache_dir

    base = get_cython_cache_dir() or os.path.join(os.path.expanduser("~"), ".cython", "brian")
    return os.path.join(os.path.dirname(base), "spiking_obs-workers")


def _worker_cache(cache_root: str | None) -> str | None:
    """Point Brian2 at this worker's Cython cache (``None``: the current process keeps its own)."""
    name = _WORKER["name"]
    try:
        from distributed import get_worker

        name = get_worker().name
    except (ImportError, ValueError):
        pass
    root = cache_root or _WORKER["cache_root"]
    if name is None or root is None:
        return None
    import brian2

    path = os.path.join(root, "worker-" + _SAFE.sub("_", str(name)))
    os.makedirs(path, exist_ok=True)
    brian2.prefs.codegen.runtime.cython.cache_dir = path
    return path


def _prepare_worker() -> str:
    """Import Brian2 and the figures in a worker's main thread (Brian2 installs a signal handler
    when imported, which only the main thread may do; Dask runs tasks in other threads)."""
    from spiking_obs.runner.reproduce import registry

    registry()
    code_version()      # the code this worker imports, labelled as it is now (cli.main)
    return "ready"


def dask_setup(worker) -> None:
    """``dask worker ADDRESS --nthreads 1 --preload spiking_obs.runner.sweep`` calls this at start."""
    _prepare_worker()


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, SpikingObsError):
        return str(exc)
    frame = traceback.extract_tb(exc.__traceback__)[-1:] or None
    where = f" ({Path(frame[0].filename).name}:{frame[0].lineno})" if frame else ""
    return f"{type(exc).__name__}: {exc}{where}"


def execute(task: Task, cache_root: str | None = None) -> dict[str, Any]:
    """Run ``task`` in this process into a temporary directory; return its files' bytes.

    Returns ``{"files": {ext: bytes}, "wall_s": s, "cache_dir": path}`` or, if the run fails,
    ``{"error": message, "wall_s": s}``: a failure is data, not an exception, so one failed task
    never stops a sweep.
    """
    from spiking_obs.runner.progress import simulated_total
    from spiking_obs.runner.reproduce import run_reproduction

    start = time.perf_counter()
    with _LOCK:
        simulated0 = simulated_total()
        try:
            cache = _worker_cache(cache_root)
            with tempfile.TemporaryDirectory(prefix=f"spiking-obs-{task.id}-") as tmp:
                paths = run_reproduction(task.id, tmp, seed=task.seed, quick=task.quick,
                                         target=task.target, settings=dict(task.settings),
                                         export=task.export, engine=task.engine)
                files = {ext: Path(p).read_bytes() for ext, p in paths.items()}
        except Exception as exc:  # noqa: BLE001 - reported as the task's error
            return {"error": _error_text(exc), "wall_s": time.perf_counter() - start}
        simulated = simulated_total() - simulated0
    return {"files": files, "wall_s": time.perf_counter() - start, "cache_dir": cache,
            "simulated_s": simulated}


def store(task: Task, root: str | os.PathLike, files: Mapping[str, bytes]) -> Path:
    """Write a task's files into its directory atomically, ``ID.json`` last; returns the json's path.

    An earlier ``ID.json`` is removed first, so a process killed while the new files are written
    leaves no json beside arrays it does not describe (and the json's digests catch any other mix).
    """
    out = task.out_dir(root)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob(f".{task.id}.*.tmp*"):  # left by a process killed mid-write
        stale.unlink(missing_ok=True)
    (out / f"{task.id}.json").unlink(missing_ok=True)
    for ext in set(EXPORTS) - set(files):  # an earlier run's export is not this result's
        (out / f"{task.id}.{ext}").unlink(missing_ok=True)
    for ext in sorted(files, key=lambda e: _FILE_ORDER.index(e) if e in _FILE_ORDER else -1):
        with atomic_path(out / f"{task.id}.{ext}") as tmp:
            tmp.write_bytes(files[ext])
    return out / f"{task.id}.json"


# --- the driver -----------------------------------------------------------------------------------

@dataclass
class SweepReport:
    """What a sweep did: tasks done, skipped (already complete) and failed (with their errors)."""

    done: list[Task] = field(default_factory=list)
    skipped: list[Task] = field(default_factory=list)
    failed: list[tuple[Task, str]] = field(default_factory=list)
    wall_s: float = 0.0


class _Bar:
    """Tasks done / running / failed: a tqdm bar and a line per task on a terminal, the lines
    alone otherwise (logs), only the failures with ``$SPIKING_OBS_QUIET=1``."""

    def __init__(self, total: int, workers: int, quiet: bool, bar: bool):
        self.total, self.workers, self.quiet = total, workers, quiet
        self.done = self.failed = 0
        self.simulated_s = 0.0
        self._start = time.perf_counter()
        self._tqdm = None
        if bar and not quiet:
            from tqdm.auto import tqdm

            self._tqdm = tqdm(total=total, desc="sweep", unit="task", file=sys.stderr,
                              dynamic_ncols=True)
            self._show()

    def _show(self) -> None:
        running = min(self.workers, self.total - self.done - self.failed)
        wall = time.perf_counter() - self._start
        ratio = f", sim/wall {self.simulated_s / wall:.2f}" if self.simulated_s and wall else ""
        self._tqdm.set_postfix_str(f"done {self.done}, running {running}, failed {self.failed}"
                                   f"{ratio}")

    def finished(self, task: Task, result: Mapping[str, Any]) -> None:
        """Count a finished task; report it (always, if it failed)."""
        failed = "error" in result
        self.simulated_s += float(result.get("simulated_s", 0.0))
        self.failed += failed
        self.done += not failed
        line = (f"[{task.label}] FAILED after {result['wall_s']:.1f} s: {result['error']}"
                if failed else f"[{task.label}] done ({result['wall_s']:.1f} s)")
        if self._tqdm is None:
            if failed or not self.quiet:
                print(line, file=sys.stderr, flush=True)
            return
        self._tqdm.update(1)
        self._show()
        self._tqdm.write(line, file=sys.stderr)

    def close(self) -> None:
        if self._tqdm is not None:
            self._tqdm.close()


def _as_completed(futures: Mapping, as_completed: Callable) -> Iterable:
    """``(task, result)`` of each future as it completes; a lost worker is the task's error."""
    for fut in as_completed(futures):
        try:
            result = fut.result()
        except Exception as exc:  # noqa: BLE001 - a worker died (killed, out of memory, lost)
            result = {"error": f"worker lost: {_error_text(exc)}", "wall_s": 0.0}
        yield futures[fut], result


def task_groups(tasks: Sequence[Task]) -> list[tuple[Task, ...]]:
    """``tasks`` in the groups a worker runs one after the other: the tasks of one setting and
    seed whose figures share runs (:attr:`~spiking_obs.runner.reproduce.Reproduction.shares`:
    Figs 18 and 19 make one observation run set, which the second then finds in the worker's
    store), every other task alone; in plan order."""
    from spiking_obs.runner.reproduce import registry

    entries, groups = registry(), {}
    for task in tasks:
        share = entries[task.id].shares if task.id in entries else ""
        key = (task.setting, task.seed, share) if share else (task.label,)
        groups.setdefault(key, []).append(task)
    return [tuple(g) for g in groups.values()]


def execute_group(tasks: Sequence[Task], cache_root: str | None = None) -> list[dict[str, Any]]:
    """:func:`execute` each of ``tasks`` in this worker, in order (one group of
    :func:`task_groups`)."""
    return [execute(task, cache_root) for task in tasks]


def _group_results(futures: Mapping, as_completed: Callable) -> Iterable:
    """``(task, result)`` of every task of each group's future as it completes."""
    for group, results in _as_completed(futures, as_completed):
        if isinstance(results, dict):             # the worker was lost: every task failed
            results = [results] * len(group)
        yield from zip(group, results)


def _run_local(tasks: Sequence[Task], jobs: int, cache_root: str | None) -> Iterable:
    if jobs == 1:
        for task in tasks:
            yield task, execute(task)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = multiprocessing.get_context("spawn")
    names = ctx.Queue()
    for k in range(jobs):
        names.put(k)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_pool_worker,
                             initargs=(names, cache_root)) as pool:
        yield from _group_results({pool.submit(execute_group, group): group
                                   for group in task_groups(tasks)}, as_completed)


def _run_dask(tasks: Sequence[Task], jobs: int, scheduler: str | None,
              cache_root: str | None, retries: int = 1,
              dashboard: str | None = None) -> Iterable:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                               dashboard_address=dashboard)
    client = Client(cluster if cluster is not None else scheduler)
    try:
        client.run(_prepare_worker)
        futures = {client.submit(execute_group, group, cache_root, pure=False, retries=retries,
                                 key=f"spiking-obs-{group[0].label}-{time.time_ns()}"): group
                   for group in task_groups(tasks)}
        yield from _group_results(futures, as_completed)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _results(todo: Sequence[Task], jobs: int, dask: bool, scheduler: str | None,
             cache_root: str | None, retries: int = 1, dashboard: str | None = None) -> Iterable:
    """(task, result) pairs as the tasks finish, from the chosen backend."""
    if jobs > 1 or dask or scheduler:
        cache_root = cache_root or default_cache_root()
    if dask or scheduler:
        return _run_dask(todo, jobs, scheduler, cache_root, retries, dashboard)
    return _run_local(todo, jobs, cache_root)


def _lock(root: Path):
    """The held lock on a sweep's output directory, or :class:`SweepLocked`."""
    from filelock import FileLock, Timeout

    lock = FileLock(str(root / LOCK_NAME))
    try:
        lock.acquire(timeout=0)
    except Timeout:
        raise SweepLocked(f"--out: another sweep is writing into {str(root)!r} (it holds "
                          f"{str(root / LOCK_NAME)!r}); wait for it to finish or choose another "
                          "--out") from None
    return lock


def _store_failure(task: Task, exc: BaseException) -> dict:
    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else _error_text(exc)
    return {"error": f"writing its files failed: {reason}", "wall_s": 0.0}


def run_sweep(tasks: Sequence[Task], root: str | os.PathLike, *, jobs: int = 1,
              dask: bool = False, scheduler: str | None = None, cache_root: str | None = None,
              quiet: bool | None = None, force: bool = False, retries: int = 1,
              dashboard: str | None = None,
              on_done: Callable[[Task, Mapping], None] | None = None) -> SweepReport:
    """Run the tasks not yet complete under ``root``; write their files; regenerate the summary.

    Parameters
    ----------
    tasks : sequence of Task
        What to run (see :func:`plan`).
    root : path
        The sweep's output directory; locked for the sweep's duration (``root/.sweep.lock``).
    jobs : int
        Workers: > 1 is a local process pool (or, with ``dask``, a Dask ``LocalCluster``) of that
        many (default 1: this process).
    dask, scheduler
        A Dask ``LocalCluster`` of ``jobs`` workers, or the Dask scheduler at that address.
    cache_root : str or None
        Where the per-worker Cython caches go (default :func:`default_cache_root`).
    quiet : bool or None
        Report failures only (default: ``$SPIKING_OBS_QUIET``).
    force : bool
        Let a task replace a result of the other size (quick vs paper; default False: refuse).
    retries : int
        Dask only: how often a task whose worker died is resubmitted (default 1).
    dashboard : str or None
        Dask ``LocalCluster`` only: serve the dashboard at this address (e.g. ``"127.0.0.1:8787"``);
        default None, no dashboard.
    on_done : callable or None
        ``on_done(task, result)`` as each task finishes (``result``: see :func:`execute`).

    Raises
    ------
    SweepLocked
        Another sweep holds ``root``.
    ConfigError
        A task would replace a result of the other size and ``force`` is not set.
    """
    from spiking_obs.runner.progress import QUIET_ENV, is_quiet
    from spiking_obs.runner.reproduce import size_conflict

    start = time.perf_counter()
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    lock = _lock(root)
    try:
        report = SweepReport()
        todo = []
        for task in tasks:
            (report.skipped if is_complete(task, root) else todo).append(task)
        conflicts = [] if force else [c for t in todo if (c := size_conflict(
            t.out_dir(root) / f"{t.id}.json", t.quick))]
        if conflicts:
            more = f" (and {len(conflicts) - 1} more)" if len(conflicts) > 1 else ""
            raise ConfigError(f"--out: {conflicts[0]}{more}")
        if todo:
            quiet = os.environ.get(QUIET_ENV, "0") == "1" if quiet is None else quiet
            bar = _Bar(len(todo), len(todo) if scheduler else jobs, quiet, not is_quiet())
            try:
                for task, result in _results(todo, jobs, dask, scheduler, cache_root, retries,
                                             dashboard):
                    if "error" not in result:
                        try:
                            store(task, root, result["files"])
                        except Exception as exc:  # noqa: BLE001 - one failed task, not a sweep
                            result = _store_failure(task, exc)
                    if "error" in result:
                        report.failed.append((task, result["error"]))
                    else:
                        report.done.append(task)
                    bar.finished(task, result)
                    if on_done is not None:
                        on_done(task, result)
            finally:
                bar.close()
        write_summary(root)
    finally:
        lock.release()
    report.wall_s = time.perf_counter() - start
    return report


# --- command line ----------------------------------------------------------------------------------

def add_sweep_parser(subparsers) -> None:
    """Register the ``sweep`` and ``summary`` commands on the CLI's subparsers."""
    sw = subparsers.add_parser("sweep", help="run figures over seeds and settings (resumable)")
    sw.add_argument("ids", nargs="+", metavar="ID", help="reproduction ids, or 'all'")
    sw.add_argument("--seeds", default="0", help="seeds: '0-4', '0,2,5' (default: 0)")
    sw.add_argument("--set", dest="set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a declared parameter; repeat a name to sweep its values")
    sw.add_argument("--quick", action="store_true", help="reduced-size runs")
    sw.add_argument("--out", default="sweep", help="output directory (default: sweep)")
    sw.add_argument("--jobs", type=int, default=1, help="local worker processes (default: 1)")
    sw.add_argument("--dask", action="store_true",
                    help="run on a Dask LocalCluster of --jobs workers instead of a process pool")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run on the Dask cluster whose scheduler is at ADDRESS")
    sw.add_argument("--cache-dir", default=None,
                    help="root of the per-worker Cython caches (default: beside Brian2's cache)")
    add_engine_options(sw)
    sw.add_argument("--export", action="append", choices=EXPORTS, default=[],
                    help="also write the runs' recordings (nwb: spikes and traces, pynwb)")
    sw.add_argument("--yes", action="store_true",
                    help=f"run more than {MAX_SEEDS} seeds (refused otherwise)")
    sw.add_argument("--force", action="store_true",
                    help="let quick results replace paper-size ones in --out, or the reverse")
    sw.add_argument("--retries", type=int, default=1,
                    help="Dask: resubmit a task whose worker died this often (default: 1)")
    sw.add_argument("--dashboard", default=None, metavar="ADDRESS",
                    help="--dask: serve the Dask dashboard at ADDRESS, e.g. 127.0.0.1:8787 "
                         "(default: none; anyone who reaches it sees the cluster)")
    su = subparsers.add_parser("summary", help="regenerate DIR/summary.{md,json} from result files")
    su.add_argument("dir", metavar="DIR", help="a sweep's output directory")
    su.add_argument("--markdown-table", action="store_true",
                    help="print the default setting's table (for the README) from "
                         "DIR/summary.json instead")


def _check_sweep_args(args) -> None:
    from spiking_obs.runtime import default_target

    if args.jobs < 1:
        raise ConfigError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.retries < 0:
        raise ConfigError(f"--retries must be a non-negative integer, got {args.retries}")
    if args.dashboard and not args.dask:
        raise ConfigError("--dashboard needs --dask (a --scheduler's cluster serves its own)")
    if args.target is None:
        default_target()  # a bad $SPIKING_OBS_TARGET fails here, before any task
    if args.scheduler and args.dask:
        raise ConfigError("--scheduler and --dask exclude each other (--dask starts a local "
                          "cluster; --scheduler uses an existing one)")
    if args.scheduler or args.dask:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ConfigError("--dask/--scheduler need dask.distributed: "
                              "pip install 'spiking-obs[dask]'") from None
    if "nwb" in args.export:
        from spiking_obs.runner.export import require_pynwb

        require_pynwb()


def _sweep(args) -> int:
    from spiking_obs.runner.reproduce import registry

    entries = registry()
    ids = list(entries) if args.ids == ["all"] else list(dict.fromkeys(args.ids))
    unknown = [i for i in ids if i not in entries]
    if unknown:
        raise ConfigError(f"unknown reproduction id(s) {', '.join(unknown)}; "
                          f"known: {', '.join(entries)} (or 'all')")
    _check_sweep_args(args)
    tasks = plan(ids, parse_seeds(args.seeds, cap=None if args.yes else MAX_SEEDS), args.set,
                 quick=args.quick, target=args.target, export=tuple(dict.fromkeys(args.export)),
                 engine=args.engine, fallback=args.ids == ["all"])
    others = engine_fallbacks(tasks, check_engine(args.engine))
    if others:
        print(f"sweep all --engine {args.engine}: {', '.join(others)} have no {args.engine} "
              f"coupling and run on the {DEFAULT_ENGINE} engine (their provenance says so)",
              flush=True)
    try:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create directory {args.out!r}: {exc.strerror}") from None
    report = run_sweep(tasks, args.out, jobs=args.jobs, dask=args.dask, scheduler=args.scheduler,
                       cache_root=args.cache_dir, force=args.force, retries=args.retries,
                       dashboard=args.dashboard)
    print(f"sweep: {len(tasks)} tasks: {len(report.done)} run, {len(report.skipped)} already "
          f"complete, {len(report.failed)} failed ({report.wall_s:.1f} s); summary in "
          f"{Path(args.out) / 'summary.md'}", flush=True)
    for task, error in report.failed:
        print(f"spiking-obs: error: {task.label}: {error}", file=sys.stderr)
    return 1 if report.failed else 0


def add_engine_options(parser: argparse.ArgumentParser) -> None:
    """``--target`` (the runtime engine's codegen target) and ``--engine`` of ``reproduce`` and
    ``sweep``."""
    parser.add_argument("--target", type=target_argument, default=None,
                        help="Brian2 codegen target of the runtime engine, one of "
                             f"{', '.join(TARGETS)} (default: $SPIKING_OBS_TARGET or cython)")
    parser.add_argument("--engine", choices=ENGINES, default=DEFAULT_ENGINE,
                        help="runtime (Python bridge, default) or standalone (the whole loop as "
                             "C++, figures that declare it; needs a C++ compiler)")


def target_argument(text: str) -> str:
    """argparse type of ``--target``: a codegen target (:func:`spiking_obs.runtime.check_target`;
    ``cpp_standalone`` is refused with a pointer to ``--engine``)."""
    try:
        return check_target(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run ``sweep`` or ``summary`` from parsed arguments; returns the exit status."""
    try:
        if args.command == "summary":
            if not Path(args.dir).is_dir():
                raise ConfigError(f"summary: {args.dir!r} is not a directory")
            if args.markdown_table:
                print(markdown_table(load_summary(args.dir)), end="")
                return 0
            records = collect(args.dir)
            if not records:
                raise ConfigError(f"summary: no result files under {args.dir!r} (expected "
                                  "<setting>/seed-N/ID.json)")
            for path in write_summary(args.dir, records):
                print(f"wrote {path}")
            return 0
        return _sweep(args)
    except SpikingObsError as exc:
        print(f"spiking-obs: error: {exc}", file=sys.stderr)
        return 2
