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


def test_attractor_metrics_by_hand():
    """``attractor_force_nrmse`` is Fig 17's block NRMSE of the replayed record against the
    analytic force of the learned parameters; ``executed_deviation_cm_analytic`` the reference
    execution's deviation; their means over seeds and demonstrations."""
    from types import SimpleNamespace

    from analysis.metrics.higher_order import block_nrmse
    from analysis.metrics.observation import attractor_force_nrmse, attractor_metrics
    from spiking_obs.motor.force import AttractorForce, HigherOrderForce

    learned = HigherOrderForce(20.0, 4.0, "up")
    t = 0.01 * np.arange(150)
    exact = AttractorForce(learned.magnitude(t), 20.0, 4.0, "up")
    slow = AttractorForce(20.0 * np.exp(-2.0 * t), 20.0, 4.0, "up")
    demo = np.zeros((150, 2))
    runs = [SimpleNamespace(executed_force=f, learned_force=learned, demonstrated=demo,
                            executed=demo + [0.0, dy], executed_analytic=demo + [0.0, 0.01])
            for f, dy in ((exact, 0.02), (slow, 0.04))]
    assert attractor_force_nrmse(runs[0]) == pytest.approx(0.0, abs=1e-12)
    blocks = (lambda v: v.reshape(15, 10).mean(axis=1))
    d, p = blocks(learned.magnitude(t)), blocks(slow.magnitudes)
    want = np.sqrt(np.mean((d - p) ** 2)) / np.std(d)
    assert attractor_force_nrmse(runs[1]) == pytest.approx(want)
    assert block_nrmse(learned.magnitude(t), slow.magnitudes) == pytest.approx(want)
    m = attractor_metrics([runs])
    assert m["attractor_force_nrmse"] == pytest.approx(want / 2)
    assert m["attractor_force_nrmse_per_seed_demo"] == [[pytest.approx(0.0, abs=1e-12),
                                                          pytest.approx(want)]]
    assert m["executed_deviation_cm_analytic"] == pytest.approx(1.0)
    assert m["executed_to_analytic"] == pytest.approx(3.0)
    # runs executed without the attractor have no such metrics
    bare = SimpleNamespace(executed_force=None, executed_analytic=None, learned_force=learned,
                           demonstrated=demo, executed=demo)
    m = attractor_metrics([[bare]])
    assert m["attractor_force_nrmse"] is None and m["executed_to_analytic"] is None


def _demo_result(true, learned, prior, settled, shift_cm):
    """A result of one demonstration: the paths are straight lines, the executed one
    ``shift_cm`` off the demonstrated, the prior-only twice as far."""
    from types import SimpleNamespace

    from spiking_obs.motor.force import HigherOrderForce

    demo = np.column_stack([np.linspace(0, 0.1, 11), np.zeros(11)])
    off = np.array([0.0, 0.01])

    def force(p):
        return None if p is None else HigherOrderForce(p[0], p[1], "up")

    return SimpleNamespace(
        demonstrated=demo, executed=demo + shift_cm * off, prior_only=demo + 2 * shift_cm * off,
        demonstrated_force=force(true), learned_force=force(learned), prior_force=force(prior),
        settled_force=force(settled), executed_settled=None, reference_labels=None, sse_grid=None,
        sse=np.array([3.0, 1.0]), side=9, readout_cv_r2=None)


