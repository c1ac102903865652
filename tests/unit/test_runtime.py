"""Seeds (``rng_for``), progress bars (``spiking_obs.runner.progress``), build-time code
(``connect``) and the readouts' one BLAS thread (``one_blas_thread``)."""

import io
import os
import subprocess
import sys

import numpy as np
import pytest

from spiking_obs.runner import progress as progress_mod
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import (connect, frozen_gc, one_blas_thread, rng_for, seed_brian2,
                                 seed_everything)
from spiking_obs.runner.progress import progress


class _TTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_counts_and_ratio_when_quiet(monkeypatch):
    monkeypatch.setenv(progress_mod.QUIET_ENV, "1")
    with progress(total=3, desc="t", unit="trial") as bar:
        for _ in range(3):
            bar.advance(simulated_s=0.5)
    assert bar.count == 3
    assert bar.simulated_s == pytest.approx(1.5)
    assert bar.ratio > 0


def test_progress_draws_on_a_terminal_unless_quiet(monkeypatch):
    tty = _TTY()
    monkeypatch.setattr(sys, "stderr", tty)
    monkeypatch.delenv(progress_mod.QUIET_ENV, raising=False)
    assert not progress_mod.is_quiet()
    with progress(total=2, desc="demo trials", unit="trial") as bar:
        bar.advance(simulated_s=1.0)
        bar.advance(n=1, simulated_s=1.0)
    assert "demo trials" in tty.getvalue()
    monkeypatch.setenv(progress_mod.QUIET_ENV, "1")
    assert progress_mod.is_quiet()


def test_progress_silent_when_stderr_is_not_a_terminal(monkeypatch):
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stderr", buf)
    monkeypatch.delenv(progress_mod.QUIET_ENV, raising=False)
    with progress(total=2, desc="hidden") as bar:
        bar.advance()
    assert buf.getvalue() == ""
    assert bar.count == 1


# ------------------------------------------------------------------ rng_for: the whole key counts


def _draw(seed, *key):
    return rng_for(seed, *key).integers(0, 2**63, size=4).tolist()


@pytest.mark.parametrize("a, b", [
    (("fig13", "model", 0.001), ("fig13", "model", 0.005)),
    (("objects",), ("objects-split",)),
    (("fig12", "train"), ("fig13", "train")),
    (("x", 0.1), ("x", float(np.nextafter(0.1, 1.0)))),          # last digit of a float
    (("a" * 200 + "x",), ("a" * 200 + "y",)),                    # long strings differing at the end
    (("ab", "c"), ("a", "bc")),                                  # parts do not run together
    (("k", 1), ("k", "1")), (("k", 1), ("k", 1.0)), (("k", 1), ("k", True)),
    ((), ("",)),
])
def test_distinct_keys_give_distinct_streams(a, b):
    assert _draw(7, *a) != _draw(7, *b)


def test_same_key_same_stream_and_numpy_scalars_canonicalised():
    assert _draw(7, "liquid", 2) == _draw(7, "liquid", 2)
    assert _draw(7, "som", np.int64(25)) == _draw(7, "som", 25)
    assert _draw(7, "model", np.float64(0.005)) == _draw(7, "model", 0.005)
    assert _draw(7, "liquid") != _draw(8, "liquid")
    assert _draw(seed_everything(7), "liquid") == _draw(7, "liquid")


def test_same_key_same_draws_in_another_process():
    code = ("from spiking_obs.runtime import rng_for; "
            "print(rng_for(11, 'fig13', 'model', 0.005).integers(0, 2**63, size=4).tolist())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONHASHSEED": "123"})
    assert out.stdout.strip() == str(_draw(11, "fig13", "model", 0.005))


@pytest.mark.parametrize("bad", [None, -1, True, 1.5, "abc", [1]])
def test_rng_for_refuses_what_is_not_a_seed(bad):
    with pytest.raises(ConfigError, match="SubstrateBuilder.rng: expected a non-negative"):
        rng_for(bad, "x", name="SubstrateBuilder.rng")


def test_rng_for_refuses_odd_key_parts_and_passes_generators_through():
    with pytest.raises(ConfigError, match="key parts"):
        rng_for(0, object())
    gen = np.random.default_rng(0)
    assert rng_for(gen, "anything") is gen


def test_frozen_gc_leaves_older_objects_alone_and_restores_the_collector():
    import gc
    import weakref

    class Node:
        pass

    def garbage_cycle():
        a, b = Node(), Node()
        a.other, b.other = b, a
        return weakref.ref(a)

    enabled = gc.isenabled()
    gc.disable()            # no automatic collection between the steps below
    try:
        old = garbage_cycle()
        with frozen_gc():
            assert gc.get_freeze_count() > 0
            new = garbage_cycle()
            gc.collect()
            assert old() is not None and new() is None   # only the block's own garbage
        assert gc.get_freeze_count() == 0
        gc.collect()
        assert old() is None
        gc.freeze()         # a caller that froze the collector itself keeps it frozen
        with frozen_gc():
            pass
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
        if enabled:
            gc.enable()


