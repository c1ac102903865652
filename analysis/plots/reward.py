"""Plots of the reward pathway's critic: dopamine-like responses over 100 ms time blocks (Fig 11).

Every function takes arrays (per-block values as recorded by :mod:`circuits.reward`), an optional
``ax``/``axes`` and ``**kwds`` passed on to the underlying matplotlib call, and returns the Axes.
Blocks are numbered from 1, as in the paper's x axes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from analysis.plots.common import get_axes
from analysis.plots.rasters import plot_raster

__all__ = ["BLOCK_LABEL", "plot_block_response", "plot_critic_snapshots",
           "plot_reward_and_prediction", "plot_delta_map", "plot_delta_by_block",
           "plot_delta_at_reward", "plot_critic_training"]

BLOCK_LABEL = "time block (100 ms)"


def _blocks(n):
    return np.arange(1, n + 1)


def plot_block_response(values, ax=None, reward_block: int | None = None,
                        ylabel: str = "critic output (a.u.)", **kwds):
    """Bar plot of one value per time block (e.g. the critic's output in one trial).

    Parameters
    ----------
    values : array_like, shape (n_blocks,)
        One value per block, block 1 first.
    ax : matplotlib Axes, optional
    reward_block : int, optional
        1-based block of the reward, marked by a dashed line.
    ylabel : str
        Label of the y axis.
    **kwds
        Passed to ``ax.bar``.

    Returns
    -------
    matplotlib Axes
    """
    ax = get_axes(ax)
    v = np.asarray(values, dtype=float).ravel()
    kwds.setdefault("color", "0.3")
    ax.bar(_blocks(len(v)), v, width=0.7, **kwds)
    if reward_block is not None:
        ax.axvline(reward_block, color="tab:red", ls="--", lw=0.8)
    ax.set_xticks(_blocks(len(v)))
    ax.set_xlabel(BLOCK_LABEL)
    ax.set_ylabel(ylabel)
    return ax


def plot_critic_snapshots(snapshots: Mapping[int, Sequence[float]], axes=None,
                          reward_block: int | None = None, sharey: bool = True, **kwds):
    """Fig 11a: the critic's output per block at several points of training, one panel each.

    Parameters
    ----------
    snapshots : mapping {trial number: array (n_blocks,)}
        E.g. ``{1: first_trial, 10: ..., 20: ..., 30: ...}`` (trial numbers counted from 1).
    axes : sequence of matplotlib Axes, optional
        One per snapshot; a new row of panels by default.
    reward_block : int, optional
        Block of the reward (marked).
    sharey : bool
        Use one y range for all panels (so growth is visible).
    **kwds
        Passed to :func:`plot_block_response`.

    Returns
    -------
    list of matplotlib Axes
    """
    items = sorted(snapshots.items())
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, len(items), figsize=(3 * len(items), 2.6), squeeze=False)
        axes = list(axes[0])
    axes = list(np.ravel(axes))
    if len(axes) != len(items):
        raise ValueError(f"plot_critic_snapshots: {len(items)} snapshots for {len(axes)} axes")
    top = max(float(np.max(v)) for _, v in items) if items else 1.0
    low = min(0.0, min(float(np.min(v)) for _, v in items)) if items else 0.0
    for ax, (trial, values) in zip(axes, items):
        plot_block_response(values, ax=ax, reward_block=reward_block, **kwds)
        ax.set_title("first successful trial" if trial == 1 else f"Nt = {trial}")
        if sharey:
            ax.set_ylim(low - 0.05 * abs(top), 1.1 * top if top > 0 else 1.0)
    for ax in axes[1:]:
        ax.set_ylabel("")
    return axes


def plot_reward_and_prediction(reward, prediction, axes=None, **kwds):
    """Fig 11b: the reward (top) and the critic's prediction (bottom) per block after training.

    Parameters
    ----------
    reward, prediction : array_like, shape (n_blocks,)
    axes : pair of matplotlib Axes, optional
        Top and bottom; a new two-row figure by default.
    **kwds
        Passed to ``ax.step`` of both traces.

    Returns
    -------
    list of two matplotlib Axes
    """
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(2, 1, sharex=True, figsize=(4, 3.5))
    top, bottom = list(np.ravel(axes))
    r = np.asarray(reward, dtype=float).ravel()
    p = np.asarray(prediction, dtype=float).ravel()
    for ax, v, label, color in ((top, r, "reward", "tab:red"),
                                (bottom, p, "prediction P", "tab:blue")):
        kw = dict(kwds)
        kw.setdefault("color", color)
        ax.step(_blocks(len(v)), v, where="mid", **kw)
        ax.fill_between(_blocks(len(v)), v, step="mid", alpha=0.25, color=kw["color"])
        ax.set_ylabel(label)
        ax.set_xticks(_blocks(len(v)))
    bottom.set_xlabel(BLOCK_LABEL)
    return [top, bottom]


def plot_delta_map(deltas, ax=None, colorbar: bool = True, **kwds):
    """δ per block (columns) across trials (rows): the transfer of the dopamine response.

    Parameters
    ----------
    deltas : array_like, shape (n_trials, n_blocks)
        The TD error ``δ_t`` of one critic, trial 1 in the first row.
    ax : matplotlib Axes, optional
    colorbar : bool
        Add a colour bar labelled "δ".
    **kwds
        Passed to ``ax.imshow`` (default diverging colormap centred on 0).

    Returns
    -------
    matplotlib Axes
    """
    ax = get_axes(ax)
    d = np.atleast_2d(np.asarray(deltas, dtype=float))
    vmax = float(np.max(np.abs(d))) or 1.0
    kwds.setdefault("cmap", "RdBu_r")
    kwds.setdefault("vmin", -vmax)
    kwds.setdefault("vmax", vmax)
    kwds.setdefault("aspect", "auto")
    kwds.setdefault("interpolation", "nearest")
    image = ax.imshow(d, origin="lower",
                      extent=(0.5, d.shape[1] + 0.5, 0.5, d.shape[0] + 0.5), **kwds)
    if colorbar:
        ax.figure.colorbar(image, ax=ax, label="δ (a.u.)")
    ax.set_xticks(_blocks(d.shape[1]))
    ax.set_xlabel(BLOCK_LABEL)
    ax.set_ylabel("trial")
    return ax


def plot_delta_by_block(deltas, trials: Sequence[int], ax=None, **kwds):
    """δ per block for a few trials (numbered from 1), one line each.

    Parameters
    ----------
    deltas : array_like, shape (n_trials, n_blocks)
    trials : sequence of int
        1-based trial numbers to draw.
    ax : matplotlib Axes, optional
    **kwds
        Passed to ``ax.plot``.

    Returns
    -------
    matplotlib Axes
    """
    ax = get_axes(ax)
    d = np.atleast_2d(np.asarray(deltas, dtype=float))
    kwds.setdefault("marker", "o")
    for trial in trials:
        ax.plot(_blocks(d.shape[1]), d[trial - 1], label=f"trial {trial}", **kwds)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xticks(_blocks(d.shape[1]))
    ax.set_xlabel(BLOCK_LABEL)
    ax.set_ylabel("δ (a.u.)")
    ax.legend(fontsize="small")
    return ax


def plot_delta_at_reward(delta_at_reward, ax=None, spread=None, **kwds):
    """δ at the reward block per trial (mean over seeds, optional ± spread band).

    Parameters
    ----------
    delta_at_reward : array_like, shape (n_trials,)
    ax : matplotlib Axes, optional
    spread : array_like, shape (n_trials,), optional
        Half-width of a shaded band (e.g. the s.d. over seeds).
    **kwds
        Passed to ``ax.plot``.

    Returns
    -------
    matplotlib Axes
    """
    ax = get_axes(ax)
    d = np.asarray(delta_at_reward, dtype=float).ravel()
    trials = np.arange(1, len(d) + 1)
    line, = ax.plot(trials, d, **kwds)
    if spread is not None:
        s = np.asarray(spread, dtype=float).ravel()
        ax.fill_between(trials, d - s, d + s, alpha=0.25, color=line.get_color())
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("trial")
    ax.set_ylabel("δ at reward block (a.u.)")
    return ax


def plot_critic_training(results: list[dict], snapshots, reward_block: int, n_events: int,
                         column_size: int):
    """Fig 11 from the runs of :func:`analysis.experiments.reward.train_critic` (the first
    seed's raster): (a) the critic's output at the snapshots; (b) after training, the reward and
    the prediction; δ per block across trials; δ at the reward block; the probe trials; the
    columns' raster of the rewarded probe."""
    import matplotlib.pyplot as plt
    from brian2 import second

    fig = plt.figure(figsize=(15, 10), layout="constrained")
    grid = fig.add_gridspec(3, 4)
    mean_out = {nt: np.mean([r["output"][nt - 1] for r in results], axis=0) for nt in snapshots}
    plot_critic_snapshots(mean_out, axes=[fig.add_subplot(grid[0, k]) for k in range(4)],
                          reward_block=reward_block)
    fig.axes[0].set_title(f"(a) {fig.axes[0].get_title()}")
    sub = grid[1, 0].subgridspec(2, 1)
    top = fig.add_subplot(sub[0])
    bottom = fig.add_subplot(sub[1], sharex=top)
    first = results[0]
    plot_reward_and_prediction(first["probe_reward"], first["probe_prediction"],
                               axes=[top, bottom])
    top.set_title("(b) after training", loc="left")
    ax = plot_delta_map(first["delta"], ax=fig.add_subplot(grid[1, 1]))
    ax.set_title("δ per block across trials")
    d_rew = np.array([r["delta"][:, reward_block - 1] for r in results])
    ax = plot_delta_at_reward(d_rew.mean(0), ax=fig.add_subplot(grid[1, 2]),
                              spread=d_rew.std(0) if len(results) > 1 else None, marker=".")
    ax.set_title(f"δ at the reward block ({len(results)} seed(s))")
    ax = plot_delta_by_block(first["delta"], trials=list(snapshots),
                             ax=fig.add_subplot(grid[1, 3]))
    ax.set_title("δ per block (training trials)")
    ax = fig.add_subplot(grid[2, 0])
    ax.plot(np.arange(1, len(first["probe_delta"]) + 1), first["probe_delta"], "o-",
            label="rewarded")
    ax.plot(np.arange(1, len(first["omit_delta"]) + 1), first["omit_delta"], "s--",
            color="tab:red", label="reward omitted")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.axvline(reward_block, color="tab:red", ls=":", lw=0.8)
    ax.set_xlabel(BLOCK_LABEL)
    ax.set_ylabel("δ (a.u.)")
    ax.set_title("probe trials after training")
    ax.legend(fontsize="small")
    ax = fig.add_subplot(grid[2, 1:])
    if "raster_i" in first:
        i = first["raster_i"] - first["column_starts"][0]
        plot_raster(i, first["raster_t"] * second, ax=ax, ms=1.5)
        for k in range(1, n_events):
            ax.axhline(k * column_size - 0.5, color="0.6", lw=0.6)
        ax.set_ylabel("column neuron (column 1 at bottom)")
        ax.set_title("liquid columns, rewarded probe trial")
    return fig
