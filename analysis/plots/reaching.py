"""Plots of online reaching: target points, the hand's path, the error distribution (Fig. 16)."""

from __future__ import annotations

import numpy as np

from spiking_obs.errors import ConfigError

from analysis.plots.common import get_axes, merged

__all__ = ["plot_trajectory", "plot_error_histogram", "plot_training_curve",
           "plot_distance_readout", "plot_reaching"]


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


def plot_distance_readout(errors: dict, metrics: dict):
    """Fig 15 from :func:`analysis.metrics.reaching.distance_errors`: the inputs (top), the
    readout at 10 ms, offline and of the Brian2 units (middle), its 100 ms average against the
    true difference (bottom), per axis."""
    import matplotlib.pyplot as plt

    from spiking_obs.substrate.readouts import block_average

    hand, target, truth, pred = errors["hand"], errors["target"], errors["truth"], errors["pred"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    ts = errors["t_ms"]
    for j, axis in enumerate("xy"):
        ax = axes[0, j]
        ax.plot(ts, hand[1:, j], label=f"hand {axis}")
        ax.plot(ts, target[1:, j], label=f"target {axis}")
        ax.set_ylabel(f"{axis} position (m)")
        ax.legend(fontsize="small")
        ax.set_title(f"inputs ({axis})")
        ax = axes[1, j]
        ax.plot(ts, pred[:, j], color="0.5", linewidth=0.8, label="offline fit (10 ms)")
        ax.plot(ts, errors["online"][:, j], color="C1", linewidth=0.8,
                label="Brian2 readout unit")
        ax.plot(ts, truth[:, j], "k--", linewidth=1, label="target - hand")
        ax.set_ylabel(f"d{axis} (m)")
        ax.legend(fontsize="small")
        ax.set_title(f"readout, 10 ms: NRMSE {metrics[f'nrmse_10ms_d{axis}']:.2f} (Brian2 unit "
                     f"{metrics[f'nrmse_brian2_10ms_d{axis}']:.2f})")
        ax = axes[2, j]
        tb = block_average(ts, drop_partial=True)
        ax.plot(tb, block_average(pred[:, j], drop_partial=True), "o-", color="C0", markersize=3,
                label="readout (100 ms average)")
        ax.plot(tb, block_average(truth[:, j], drop_partial=True), "ks--", markersize=3, label="target - hand")
        ax.set_ylabel(f"d{axis} (m)")
        ax.set_xlabel("Time (ms)")
        ax.legend(fontsize="small")
        ax.set_title(f"100 ms average: NRMSE {metrics[f'nrmse_100ms_d{axis}']:.2f}")
    fig.tight_layout()
    return fig


def _title(name: str, m: dict) -> str:
    return (f"{name}: error {m['error_pct']:.2f} %\n"
            f"deviation {m['deviation_cm']:.1f} cm, path ratio {m['path_ratio']:.2f}")


def plot_reaching(result: dict, metrics: dict):
    """Fig 16: the two complex trajectories, the training curve; the template, a random
    trajectory and the error histogram of the test set."""
    import matplotlib.pyplot as plt

    from analysis.metrics.reaching import trajectory_metrics
    from spiking_obs.motor.trajectories import line_template

    fig, axes = plt.subplots(2, 3, figsize=(14, 9))
    for ax, r, name in zip(axes[0, :2], result["complex"], ("Trajectory 1 (random points)",
                                                          "Trajectory 2 (cone)")):
        plot_trajectory(r["points"], r["hand"], ax=ax)
        ax.set_title(_title(name, trajectory_metrics(r)), fontsize="medium")
    report = result["report"]
    plot_training_curve(report.successes, report.block_of_trial, ax=axes[0, 2])
    axes[0, 2].set_title(f"Training: {report.trials} trials"
                         f"{'' if report.converged else ' (not converged)'}")
    plot_trajectory(line_template(), ax=axes[1, 0])
    axes[1, 0].set_title("Template")
    first = result["tests"][0]
    plot_trajectory(first["points"], first["hand"], ax=axes[1, 1])
    axes[1, 1].set_title(_title("A random trajectory", trajectory_metrics(first)),
                         fontsize="medium")
    errors = np.array([trajectory_metrics(r)["error_pct"] for r in result["tests"]])
    plot_error_histogram(errors, ax=axes[1, 2])
    axes[1, 2].set_title(f"{metrics['n_trajectories']} random trajectories: deviation "
                         f"{metrics['polyline_deviation_cm_mean']:.1f} cm,\npath ratio "
                         f"{metrics['path_length_ratio_median']:.2f}, "
                         f"{100 * metrics['points_reached_fraction']:.0f} % reached",
                         fontsize="medium")
    fig.tight_layout()
    return fig
