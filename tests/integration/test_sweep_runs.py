"""Sweeps on real figures: SIGKILL mid-task and resume equals an uninterrupted sweep (process
pool); a two-worker Dask LocalCluster runs the same tasks to the same results."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spiking_obs.runner.sweep import plan, run_sweep

ROOT = Path(__file__).resolve().parents[2]
IDS, SEEDS = ["fig05", "fig12"], [0]


def _sweep_cmd(out):
    return [sys.executable, "-m", "spiking_obs", "sweep", *IDS, "--seeds", "0", "--quick",
            "--target", "numpy", "--out", str(out)]


def _metrics(root):
    return {str(p.relative_to(root)): json.loads(p.read_text())["metrics"]
            for p in sorted(Path(root).glob("*/seed-*/*.json"))}


def test_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SPIKING_OBS_QUIET": "1"}
    killed = tmp_path / "killed"
    first = killed / "default" / "seed-0" / "fig05.json"
    proc = subprocess.Popen(_sweep_cmd(killed), cwd=ROOT, env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 120
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # fig12 (~5 s) is now running
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert first.exists(), proc.stdout.read().decode()
    assert not (killed / "default" / "seed-0" / "fig12.json").exists()

    rerun = subprocess.run(_sweep_cmd(killed), cwd=ROOT, env=env, capture_output=True, text=True,
                           timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert re.search(r"2 tasks: 1 run, 1 already complete, 0 failed", rerun.stdout)
    assert not list(killed.rglob(".*.tmp*"))

    whole = tmp_path / "whole"
    report = run_sweep(plan(IDS, SEEDS, quick=True, target="numpy"), whole, jobs=2, quiet=True,
                       cache_root=str(tmp_path / "cache"))
    assert not report.failed and len(report.done) == 2
    assert _metrics(killed) == _metrics(whole) and len(_metrics(whole)) == 2
    summary = json.loads((killed / "summary.json").read_text())
    rows = summary["settings"]["default"]["figures"][0]["rows"]
    assert rows[0]["metric"] == "n_fields" and rows[0]["meets"] is True


@pytest.mark.timeout(180)
def test_dask_local_cluster_runs_the_same_tasks(tmp_path):
    pytest.importorskip("distributed")
    tasks = plan(["fig05"], [0, 1], quick=True, target="numpy")
    caches = []
    report = run_sweep(tasks, tmp_path / "dask", jobs=2, dask=True, quiet=True,
                       cache_root=str(tmp_path / "cache"),
                       on_done=lambda task, result: caches.append(result.get("cache_dir")))
    assert not report.failed and len(report.done) == 2
    # each worker has its own fixed-name Cython cache under the root
    assert all(re.fullmatch(r"worker-\d+", Path(c).name) for c in caches)
    assert {Path(c).parent for c in caches} == {tmp_path / "cache"}
    local = run_sweep(tasks, tmp_path / "local", quiet=True)
    assert len(local.done) == 2
    assert _metrics(tmp_path / "dask") == _metrics(tmp_path / "local")
    again = run_sweep(tasks, tmp_path / "dask", jobs=2, dask=True, quiet=True)
    assert len(again.skipped) == 2 and not again.done  # nothing to do: no cluster started


def test_two_runs_of_a_quick_figure_give_identical_metrics(tmp_path):
    """``metrics`` are a function of code, seed, size and settings: wall-clock times live in
    ``timing``, so the comparison is exact (fig12: a forward model trained from seeded draws)."""
    from spiking_obs.runner.reproduce import run_reproduction

    records = []
    for k in range(2):
        path = run_reproduction("fig12", tmp_path / str(k), seed=0, quick=True,
                                target="numpy")["json"]
        records.append(json.loads(path.read_text()))
    assert records[0]["metrics"] == records[1]["metrics"]
    assert records[0]["files"]["npz"] == records[1]["files"]["npz"]      # the same arrays too
    assert "wall_time_s" in records[0]["timing"]
    assert not {"wall_time_s", "real_time_factor", "follow_wall_s"} & set(records[0]["metrics"])


def test_concurrent_sweeps_on_one_out_one_runs_the_other_exits_2(tmp_path, capsys):
    from spiking_obs.runner.cli import main

    env = {**os.environ, "PYTHONPATH": str(ROOT), "SPIKING_OBS_QUIET": "1"}
    out = tmp_path / "shared"
    cmd = _sweep_cmd(out)
    cmd[cmd.index("--seeds") + 1] = "0-2"          # fig05 and fig12 for three seeds: ~20 s
    first = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    started = out / "default" / "seed-0" / "fig05.json"
    deadline = time.monotonic() + 120
    while first.poll() is None and time.monotonic() < deadline and not started.exists():
        time.sleep(0.05)
    assert first.poll() is None, first.communicate()
    second = main(cmd[cmd.index("sweep"):])          # the same sweep, while the first runs
    err = capsys.readouterr().err.strip().splitlines()
    _, first_err = first.communicate(timeout=300)
    assert first.returncode == 0, first_err
    assert second == 2 and len(err) == 1 and "another sweep is writing into" in err[0], err
    assert str(out / ".sweep.lock") in err[0]
    assert len(_metrics(out)) == 6
