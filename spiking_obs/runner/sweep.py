"""``spiking-obs sweep``: every (figure, seed, setting) as its own task, resumable, local or on Dask.

    spiking-obs sweep fig12 fig13 --seeds 0-4 --quick --jobs 2
    spiking-obs sweep fig13 --seeds 0,2 --set noise_levels=0.001,0.02 --set noise_levels=0.05
    spiking-obs sweep all --seeds 0-4 --scheduler tcp://head:8786
    spiking-obs summary sweep/

Each task writes what ``reproduce`` writes, into ``DIR/<setting>/seed-N/ID.{png,json,npz}``
(``<setting>`` is ``default`` or the overridden names and values, e.g. ``noise_levels=0.05``).
A task runs in a worker (the current process, a local process pool, or a Dask worker) into a
private temporary directory; the worker sends the files back and this process writes them
atomically, ``ID.json`` last, so the sweep's directory needs no shared file system and a task
killed at any point leaves no ``ID.json`` (only hidden ``.ID.*.tmp*`` files, removed on the rerun).

A rerun skips every task whose ``ID.json`` parses and names the same id, seed, settings, size
(``--quick``) and package version (and lists every ``--export`` asked for), and runs the rest.
A failed task is reported with its error and does not stop the others; the exit status is 1 if
any failed. After every sweep ``DIR/summary.{md,json}`` is regenerated from the files
(:mod:`spiking_obs.runner.summary`).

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
import itertools
import json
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

from spiking_obs.engine import DEFAULT_ENGINE, ENGINES, check_engine
from spiking_obs.errors import ConfigError, SpikingObsError
from spiking_obs.runner.results import atomic_path, to_jsonable
from spiking_obs.runner.settings import format_value
from spiking_obs.runner.summary import DEFAULT_SETTING, collect, load_summary, markdown_table, write_summary
from spiking_obs.runtime import TARGETS, check_target

__all__ = ["Task", "parse_seeds", "setting_dir", "plan", "is_complete", "execute", "store",
           "run_sweep", "SweepReport", "add_sweep_parser", "run_sweep_command", "EXPORTS"]

EXPORTS = ("nwb",)
_FILE_ORDER = ("png", "npz", "nwb", "json")  # json last: its presence means "complete"
_SAFE = re.compile(r"[^A-Za-z0-9._,=+-]")


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"0-4"``, ``"0,2,5"`` or a mix (``"0-2,7"``), in order, without repeats."""
    seeds: list[int] = []
    for part in str(text).split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if m is None or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
            raise ConfigError(f"--seeds: expected non-negative integers like '0-4' or '0,2,5', "
                              f"got {text!r}")
        lo = int(m.group(1))
        hi = lo if m.group(2) is None else int(m.group(2))
        seeds += [s for s in range(lo, hi + 1) if s not in seeds]
    return seeds


def setting_dir(settings: Mapping[str, Any]) -> str:
    """The directory name of a setting: ``default``, or ``name=value+name2=value2`` (sorted)."""
    if not settings:
        return DEFAULT_SETTING
    text = "+".join(f"{k}={format_value(settings[k])}" for k in sorted(settings))
    return _SAFE.sub("_", text)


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
         export: Sequence[str] = (), engine: str | None = None) -> list[Task]:
    """Every task of a sweep, by setting, then seed, then figure (registry order).

    ``engine``: every figure must run on it (ReproductionError naming the first that does not).
    """
    from spiking_obs.runner.reproduce import refuse_engine, registry

    entries = registry()
    engine = check_engine(engine)
    for rid in ids:
        refuse_engine(entries[rid], engine)
    grid = setting_grid(entries, ids, pairs)
    tasks = {}
    for rid in ids:
        for settings in grid[rid]:
            for seed in seeds:
                task = Task(rid, int(seed), tuple(sorted(settings.items())), quick, target,
                            tuple(export), engine)
                tasks[(task.setting, task.seed, rid)] = task
    order = {rid: k for k, rid in enumerate(entries)}
    return [tasks[k] for k in sorted(tasks, key=lambda k: (k[0] != DEFAULT_SETTING, k[0], k[1],
                                                            order[k[2]]))]