def test_control_metrics_against_the_errors_computed_by_hand():
    """Two demonstrations: the means, the ratios of the means to the prior's, and the settled
    parameters' errors beside the executed ones' (``None`` for a learner without them)."""
    from analysis.metrics.observation import control_metrics

    runs = [[_demo_result((10.0, 6.0), (14.0, 4.0), (20.0, 3.5), (12.0, 5.0), 1.0),
             _demo_result((30.0, 2.0), (28.0, 2.5), (20.0, 3.5), (29.0, 2.0), 2.0)]]
    m = control_metrics(runs)
    assert m["f0_error_n"] == pytest.approx(3.0) and m["prior_f0_error_n"] == pytest.approx(10.0)
    assert m["f0_error_to_prior"] == pytest.approx(0.3)
    assert m["decay_error_to_prior"] == pytest.approx(1.25 / 2.0)
    assert m["settled_f0_error_n_per_seed_demo"] == [[2.0, 1.0]]
    assert m["settled_f0_error_to_prior"] == pytest.approx(0.15)
    assert m["settled_decay_error_to_prior"] == pytest.approx(0.5 / 2.0)
    assert m["executed_to_prior_only"] == pytest.approx(0.5)
    assert m["f0_settled_per_seed_demo"] == [[12.0, 29.0]]
    assert m["decay_demonstrated_per_seed_demo"] == [[6.0, 2.0]]
    # no settled execution of its own: the settled parameters are the executed ones
    assert m["settled_executed_to_prior_only"] == pytest.approx(0.5)
    runs[0][1].executed_settled = runs[0][1].demonstrated            # 0 cm instead of 2 cm
    assert control_metrics(runs)["settled_executed_deviation_cm_per_seed_demo"] == [
        [pytest.approx(1.0), 0.0]]
    lm = control_metrics([[_demo_result((10.0, 6.0), (14.0, 4.0), (20.0, 3.5), None, 1.0)]])
    assert lm["settled_f0_error_n"] is None and lm["settled_f0_error_to_prior"] is None
    assert lm["settled_executed_to_prior_only"] is None
    assert lm["decay_settled_per_seed_demo"] == [[None]]


def test_the_grid_points_errors_by_hand():
    """The grid points within the convergence bound of the lowest SSE (their mean errors and
    share) and the point nearest the truth, per parameter, beside the learner's errors;
    ``None`` without a grid."""
    from analysis.metrics.observation import control_metrics

    r = _demo_result((12.0, 5.0), (14.0, 4.0), (20.0, 3.5), (12.0, 5.0), 1.0)
    r.grid_f0, r.grid_decay = np.array([5.0, 15.0, 25.0]), np.array([2.0, 4.0, 8.0])
    r.sse_grid = np.array([[3.0, 2.0, 4.0],
                           [1.5, 2.5, 0.5],     # the lowest: F0 15 N, decay 8 /s
                           [9.0, 0.6, 9.0]])    # within 0.1 of it: F0 25 N, decay 4 /s
    m = control_metrics([[r]])
    assert m["sse_grid_min"] == 0.5
    assert m["grid_best_fraction"] == pytest.approx(2 / 9)
    assert m["grid_best_f0_error_n"] == pytest.approx((3.0 + 13.0) / 2)      # |15, 25 − 12|
    assert m["grid_best_decay_error_per_s"] == pytest.approx((3.0 + 1.0) / 2)  # |8, 4 − 5|
    assert m["grid_nearest_f0_error_n"] == pytest.approx(3.0)      # 15 is nearest 12
    assert m["grid_nearest_decay_error_per_s"] == pytest.approx(1.0)   # 4 is nearest 5
    assert m["grid_best_f0_error_to_prior"] == pytest.approx(8.0 / 8.0)
    assert m["grid_best_decay_error_to_prior"] == pytest.approx(2.0 / 1.5)
    assert m["grid_best_decay_error_per_s_per_seed_demo"] == [[pytest.approx(2.0)]]
    bare = control_metrics([[_demo_result((12.0, 5.0), (14.0, 4.0), (20.0, 3.5), None, 1.0)]])
    assert bare["grid_best_f0_error_n"] is None and bare["grid_best_decay_error_to_prior"] is None


