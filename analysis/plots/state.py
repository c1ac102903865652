"""Plots of the state-estimation pathway and the ventral stream: arrays in, Axes out.

Every function takes arrays (metres for positions), ``ax=None`` (a new figure when omitted) and
``**kwds`` passed to the main matplotlib call, and returns the Axes. Nothing here builds networks.
"""

from __future__ import annotations

import numpy as np

from analysis.plots.common import get_axes

__all__ = ["plot_positions", "plot_trajectory_pair", "plot_som_labels", "plot_energy_grids",
           "plot_confusion"]


def _xy(points) -> np.ndarray:
    return np.asarray(points, dtype=float).reshape(-1, 2)


def plot_positions(actual, predicted, ax=None, **kwds):
    """Actual (red crosses) vs predicted (blue circles) hand positions (m), as in paper Fig. 12."""
    ax = get_axes(ax)
    a, p = _xy(actual), _xy(predicted)
    ax.plot(a[:, 0], a[:, 1], "x", color="tab:red", label="actual", **kwds)
    ax.plot(p[:, 0], p[:, 1], "o", mfc="none", color="tab:blue", label="forward model", **kwds)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_trajectory_pair(true_xy, perceived_xy, ax=None, **kwds):
    """A true trajectory (black line) and its perceived estimate (blue dots), m (paper Fig. 13)."""
    ax = get_axes(ax)
    t, p = _xy(true_xy), _xy(perceived_xy)
    ax.plot(t[:, 0], t[:, 1], "-", color="k", lw=1.5, label="demonstrated")
    ax.plot(p[:, 0], p[:, 1], ".", color="tab:blue", ms=3, label="perceived", **kwds)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_som_labels(prototypes, training_xy, ax=None, **kwds):
    """SOM label positions (red circles) over training positions (black crosses), m (Fig. 14)."""
    ax = get_axes(ax)
    w, x = _xy(prototypes), _xy(training_xy)
    ax.plot(x[:, 0], x[:, 1], "+", color="k", ms=3, alpha=0.4, label="training positions")
    ax.plot(w[:, 0], w[:, 1], "o", mfc="none", color="tab:red", label="labels", **kwds)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="box")
    return ax


def plot_energy_grids(grids, orientations, axes=None, **kwds):
    """The pooled Gabor energy grids of one image, one panel per orientation (radians).

    ``grids`` has shape (n_orientations, g, g); ``axes`` a sequence of as many Axes (new figure
    when omitted). Returns the Axes.
    """
    g = np.asarray(grids, dtype=float)
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, g.shape[0])
    vmax = g.max() if g.size else 1.0
    for ax, grid, theta in zip(np.ravel(axes), g, orientations):
        ax.imshow(grid, cmap="viridis", vmin=0.0, vmax=vmax, **kwds)
        ax.set_title(f"θ = {np.degrees(theta):.0f}°", fontsize="small")
        ax.set_xticks([])
        ax.set_yticks([])
    return axes


def plot_confusion(matrix, class_names, ax=None, **kwds):
    """A confusion matrix (counts; rows = true class, columns = predicted)."""
    ax = get_axes(ax)
    m = np.asarray(matrix)
    ax.imshow(m, cmap="Blues", **kwds)
    for (i, j), v in np.ndenumerate(m):
        ax.text(j, i, str(v), ha="center", va="center", fontsize="small",
                color="white" if v > m.max() / 2 else "black")
    ax.set_xticks(range(len(class_names)), class_names, rotation=45, fontsize="small")
    ax.set_yticks(range(len(class_names)), class_names, fontsize="small")
    ax.set_xlabel("predicted class")
    ax.set_ylabel("true class")
    return ax
