"""The paper-vs-ours summary of a sweep, built from its result files alone.

Every reproduction marks its headline metrics (``@reproduction(..., headline=...)``); each
``ID.json`` carries them (``"headline"``: metric, value, comparator, the paper's value).
:func:`write_summary` reads every ``DIR/<setting>/seed-N/ID.json`` of a sweep and writes
``DIR/summary.json`` and ``DIR/summary.md``: per setting, one row per headline metric in figure
order, with mean ± sd over seeds, min–max, the number of seeds, the paper's value and whether ours
meets it. Nothing is re-run and no figure module is imported, so a summary can be regenerated
anywhere the files are (``spiking-obs summary DIR``).

A headline is declared as ``"metric"`` (shown beside the paper's value at the same path, if any;
no verdict), ``("metric", op)`` (compared with the paper's value at the same path) or
``("metric", op, target)`` with ``target`` a number or bool (the paper's value where the paper's
dict holds none under that path) or a dotted path into the paper's dict. ``op`` is one of
``<= < >= > ==`` or ``None`` (show, do not judge). Paths are dotted (``angular_error_deg.up``); a
top-level ``*`` pattern (``rmse_heldout_m_sigma_*``) marks every metric it matches, so a headline
follows a setting that changes which metrics a run has.
"""

from __future__ import annotations

import fnmatch
import json
import math
import operator
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spiking_obs.errors import ConfigError
from spiking_obs.runner.results import atomic_path, write_json
from spiking_obs.runner.settings import format_value

__all__ = ["Headline", "headline_record", "collect", "summarize", "write_summary", "load_summary",
           "markdown_table", "DEFAULT_SETTING"]

DEFAULT_SETTING = "default"
_OPS = {"<=": operator.le, "<": operator.lt, ">=": operator.ge, ">": operator.gt,
        "==": lambda a, b: math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)}
_MISSING = object()


def _lookup(tree: Any, path: str) -> Any:
    """``tree["a"]["b"]`` for ``path="a.b"`` (a key may itself hold dots: ``sigma_0.01``);
    ``_MISSING`` where no key matches."""
    if not isinstance(tree, Mapping):
        return _MISSING
    if path in tree:
        return tree[path]
    parts = path.split(".")
    for k in range(1, len(parts)):
        head = ".".join(parts[:k])
        if head in tree:
            found = _lookup(tree[head], ".".join(parts[k:]))
            if found is not _MISSING:
                return found
    return _MISSING


@dataclass(frozen=True)
class Headline:
    """One headline metric of a reproduction and how it is judged against the paper."""

    metric: str
    op: str | None = None
    target: Any = None

    @classmethod
    def of(cls, spec: str | Sequence | Headline) -> Headline:
        """A :class:`Headline` from ``"metric"``, ``(metric, op)`` or ``(metric, op, target)``."""
        if isinstance(spec, Headline):
            return spec
        parts = (spec,) if isinstance(spec, str) else tuple(spec)
        if not parts or len(parts) > 3 or not isinstance(parts[0], str):
            raise ConfigError(f"headline: expected 'metric', (metric, op) or (metric, op, target), "
                              f"got {spec!r}")
        h = cls(*parts)
        if h.op is not None and h.op not in _OPS:
            raise ConfigError(f"headline {h.metric}: op must be one of {list(_OPS)} or None, "
                              f"got {h.op!r}")
        return h

    def paper_value(self, paper: Mapping[str, Any]) -> Any:
        """The paper's value this metric is shown against (``None``: the paper gives none)."""
        if isinstance(self.target, str):
            value = _lookup(paper, self.target)
        elif self.target is not None:
            return self.target
        else:
            value = _lookup(paper, self.metric)
        return None if value is _MISSING else value

    def resolve(self, metrics: Mapping[str, Any], paper: Mapping[str, Any]) -> list[dict]:
        """The entries written into ``ID.json`` (none if this run has no such metric)."""
        if "*" in self.metric:
            names = fnmatch.filter(metrics, self.metric)
            return [row for n in names
                    for row in Headline(n, self.op, self.target).resolve(metrics, paper)]
        value = _lookup(metrics, self.metric)
        if value is _MISSING:
            return []
        return [{"metric": self.metric, "value": value, "op": self.op,
                 "paper": self.paper_value(paper)}]


