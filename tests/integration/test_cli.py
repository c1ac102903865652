"""The command line: list, reproduce, and clean failures on bad arguments."""

import json
import os
import subprocess
import sys

import pytest

from spiking_obs.runner.cli import main


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "spiking_obs", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_list_names_every_registered_reproduction():
    from spiking_obs.runner.reproduce import registry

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


@pytest.mark.parametrize("under_file", [True, False])
def test_out_path_that_cannot_be_a_directory_is_rejected(tmp_path, capsys, under_file):
    # A path under a regular file, or the file itself, fails for root too (unlike permissions).
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = blocker / "sub" if under_file else blocker
    assert main(["reproduce", "all", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("spiking-obs: error: --out: cannot create")


@pytest.fixture
def fake_runs(monkeypatch):
    """Replace the reproduction runner: record the ids asked for, raise for ids in ``fail``."""
    from spiking_obs.runner import reproduce

    calls, fail = [], {}

    def run(rid, out, **kw):
        calls.append(rid)
        if rid in fail:
            raise fail[rid]
        return {}

    monkeypatch.setattr(reproduce, "run_reproduction", run)
    return calls, fail


def test_all_plus_ids_runs_each_once_in_order(fake_runs, tmp_path):
    from spiking_obs.runner.reproduce import registry

    calls, _ = fake_runs
    assert main(["reproduce", "fig07", "all", "fig05", "--out", str(tmp_path), "--quiet"]) == 0
    ids = list(registry())
    assert calls == ["fig07"] + [i for i in ids if i != "fig07"]


@pytest.mark.parametrize("argv, where", [
    (["reproduce", "fig05", "--seed", "x"], "reproduce: argument --seed: invalid int value"),
    (["reproduce"], "reproduce: the following arguments are required: ID"),
    (["frobnicate"], "argument COMMAND: invalid choice: 'frobnicate'"),
    (["reproduce", "fig05", "--target", "cpp_standalone"],
     "argument --target: codegen target: cpp_standalone is not a codegen target"),
    ([], "the following arguments are required: COMMAND"),
])
def test_usage_errors_are_one_line_with_status_2(argv, where, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("spiking-obs: error: ") and where in lines[0]


def test_unexpected_failure_is_one_line_naming_the_figure(fake_runs, tmp_path, capsys):
    calls, fail = fake_runs
    fail["fig07"] = ZeroDivisionError("float division by zero")
    assert main(["reproduce", "fig05", "fig07", "fig10", "--out", str(tmp_path)]) == 1
    assert calls == ["fig05", "fig07"]                       # stops at the failure
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["spiking-obs: error: fig07 failed: ZeroDivisionError: float division by zero "
                   "(run with --debug for the traceback)"]
    assert main(["reproduce", "fig07", "--out", str(tmp_path), "--debug"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "ZeroDivisionError" in err


def test_package_error_in_a_run_is_one_line(fake_runs, tmp_path, capsys):
    from spiking_obs.errors import ConfigError

    _, fail = fake_runs
    fail["fig05"] = ConfigError("LiquidConfig.tau_mem: expected a time, got 5.0")
    assert main(["reproduce", "fig05", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["spiking-obs: error: fig05: LiquidConfig.tau_mem: expected a time, got 5.0"]


def test_quiet_sets_the_progress_switch(fake_runs, tmp_path, monkeypatch):
    from spiking_obs.runner.progress import QUIET_ENV

    monkeypatch.delenv(QUIET_ENV, raising=False)
    assert main(["reproduce", "fig05", "--out", str(tmp_path)]) == 0
    assert os.environ.get(QUIET_ENV) is None
    assert main(["--quiet", "reproduce", "fig05", "--out", str(tmp_path)]) == 0
    assert os.environ[QUIET_ENV] == "1"


def test_a_registered_subcommand_is_parsed_and_run(monkeypatch, capsys):
    from spiking_obs.runner import cli

    def add(subparsers):
        p = subparsers.add_parser("hello")
        p.add_argument("--n", type=int, default=1)

    monkeypatch.setattr(cli, "SUBCOMMANDS", cli.SUBCOMMANDS + [(add, lambda a: a.n + 40)])
    assert "hello" in cli.build_parser().subcommands.choices
    assert main(["hello", "--n", "2"]) == 42
    assert main(["hello", "--n", "two"]) == 2
    assert "hello: argument --n" in capsys.readouterr().err


def test_reproduce_writes_all_three_files(tmp_path):
    out = run_cli("reproduce", "fig05", "--quick", "--target", "numpy", "--seed", "3",
                  "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["fig05.json", "fig05.npz", "fig05.png"]
    record = json.loads((tmp_path / "fig05.json").read_text())
    assert record["id"] == "fig05" and record["provenance"]["seed"] == 3
    assert set(record) >= {"id", "title", "metrics", "paper", "params", "provenance"}
