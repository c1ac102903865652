"""The one store: keys built from everything a value depends on, values made once, artefacts on
disk keyed by the code version."""

import dataclasses

import numpy as np
import pytest
from brian2 import ms, second

from analysis.experiments import demonstrations, observation
from analysis.experiments.sizes import SizeTable
from analysis.experiments.store import Store, key_of
from circuits.observation import ObservationConfig
from spiking_obs.errors import ConfigError


def _changed(value):
    """A different value of the same kind (a config field's alternative)."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value + 1
    if isinstance(value, str):
        return value + "x"
    if isinstance(value, tuple):
        return tuple(_changed(v) for v in value)
    if value is None:
        return 1.0
    raise AssertionError(f"no alternative for {value!r}")


def _with(config, path, value):
    """A copy of ``config`` with the (dotted, nested) field ``path`` set, unvalidated."""
    name, _, rest = path.partition(".")
    other = object.__new__(type(config))                     # skip validation: keys only
    for g in dataclasses.fields(config):
        object.__setattr__(other, g.name, getattr(config, g.name))
    inner = getattr(config, name)
    object.__setattr__(other, name, _with(inner, rest, value) if rest else value)
    return other


def _leaves(config, prefix=""):
    """The dotted paths of every field of ``config``, nested configs' fields included."""
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", value


def test_every_field_of_a_config_is_part_of_its_key():
    base = ObservationConfig()
    paths = [path for path, _ in _leaves(base)]
    assert {"planner.copies", "planner.alpha", "dorsal.margin", "reach.stiffness"} <= set(paths)
    for path, value in _leaves(base):
        assert key_of(_with(base, path, _changed(value))) != key_of(base), path
    assert key_of(ObservationConfig()) == key_of(base)


def test_quantities_arrays_and_floats_key_by_value_and_unit():
    assert key_of(5 * ms) == key_of(0.005 * second)
    assert key_of(5 * ms) != key_of(5.0)
    assert key_of(np.arange(3.0)) != key_of(np.arange(3.0) + 1e-12)
    assert key_of(0.1 + 0.2) != key_of(0.3)
    assert key_of((1, 2)) != key_of([1, 2])


def test_an_opaque_object_is_refused_not_keyed_by_identity():
    with pytest.raises(ConfigError, match="cannot key a value of type object"):
        key_of(object())


def test_values_are_made_once_per_key():
    store, calls = Store(), []
    make = (lambda: calls.append(1) or len(calls))
    assert store.get("k", (1, ObservationConfig()), make) == 1
    assert store.get("k", (1, ObservationConfig()), make) == 1
    assert store.get("k", (2, ObservationConfig()), make) == 2
    assert store.get("other", (1, ObservationConfig()), make) == 3
    assert store.values("k") == [1, 2]
    store.clear("k")
    assert store.values("k") == [] and store.values("other") == [3]


def test_an_export_session_never_reuses_a_value_made_outside_it():
    """An NWB export records the runs it makes: a run stored before ``--export nwb`` (or in
    another export) is made again inside the session, once, and the old value stays outside."""
    from spiking_obs import recording

    store, calls = Store(), []
    make = (lambda: calls.append(1) or len(calls))
    assert store.get("k", (1,), make) == 1
    with recording.session():
        assert store.get("k", (1,), make) == 2
        assert store.get("k", (1,), make) == 2
    with recording.session():
        assert store.get("k", (1,), make) == 3
    assert store.get("k", (1,), make) == 1
    assert store.values("k") == [1, 2, 3]


def test_persistent_artefacts_are_reused_across_stores_and_not_across_code(tmp_path,
                                                                          monkeypatch):
    calls = []

    def make():
        calls.append(1)
        return np.arange(4.0)

    def save(value, path):
        np.save(path.with_suffix(".npy"), value)
        path.with_suffix(".npy").rename(path)

    def load(path):
        return np.load(path.open("rb"))

    first = Store(tmp_path).persistent("w", (0,), make, save, load)
    second = Store(tmp_path).persistent("w", (0,), make, save, load)
    np.testing.assert_array_equal(first, second)
    assert len(calls) == 1
    monkeypatch.setattr("analysis.experiments.store.code_digest", lambda: "another version")
    Store(tmp_path).persistent("w", (0,), make, save, load)
    assert len(calls) == 2
    assert not list(tmp_path.rglob("*.partial-*"))


