"""The observation protocol's pieces that need no simulation: the demonstrations' parameter draws,
the parameter grid, the percept, and the plant check."""

import numpy as np
import pytest

from analysis.experiments.observation import (
    ObservationResult,
    demonstration_forces,
    parameter_grid,
)
from circuits.observation import ObservationConfig, Percept
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import HigherOrderForce


def test_demonstration_draws_cover_the_whole_range_by_thirds():
    config = ObservationConfig()
    (lo_f, hi_f), (lo_k, hi_k) = config.planner.f0_range, config.planner.decay_range
    draws = np.array(demonstration_forces(12, np.random.default_rng(0), (lo_f, hi_f),
                                          (lo_k, hi_k)))
    f0, decay = draws.T
    assert np.all((f0 >= lo_f) & (f0 <= hi_f)) and np.all((decay >= lo_k) & (decay <= hi_k))
    for v, lo, hi in ((f0, lo_f, hi_f), (decay, lo_k, hi_k)):
        w = (hi - lo) / 3
        outside = (v < lo + w) | (v > hi - w)
        assert outside.mean() >= 1 / 3
        # every third is drawn from
        assert {int(x) for x in np.minimum((v - lo) // w, 2)} == {0, 1, 2}
    # weak, fast-decaying forces are among them (lower F0 third with the upper decay third)
    assert np.any((f0 < lo_f + (hi_f - lo_f) / 3) & (decay > hi_k - (hi_k - lo_k) / 3))


def test_the_grid_spans_the_learners_range():
    f0, decay = parameter_grid(ObservationConfig(), (5, 4))
    assert f0[0] == 5.0 and f0[-1] == 40.0 and len(f0) == 5
    assert decay[0] == pytest.approx(1.5) and decay[-1] == pytest.approx(7.5)
    with pytest.raises(ConfigError, match="shape"):
        parameter_grid(ObservationConfig(), (1, 4))


def test_a_percept_refuses_what_was_not_perceived():
    ok = {"hand": np.zeros((150, 2)), "labels": np.zeros(150, int), "start": np.zeros(2),
          "start_state": np.zeros(4), "target": np.ones(2)}
    assert len(Percept(**ok).key) == 16
    for name in ("hand", "start", "start_state", "target"):
        bad = dict(ok, **{name: np.full_like(ok[name], np.nan)})
        with pytest.raises(ConfigError, match=name):
            Percept(**bad)


def test_plant_unchanged_compares_the_state_bit_for_bit():
    force = HigherOrderForce(10.0, 3.0, "up")
    state = np.array([1.0, -1.5, 0.0, 0.0])
    still = np.broadcast_to(state, (3, 2, 4)).copy()
    r = ObservationResult(*[None] * 11, demonstrated_force=force, learned_force=force,
                          object_label=0, plant_states=still)
    assert r.plant_unchanged
    moved = still.copy()
    moved[1, 1, 0] = np.nextafter(state[0], 2.0)      # one ulp at the end of one covert run
    r.plant_states = moved
    assert not r.plant_unchanged
