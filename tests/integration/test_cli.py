"""The command line: list, reproduce, and clean failures on bad arguments."""

import json
import os
import subprocess
import sys

import pytest

from spiking_obs.cli import main


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "spiking_obs", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_list_names_every_registered_reproduction():
    from spiking_obs.reproduce import registry

    out = run_cli("list")
    assert out.returncode == 0
    listed = [line.split()[0] for line in out.stdout.splitlines() if line.strip()]
    assert listed == list(registry())


@pytest.mark.parametrize("args, message", [
    (["reproduce", "no_such_fig"], "unknown reproduction id(s) no_such_fig"),
    (["reproduce", "all", "--seed", "-3"], "--seed must be a non-negative integer, got -3"),
])
def test_bad_arguments_exit_nonzero_with_one_line(args, message, tmp_path):
    out = run_cli(*args, "--out", str(tmp_path / "res"))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
    assert not (tmp_path / "res").exists() or not any((tmp_path / "res").iterdir())


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_out_dir(tmp_path):  # pragma: no cover - CI runs as root
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    assert main(["reproduce", "all", "--out", str(ro / "x")]) == 2


def test_out_path_that_is_a_file_is_rejected(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["reproduce", "all", "--out", str(blocker / "sub")]) == 2
    assert "--out" in capsys.readouterr().err


def test_reproduce_writes_all_three_files(tmp_path):
    out = run_cli("reproduce", "fig05", "--quick", "--target", "numpy", "--seed", "3",
                  "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["fig05.json", "fig05.npz", "fig05.png"]
    record = json.loads((tmp_path / "fig05.json").read_text())
    assert record["id"] == "fig05" and record["provenance"]["seed"] == 3
    assert set(record) >= {"id", "title", "metrics", "paper", "params", "provenance"}