_CONCURRENT = """
import sys, time
from pathlib import Path
from analysis.experiments.store import Store
out = Path(sys.argv[1])

def make():
    with open(out / "made", "a") as f:
        f.write("x")
    time.sleep(1.0)      # long enough for the other process to ask meanwhile
    return sys.argv[2]

value = Store(out / "store").persistent(
    "w", (0,), make, lambda v, p: p.write_text(v), lambda p: p.read_text())
print(value)
"""


def test_two_processes_asking_at_once_make_the_artefact_once(tmp_path):
    """The second process waits on the first's lock and loads what it wrote (it would train a
    policy a second time otherwise)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root))
    procs = [subprocess.Popen([sys.executable, "-c", _CONCURRENT, str(tmp_path), name],
                              cwd=root, stdout=subprocess.PIPE, text=True, env=env)
             for name in ("first", "second")]
    values = [p.communicate(timeout=120)[0].split()[-1] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert (tmp_path / "made").read_text() == "x"
    assert values[0] == values[1] and values[0] in ("first", "second")
    assert not list(tmp_path.rglob("*.partial-*"))


def test_the_observation_run_set_key_holds_every_argument(monkeypatch):
    """The stale-cache bug this store replaces was a key that forgot a dependency (the internal
    model): every argument of run_set must make a value of its own."""
    made = []
    monkeypatch.setattr(observation, "_run_set", lambda *a: made.append(a) or len(made))
    monkeypatch.setattr(observation, "STORE", Store())
    sizes = observation.SIZES.quick
    base = dict(noise_sd=0.05, n_labels=81, config=ObservationConfig(),
                demonstrator="reference", internal_model="reference")
    assert observation.run_set(0, sizes, **base) == observation.run_set(0, sizes, **base) == 1
    variants = [((1, sizes), {}), ((0, dataclasses.replace(sizes, n_trials=5)), {}),
                ((0, sizes), {"noise_sd": 0.1}), ((0, sizes), {"n_labels": 25}),
                ((0, sizes), {"config": dataclasses.replace(ObservationConfig(), smoothing=3)}),
                ((0, sizes), {"demonstrator": "learned"}),
                ((0, sizes), {"internal_model": "policy"}),
                ((0, sizes), {"learner_type": observation.NonLearningPlanner}),
                ((0, sizes), {"engine": "standalone"})]
    for k, (args, change) in enumerate(variants, start=2):
        assert observation.run_set(*args, **{**base, **change}) == k, change


def test_the_trained_policy_key_holds_seed_size_and_config(monkeypatch):
    made = []

    class Fake:
        def __init__(self, config, seed):
            made.append((seed, config))

        def train_distance(self):
            pass

        def train_policy(self, blocks):
            return None

    monkeypatch.setattr(demonstrations, "ReachingExperiment", Fake)
    class Policy:
        def __init__(self, exp, *args):
            self.experiment = exp

        save = load = None

    monkeypatch.setattr(demonstrations, "LearnedPolicy", Policy)
    monkeypatch.setenv("SPIKING_OBS_STORE", "none")       # memory only: nothing to save
    monkeypatch.setattr(demonstrations, "STORE", Store())
    a = demonstrations.trained_policy(0, True)
    assert demonstrations.trained_policy(0, True) is a
    demonstrations.trained_policy(1, True)
    demonstrations.trained_policy(0, False)
    assert len(made) == 3


def test_one_size_convention():
    table = SizeTable(paper="P", quick="Q", sweep="S")
    assert (table.pick(False), table.pick(True), table.pick(False, sweep=True),
            table.pick(True, sweep=True)) == ("P", "Q", "S", "Q")
    assert SizeTable(paper="P", quick="Q").pick(False, sweep=True) == "P"


def test_the_default_directory_is_the_users_cache_or_the_environments(monkeypatch, tmp_path):
    from analysis.experiments.store import default_directory

    monkeypatch.delenv("SPIKING_OBS_STORE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_directory() == tmp_path / "spiking_obs" / "store"
    monkeypatch.setenv("SPIKING_OBS_STORE", str(tmp_path / "mine"))
    assert default_directory() == tmp_path / "mine"
    monkeypatch.setenv("SPIKING_OBS_STORE", "none")
    assert default_directory() is None and Store().directory is None
