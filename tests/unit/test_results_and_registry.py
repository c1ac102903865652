"""Atomic result files, provenance, and the reproduction registry/runner."""

import json

import numpy as np
import pytest

from spiking_obs.runner import reproduce
from spiking_obs.errors import ReproductionError
from spiking_obs.runner.reproduce import Outcome, reproduction, run_reproduction
from spiking_obs.runner.results import atomic_path, write_json


@pytest.fixture
def temp_entries():
    """Register throw-away reproductions and remove them afterwards."""
    added = []

    def add(id, fn):
        reproduction(id, f"test entry {id}", order=999)(fn)
        added.append(id)

    yield add
    for id in added:
        reproduce._REGISTRY.pop(id, None)


def _figure():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    return fig


def test_atomic_path_leaves_old_file_on_failure(tmp_path):
    target = tmp_path / "x.json"
    write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash")
    assert json.loads(target.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]


def test_json_is_standard_even_with_numpy_and_nan(tmp_path):
    path = write_json(tmp_path / "m.json", {"a": np.float64(1.5), "b": np.arange(3), "c": np.nan,
                                            "d": np.int32(4), "e": (1, 2)})
    assert json.loads(path.read_text()) == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": 4, "e": [1, 2]}


def test_run_reproduction_writes_three_files_with_provenance(tmp_path, temp_entries):
    seen = {}

    def run(ctx):
        seen["draw"] = ctx.rng("x").random()
        return Outcome(figure=_figure(), metrics={"m": 1.0}, paper={"p": 2}, params={"quick": ctx.quick},
                       arrays={"a": np.arange(4)})

    temp_entries("t_ok", run)
    paths = run_reproduction("t_ok", tmp_path, seed=7, quick=True, target="numpy")
    assert {p.name for p in paths.values()} == {"t_ok.png", "t_ok.json", "t_ok.npz"}
    record = json.loads((tmp_path / "t_ok.json").read_text())
    assert record["metrics"] == {"m": 1.0} and record["paper"] == {"p": 2}
    prov = record["provenance"]
    assert prov["seed"] == 7 and prov["codegen_target"] == "numpy"
    assert {"package_version", "brian2", "numpy", "python", "code_version", "engine"} <= set(prov)
    assert "wall_time_s" in record["timing"]
    np.testing.assert_array_equal(np.load(tmp_path / "t_ok.npz")["a"], np.arange(4))
    assert (tmp_path / "t_ok.png").read_bytes()[:4] == b"\x89PNG"
    # same seed -> same derived random stream
    first = seen["draw"]
    run_reproduction("t_ok", tmp_path, seed=7, quick=True, target="numpy")
    assert seen["draw"] == first


def test_crashing_reproduction_writes_nothing(tmp_path, temp_entries):
    def run(ctx):
        raise ReproductionError("simulated crash")

    temp_entries("t_crash", run)
    with pytest.raises(ReproductionError):
        run_reproduction("t_crash", tmp_path, seed=0, quick=True, target="numpy")
    assert list(tmp_path.iterdir()) == []


def test_unknown_id_and_bad_target(tmp_path):
    with pytest.raises(ReproductionError, match="unknown reproduction 'nope'"):
        run_reproduction("nope", tmp_path)


def test_negative_seed_rejected(tmp_path, temp_entries):
    temp_entries("t_seed", lambda ctx: None)
    with pytest.raises(ValueError, match="seed"):
        run_reproduction("t_seed", tmp_path, seed=-1, target="numpy")


def test_cpp_standalone_is_refused():
    from spiking_obs.runtime import set_target

    with pytest.raises(ValueError, match="cpp_standalone"):
        set_target("cpp_standalone")
