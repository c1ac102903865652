"""The higher-order force, the reference demonstrations and the circuits' configurations."""

import numpy as np
import pytest
from brian2 import ms

from circuits.dorsal import DorsalConfig, raw_grid_features
from circuits.higher_order import (HigherOrderConfig, planner_features,
                                   planner_sequence_features)
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import (DIRECTIONS, HigherOrderForce, ReferenceReachConfig,
                                      demonstrate, path_deviation, reference_activations,
                                      sample_forces)
from spiking_obs.motor.primitives import fit_primitives


@pytest.fixture(scope="module")
def prims():
    return fit_primitives(rng=np.random.default_rng(0), n_samples=800, n_test=100)


def test_force_is_exponential_from_onset():
    f = HigherOrderForce(f0=8.0, decay=2.5, direction="down", onset=0.2)
    t = np.array([0.0, 0.1999, 0.2, 0.6, 1.2])
    expected = np.r_[0.0, 0.0, 8.0 * np.exp(-2.5 * np.array([0.0, 0.4, 1.0]))]
    np.testing.assert_allclose(f.magnitude(t), expected)
    np.testing.assert_allclose(f.vector(0.6), [0.0, -8.0 * np.exp(-1.0)])
    assert f.activations(0.2).tolist() == [0.0, 8.0, 0.0, 0.0]
    assert DIRECTIONS == ("up", "down", "left", "right")


@pytest.mark.parametrize("kwargs, field", [
    (dict(f0=-1.0, decay=1.0, direction="up"), "f0"),
    (dict(f0=float("nan"), decay=1.0, direction="up"), "f0"),
    (dict(f0=1.0, decay=0.0, direction="up"), "decay"),
    (dict(f0=1.0, decay=1.0, direction="sideways"), "direction"),
    (dict(f0=1.0, decay=1.0, direction="up", onset=-0.1), "onset"),
])
def test_bad_force_parameters(kwargs, field):
    with pytest.raises(ConfigError, match=f"HigherOrderForce.{field}"):
        HigherOrderForce(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(direction="forward"), "direction"),
    (dict(force_scale=0.0), "force_scale"),
    (dict(decay_range=(3.0, 1.0)), "decay_range"),
    (dict(input_gain=4.0), "input_gain"),
    (dict(input_fraction=0.7), "input_fraction"),
    (dict(start_rate=5 * ms), "start_rate"),
    (dict(n_start=0), "n_start"),
    (dict(loop_gain=0.0), "loop_gain"),
    (dict(loop_gain=1.2), "loop_gain"),
])
def test_bad_circuit_config(kwargs, match):
    with pytest.raises(ConfigError, match=f"HigherOrderConfig.{match}"):
        HigherOrderConfig(**kwargs)


def test_config_normalisation_checks_range():
    c = HigherOrderConfig(force_scale=20.0, decay_range=(1.0, 5.0))
    assert c.normalise_f0(5.0) == 0.25 and c.normalise_decay(2.0) == 0.25
    with pytest.raises(ConfigError, match="f0"):
        c.normalise_f0(25.0)
    with pytest.raises(ConfigError, match="decay"):
        c.normalise_decay(0.5)
    with pytest.raises(ConfigError, match="DorsalConfig.p_input"):
        DorsalConfig(p_input=1.5)
    with pytest.raises(ConfigError, match="ReferenceReachConfig.dt"):
        ReferenceReachConfig(duration=0.01, dt=0.02)


def test_torque_adds_the_fitted_primitive(prims):
    f = HigherOrderForce(5.0, 2.0, "left")
    q = prims.arm.inverse_kinematics((0.2, 1.2))
    tau = f.torque(prims, q, 0.0, reaching_torque=[0.1, -0.2])
    expected = 5.0 * prims.torque_field("left", q) + np.array([0.1, -0.2])
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-12)
    # the end-point force of that torque points left (fit error ~7°), ~5 N
    force = np.linalg.solve(prims.arm.jacobian(q).T, tau - [0.1, -0.2])
    angle = np.degrees(np.arctan2(abs(force[1]), -force[0]))
    assert angle < 15 and 3.5 < np.hypot(*force) < 6.5


