"""A result on disk is whole and current, or it is not taken for one: the kill, rerun and
concurrency cases of issue #23, on throw-away reproductions (no simulation).

Each case is written against the public API that existed before the fix (``is_complete``,
``store``, ``run_sweep``, ``collect``, the CLI), so each one fails on the code before it.
"""

import json
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from spiking_obs.runner import reproduce
from spiking_obs.runner.cli import main
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.summary import collect, summarize
from spiking_obs.runner.sweep import Task, is_complete, plan, run_sweep, store


@pytest.fixture
def entry():
    """One throw-away reproduction ``t_unit``: a seed-derived metric and a small array."""

    def run(ctx):
        import matplotlib.pyplot as plt

        draw = ctx.rng("m").random()
        return Outcome(figure=plt.figure(figsize=(1, 1)), metrics={"m": draw},
                       arrays={"x": np.full(3, draw)})

    reproduction("t_unit", "a unit", order=990, headline=("m",))(run)
    yield "t_unit"
    reproduce._REGISTRY.pop("t_unit", None)


def _done(root, seed=0, target="numpy", quick=True):
    task = Task("t_unit", seed, quick=quick, target=target)
    report = run_sweep([task], root, quiet=True)
    assert report.done == [task] and is_complete(task, root)
    return task, task.out_dir(root)


def test_kill_between_the_arrays_and_the_json_leaves_no_complete_result(tmp_path, entry,
                                                                         monkeypatch):
    task, out = _done(tmp_path, seed=0)
    other, _ = _done(tmp_path / "other", seed=1)  # the files a second run would write
    new = {ext: (other.out_dir(tmp_path / "other") / f"t_unit.{ext}").read_bytes()
           for ext in ("png", "npz", "json")}
    import spiking_obs.runner.sweep as sweep

    real = sweep.atomic_path

    def killed_at_json(path, *a, **k):
        if str(path).endswith(".json"):
            raise KeyboardInterrupt("SIGKILL")
        return real(path, *a, **k)

    monkeypatch.setattr(sweep, "atomic_path", killed_at_json)
    with pytest.raises(KeyboardInterrupt):
        store(task, tmp_path, new)
    assert (out / "t_unit.npz").read_bytes() == new["npz"]
    assert not is_complete(task, tmp_path)          # the old json never vouches for new arrays


def test_arrays_replaced_under_an_old_json_are_not_complete(tmp_path, entry):
    task, out = _done(tmp_path, seed=0)
    _, other = _done(tmp_path / "other", seed=1)
    shutil.copy(other / "t_unit.npz", out / "t_unit.npz")  # a valid npz, but not this result's
    assert not is_complete(task, tmp_path)


def test_a_zero_byte_npz_is_not_complete_and_not_summarized(tmp_path, entry, capsys):
    task, out = _done(tmp_path)
    (out / "t_unit.npz").write_bytes(b"")
    assert not is_complete(task, tmp_path)
    assert collect(tmp_path) == []
    assert "t_unit.json" in capsys.readouterr().err


def test_a_target_change_reruns(tmp_path, entry):
    _done(tmp_path, target="numpy")
    assert not is_complete(Task("t_unit", 0, quick=True, target="cython"), tmp_path)


def test_a_code_change_reruns(tmp_path, entry):
    """A result whose code version is not this code's (as after an edit) is stale."""
    task, out = _done(tmp_path)
    path = out / "t_unit.json"
    record = json.loads(path.read_text())
    record["provenance"]["code_version"] = "sha256:0000000000000000"
    path.write_text(json.dumps(record))
    assert not is_complete(task, tmp_path)
    again = run_sweep([task], tmp_path, quiet=True)
    assert again.done == [task] and is_complete(task, tmp_path)


def test_a_json_without_required_keys_is_not_complete(tmp_path, entry):
    task, out = _done(tmp_path)
    path = out / "t_unit.json"
    record = json.loads(path.read_text())
    path.write_text(json.dumps({k: v for k, v in record.items() if k != "metrics"}))
    assert not is_complete(task, tmp_path)


def test_a_truncated_json_is_rerun_and_named_by_the_summary(tmp_path, entry, capsys):
    task, out = _done(tmp_path)
    _done(tmp_path, seed=1)
    path = out / "t_unit.json"
    path.write_text(path.read_text()[:-40])
    assert not is_complete(task, tmp_path)
    capsys.readouterr()
    assert main(["summary", str(tmp_path)]) == 0      # the other seed is still summarized
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "not valid JSON" in err[0]


