"""Seeds (``rng_for``) and progress bars (``spiking_obs.runner.progress``)."""

import io
import os
import subprocess
import sys

import numpy as np
import pytest

from spiking_obs.runner import progress as progress_mod
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import frozen_gc, rng_for, seed_everything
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
