"""Plots of observational learning (Figs 18–20): paths, SOM labels over time, forces, SSE."""

from __future__ import annotations

import numpy as np

from analysis.plots.common import get_axes

__all__ = ["plot_paths", "plot_labels", "plot_force_blocks", "plot_sse"]


def plot_paths(reference, others=(), ax=None, *, reference_label="demonstrated", every: int = 5):
    """The reference hand path as red circles (every ``every``-th sample) and other paths
    (``(label, (T, 2) m, style)`` triples) as lines with squares; metres."""
    ax = get_axes(ax)
    ref = np.asarray(reference)
    ax.plot(ref[::every, 0], ref[::every, 1], "o", mfc="none", color="tab:red",
            label=reference_label)
    for label, path, style in others:
        p = np.asarray(path)
        ax.plot(p[::every, 0], p[::every, 1], style, ms=3, label=label)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    return ax


def plot_labels(time_s, perceived, covert, first=None, ax=None):
    """SOM labels over time: perceived (green), covert at convergence (red), first trial (blue)."""
    ax = get_axes(ax)
    ax.step(time_s, perceived, where="post", color="tab:green", label="perceived")
    ax.step(time_s, covert, where="post", color="tab:red", label="covert (last trial)")
    if first is not None:
        ax.step(time_s, first, where="post", color="tab:blue", alpha=0.6,
                label="covert (first trial)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("SOM label")
    ax.legend(fontsize=7)
    return ax


def plot_force_blocks(desired, output, ax=None, block_s: float = 0.1):
    """Per 100 ms block: the desired higher-order force (red circles) and the planning output
    (blue squares), N."""
    ax = get_axes(ax)
    blocks = np.arange(1, len(desired) + 1)
    ax.plot(blocks, desired, "o", mfc="none", color="tab:red", label="desired (demonstrated)")
    ax.plot(blocks, output, "s", mfc="none", color="tab:blue", label="learned")
    ax.set_xlabel(f"time ({block_s * 1000:.0f} ms blocks)")
    ax.set_ylabel("|F_h| (N)")
    ax.legend(fontsize=7)
    return ax


def plot_sse(sse, ax=None, floor=None):
    """SSE per trial (node spacings²), one thin line per run and their mean (thick), log y;
    ``floor``: the mean SSE of the demonstrated parameters themselves, dashed."""
    ax = get_axes(ax)
    s = np.atleast_2d(np.asarray(sse, dtype=float))
    trials = np.arange(1, s.shape[1] + 1)
    for row in s:
        ax.plot(trials, row, color="0.7", lw=0.8)
    ax.plot(trials, s.mean(axis=0), color="k", lw=2, label="mean")
    if floor is not None:
        ax.axhline(floor, color="tab:red", ls="--", lw=1,
                   label="demonstrated parameters' own SSE")
    ax.set_yscale("log")
    ax.set_xlabel("observation trial")
    ax.set_ylabel("SSE (node spacings²)")
    ax.legend(fontsize=7)
    return ax
