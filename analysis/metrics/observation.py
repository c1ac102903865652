"""Metrics of the observational-learning experiment (Figs 18–20; docs/observation.md).

Pure functions of recorded arrays, so anyone can recompute the figures' metrics from their npz
files.

Label space
-----------
The symbolic map (:class:`circuits.state_estimation.SymbolicMap`) is a ``side × side`` grid of
nodes; label ``l`` is node ``(row, col) = divmod(l, side)``. The SSE is measured in this grid:
the distance between two labels is the Euclidean distance between their nodes in **node
spacings** (the map's "units"). Why the grid and not metres: the agent compares covert and
perceived *labels* — it has no metric position of the demonstrator's hand beyond them — and the
map is topographic, so neighbouring nodes hold neighbouring hand positions and the grid distance
grows with the spatial distance.
"""

from __future__ import annotations

import numpy as np

from circuits.state_estimation import label_agreement
from spiking_obs.config import check_int, check_number
from spiking_obs.errors import ConfigError

__all__ = ["label_grid", "sse_per_trial", "trials_to_converge", "label_agreement",
           "path_distance_cm", "executed_deviation_cm", "perceived_deviation_cm",
           "max_displacement_m"]


def label_grid(labels, side: int) -> np.ndarray:
    """Grid coordinates ``(row, col)`` (node spacings, float, shape ``(..., 2)``) of labels.

    Raises
    ------
    ConfigError
        A label outside ``range(side²)`` or a non-integer label.
    """
    side = check_int("label_grid", "side", side, minimum=1)
    lab = np.asarray(labels)
    if lab.size and (not np.issubdtype(lab.dtype, np.integer)
                     or lab.min() < 0 or lab.max() >= side * side):
        raise ConfigError(f"label_grid: labels must be integers in [0, {side * side}), got "
                          f"{lab.dtype} values in [{lab.min()}, {lab.max()}]")
    row, col = np.divmod(lab, side)
    return np.stack([row, col], axis=-1).astype(float)


def sse_per_trial(covert, perceived, side: int, samples_per_block: int = 10) -> np.ndarray:
    """Sum of squared label deviations of each trial (node spacings²).

    ``SSE = Σ_b (1/n) Σ_{t ∈ block b} ‖g(c_t) − g(p_t)‖²``: over the trial's 100 ms blocks ``b``
    (``n = samples_per_block`` control periods of 10 ms each), the block's mean squared grid
    distance between the covert label ``c_t`` and the perceived label ``p_t`` (:func:`label_grid`),
    summed over blocks. A 1500 ms trial has 15 blocks; one label off by one node over a whole
    block adds 1.

    Parameters
    ----------
    covert, perceived : array_like of int, shape (..., T)
        Labels at every control period; the last axis is time, ``T`` a multiple of
        ``samples_per_block``; leading axes (trials) are kept.
    side : int
        The map's side (9 for 81 labels).
    samples_per_block : int
        Control periods per block (10: 100 ms blocks of 10 ms periods).

    Returns
    -------
    ndarray, shape (...)
    """
    c, p = np.asarray(covert), np.asarray(perceived)
    if c.shape != p.shape or c.ndim == 0:
        raise ConfigError(f"sse_per_trial: covert and perceived must have the same shape (..., T), "
                          f"got {c.shape} and {p.shape}")
    n = check_int("sse_per_trial", "samples_per_block", samples_per_block, minimum=1)
    if c.shape[-1] % n or c.shape[-1] == 0:
        raise ConfigError(f"sse_per_trial: the time axis ({c.shape[-1]} samples) must be a "
                          f"non-zero multiple of samples_per_block={n}")
    d2 = np.sum((label_grid(c, side) - label_grid(p, side)) ** 2, axis=-1)
    blocks = d2.reshape(d2.shape[:-1] + (-1, n)).mean(axis=-1)
    return blocks.sum(axis=-1)


def trials_to_converge(sse, tolerance: float = 0.1) -> int:
    """First trial (1-based) after which the SSE stays within ``tolerance`` of its final value.

    The final value is the last trial's SSE ``s_N``; the result is the smallest ``k`` with
    ``|s_j − s_N| ≤ tolerance · s_N`` for every ``j ≥ k`` (so at most ``N``). A final SSE of 0
    asks the SSE to be exactly 0 from trial ``k`` on.
    """
    s = np.asarray(sse, dtype=float).reshape(-1)
    if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ConfigError(f"trials_to_converge: expected a non-empty sequence of finite SSEs >= 0, "
                          f"got {s.tolist()}")
    tol = check_number("trials_to_converge", "tolerance", tolerance, low=0.0)
    outside = np.flatnonzero(np.abs(s - s[-1]) > tol * s[-1])
    return int(outside[-1] + 2) if outside.size else 1


def path_distance_cm(path, reference) -> float:
    """Mean distance (cm) between two hand paths sampled at the same times ((T, 2) m each)."""
    a, b = np.asarray(path, dtype=float), np.asarray(reference, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2 or a.shape[0] == 0:
        raise ConfigError(f"path_distance_cm: expected two (T, 2) paths in metres on one time "
                          f"base, got shapes {a.shape} and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ConfigError("path_distance_cm: paths must be finite")
    return float(100.0 * np.linalg.norm(a - b, axis=1).mean())


def executed_deviation_cm(executed, demonstrated) -> float:
    """``executed_deviation_cm``: mean distance (cm) of the executed from the demonstrated hand
    positions at the same times (:func:`path_distance_cm`)."""
    return path_distance_cm(executed, demonstrated)


def perceived_deviation_cm(perceived, demonstrated) -> float:
    """``perceived_deviation_cm``: mean distance (cm) of the agent's egocentric estimate of the
    demonstrator's hand from the demonstrated positions at the same times."""
    return path_distance_cm(perceived, demonstrated)


def max_displacement_m(hand) -> float:
    """``arm_max_displacement_m``: the largest distance (m) of the hand from its first recorded
    position; exactly 0 for an arm that did not move.

    ``hand`` has shape (..., T, 2), in metres (several trials may be stacked; all are compared
    with the very first position).
    """
    h = np.asarray(hand, dtype=float)
    if h.ndim < 2 or h.shape[-1] != 2 or h.shape[-2] == 0 or not np.all(np.isfinite(h)):
        raise ConfigError(f"max_displacement_m: expected finite hand positions of shape "
                          f"(..., T, 2) m, got {h.shape}")
    flat = h.reshape(-1, 2)
    return float(np.max(np.linalg.norm(flat - flat[0], axis=1)))