def test_a_malformed_record_is_one_line_naming_the_file(tmp_path, entry, capsys):
    task, out = _done(tmp_path)
    _done(tmp_path, seed=1)
    path = out / "t_unit.json"
    record = json.loads(path.read_text())
    record["headline"] = [{"value": 1.0}]            # no "metric": a KeyError in summarize before
    path.write_text(json.dumps(record))
    capsys.readouterr()
    assert main(["summary", str(tmp_path)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "headline[0]" in err[0]


def test_a_copied_seed_folder_counts_once(tmp_path, entry, capsys):
    task, out = _done(tmp_path, seed=0)
    for seed in (1, 2):
        shutil.copytree(out, tmp_path / "default" / f"seed-{seed}")
    records = collect(tmp_path)
    assert len(records) == 1
    row = summarize(records)["settings"]["default"]["figures"][0]["rows"][0]
    assert row["n"] == 1 and row["seeds"] == [0]
    assert capsys.readouterr().err.count("a copied or moved file") == 2
    assert not is_complete(Task("t_unit", 1, quick=True, target="numpy"), tmp_path)


def test_a_concurrent_sweep_on_the_same_out_exits_2_with_one_line(tmp_path, entry, capsys):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from filelock import FileLock; "
         f"lock = FileLock({str(tmp_path / '.sweep.lock')!r}); lock.acquire(); "
         "print('held', flush=True); "
         "time.sleep(60)"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        start = time.monotonic()
        status = main(["sweep", "t_unit", "--quick", "--target", "numpy", "--out", str(tmp_path)])
        err = capsys.readouterr().err
        assert status == 2 and err.count("\n") == 1 and "another sweep" in err, err
        assert time.monotonic() - start < 30 and not (tmp_path / "default").exists()
    finally:
        holder.kill()
        holder.wait()
    assert main(["sweep", "t_unit", "--quick", "--target", "numpy", "--out", str(tmp_path)]) == 0


def test_quick_and_paper_results_never_silently_replace_each_other(tmp_path, entry, capsys):
    _done(tmp_path, quick=False)
    paper = (tmp_path / "default" / "seed-0" / "t_unit.json").read_text()
    args = ["sweep", "t_unit", "--quick", "--target", "numpy", "--out", str(tmp_path)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "paper-size result" in err and "--force" in err
    assert (tmp_path / "default" / "seed-0" / "t_unit.json").read_text() == paper
    assert main(args + ["--force"]) == 0
    assert json.loads((tmp_path / "default" / "seed-0" / "t_unit.json").read_text())["quick"]
    rep = tmp_path / "rep"
    assert main(["reproduce", "t_unit", "--quick", "--target", "numpy", "--out", str(rep)]) == 0
    capsys.readouterr()
    assert main(["reproduce", "t_unit", "--target", "numpy", "--out", str(rep)]) == 2
    assert "quick result" in capsys.readouterr().err


def test_a_failed_store_is_one_failed_task(tmp_path, entry, monkeypatch):
    import spiking_obs.runner.sweep as sweep

    real = sweep.store

    def disk_full_for_seed_1(task, root, files):
        if task.seed == 1:
            raise OSError(28, "No space left on device")
        return real(task, root, files)

    monkeypatch.setattr(sweep, "store", disk_full_for_seed_1)
    report = run_sweep(plan(["t_unit"], [0, 1, 2], quick=True, target="numpy"), tmp_path,
                       quiet=True)
    assert [t.seed for t in report.done] == [0, 2]
    assert [(t.seed, "No space left on device" in e) for t, e in report.failed] == [(1, True)]
    assert (tmp_path / "summary.json").is_file()


def test_run_reproduction_killed_at_the_json_leaves_no_json(tmp_path, entry, monkeypatch):
    reproduce.run_reproduction("t_unit", tmp_path, seed=0, quick=True, target="numpy")

    def killed(path, data, **kw):
        raise KeyboardInterrupt("SIGKILL")

    monkeypatch.setattr(reproduce, "write_json", killed)
    with pytest.raises(KeyboardInterrupt):
        reproduce.run_reproduction("t_unit", tmp_path, seed=1, quick=True, target="numpy")
    assert not (tmp_path / "t_unit.json").exists()


def test_the_code_version_follows_every_source_edit(tmp_path):
    from spiking_obs.runner.results import code_version, source_digest

    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    (pkg / "notes.md").write_text("not code")
    before = source_digest({"pkg": pkg})
    (pkg / "notes.md").write_text("still not code")
    assert source_digest({"pkg": pkg}) == before
    (pkg / "sub" / "b.py").write_text("y = 3\n")              # one character of one file
    assert source_digest({"pkg": pkg}) != before
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    (pkg / "sub" / "b.py").rename(pkg / "sub" / "c.py")       # a rename counts too
    assert source_digest({"pkg": pkg}) != before
    assert code_version().startswith("sha256:") and len(code_version()) == 7 + 16


def test_version_prints_the_code_digest(capsys):
    from spiking_obs.runner.results import code_version

    assert main(["--version"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("spiking-obs 0.1.0 (code ") and code_version() in out
