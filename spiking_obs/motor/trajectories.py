"""Reaching trajectories (sequences of Cartesian target points) and the error of following them.

The paper (§4.5, §5.5) uses four kinds of trajectory, all of them sequences of hand targets in the
arm's horizontal plane, in metres, with the shoulder at the origin:

* the **training square** of eight points ``p1 … p8`` (:func:`square_trajectory`), cut into four
  training blocks trained backwards from the final point (:func:`training_blocks`);
* the **test template**, a straight line of points, from which the 100 random test trajectories are
  made by displacing 2, 3 or 4 of its points at random (:func:`line_template`,
  :func:`displaced_trajectory`, :func:`random_test_trajectories`);
* two **complex trajectories**: random points across the workspace
  (:func:`random_points_trajectory`) and a circular motion on a cone, i.e. a circle whose radius
  shrinks as it turns (:func:`circular_trajectory`).

The error metric (:func:`trajectory_error`) is the paper's "overall deviation of the agent's
movement from the points in the trajectory" made precise (docs/model.md §9, interpretation): the mean,
over target points, of the distance from each point to the hand's path (a polyline through the hand
positions), divided by the arm's 2 m reach, in percent.

Everything here is plain numpy and SI units; nothing builds a network.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spiking_obs.config import check_int, check_number, number, validate_fields
from spiking_obs.errors import ConfigError, UnreachableTargetError

__all__ = ["REACH", "Workspace", "DEFAULT_WORKSPACE", "check_reachable", "square_trajectory",
           "training_blocks", "TrainingBlock", "line_template", "displaced_trajectory",
           "random_test_trajectories", "random_points_trajectory", "circular_trajectory",
           "point_to_path_distances", "trajectory_error"]

REACH = 2.0
"""Reach of the two-link arm with ``l1 = l2 = 1 m`` (m): the error metric's normaliser."""


@dataclass(frozen=True)
class Workspace:
    """Where generated target points may lie: an annulus sector in front of the shoulder.

    Kept away from the arm's singular configurations (fully stretched, ``r = l1 + l2``; folded,
    ``r = |l1 - l2|``) where the Cartesian force primitives cannot be realised.

    Parameters
    ----------
    r_min, r_max : float
        Inner and outer radius of the annulus (m), ``0 <= r_min < r_max``.
    y_min : float
        Points must have ``y >= y_min`` (m): in front of the body.
    """

    r_min: float = number(0.6, low=0.0)
    r_max: float = number(1.7, low=0.0, low_open=True)
    y_min: float = number(0.3)

    def __post_init__(self):
        validate_fields(self)
        if self.r_max <= self.r_min:
            raise ConfigError(f"Workspace.r_max: must exceed r_min={self.r_min}, got {self.r_max}")

    def contains(self, points) -> np.ndarray:
        """Boolean mask of the points (``(..., 2)`` array, m) inside the workspace."""
        p = np.asarray(points, dtype=float)
        r = np.hypot(p[..., 0], p[..., 1])
        return (r >= self.r_min) & (r <= self.r_max) & (p[..., 1] >= self.y_min)


DEFAULT_WORKSPACE = Workspace()


