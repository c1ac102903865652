"""spiking-obs sweep: seeds, settings, task planning, resumability, failures, the CLI's errors."""

import json

import numpy as np
import pytest

from spiking_obs.runner import reproduce
from spiking_obs.runner.cli import main
from spiking_obs.errors import ConfigError
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting, validate_settings
from spiking_obs.runner.sweep import (Task, is_complete, parse_seeds, plan, run_sweep, setting_dir,
                               store)


@pytest.fixture
def entries():
    """Register throw-away reproductions (``register(id, fn, **decorator_kwargs)``)."""
    added = []

    def register(id, fn, **kw):
        reproduction(id, f"entry {id}", order=900 + len(added), **kw)(fn)
        added.append(id)

    yield register
    for id in added:
        reproduce._REGISTRY.pop(id, None)


def _figure():
    import matplotlib.pyplot as plt

    return plt.figure(figsize=(1, 1))


def _gain_run(ctx):
    """Metric = gain × a seed-derived draw, so results differ per seed and per setting."""
    gain = ctx.setting("gain", 1.0)
    return Outcome(figure=_figure(), metrics={"m": gain * ctx.rng("m").random()},
                   arrays={"x": np.arange(3)})


GAIN = {"gain": Setting(float, "a gain", low=0.0, high=10.0)}


