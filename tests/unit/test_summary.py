"""The sweep summary: headline declarations, statistics over seeds, verdicts, from files alone."""

import hashlib
import json
import statistics

import pytest

from spiking_obs.runner.cli import main
from spiking_obs.errors import ConfigError
from spiking_obs.runner.summary import (Headline, collect, headline_record, markdown_table, summarize,
                                 write_summary)


def _write(root, setting, seed, rid, order, headline, quick=True, settings=None):
    """A whole result as the runner writes it: png and npz beside a json with their digests."""
    path = root / setting / f"seed-{seed}" / f"{rid}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    files = {}
    for ext in ("png", "npz"):
        (path.parent / f"{rid}.{ext}").write_bytes(ext.encode())
        files[ext] = {"sha256": hashlib.sha256(ext.encode()).hexdigest(), "bytes": 3}
    path.write_text(json.dumps({
        "id": rid, "title": f"title {rid}", "order": order, "quick": quick,
        "settings": settings or {}, "metrics": {}, "headline": headline, "params": {},
        "timing": {}, "files": files,
        "provenance": {"seed": seed, "package_version": "0.1.0", "code_version": "sha256:x",
                       "engine": "runtime", "codegen_target": "numpy"}}))
    return path


def _entry(metric, value, op=None, paper=None):
    return {"metric": metric, "value": value, "op": op, "paper": paper}


def test_headline_declarations():
    metrics = {"err": {"up": 3.0, "down": 1.0}, "rmse_sigma_0.01": 0.2, "rmse_sigma_0.05": 0.4,
               "flag": True}
    paper = {"err": {"up": 2.0}, "delay": 5.0}
    rows = headline_record([("err.up", "<="), "err.down", ("rmse_sigma_*", "<", 0.3),
                            ("flag", "==", True), ("flag", None, "delay"), "absent"], metrics, paper)
    assert rows == [_entry("err.up", 3.0, "<=", 2.0), _entry("err.down", 1.0),
                    _entry("rmse_sigma_0.01", 0.2, "<", 0.3), _entry("rmse_sigma_0.05", 0.4, "<", 0.3),
                    _entry("flag", True, "==", True), _entry("flag", True, None, 5.0)]
    for bad in [("m", "≈"), (), ("m", "<", 1, 2), (3,)]:
        with pytest.raises(ConfigError, match="headline"):
            Headline.of(bad)


def test_statistics_verdicts_and_order_from_files(tmp_path):
    values = [1.5, 2.5, 1.0]
    for seed, v in enumerate(values):
        # written in reverse figure order; ids that no module registers (files alone suffice)
        _write(tmp_path, "default", seed, "zz_late", 20, [_entry("count", 18, "==", 18)])
        _write(tmp_path, "default", seed, "aa_early", 10,
               [_entry("err", v, "<=", 2.0), _entry("claim", v), _entry("gone", None)])
    _write(tmp_path, "gain=2", 0, "aa_early", 10, [_entry("err", 9.0, "<=", 2.0)],
           settings={"gain": 2.0})
    (tmp_path / "default" / "seed-0" / "junk.json").write_text("{not json")

    summary = summarize(collect(tmp_path))
    assert list(summary["settings"]) == ["default", "gain=2"]
    figs = summary["settings"]["default"]["figures"]
    assert [f["id"] for f in figs] == ["aa_early", "zz_late"]
    err, claim, gone = figs[0]["rows"]
    assert err["mean"] == pytest.approx(statistics.mean(values))
    assert err["sd"] == pytest.approx(statistics.stdev(values))
    assert (err["min"], err["max"], err["n"], err["seeds"]) == (1.0, 2.5, 3, [0, 1, 2])
    assert err["meets"] is True and err["n_meets"] == 2        # mean 1.67 <= 2; seed 1 misses
    assert claim["meets"] is None and claim["paper"] is None
    assert gone["n"] == 0 and gone["mean"] is None
    assert figs[1]["rows"][0]["sd"] == 0.0 and figs[1]["rows"][0]["n_meets"] == 3
    one = summary["settings"]["gain=2"]["figures"][0]["rows"][0]
    assert one["sd"] is None and one["meets"] is False and summary["settings"]["gain=2"][
        "settings"] == {"gain": 2.0}

    table = markdown_table(summary)
    assert "| `aa_early` | `err` | 1.667 ± 0.76 | 1–2.5 | 3 | quick | <= 2 | yes (2/3 seeds) |" in table
    assert "| `aa_early` | `claim` |" in table and "| — | — |" in table
    json_path, md_path = write_summary(tmp_path)
    assert json.loads(json_path.read_text()) == json.loads(json.dumps(summary))
    assert "## Setting `gain=2` (gain=2)" in md_path.read_text()


def test_summary_command_and_markdown_table_from_committed_summary(tmp_path, capsys):
    _write(tmp_path, "default", 0, "aa", 1, [_entry("err", 1.0, "<=", 2.0)])
    assert main(["summary", str(tmp_path)]) == 0
    assert (tmp_path / "summary.md").is_file()
    committed = tmp_path / "committed"
    committed.mkdir()
    (committed / "summary.json").write_text((tmp_path / "summary.json").read_text())
    capsys.readouterr()
    assert main(["summary", str(committed), "--markdown-table"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| id | metric |") and "| `aa` | `err` | 1 | 1–1 | 1 |" in out


def test_committed_summary_is_never_replaced_by_an_empty_one(tmp_path, capsys):
    _write(tmp_path, "default", 0, "aa", 1, [_entry("err", 1.0)])
    write_summary(tmp_path)
    committed = tmp_path / "committed"
    committed.mkdir()
    kept = (tmp_path / "summary.json").read_text()
    (committed / "summary.json").write_text(kept)
    write_summary(committed)
    assert (committed / "summary.json").read_text() == kept
    assert main(["summary", str(committed)]) == 2
    assert "no result files" in capsys.readouterr().err