def test_the_readouts_cross_validated_r2_against_a_least_squares_reference_and_controls():
    """``readout_cv_r2``: with a negligible penalty its held-out R² is that of ordinary least
    squares on the same four contiguous folds (written here with ``numpy.linalg.lstsq``); with
    the targets shuffled, and for features of pure noise, the held-out R² is ≤ 0.05 (a readout
    that tells nothing: measured −0.21 to 0.01); the values reach the controls per
    demonstration and mean, ``None`` without a readout."""
    from analysis.metrics.observation import READOUT, control_metrics, readout_cv_r2

    gen = np.random.default_rng(3)
    y = gen.uniform(0.1, 1.0, size=(120, 2))
    x = np.hstack([y @ gen.normal(size=(2, 8)), gen.normal(size=(120, 4))])
    x += gen.normal(scale=0.3, size=x.shape)
    m = readout_cv_r2(x, y, alpha=1e-9, rng=np.random.default_rng(0))
    pred = np.empty_like(y)
    for fold in np.array_split(np.arange(120), 4):
        train = np.setdiff1d(np.arange(120), fold)
        design = np.column_stack([x[train], np.ones(len(train))])
        w = np.linalg.lstsq(design, y[train], rcond=None)[0]
        pred[fold] = np.column_stack([x[fold], np.ones(len(fold))]) @ w
    reference = 1 - ((y - pred) ** 2).sum(axis=0) / ((y - y.mean(axis=0)) ** 2).sum(axis=0)
    assert 0.5 < reference.min() < 0.99                   # noisy enough to tell a difference
    assert [m["readout_cv_r2_f0"], m["readout_cv_r2_impulse"]] == pytest.approx(reference,
                                                                               abs=1e-6)
    assert m["readout_cv_r2_f0_shuffled"] < 0.05 and m["readout_cv_r2_impulse_shuffled"] < 0.05
    blind = readout_cv_r2(gen.normal(size=(120, 50)), y, alpha=100.0,
                          rng=np.random.default_rng(0))
    assert blind["readout_cv_r2_f0"] < 0.05 and blind["readout_cv_r2_impulse"] < 0.05
    with pytest.raises(ConfigError, match="n_folds"):
        readout_cv_r2(x[:3], y[:3], alpha=1.0, rng=np.random.default_rng(0))
    labels = readout_cv_r2(x[:, :4], y, alpha=0.1, rng=np.random.default_rng(1),
                           name="readout_cv_r2_labels") | readout_cv_r2(
        x[:, 4:], y, alpha=1.0, rng=np.random.default_rng(2), name="readout_cv_r2_input")
    assert sorted(m | labels) == sorted(READOUT)
    r = _demo_result((12.0, 5.0), (14.0, 4.0), (20.0, 3.5), None, 1.0)
    r.readout_cv_r2 = m | labels
    c = control_metrics([[r]])
    assert all(c[k] == pytest.approx((m | labels)[k]) for k in READOUT)
    assert c["readout_cv_r2_f0_per_seed_demo"] == [[pytest.approx(m["readout_cv_r2_f0"])]]
    r.readout_cv_r2 = None
    assert control_metrics([[r]])["readout_cv_r2_f0"] is None


def test_the_experiment_scores_its_rehearsals_liquid_labels_and_input_trains():
    """``ObservationExperiment._readout_r2`` on rehearsals whose label row walks by the first
    target within the planner's 800 ms window and whose column jumps by the second only after
    it: the labels' and the input trains' readouts tell the first target (R² > 0.8) and not the
    second (< 0.1: they read the planner's window only); features of pure noise tell neither
    (< 0.1); every key of ``READOUT`` is there."""
    from types import SimpleNamespace

    from analysis.experiments.observation import ObservationConfig, ObservationExperiment
    from analysis.metrics.observation import READOUT

    gen = np.random.default_rng(5)
    n, config = 64, ObservationConfig()
    targets = np.column_stack([gen.uniform(0.1, 0.9, n), gen.uniform(0.1, 0.9, n)])
    steps = np.arange(config.n_steps)
    rows = np.minimum(steps / 30, 1)[None] * targets[:, :1] * 8
    cols = (steps >= 80)[None] * targets[:, 1:] * 8
    labels = (np.round(rows) * 9 + np.round(cols)).astype(int)
    me = SimpleNamespace(config=config, models=SimpleNamespace(side=9), seed=0)
    out = ObservationExperiment._readout_r2(me, gen.normal(size=(n, 40)), targets, labels, "t")
    assert sorted(out) == sorted(READOUT)
    for name in ("labels", "input"):
        assert out[f"readout_cv_r2_{name}_f0"] > 0.8
        assert out[f"readout_cv_r2_{name}_impulse"] < 0.1
    assert max(out["readout_cv_r2_f0"], out["readout_cv_r2_impulse"]) < 0.1