@pytest.mark.parametrize("text, seeds", [("0-4", [0, 1, 2, 3, 4]), ("0,2,5", [0, 2, 5]),
                                         ("3", [3]), ("0-2,7,1", [0, 1, 2, 7])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["4-2", "-1", "a", "", "1,,2", "1.5"])
def test_parse_seeds_rejects(text):
    with pytest.raises(ConfigError, match="--seeds"):
        parse_seeds(text)


def test_parse_seeds_caps_the_count_unless_confirmed(capsys):
    with pytest.raises(ConfigError, match=r"'0-1000000' is up to 1000001 seeds, more than the cap "
                                          r"of 100 .*--yes"):
        parse_seeds("0-1000000")
    assert len(parse_seeds("0-1000", cap=None)) == 1001
    assert main(["sweep", "fig05", "--seeds", "0-1000000", "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--yes" in err


def test_setting_dir_names():
    assert setting_dir({}) == "default"
    assert setting_dir({"b": 2, "a": (0.5, 1.0)}) == "a=0.5,1+b=2"
    assert setting_dir({"s": "x/y z"}) == "s=x_y_z"  # never a path separator


def test_long_setting_dir_names_are_capped_and_stay_distinct():
    from spiking_obs.runner.sweep import MAX_SETTING_DIR

    a = setting_dir({"levels": tuple(range(200))})
    b = setting_dir({"levels": tuple(range(201))})
    assert len(a) == len(b) == MAX_SETTING_DIR and a != b
    assert a.startswith("levels=0,1,2,") and a[-13] == "~"


def test_a_bad_target_in_the_environment_fails_before_any_task(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("SPIKING_OBS_TARGET", "cuda")
    for argv in (["sweep", "fig05", "--quick", "--out", str(tmp_path / "s")],
                 ["reproduce", "fig05", "--quick", "--out", str(tmp_path / "r")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "$SPIKING_OBS_TARGET: expected one of" in err
        assert "'cuda'" in err
    assert not (tmp_path / "s" / "default").exists() and not list((tmp_path / "r").iterdir())


def test_export_nwb_without_pynwb_fails_before_any_run(monkeypatch, tmp_path, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "pynwb", None)  # "import pynwb" raises ImportError
    for argv in (["sweep", "fig05", "--quick", "--export", "nwb", "--out", str(tmp_path)],
                 ["reproduce", "fig05", "fig07", "--quick", "--export", "nwb", "--out",
                  str(tmp_path)]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "pip install 'spiking-obs[nwb]'" in err


def test_setting_parse_and_validate():
    many = Setting(int, low=1, many=True)
    assert many.parse("sizes", "25, 81") == (25, 81)
    assert Setting(bool).parse("flag", "yes") is True
    assert Setting(float, low=0.0, high=1.0).validate("p", 1) == 1.0
    for spec, text in [(many, "25,x"), (many, "0"), (Setting(float, high=1.0), "2"),
                       (Setting(int), "1.5"), (Setting(bool), "maybe"), (many, ""),
                       (Setting(str, choices=("a", "b")), "c"), (Setting(float), "nan"),
                       (Setting(int, many=True, check=lambda n: n % 2 == 0, must="even"), "2,3")]:
        with pytest.raises(ConfigError):
            spec.parse("name", text)
    with pytest.raises(ConfigError, match="unknown setting 'gian'; known: gain"):
        validate_settings("figX", GAIN, {"gian": 1.0})


def test_plan_grid_and_unknown_names(entries):
    entries("t_gain", _gain_run, settings=GAIN)
    entries("t_plain", _gain_run)
    tasks = plan(["t_gain", "t_plain"], [0, 1], ["gain=2", "gain=3"], quick=True)
    labels = [t.label for t in tasks]
    # the figure without the setting runs once per seed, in default, and not once per value
    assert labels == ["default/seed-0/t_plain", "default/seed-1/t_plain",
                      "gain=2/seed-0/t_gain", "gain=2/seed-1/t_gain",
                      "gain=3/seed-0/t_gain", "gain=3/seed-1/t_gain"]
    with pytest.raises(ConfigError, match=r"unknown setting\(s\) gian; known: gain \(float"):
        plan(["t_gain"], [0], ["gian=2"])
    with pytest.raises(ConfigError, match="out of range"):
        plan(["t_gain"], [0], ["gain=20"])


def test_is_complete_checks_id_seed_setting_size_target_engine_and_code(tmp_path, entries):
    entries("t_done", _gain_run, settings=GAIN)
    task = Task("t_done", 3, (("gain", 2.0),), quick=True, target="numpy")
    assert not is_complete(task, tmp_path)
    report = run_sweep([task], tmp_path, quiet=True)
    assert [t.label for t in report.done] == ["gain=2/seed-3/t_done"]
    assert is_complete(task, tmp_path)
    assert not is_complete(Task("t_done", 3, task.settings, quick=False), tmp_path)  # same dir
    assert not is_complete(Task("t_done", 3, task.settings, True, export=("nwb",)), tmp_path)
    path = task.out_dir(tmp_path) / "t_done.json"
    record = json.loads(path.read_text())
    for key, value in [("quick", False), ("id", "t_other"), ("settings", {"gain": 3.0})]:
        path.write_text(json.dumps({**record, key: value}))
        assert not is_complete(task, tmp_path), key
    for key, value in [("code_version", "sha256:other"), ("codegen_target", "cython"),
                        ("engine", "standalone")]:
        path.write_text(json.dumps({**record, "provenance": {**record["provenance"], key: value}}))
        assert not is_complete(task, tmp_path), key
    path.write_text(json.dumps(record)[:-20])  # truncated
    assert not is_complete(task, tmp_path)
    path.write_text(json.dumps(record))
    (task.out_dir(tmp_path) / "t_done.npz").unlink()
    assert not is_complete(task, tmp_path)


def test_store_writes_json_last_and_a_crash_leaves_no_json(tmp_path, monkeypatch):
    task = Task("t_x", 0)
    out = task.out_dir(tmp_path)
    out.mkdir(parents=True)
    (out / ".t_x.abc123.tmp.json").write_text("{")  # a temporary file of a killed writer
    import spiking_obs.runner.sweep as sweep

    written = []
    real = sweep.atomic_path

    def crash_on_json(path, *a, **k):
        if str(path).endswith(".json"):
            raise KeyboardInterrupt("killed")
        written.append(path.name)
        return real(path, *a, **k)

    monkeypatch.setattr(sweep, "atomic_path", crash_on_json)
    with pytest.raises(KeyboardInterrupt):
        store(task, tmp_path, {"json": b"{}", "npz": b"z", "png": b"p"})
    assert written == ["t_x.png", "t_x.npz"]
    assert sorted(p.name for p in out.iterdir()) == ["t_x.npz", "t_x.png"]  # stale tmp removed
    assert not is_complete(task, tmp_path)


def test_failed_task_is_reported_and_others_run(tmp_path, entries):
    def crash(ctx):
        raise RuntimeError("boom")

    entries("t_ok", _gain_run)
    entries("t_crash", crash)
    tasks = plan(["t_crash", "t_ok"], [0, 1], quick=True, target="numpy")
    report = run_sweep(tasks, tmp_path, quiet=True)
    assert sorted(t.label for t in report.done) == ["default/seed-0/t_ok", "default/seed-1/t_ok"]
    assert [(t.label, "boom" in e) for t, e in report.failed] == [
        ("default/seed-0/t_crash", True), ("default/seed-1/t_crash", True)]
    assert not (tmp_path / "default" / "seed-0" / "t_crash.json").exists()
    again = run_sweep(tasks, tmp_path, quiet=True)  # the rerun retries only the failures
    assert len(again.skipped) == 2 and len(again.failed) == 2 and not again.done
    assert (tmp_path / "summary.md").is_file() and (tmp_path / "summary.json").is_file()


def test_sweep_results_equal_reproduce(tmp_path, entries):
    """A sweep task writes what ``reproduce`` writes for the same id, seed and setting."""
    entries("t_same", _gain_run, settings=GAIN)
    run_sweep(plan(["t_same"], [5], ["gain=4"], target="numpy"), tmp_path / "sw", quiet=True)
    reproduce.run_reproduction("t_same", tmp_path / "rep", seed=5, target="numpy",
                               settings={"gain": 4.0})
    a = json.loads((tmp_path / "sw" / "gain=4" / "seed-5" / "t_same.json").read_text())
    b = json.loads((tmp_path / "rep" / "t_same.json").read_text())
    assert a["metrics"] == b["metrics"] and a["settings"] == b["settings"] == {"gain": 4.0}
    # the seed reached the task: the draw is seed 5's stream for key "m", not another seed's
    from spiking_obs.runtime import rng_for
    assert a["metrics"]["m"] == 4.0 * rng_for(5, "m").random()
    assert a["metrics"]["m"] != 4.0 * rng_for(6, "m").random()


@pytest.mark.parametrize("args, message", [
    (["sweep", "nope", "--seeds", "0"], "unknown reproduction id(s) nope"),
    (["sweep", "fig05", "--seeds", "2-1"], "--seeds"),
    (["sweep", "fig05", "--set", "gain=1"], "unknown setting(s) gain; known: none"),
    (["sweep", "fig13", "--set", "noise_levels=a"], "'a' is not a float"),
    (["sweep", "fig05", "--jobs", "0"], "--jobs must be a positive integer"),
    (["sweep", "fig05", "--dask", "--scheduler", "tcp://x:1"], "exclude each other"),
    (["sweep", "fig05", "--dashboard", "127.0.0.1:8787"], "--dashboard needs --dask"),
    (["sweep", "fig05", "--retries", "-1"], "--retries must be a non-negative integer"),
    (["summary", "/nonexistent/dir"], "is not a directory"),
])
def test_cli_errors_are_one_line(args, message, capsys, tmp_path):
    assert main(args + (["--out", str(tmp_path)] if args[0] == "sweep" else [])) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_sweep_all_on_the_standalone_engine_runs_the_others_on_the_runtime_engine(capsys):
    """``sweep all --engine standalone``: every figure with a standalone coupling runs on it, the
    others on the runtime engine, and the sweep says which; naming a runtime-only figure with
    ``--engine standalone`` is still refused in one line."""
    from spiking_obs.runner.reproduce import ReproductionError, registry
    from spiking_obs.runner.sweep import engine_fallbacks

    every = registry()
    tasks = plan(list(every), [0], engine="standalone", fallback=True)
    engines = {t.id: t.engine for t in tasks}
    assert engines == {rid: "standalone" if "standalone" in e.engines else "runtime"
                       for rid, e in every.items()}
    assert engines["fig16"] == "standalone" and engines["fig12"] == "runtime"
    assert engine_fallbacks(tasks, "standalone") == [t.id for t in tasks
                                                     if t.engine == "runtime"]
    with pytest.raises(ReproductionError, match="fig05 does not run on the standalone engine"):
        plan(list(every), [0], engine="standalone")


def test_tasks_that_share_runs_go_to_one_worker_together():
    """Figs 18 and 19 make one observation run set (``shares="observation"``): a sweep groups
    their tasks of one setting and seed, in plan order; every other task is a group alone."""
    from spiking_obs.runner.reproduce import registry
    from spiking_obs.runner.sweep import task_groups

    assert registry()["fig18"].shares == registry()["fig19"].shares == "observation"
    tasks = plan(["fig16", "fig18", "fig19"], [0, 1], quick=True)
    groups = [[(t.id, t.seed) for t in g] for g in task_groups(tasks)]
    assert groups == [[("fig16", 0)], [("fig18", 0), ("fig19", 0)], [("fig16", 1)],
                      [("fig18", 1), ("fig19", 1)]]