def test_reference_controller_is_a_split_spring():
    c = ReferenceReachConfig(stiffness=10.0, max_force=3.0)
    a = reference_activations((0.0, 1.0), (0.1, 0.5), c)
    np.testing.assert_allclose(a, [0.0, 3.0, 0.0, 1.0])   # down capped at 3 N, right 1 N


def test_force_bends_the_reach_and_the_hand_arrives(prims):
    start, target = (0.0, 0.9), (0.6, 1.4)
    straight = demonstrate(prims, start, target, HigherOrderForce(0.0, 1.0, "up"))
    paths = {}
    for f in (HigherOrderForce(12.0, 2.0, "left"), HigherOrderForce(12.0, 2.0, "right"),
              HigherOrderForce(12.0, 5.0, "left"), HigherOrderForce(6.0, 2.0, "left")):
        d = demonstrate(prims, start, target, f)
        assert d.final_error < 0.06, (f, d.final_error)   # it still arrives
        paths[f] = d.hand
    # every force moves the path away from the straight reach...
    for f, hand in paths.items():
        assert np.mean(np.linalg.norm(hand - straight.hand, axis=1)) > 0.02, f
    # ... and different (F0, decay, d) give clearly different curves
    keys = list(paths)
    for i in range(len(keys)):
        for j in range(i + 1, len(keys)):
            gap = np.max(np.linalg.norm(paths[keys[i]] - paths[keys[j]], axis=1))
            assert gap > 0.03, (keys[i], keys[j], gap)
    # left bends to the left of the travel direction, right to the right (signed deviation)
    left = path_deviation(paths[keys[0]], start, target) - straight.deviation
    right = path_deviation(paths[keys[1]], start, target) - straight.deviation
    assert left > 0 > right


def test_sample_forces_cover_every_direction():
    forces = sample_forces(8, np.random.default_rng(1), f0_range=(5, 10), decay_range=(2, 3))
    assert sorted({f.direction for f in forces}) == sorted(DIRECTIONS)
    assert all(5 <= f.f0 <= 10 and 2 <= f.decay <= 3 for f in forces)
    with pytest.raises(ConfigError, match="f0_range"):
        sample_forces(2, np.random.default_rng(1), f0_range=(5, 1))


def test_planner_features_hold_every_block_up_to_that_moment():
    s = np.arange(40, dtype=float).reshape(20, 2)
    f = planner_features(s, samples_per_block=10)
    np.testing.assert_allclose(f[0], [9, 10, 0, 0])       # block 0 seen, block 1 still to come
    np.testing.assert_allclose(f[1], [9, 10, 29, 30])     # the whole movement
    np.testing.assert_allclose(f[-1], planner_sequence_features(s, samples_per_block=10))
    with pytest.raises(ConfigError, match="planner_features.states"):
        planner_features(s[:5], samples_per_block=10)


def test_planner_controls_without_the_liquid():
    from analysis.experiments.higher_order import input_train_features, label_sequence_features

    labels = np.array([0] * 10 + [80] * 10)          # node (0, 0), then (8, 8) of a 9 × 9 map
    np.testing.assert_allclose(label_sequence_features(labels, 9), [0, 0, 1, 1])
    c = HigherOrderConfig()
    f = input_train_features(labels, c, np.random.default_rng(0)).reshape(2, 2, c.n_per_dim)
    assert f.shape == (2, 2, 10) and np.all(f >= 0)
    # the first block drives the low-value neurons of both dimensions, the second the high ones
    assert f[0, :, 0].min() > f[0, :, -1].max() and f[1, :, -1].min() > f[1, :, 0].max()
    with pytest.raises(ConfigError, match=r"label_sequence_features.labels.*\[0, 81\)"):
        label_sequence_features([0, 81], 9)


def test_raw_grid_features_one_hot():
    r = raw_grid_features([[0.0, 1.0], [-1.1, 0.35]])
    assert r.shape == (2, 25)
    assert (r == 100.0).sum(axis=1).tolist() == [1, 1]
    assert np.argmax(r[1]) == 0