def _as_points(points, name: str = "points") -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
        raise ConfigError(f"{name}: expected an (N, 2) array of x, y positions in metres with "
                          f"N >= 1, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ConfigError(f"{name}: positions must be finite, got {p.tolist()}")
    return p


def check_reachable(points, r_min: float = 0.0, r_max: float = REACH) -> np.ndarray:
    """Return ``points`` as an ``(N, 2)`` array, or raise if one lies outside the reach annulus.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Target positions (m).
    r_min, r_max : float
        Reachable annulus (m); for the default arm ``(0, 2)``.

    Raises
    ------
    UnreachableTargetError
        Naming the first offending point and its distance from the shoulder.
    """
    p = _as_points(points)
    r = np.hypot(p[:, 0], p[:, 1])
    bad = np.flatnonzero((r < r_min - 1e-12) | (r > r_max + 1e-12))
    if bad.size:
        i = int(bad[0])
        raise UnreachableTargetError(
            f"target point {i} at ({p[i, 0]:.3f}, {p[i, 1]:.3f}) m is {r[i]:.3f} m from the "
            f"shoulder, outside the reachable annulus [{r_min:.3f}, {r_max:.3f}] m")
    return p


def square_trajectory(center=(0.0, 1.2), side: float = 0.5) -> np.ndarray:
    """The training square: eight points ``p1 … p8`` (corners and edge midpoints), anticlockwise.

    ``p8`` is the lower-left corner and also where the square starts (the hand begins at ``p8``,
    goes right to ``p1``, ``p2``, up to ``p3``, ``p4``, left to ``p5``, ``p6`` and down to ``p7``,
    ``p8``), so each straight movement needs one primitive direction and the four directions come
    in the order right, up, left, down.

    Parameters
    ----------
    center : (float, float)
        Centre of the square (m).
    side : float
        Side length (m), > 0.

    Returns
    -------
    ndarray, shape (8, 2)
        ``p1 … p8`` in metres.

    Raises
    ------
    ConfigError
        ``side`` not > 0, ``center`` not two finite numbers.
    UnreachableTargetError
        A point of the square outside the arm's reach (:func:`check_reachable`).
    """
    side = check_number("square_trajectory", "side", side, low=0.0, low_open=True)
    c = _as_points([center], "square_trajectory.center")[0]
    h = side / 2.0
    offsets = np.array([[0, -h], [h, -h], [h, 0], [h, h], [0, h], [-h, h], [-h, 0], [-h, -h]])
    try:
        return check_reachable(c + offsets)
    except UnreachableTargetError as exc:
        raise UnreachableTargetError(f"square_trajectory: center={c.tolist()} m, side={side:g} m: "
                                     f"{exc}") from None


@dataclass(frozen=True)
class TrainingBlock:
    """One training block: the hand starts at ``start`` and must visit ``targets`` in order.

    Attributes
    ----------
    index : int
        1-based block number (1 = the block nearest the final point, trained first).
    start : ndarray, shape (2,)
        Hand position at the start of the block (m).
    targets : ndarray, shape (K, 2)
        Targets in the order they are presented (m); the last one is the final point ``p8``.
    """

    index: int
    start: np.ndarray
    targets: np.ndarray


def training_blocks(points, n_blocks: int = 4) -> list[TrainingBlock]:
    """Cut a closed trajectory ``p1 … pN`` into ``n_blocks`` nested blocks, trained backwards.

    Interpretation of §4.5 ("trained ... by starting from the final location in four blocks; each
    block contains the whole repertoire of movements up to that point"): the trajectory is closed
    (it starts at its final point ``pN``), so it has ``N`` movements; block ``b`` holds the last
    ``b·N/n_blocks`` of them, i.e. it starts at ``p(N - b·N/n_blocks)`` (``p0 = pN``) and ends at
    ``pN``. For the 8-point square: block 1 = ``p6 → p7 → p8``, block 2 = ``p4 → … → p8``,
    block 3 = ``p2 → … → p8``, block 4 = the whole square from ``p8``.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        ``p1 … pN`` (m); ``N`` must be a multiple of ``n_blocks``.
    n_blocks : int
        Number of blocks (>= 1).

    Returns
    -------
    list of TrainingBlock
        In training order (block 1 first).
    """
    p = _as_points(points)
    n_blocks = check_int("training_blocks", "n_blocks", n_blocks, minimum=1)
    n = len(p)
    if n % n_blocks:
        raise ConfigError(f"training_blocks: the number of points ({n}) must be a multiple of "
                          f"n_blocks={n_blocks}")
    per_block = n // n_blocks
    blocks = []
    for b in range(1, n_blocks + 1):
        first = n - b * per_block  # 0-based index of the first target; start is the point before
        start = p[first - 1] if first > 0 else p[-1]
        blocks.append(TrainingBlock(index=b, start=start.copy(), targets=p[first:].copy()))
    return blocks


def line_template(start=(-0.6, 1.1), end=(0.6, 1.1), n_points: int = 8) -> np.ndarray:
    """The test template: ``n_points`` equally spaced points on the segment ``start → end`` (m)."""
    n_points = check_int("line_template", "n_points", n_points, minimum=2)
    a = _as_points([start], "line_template.start")[0]
    b = _as_points([end], "line_template.end")[0]
    s = np.linspace(0.0, 1.0, n_points)[:, None]
    return a + s * (b - a)


def displaced_trajectory(template, n_displaced: int, rng: np.random.Generator, *,
                         max_shift: float = 0.3, workspace: Workspace = DEFAULT_WORKSPACE,
                         keep_first: bool = True) -> np.ndarray:
    """A random test trajectory: ``template`` with ``n_displaced`` of its points moved at random.

    Each chosen point is shifted by a vector drawn uniformly from the square
    ``[-max_shift, max_shift]²``, redrawn until the shifted point lies in ``workspace``.

    Parameters
    ----------
    template : array_like, shape (N, 2)
        Points of the template (m).
    n_displaced : int
        How many points to displace (``1 <= n_displaced <= N``, minus one if ``keep_first``).
    rng : numpy.random.Generator
        Source of randomness (e.g. ``ctx.rng("fig16", "test")``).
    max_shift : float
        Largest shift per axis (m).
    workspace : Workspace
        Where displaced points must land.
    keep_first : bool
        Never displace the first point (the hand starts there).

    Returns
    -------
    ndarray, shape (N, 2)
    """
    p = _as_points(template, "template").copy()
    candidates = np.arange(1 if keep_first else 0, len(p))
    n_displaced = check_int("displaced_trajectory", "n_displaced", n_displaced, minimum=1,
                            maximum=len(candidates))
    max_shift = check_number("displaced_trajectory", "max_shift", max_shift, low=0.0,
                             low_open=True)
    chosen = np.sort(rng.choice(candidates, size=n_displaced, replace=False))
    for i in chosen:
        for _ in range(1000):
            q = p[i] + rng.uniform(-max_shift, max_shift, size=2)
            if workspace.contains(q):
                p[i] = q
                break
        else:  # pragma: no cover - only for a template outside the workspace
            raise ConfigError(f"displaced_trajectory: could not place point {i} "
                              f"({p[i].tolist()}) inside {workspace} within 1000 draws")
    return p


def random_test_trajectories(n: int, rng: np.random.Generator, *, template=None,
                             counts: Sequence[int] = (2, 3, 4), max_shift: float = 0.3,
                             workspace: Workspace = DEFAULT_WORKSPACE) -> list[np.ndarray]:
    """The paper's random test set: ``n`` copies of ``template`` with 2, 3 or 4 points displaced.

    The number of displaced points of each trajectory is drawn uniformly from ``counts``.

    Parameters
    ----------
    n : int
        Number of trajectories (the paper: 100).
    rng : numpy.random.Generator
    template : array_like, shape (N, 2), optional
        Default :func:`line_template`.
    counts : sequence of int
        Allowed numbers of displaced points.
    max_shift, workspace
        As in :func:`displaced_trajectory`.

    Returns
    -------
    list of ndarray, each (N, 2)
    """
    n = check_int("random_test_trajectories", "n", n, minimum=1)
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"random_test_trajectories.rng: expected a numpy.random.Generator "
                          f"(e.g. spiking_obs.runtime.rng_for(seed, 'tests')), got {rng!r}")
    template = line_template() if template is None else _as_points(template, "template")
    counts = [check_int("random_test_trajectories", "counts", c, minimum=1) for c in counts]
    if not counts:
        raise ConfigError("random_test_trajectories.counts: expected at least one count, got []")
    return [displaced_trajectory(template, int(rng.choice(counts)), rng, max_shift=max_shift,
                                 workspace=workspace) for _ in range(n)]