def headline_record(specs: Sequence, metrics: Mapping[str, Any],
                    paper: Mapping[str, Any]) -> list[dict]:
    """The ``"headline"`` list of an ``ID.json`` (metrics a run did not produce are left out)."""
    return [row for s in specs for row in Headline.of(s).resolve(metrics, paper)]


def _number(x: Any) -> float | None:
    if isinstance(x, bool):
        return float(x)
    if isinstance(x, (int, float)) and math.isfinite(x):
        return float(x)
    return None


def _meets(op: str | None, value: float | None, paper: Any) -> bool | None:
    target = _number(paper)
    if op is None or value is None or target is None:
        return None
    return bool(_OPS[op](value, target))


def _where_it_belongs(record: Mapping, path: Path) -> str | None:
    """Why ``record`` is not the result its path names (``<setting>/seed-N/ID.json``), or None."""
    from spiking_obs.runner.sweep import setting_dir

    seed = record["provenance"]["seed"]
    expected = {"file name": (path.stem, record["id"]),
                "seed folder": (path.parent.name, f"seed-{seed}"),
                "setting folder": (path.parent.parent.name, setting_dir(record["settings"]))}
    for what, (have, want) in expected.items():
        if have != want:
            return f"its {what} is {have!r} but the record is {want!r} (a copied or moved file)"
    return None


def collect(root: str | Path, warn=None) -> list[dict]:
    """Every whole result record under ``root/<setting>/seed-N/ID.json``, once each.

    A file is skipped, with a warning naming it, when it is not a whole result
    (:func:`~spiking_obs.runner.results.check_result`: unreadable, truncated, malformed, a listed
    file missing or not matching its SHA-256), when its path does not match its contents (id,
    seed, setting: a copied ``seed-0`` folder counts once, not three times), or when it repeats a
    (setting, id, seed) already counted.

    Parameters
    ----------
    root : path
        A sweep's output directory.
    warn : callable or None
        Called with one line per skipped file (default: print to stderr as
        ``spiking-obs: warning: ...``).
    """
    from spiking_obs.runner.results import check_result

    if warn is None:
        def warn(line):
            print(f"spiking-obs: warning: {line}", file=sys.stderr)
    records, seen = [], {}
    for path in sorted(Path(root).glob("*/seed-*/*.json")):
        record, problem = check_result(path)
        problem = problem or _where_it_belongs(record, path)
        key = None if problem else (path.parent.parent.name, record["id"],
                                    record["provenance"]["seed"])
        if key in seen:
            problem = f"repeats {'/'.join(map(str, key))}, already counted from {seen[key]}"
        if problem:
            warn(f"summary: skipped {path}: {problem}")
            continue
        seen[key] = path
        record["_setting_dir"] = key[0]
        records.append(record)
    return records


def _row(entries: list[tuple[int, dict]]) -> dict:
    seeds = [s for s, _ in entries]
    first = entries[0][1]
    values = [_number(e["value"]) for _, e in entries]
    nums = [v for v in values if v is not None]
    row = {"metric": first["metric"], "op": first["op"], "paper": first["paper"],
           "seeds": seeds, "values": [e["value"] for _, e in entries], "n": len(nums)}
    if nums:
        mean = float(np.mean(nums))
        row.update(mean=mean, sd=float(np.std(nums, ddof=1)) if len(nums) > 1 else None,
                   min=float(np.min(nums)), max=float(np.max(nums)),
                   meets=_meets(first["op"], mean, first["paper"]))
        verdicts = [_meets(first["op"], v, first["paper"]) for v in nums]
        row["n_meets"] = None if row["meets"] is None else int(sum(bool(v) for v in verdicts))
    else:
        row.update(mean=None, sd=None, min=None, max=None, meets=None, n_meets=None)
    return row


