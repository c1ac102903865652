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