def random_points_trajectory(n_points: int, rng: np.random.Generator, *,
                             workspace: Workspace = DEFAULT_WORKSPACE,
                             min_step: float = 0.2, max_step: float = 0.6) -> np.ndarray:
    """Complex trajectory 1: ``n_points`` random points spread across ``workspace``.

    Consecutive points are ``min_step … max_step`` apart (m) so every movement is a real reach and
    none crosses the whole workspace.
    """
    n_points = check_int("random_points_trajectory", "n_points", n_points, minimum=1)
    if not 0 < min_step < max_step:
        raise ConfigError(f"random_points_trajectory: need 0 < min_step < max_step, got "
                          f"min_step={min_step}, max_step={max_step}")
    pts = []
    while len(pts) < n_points:
        q = rng.uniform([-workspace.r_max, workspace.y_min], [workspace.r_max, workspace.r_max])
        if not workspace.contains(q):
            continue
        if pts and not min_step <= np.hypot(*(q - pts[-1])) <= max_step:
            continue
        pts.append(q)
    return np.array(pts)


def circular_trajectory(center=(0.0, 1.2), radius: float = 0.4, n_points: int = 16, *,
                        turns: float = 1.0, end_radius: float | None = None,
                        start_angle: float = -math.pi / 2) -> np.ndarray:
    """Complex trajectory 2: points on a circle, or on a cone's spiral if ``end_radius`` differs.

    A circular motion on a cone, seen from above, is a circle whose radius shrinks linearly from
    ``radius`` to ``end_radius`` as it turns ``turns`` times, anticlockwise from ``start_angle``.

    Returns
    -------
    ndarray, shape (n_points, 2)
    """
    n_points = check_int("circular_trajectory", "n_points", n_points, minimum=2)
    radius = check_number("circular_trajectory", "radius", radius, low=0.0, low_open=True)
    end_radius = radius if end_radius is None else check_number(
        "circular_trajectory", "end_radius", end_radius, low=0.0)
    c = _as_points([center], "circular_trajectory.center")[0]
    s = np.linspace(0.0, 1.0, n_points)
    angle = start_angle + 2 * math.pi * turns * s
    r = radius + (end_radius - radius) * s
    return c + np.column_stack([r * np.cos(angle), r * np.sin(angle)])


