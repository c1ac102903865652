"""Trajectory templates, the training blocks and the error metric, against hand-computed cases."""

import math

import numpy as np
import pytest

from spiking_obs.errors import ConfigError, UnreachableTargetError
from spiking_obs.motor.trajectories import (
    DEFAULT_WORKSPACE,
    Workspace,
    check_reachable,
    circular_trajectory,
    displaced_trajectory,
    line_template,
    point_to_path_distances,
    random_points_trajectory,
    random_test_trajectories,
    square_trajectory,
    trajectory_error,
    training_blocks,
)


def test_square_points_and_directions():
    p = square_trajectory(center=(0.0, 1.0), side=0.4)
    expected = [(0, 0.8), (0.2, 0.8), (0.2, 1.0), (0.2, 1.2), (0, 1.2), (-0.2, 1.2), (-0.2, 1.0),
                (-0.2, 0.8)]
    np.testing.assert_allclose(p, expected, atol=1e-12)
    # closed loop from p8: right, right, up, up, left, left, down, down
    moves = np.diff(np.vstack([p[-1], p]), axis=0)
    np.testing.assert_allclose(moves, [(0.2, 0), (0.2, 0), (0, 0.2), (0, 0.2), (-0.2, 0),
                                       (-0.2, 0), (0, -0.2), (0, -0.2)], atol=1e-12)


def test_training_blocks_nested_backwards():
    p = np.arange(16, dtype=float).reshape(8, 2)  # p1 = (0, 1), ..., p8 = (14, 15)
    blocks = training_blocks(p, 4)
    assert [b.index for b in blocks] == [1, 2, 3, 4]
    assert [len(b.targets) for b in blocks] == [2, 4, 6, 8]
    np.testing.assert_array_equal(blocks[0].start, p[5])        # p6
    np.testing.assert_array_equal(blocks[0].targets, p[6:])     # p7, p8
    np.testing.assert_array_equal(blocks[1].start, p[3])        # p4
    np.testing.assert_array_equal(blocks[3].start, p[7])        # whole square starts at p8
    np.testing.assert_array_equal(blocks[3].targets, p)
    for b in blocks:                                            # every block ends at p8
        np.testing.assert_array_equal(b.targets[-1], p[-1])
    with pytest.raises(ConfigError, match="multiple of n_blocks"):
        training_blocks(p[:7], 4)


def test_line_template_evenly_spaced():
    t = line_template((0.0, 1.0), (0.7, 1.0), n_points=8)
    np.testing.assert_allclose(np.diff(t[:, 0]), 0.1)
    np.testing.assert_allclose(t[:, 1], 1.0)


def test_displaced_trajectory_moves_exactly_k_points_within_bounds():
    rng = np.random.default_rng(3)
    template = line_template()
    for k in (2, 3, 4):
        traj = displaced_trajectory(template, k, rng, max_shift=0.25)
        moved = np.any(traj != template, axis=1)
        assert moved.sum() == k
        assert not moved[0]                                     # the start point stays
        assert np.all(np.abs(traj - template) <= 0.25 + 1e-12)
        assert DEFAULT_WORKSPACE.contains(traj[moved]).all()


def test_random_test_set_is_reproducible_and_uses_counts():
    a = random_test_trajectories(30, np.random.default_rng(7))
    b = random_test_trajectories(30, np.random.default_rng(7))
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    template = line_template()
    counts = {int(np.any(t != template, axis=1).sum()) for t in a}
    assert counts == {2, 3, 4}


def test_random_points_steps_and_workspace():
    rng = np.random.default_rng(0)
    ws = Workspace(0.6, 1.7, 0.3)
    pts = random_points_trajectory(12, rng, workspace=ws, min_step=0.2, max_step=0.5)
    assert ws.contains(pts).all()
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assert np.all((steps >= 0.2) & (steps <= 0.5))


def test_circular_trajectory_radius_shrinks_on_a_cone():
    c = np.array([0.1, 1.1])
    pts = circular_trajectory(c, 0.4, 9, turns=1.0, end_radius=0.2, start_angle=0.0)
    r = np.hypot(*(pts - c).T)
    np.testing.assert_allclose(r, np.linspace(0.4, 0.2, 9))
    np.testing.assert_allclose(pts[0], c + [0.4, 0.0])
    np.testing.assert_allclose(pts[2], c + [0.0, 0.35])        # a quarter turn, 1/4 of the way


def test_distance_to_polyline_hand_computed():
    path = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]
    targets = [(0.5, 0.3),      # above the first segment: 0.3
               (2.0, 0.5),      # right of the second: 1.0
               (-0.3, -0.4),    # beyond the first vertex: 0.5
               (1.0, 0.0)]      # on the path: 0
    np.testing.assert_allclose(point_to_path_distances(targets, path), [0.3, 1.0, 0.5, 0.0],
                               atol=1e-12)
    # a single-sample path is a point
    np.testing.assert_allclose(point_to_path_distances([(3.0, 4.0)], [(0.0, 0.0)]), [5.0])


def test_trajectory_error_percent_of_reach():
    targets = [(0.0, 1.0), (0.5, 1.0)]
    path = [(-1.0, 1.02), (1.0, 1.06)]          # line y = 1.04 + 0.02 x
    d = [abs(0.04) / math.hypot(1, 0.02), abs(0.05) / math.hypot(1, 0.02)]
    assert trajectory_error(targets, path) == pytest.approx(100 * np.mean(d) / 2.0)
    assert trajectory_error(targets, path, reach=1.0) == pytest.approx(100 * np.mean(d))


def test_bad_inputs_are_rejected():
    with pytest.raises(UnreachableTargetError, match="outside the reachable annulus"):
        check_reachable([(0.0, 1.0), (2.5, 0.0)])
    with pytest.raises(ConfigError, match=r"\(N, 2\)"):
        point_to_path_distances([1.0, 2.0, 3.0], [(0.0, 0.0)])
    with pytest.raises(ConfigError, match="finite"):
        trajectory_error([(np.nan, 0.0)], [(0.0, 0.0)])
    with pytest.raises(ConfigError, match="side"):
        square_trajectory(side=0.0)
    with pytest.raises(ConfigError, match="r_max"):
        Workspace(r_min=1.0, r_max=0.5)
