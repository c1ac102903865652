"""Plots of online reaching: target points, the hand's path, the error distribution (Fig. 16)."""

from __future__ import annotations

import numpy as np

from spiking_obs.errors import ConfigError

from analysis.plots.common import get_axes, merged

__all__ = ["plot_trajectory", "plot_error_histogram", "plot_training_curve"]


def plot_trajectory(points, hand=None, ax=None, *, numbered: bool = True, **kwds):
    """Target points (red, numbered in presentation order) and the hand's path (blue).

    Parameters
    ----------
    points : array_like (N, 2)
        Target points (m).
    hand : array_like (M, 2), optional
        Hand positions sampled in time (m).
    ax : matplotlib Axes, optional
    numbered : bool
        Write each point's index (1-based) beside it.
    **kwds
        Passed to the ``plot`` of the hand's path.

    Returns
    -------
    matplotlib Axes
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ConfigError(f"plot_trajectory.points: expected (N, 2), got shape {p.shape}")
    ax = get_axes(ax)
    if hand is not None:
        h = np.asarray(hand, dtype=float)
        if h.ndim != 2 or h.shape[1] != 2:
            raise ConfigError(f"plot_trajectory.hand: expected (M, 2), got shape {h.shape}")
        ax.plot(h[:, 0], h[:, 1], **merged(dict(color="C0", linewidth=1.2, label="hand"), kwds))
    ax.plot(p[:, 0], p[:, 1], "o", color="C3", markersize=6, label="targets")
    if numbered:
        for i, (x, y) in enumerate(p, start=1):
            ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(4, 4),
                        fontsize="small")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    return ax


def plot_error_histogram(errors, ax=None, *, paper: float | None = 2.0, **kwds):
    """Histogram of per-trajectory errors (% of the reach) with the mean and the paper's value."""
    e = np.asarray(errors, dtype=float)
    if e.ndim != 1 or e.size == 0:
        raise ConfigError(f"plot_error_histogram.errors: expected a non-empty 1-D array, got "
                          f"shape {e.shape}")
    ax = get_axes(ax)
    ax.hist(e, **merged(dict(bins=min(20, max(5, e.size // 3)), color="C0", alpha=0.8), kwds))
    ax.axvline(e.mean(), color="k", linestyle="--", label=f"mean {e.mean():.2f} %")
    if paper is not None:
        ax.axvline(paper, color="C3", linestyle=":", label=f"paper {paper:g} %")
    ax.set_xlabel("Trajectory error (% of the 2 m reach)")
    ax.set_ylabel("Trajectories")
    ax.legend(fontsize="small")
    return ax


def plot_training_curve(successes, blocks=None, ax=None, **kwds):
    """Success (1) or failure (0) of each training trial, coloured by training block."""
    s = np.asarray(successes, dtype=float)
    ax = get_axes(ax)
    trials = np.arange(1, s.size + 1)
    if blocks is None:
        ax.plot(trials, s, "o", **kwds)
    else:
        b = np.asarray(blocks)
        for k in np.unique(b):
            sel = b == k
            ax.plot(trials[sel], s[sel], "o", label=f"block {k}", **kwds)
        ax.legend(fontsize="small")
    ax.set_xlabel("Training trial")
    ax.set_ylabel("Success (binary reward)")
    ax.set_yticks([0, 1])
    return ax