def point_to_path_distances(targets, path) -> np.ndarray:
    """Distance (m) from each target point to the hand's path, a polyline through ``path``.

    Parameters
    ----------
    targets : array_like, shape (N, 2)
        Target points (m).
    path : array_like, shape (M, 2)
        Hand positions in time order (m), ``M >= 1``; consecutive samples are joined by segments.

    Returns
    -------
    ndarray, shape (N,)
    """
    t = _as_points(targets, "targets")
    p = _as_points(path, "path")
    if len(p) == 1:
        return np.hypot(*(t - p[0]).T)
    a, b = p[:-1], p[1:]
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    # projection parameter of every target on every segment, clipped to the segment
    ta = t[:, None, :] - a[None, :, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(length2 > 0, np.einsum("nij,ij->ni", ta, ab) / np.where(length2 > 0,
                                                                           length2, 1.0), 0.0)
    u = np.clip(u, 0.0, 1.0)
    closest = a[None, :, :] + u[..., None] * ab[None, :, :]
    d = np.hypot(*(t[:, None, :] - closest).transpose(2, 0, 1))
    return d.min(axis=1)


def trajectory_error(targets, path, reach: float = REACH) -> float:
    """The reaching error of §5.5: mean distance from the targets to the hand's path / reach, in %.

    Parameters
    ----------
    targets : array_like, shape (N, 2)
        The trajectory's points (m).
    path : array_like, shape (M, 2)
        The hand's positions while following it (m).
    reach : float
        Normaliser (m); the arm's reach, 2 m.

    Returns
    -------
    float
        ``100 * mean(point_to_path_distances(targets, path)) / reach``.

    Examples
    --------
    >>> round(trajectory_error([[0.0, 1.0]], [[-1.0, 1.04], [1.0, 1.04]]), 6)  # 4 cm off 2 m
    2.0
    """
    reach = check_number("trajectory_error", "reach", reach, low=0.0, low_open=True)
    return float(100.0 * point_to_path_distances(targets, path).mean() / reach)