def summarize(records: Sequence[dict]) -> dict:
    """The summary of result records (see :func:`collect`): settings → figures → headline rows."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["_setting_dir"], r["id"]), []).append(r)
    settings: dict[str, dict] = {}
    for (setting, rid), recs in groups.items():
        recs.sort(key=lambda r: r["provenance"]["seed"])
        by_metric: dict[str, list[tuple[int, dict]]] = {}
        for r in recs:
            for entry in r.get("headline", []):
                by_metric.setdefault(entry["metric"], []).append((r["provenance"]["seed"], entry))
        sizes = sorted({"quick" if r.get("quick") else "paper" for r in recs})
        block = settings.setdefault(setting, {"settings": recs[0].get("settings", {}),
                                              "figures": []})
        block["figures"].append({
            "id": rid, "title": recs[0].get("title", ""), "order": recs[0].get("order", 100),
            "size": "+".join(sizes), "seeds": [r["provenance"]["seed"] for r in recs],
            "package_version": sorted({r["provenance"].get("package_version") for r in recs}),
            "rows": [_row(v) for v in by_metric.values()]})
    for block in settings.values():
        block["figures"].sort(key=lambda f: (f["order"], f["id"]))
    ordered = sorted(settings, key=lambda s: (s != DEFAULT_SETTING, s))
    return {"settings": {s: settings[s] for s in ordered}}


def _fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, (list, tuple)):
        return ", ".join(_fmt(v) for v in x)
    return str(x)


def _cell_ours(row: dict) -> str:
    if row["mean"] is None:
        return "—"
    sd = "" if row["sd"] is None else f" ± {row['sd']:.2g}"
    return f"{row['mean']:.4g}{sd}"


def _cell_meets(row: dict) -> str:
    if row["meets"] is None:
        return "—"
    return f"{'yes' if row['meets'] else 'no'} ({row['n_meets']}/{row['n']} seeds)"


def markdown_table(summary: Mapping, setting: str = DEFAULT_SETTING) -> str:
    """One setting's rows as a Markdown table (what the README's "What is reproduced" shows)."""
    block = summary["settings"].get(setting)
    head = ("| id | metric | ours: mean ± sd | min–max | seeds | size | paper | meets |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- |\n")
    if block is None:
        return head
    lines = []
    for fig in block["figures"]:
        for row in fig["rows"]:
            op = f"{row['op']} " if row["op"] and row["paper"] is not None else ""
            span = "—" if row["min"] is None else f"{row['min']:.4g}–{row['max']:.4g}"
            lines.append(f"| `{fig['id']}` | `{row['metric']}` | {_cell_ours(row)} | {span} | "
                         f"{row['n']} | {fig['size']} | {op}{_fmt(row['paper'])} | "
                         f"{_cell_meets(row)} |")
    return head + "\n".join(lines) + ("\n" if lines else "")


def _markdown(summary: Mapping, root: Path) -> str:
    out = [f"# Sweep summary: `{root.name}`", "",
           "Generated from the result files by `spiking-obs summary`; mean ± sd (sample s.d.) over "
           "seeds, min–max, the paper's value and whether the mean meets it (in how many seeds "
           "each seed's value does). \"—\": the paper gives no number to compare with.", ""]
    for setting, block in summary["settings"].items():
        named = ", ".join(f"{k}={format_value(v)}" for k, v in block["settings"].items())
        out += [f"## Setting `{setting}`" + (f" ({named})" if named else ""), "",
                markdown_table(summary, setting)]
    return "\n".join(out)


def write_summary(root: str | Path, records: Sequence[dict] | None = None) -> tuple[Path, Path]:
    """Regenerate ``root/summary.json`` and ``root/summary.md`` from the result files.

    ``records``: what :func:`collect` returned for ``root`` (default: collect now). A directory
    without result files keeps the summary it has (a committed summary is never replaced by an
    empty one).
    """
    root = Path(root)
    records = collect(root) if records is None else records
    json_path, md_path = root / "summary.json", root / "summary.md"
    if not records and json_path.exists():
        return json_path, md_path
    summary = summarize(records)
    write_json(json_path, summary)
    with atomic_path(md_path) as tmp:
        tmp.write_text(_markdown(summary, root))
    return json_path, md_path


def load_summary(root: str | Path) -> dict:
    """``root/summary.json`` if there is one (a committed summary), else built from the files."""
    path = Path(root) / "summary.json"
    if path.is_file():
        try:
            return json.loads(path.read_text())
        except ValueError:
            raise ConfigError(f"summary: {str(path)!r} is not valid JSON") from None
    return summarize(collect(root))
