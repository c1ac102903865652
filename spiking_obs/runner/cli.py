"""Command-line entry point: ``spiking-obs list``, ``reproduce``, ``sweep`` and ``summary``.

    spiking-obs --version                        # package version, code digest, git revision
    spiking-obs list
    spiking-obs reproduce fig05 fig10 --out results --seed 0 --quick
    spiking-obs reproduce all
    spiking-obs reproduce all fig05 --quiet      # ids may repeat; each runs once, in paper order of
                                                 # first mention

Every failure is one line on stderr, ``spiking-obs: error: ...``:

- exit 2: bad arguments (an unknown option or id, a negative seed, an unwritable ``--out``, a bad
  ``$SPIKING_OBS_TARGET``, ``--export nwb`` without pynwb), reported before anything runs;
- exit 1: a reproduction failed. The line names the figure and the cause; the files of the
  reproductions that completed before it stay. ``--debug`` prints the full traceback instead.

``--quiet`` hides the progress bars (it sets ``$SPIKING_OBS_QUIET=1``, see
:mod:`spiking_obs.runner.progress`); ``--debug`` and ``--quiet`` are accepted before or after the
sub-command.

Adding a sub-command
--------------------
:func:`build_parser` builds the parser from :data:`SUBCOMMANDS`, a list of
``(add_parser, run)`` pairs: ``add_parser(subparsers)`` declares one or more sub-commands on the
``argparse`` sub-parsers object (``subparsers.add_parser("sweep", ...)``) and ``run(args) -> int``
runs them and returns the exit status. Register a new one in this module, below
:data:`SUBCOMMANDS`::

    from spiking_obs.runner.sweep import add_sweep_parser, run_sweep_command
    SUBCOMMANDS.append((add_sweep_parser, run_sweep_command))

The sub-parsers object of a built parser is also reachable as ``parser.subcommands``. A
:class:`~spiking_obs.errors.SpikingObsError` raised by ``run`` prints as one line with exit 1,
like a failing reproduction; any other exception is reported as one line too (``--debug``: the
traceback).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import traceback
from collections.abc import Callable
from typing import Any

from spiking_obs.errors import SpikingObsError
from spiking_obs.runner.progress import QUIET_ENV
from spiking_obs.runner.results import code_version
from spiking_obs.runner.sweep import EXPORTS, add_engine_options, add_sweep_parser, run_sweep_command

__all__ = ["main", "build_parser", "SUBCOMMANDS", "PROG"]

PROG = "spiking-obs"


def _one_line(text: str) -> str:
    """``text`` with every non-printable character (newlines, separators) escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class _OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``spiking-obs: error: ...``, exit 2."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        where = self.prog[len(PROG):].strip()
        hint = f" (see '{self.prog} --help')"
        self.exit(2, f"{PROG}: error: {_one_line(where + ': ' if where else '')}"
                     f"{_one_line(message)}{hint}\n")