def is_complete(task: Task, root: str | os.PathLike) -> bool:
    """Whether ``task`` already has a valid result under ``root`` (so a rerun skips it)."""
    from spiking_obs import __version__

    out = task.out_dir(root)
    try:
        record = json.loads((out / f"{task.id}.json").read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(record, dict):
        return False
    prov = record.get("provenance") or {}
    exported = record.get("export") or {}
    return (record.get("id") == task.id and record.get("quick") == task.quick
            and prov.get("seed") == task.seed and prov.get("package_version") == __version__
            and prov.get("engine", DEFAULT_ENGINE) == task.engine
            and record.get("settings", {}) == to_jsonable(dict(task.settings))
            and all(fmt in exported for fmt in task.export)
            and all((out / f"{task.id}.{ext}").is_file() for ext in ("png", "npz")))


# --- the worker side ----------------------------------------------------------------------------

_WORKER = {"name": None, "cache_root": None}
_LOCK = threading.Lock()  # Brian2's state is per process: one task at a time per worker


def _init_pool_worker(names, cache_root: str | None) -> None:
    """Process-pool initializer: take a fixed worker name and set up its Cython cache."""
    _WORKER["name"] = str(names.get())
    _WORKER["cache_root"] = cache_root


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
    from spiking_obs.runner.reproduce import run_reproduction

    start = time.perf_counter()
    with _LOCK:
        try:
            cache = _worker_cache(cache_root)
            with tempfile.TemporaryDirectory(prefix=f"spiking-obs-{task.id}-") as tmp:
                paths = run_reproduction(task.id, tmp, seed=task.seed, quick=task.quick,
                                         target=task.target, settings=dict(task.settings),
                                         export=task.export, engine=task.engine)
                files = {ext: Path(p).read_bytes() for ext, p in paths.items()}
        except Exception as exc:  # noqa: BLE001 - reported as the task's error
            return {"error": _error_text(exc), "wall_s": time.perf_counter() - start}
    return {"files": files, "wall_s": time.perf_counter() - start, "cache_dir": cache}


def store(task: Task, root: str | os.PathLike, files: Mapping[str, bytes]) -> Path:
    """Write a task's files into its directory atomically, ``ID.json`` last; returns the json's path."""
    out = task.out_dir(root)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob(f".{task.id}.*.tmp*"):  # left by a process killed mid-write
        stale.unlink(missing_ok=True)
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
        self._tqdm = None
        if bar and not quiet:
            from tqdm import tqdm

            self._tqdm = tqdm(total=total, desc="sweep", unit="task", file=sys.stderr,
                              dynamic_ncols=True)
            self._show()

    def _show(self) -> None:
        running = min(self.workers, self.total - self.done - self.failed)
        self._tqdm.set_postfix_str(f"done {self.done}, running {running}, failed {self.failed}")

    def finished(self, task: Task, result: Mapping[str, Any]) -> None:
        """Count a finished task; report it (always, if it failed)."""
        failed = "error" in result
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
        futures = {pool.submit(execute, task): task for task in tasks}
        for fut in as_completed(futures):
            try:
                result = fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker died (killed, out of memory)
                result = {"error": f"worker lost: {_error_text(exc)}", "wall_s": 0.0}
            yield futures[fut], result


def _run_dask(tasks: Sequence[Task], jobs: int, scheduler: str | None,
              cache_root: str | None) -> Iterable:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    client = Client(cluster if cluster is not None else scheduler)
    try:
        client.run(_prepare_worker)
        futures = {client.submit(execute, task, cache_root, pure=False,
                                 key=f"spiking-obs-{task.label}-{time.time_ns()}"): task
                   for task in tasks}
        for fut in as_completed(futures):
            try:
                result = fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
                result = {"error": f"worker lost: {_error_text(exc)}", "wall_s": 0.0}
            yield futures[fut], result
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _results(todo: Sequence[Task], jobs: int, dask: bool, scheduler: str | None,
             cache_root: str | None) -> Iterable:
    """(task, result) pairs as the tasks finish, from the chosen backend."""
    if jobs > 1 or dask or scheduler:
        cache_root = cache_root or default_cache_root()
    if dask or scheduler:
        return _run_dask(todo, jobs, scheduler, cache_root)
    return _run_local(todo, jobs, cache_root)


def run_sweep(tasks: Sequence[Task], root: str | os.PathLike, *, jobs: int = 1,
              dask: bool = False, scheduler: str | None = None, cache_root: str | None = None,
              quiet: bool | None = None,
              on_done: Callable[[Task, Mapping], None] | None = None) -> SweepReport:
    """Run the tasks not yet complete under ``root``; write their files; regenerate the summary.

    ``jobs`` > 1: a local process pool of that many workers; ``dask``: a Dask ``LocalCluster`` of
    ``jobs`` workers; ``scheduler``: the Dask scheduler at that address; else this process.
    ``cache_root``: where the per-worker Cython caches go (default :func:`default_cache_root`).
    ``quiet``: report failures only (default: ``$SPIKING_OBS_QUIET``). ``on_done(task, result)``
    is called as each task finishes (``result``: see :func:`execute`).
    """
    from spiking_obs.runner.progress import QUIET_ENV, is_quiet

    start = time.perf_counter()
    report = SweepReport()
    todo = []
    for task in tasks:
        (report.skipped if is_complete(task, root) else todo).append(task)
    if todo:
        quiet = os.environ.get(QUIET_ENV, "0") == "1" if quiet is None else quiet
        bar = _Bar(len(todo), len(todo) if scheduler else jobs, quiet, not is_quiet())
        try:
            for task, result in _results(todo, jobs, dask, scheduler, cache_root):
                if "error" in result:
                    report.failed.append((task, result["error"]))
                else:
                    store(task, root, result["files"])
                    report.done.append(task)
                bar.finished(task, result)
                if on_done is not None:
                    on_done(task, result)
        finally:
            bar.close()
    Path(root).mkdir(parents=True, exist_ok=True)
    write_summary(root)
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
    su = subparsers.add_parser("summary", help="regenerate DIR/summary.{md,json} from result files")
    su.add_argument("dir", metavar="DIR", help="a sweep's output directory")
    su.add_argument("--markdown-table", action="store_true",
                    help="print the default setting's table (for the README) from "
                         "DIR/summary.json instead")


def _check_sweep_args(args) -> None:
    if args.jobs < 1:
        raise ConfigError(f"--jobs must be a positive integer, got {args.jobs}")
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
    tasks = plan(ids, parse_seeds(args.seeds), args.set, quick=args.quick, target=args.target,
                 export=tuple(dict.fromkeys(args.export)), engine=args.engine)
    try:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create directory {args.out!r}: {exc.strerror}") from None
    report = run_sweep(tasks, args.out, jobs=args.jobs, dask=args.dask, scheduler=args.scheduler,
                       cache_root=args.cache_dir)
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
            if not collect(args.dir):
                raise ConfigError(f"summary: no result files under {args.dir!r} (expected "
                                  "<setting>/seed-N/ID.json)")
            for path in write_summary(args.dir):
                print(f"wrote {path}")
            return 0
        return _sweep(args)
    except SpikingObsError as exc:
        print(f"spiking-obs: error: {exc}", file=sys.stderr)
        return 2
