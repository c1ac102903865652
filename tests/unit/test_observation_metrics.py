"""Observational-learning metrics against values computed by hand."""

import numpy as np
import pytest

from analysis.metrics.observation import (executed_deviation_cm, label_grid, max_displacement_m,
                                          perceived_deviation_cm, sse_per_trial,
                                          trials_to_converge, convergence_bound,
                                          baseline_rule_fraction)
from spiking_obs.errors import ConfigError


def test_label_grid_is_row_major():
    # a 9 × 9 map: label 10 is row 1, column 1; label 80 is the last node (8, 8)
    np.testing.assert_array_equal(label_grid([0, 8, 9, 10, 80], 9),
                                  [[0, 0], [0, 8], [1, 0], [1, 1], [8, 8]])
    with pytest.raises(ConfigError, match="labels"):
        label_grid([81], 9)
    with pytest.raises(ConfigError, match="labels"):
        label_grid([0.5], 9)


def test_sse_by_hand():
    side = 9
    perceived = np.zeros(20, dtype=int)          # two blocks of 10 periods, all at node (0, 0)
    covert = perceived.copy()
    covert[:10] = 1                              # block 1: one column off all block → 1
    covert[10:15] = 10                           # block 2: (1, 1) half the block → 2 · 5/10 = 1
    assert sse_per_trial(covert, perceived, side) == pytest.approx(2.0)
    # identical sequences → 0; trials stacked on a leading axis are kept apart
    both = sse_per_trial(np.stack([covert, perceived]), np.stack([perceived, perceived]), side)
    np.testing.assert_allclose(both, [2.0, 0.0])
    # the block length matters: one block of 20 periods gives (10·1 + 5·2)/20 = 1
    assert sse_per_trial(covert, perceived, side, samples_per_block=20) == pytest.approx(1.0)


def test_sse_rejects_bad_shapes():
    with pytest.raises(ConfigError, match="multiple"):
        sse_per_trial(np.zeros(15, int), np.zeros(15, int), 9)
    with pytest.raises(ConfigError, match="same shape"):
        sse_per_trial(np.zeros(10, int), np.zeros(20, int), 9)


def test_trials_to_converge_by_hand():
    # floor 1.0: within max(10 %, 0.1) means ≤ 1.1; trial 4 (1.2) is the last above → trial 5
    assert trials_to_converge([9.0, 5.0, 1.05, 1.2, 1.08, 0.95, 1.0], 1.0) == 5
    assert trials_to_converge([1.0, 1.0], 1.0) == 1
    # below the floor counts as within it (the grid is finite)
    assert trials_to_converge([3.0, 0.0, 0.0], 0.5) == 2
    # it can fail: the last trial above the bound → None, however many trials ran
    assert trials_to_converge([9.0, 5.0, 1.0, 1.2], 1.0) is None
    assert trials_to_converge([9.0] * 40, 1.0) is None
    # a small floor: the absolute 0.1 is the larger tolerance
    assert convergence_bound(0.2) == pytest.approx(0.3)
    assert trials_to_converge([2.0, 0.29, 0.3], 0.2) == 2
    # at the bound, past rounding: 0.7 + 0.1 is not exactly 0.8 in floating point
    assert trials_to_converge([2.0, 0.8], 0.7) == 2
    assert trials_to_converge([9.0, 5.0, 1.0], 1.0, relative=5.0) == 2   # bound 6
    with pytest.raises(ConfigError):
        trials_to_converge([], 1.0)


def test_the_baseline_rule_halves_large_bends_only():
    # baselines 10 cm (halve: 4 ok, 6 not) and 1.5 cm (beat it: 1.4 ok, 1.6 not)
    assert baseline_rule_fraction([4.0, 6.0, 1.4, 1.6], [10.0, 10.0, 1.5, 1.5]) == 0.5


def test_deviations_by_hand():
    demo = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    other = demo + np.array([[0.03, 0.04], [0.0, 0.0], [0.0, -0.06]])   # 5 cm, 0, 6 cm
    assert executed_deviation_cm(other, demo) == pytest.approx(11.0 / 3)
    assert perceived_deviation_cm(demo, demo) == 0.0
    with pytest.raises(ConfigError, match="time base"):
        executed_deviation_cm(other[:2], demo)


def test_max_displacement():
    still = np.tile([0.3, 1.2], (3, 5, 1))
    assert max_displacement_m(still) == 0.0
    moved = still.copy()
    moved[2, 4] += [0.3, 0.4]
    assert max_displacement_m(moved) == pytest.approx(0.5)