def test_connect_builds_on_the_numpy_target_in_the_given_order_and_restores_the_target():
    """Build-time code runs on the numpy target (nothing to compile) and gives the order the
    per-synapse arrays set next rely on: all-to-all pre-major, explicit arrays as given (the
    Cython target's order, checked once against the circuits' builds: every synapse and
    variable of the reaching circuit, higher-order circuit, planner and dorsal banks, reward
    pathway and quick agent equal)."""
    import brian2

    brian2.prefs.codegen.target = "cython"
    a = brian2.NeuronGroup(3, "v : 1", name="connect_test_a")
    b = brian2.NeuronGroup(4, "v : 1", name="connect_test_b")
    full = brian2.Synapses(a, b, "w : 1", name="connect_test_full")
    connect(full)
    np.testing.assert_array_equal(full.i[:], np.repeat(np.arange(3), 4))
    np.testing.assert_array_equal(full.j[:], np.tile(np.arange(4), 3))
    given = brian2.Synapses(a, b, "w : 1", name="connect_test_given")
    i, j = np.array([2, 0, 2, 1], dtype=np.int32), np.array([3, 3, 0, 1], dtype=np.int32)
    connect(given, i=i, j=j)
    np.testing.assert_array_equal(given.i[:], i)
    np.testing.assert_array_equal(given.j[:], j)
    assert brian2.prefs.codegen.target == "cython"


def _brian2_draws(n: int = 5) -> np.ndarray:
    """``n`` values of ``rand()`` drawn by a Brian2 group on the numpy target (nothing to
    compile; the target restored)."""
    import brian2

    target = brian2.prefs.codegen.target
    brian2.prefs.codegen.target = "numpy"
    try:
        group = brian2.NeuronGroup(n, "v : 1")
        group.v = "rand()"
        return group.v[:].copy()
    finally:
        brian2.prefs.codegen.target = target


def test_seed_brian2_makes_brian2s_draws_a_function_of_the_key_alone():
    """After ``seed_brian2(seed, *key)`` Brian2 draws the same values whatever it drew before;
    another key or seed draws others."""
    seed_brian2(7, "trial", 1)
    first = _brian2_draws()
    _brian2_draws()                                 # the generator moves on ...
    seed_brian2(7, "trial", 1)
    np.testing.assert_array_equal(_brian2_draws(), first)   # ... and the key brings it back
    seed_brian2(7, "trial", 2)
    assert not np.array_equal(_brian2_draws(), first)
    seed_brian2(8, "trial", 1)
    assert not np.array_equal(_brian2_draws(), first)


@pytest.mark.parametrize("kwargs", [{"p": 0.5}, {"condition": "i != j"}])
def test_connect_refuses_draws_inside_brian2(kwargs):
    import brian2

    a = brian2.NeuronGroup(2, "v : 1", name="connect_refuse_a")
    syn = brian2.Synapses(a, a, "w : 1", name="connect_refuse_s")
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        connect(syn, **kwargs)
    assert len(syn) == 0


def _blas_threads() -> list[int]:
    from threadpoolctl import threadpool_info

    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_readouts_fit_and_predict_on_one_blas_thread_whatever_the_process_allows():
    """Inside ``one_blas_thread`` BLAS runs one thread and the process's setting comes back
    after it; a readout fitted with the process at 2 BLAS threads equals one fitted at 1, bit for
    bit (threaded BLAS would sum in another order), and sees one thread while it fits."""
    from threadpoolctl import threadpool_limits

    from spiking_obs.substrate import readouts
    from spiking_obs.substrate.readouts import NNReadout

    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        with one_blas_thread():
            assert set(_blas_threads()) == {1}
        assert _blas_threads() == before
    seen = []
    fit_model = NNReadout._fit_model

    def spy(self, x, y, sample_weight=None):
        seen.append(_blas_threads())
        return fit_model(self, x, y, sample_weight)

    # the dorsal readout's shape (its fit undecorated: 1e-15 apart between 2 and 1 threads, and
    # 2.4 s against 0.1 s on the busy 2-core machine, session 10)
    gen = np.random.default_rng(3)
    x, y = gen.random((2100, 125)), gen.normal(size=(2100, 2))
    preds = []
    for limit in (2, 1):
        with threadpool_limits(limits=limit, user_api="blas"):
            readout = NNReadout(hidden_layer_sizes=(30,), max_iter=10, seed=0)
            readouts.NNReadout._fit_model = spy
            try:
                readout.fit(x, y)
            finally:
                readouts.NNReadout._fit_model = fit_model
            preds.append(readout.predict(x))
    assert all(set(threads) == {1} for threads in seen), seen
    np.testing.assert_array_equal(preds[0], preds[1])