class _VersionAction(argparse.Action):
    """``--version``: print :func:`~spiking_obs.runner.results.version_text` and exit 0 (computed
    only when asked: it digests the sources)."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        from spiking_obs.runner.results import version_text

        print(version_text())
        parser.exit(0)


def _add_common_options(parser: argparse.ArgumentParser, top: bool) -> None:
    # SUPPRESS below the top level: a sub-parser's default would overwrite the top-level value.
    default = {} if top else {"default": argparse.SUPPRESS}
    if "--debug" not in parser._option_string_actions:
        parser.add_argument("--debug", action="store_true", **default,
                            help="on an unexpected error print the traceback, not one line")
    if "--quiet" not in parser._option_string_actions:
        parser.add_argument("--quiet", action="store_true", **default,
                            help="no progress bars (sets $SPIKING_OBS_QUIET=1)")


def _add_list(subparsers) -> None:
    subparsers.add_parser("list", help="list every reproducible figure/experiment")


def _add_reproduce(subparsers) -> None:
    rep = subparsers.add_parser("reproduce", help="run reproductions and write ID.png/.json/.npz")
    rep.add_argument("ids", nargs="+", metavar="ID", help="reproduction ids, or 'all'")
    rep.add_argument("--out", default="results", help="output directory (default: results)")
    rep.add_argument("--seed", type=int, default=0, help="experiment seed, >= 0 (default: 0)")
    rep.add_argument("--quick", action="store_true",
                     help="reduced-size run (CI, smoke tests) instead of the paper's size")
    add_engine_options(rep)
    rep.add_argument("--export", action="append", choices=EXPORTS, default=[],
                     help="also write the run's recordings (nwb: spikes and traces)")
    rep.add_argument("--force", action="store_true",
                     help="let a quick result replace a paper-size one in --out, or the reverse")


def _fail(message: str, status: int = 2) -> int:
    print(f"{PROG}: error: {_one_line(message)}", file=sys.stderr)
    return status


def _run_list(args) -> int:
    from spiking_obs.runner.reproduce import registry

    entries = registry()
    width = max((len(k) for k in entries), default=0)
    for key, entry in entries.items():
        engines = ", ".join(entry.engines)
        note = f" ({entry.engine_note})" if entry.engine_note else ""
        print(f"{key:<{width}}  {entry.title}  [engine: {engines}"
              f"{' only' if len(entry.engines) == 1 else ''}{note}]")
    return 0


def _expand_ids(requested: list[str], known: list[str]) -> list[str]:
    """``all`` → every known id; duplicates dropped, first mention wins."""
    return list(dict.fromkeys(one for rid in requested
                              for one in (known if rid == "all" else [rid])))


def _check_out(out: str) -> str | None:
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        return f"--out: cannot create directory {out!r}: {exc.strerror or exc}"
    if not os.access(out, os.W_OK | os.X_OK):
        return f"--out: directory {out!r} is not writable"
    return None


def _check_up_front(args, ids: list[str]) -> str | None:
    """What would make a run fail, found before the first one: a bad ``$SPIKING_OBS_TARGET``,
    ``--export nwb`` without pynwb, a result of the other size in ``--out`` (without
    ``--force``)."""
    from spiking_obs.runner.reproduce import size_conflict
    from spiking_obs.runtime import default_target

    for rid in [] if args.force else ids:
        conflict = size_conflict(os.path.join(args.out, f"{rid}.json"), args.quick)
        if conflict:
            return f"--out: {conflict}"
    try:
        if args.target is None:
            default_target()
        if "nwb" in args.export:
            from spiking_obs.runner.export import require_pynwb

            require_pynwb()
    except SpikingObsError as exc:
        return str(exc)
    return None


def _run_reproduce(args) -> int:
    from spiking_obs.runner import reproduce

    entries = reproduce.registry()
    ids = _expand_ids(args.ids, list(entries))
    unknown = [i for i in ids if i not in entries]
    if unknown:
        return _fail(f"unknown reproduction id(s) {', '.join(unknown)}; "
                     f"known: {', '.join(entries)} (or 'all')")
    if args.seed < 0:
        return _fail(f"--seed must be a non-negative integer, got {args.seed}")
    refused = [i for i in ids if args.engine not in entries[i].engines]
    if refused:
        return _fail(f"--engine {args.engine}: {', '.join(refused)} do(es) not run on it (see "
                     f"'{PROG} list')")
    problem = _check_out(args.out) or _check_up_front(args, ids)
    if problem:
        return _fail(problem)
    for rid in ids:
        start = time.perf_counter()
        print(f"[{rid}] {entries[rid].title} ...", flush=True)
        try:
            paths = reproduce.run_reproduction(rid, args.out, seed=args.seed, quick=args.quick,
                                               target=args.target, export=tuple(args.export),
                                               engine=args.engine, force=args.force)
        except SpikingObsError as exc:
            if getattr(args, "debug", False):
                traceback.print_exc()
            return _fail(f"{rid}: {exc}", status=1)
        except Exception as exc:  # noqa: BLE001 - one line per failure is the CLI's contract
            if getattr(args, "debug", False):
                traceback.print_exc()
            return _fail(f"{rid} failed: {type(exc).__name__}: {_first_line(exc)}"
                         + ("" if getattr(args, "debug", False)
                            else " (run with --debug for the traceback)"), status=1)
        print(f"[{rid}] wrote {', '.join(str(p) for p in paths.values())} "
              f"({time.perf_counter() - start:.1f} s)", flush=True)
    return 0


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else "(no message)"


#: ``(add_parser(subparsers), run(args) -> int)`` per sub-command; see the module docstring.
SUBCOMMANDS: list[tuple[Callable[[Any], Any], Callable[[argparse.Namespace], int]]] = [
    (_add_list, _run_list),
    (_add_reproduce, _run_reproduce),
    (add_sweep_parser, run_sweep_command),   # sweep and summary
]


def build_parser() -> argparse.ArgumentParser:
    """The CLI's parser, with every sub-command of :data:`SUBCOMMANDS` registered.

    Each sub-parser gets ``--debug``/``--quiet`` and a default ``_run`` (its ``run`` callable);
    the sub-parsers object is ``parser.subcommands``.
    """
    parser = _OneLineParser(
        prog=PROG,
        description="Reproduce the figures of Hourdakis & Trahanias' model of observational learning.")
    _add_common_options(parser, top=True)
    parser.add_argument("--version", action=_VersionAction,
                        help="print the package version, the code digest and the git revision")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=_OneLineParser)
    for add, run in SUBCOMMANDS:
        before = set(sub.choices)
        add(sub)
        for name in set(sub.choices) - before:
            sub.choices[name].set_defaults(_run=run)
            _add_common_options(sub.choices[name], top=False)
    parser.subcommands = sub
    return parser



def main(argv: list[str] | None = None) -> int:
    """Run the CLI and return the exit status (0 ok, 1 a run failed, 2 bad arguments)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error already printed in one line (2)
        return exc.code if isinstance(exc.code, int) else 2
    if args.quiet:
        os.environ[QUIET_ENV] = "1"
    # the code version (and git state) of what this process imported, taken now: results
    # written hours later must not be labelled with edits made meanwhile
    code_version()
    try:
        return int(args._run(args))
    except KeyboardInterrupt:
        return _fail("interrupted", status=130)
    except SpikingObsError as exc:
        return _fail(f"{args.command}: {exc}", status=1)
    except Exception as exc:  # noqa: BLE001
        if args.debug:
            traceback.print_exc()
        return _fail(f"{args.command} failed: {type(exc).__name__}: {_first_line(exc)}", status=1)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
