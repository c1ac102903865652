"""Plots of the higher-order control pathway: attractor blocks, curved reaches, planner, dorsal.

Arrays in, ``ax=None`` (a new figure) or the axes to draw on, the axes returned.
"""

from __future__ import annotations

import numpy as np
from brian2 import second

from analysis.metrics.higher_order import r_squared
from analysis.plots.common import get_axes

__all__ = ["plot_attractor_blocks", "plot_demonstrations", "plot_planner", "plot_dorsal",
           "plot_higher_order"]


def plot_attractor_blocks(desired, readout, ax=None, forced=None):
    """Readout (blue) vs desired force (red) per 100 ms block (paper Fig 17, bottom)."""
    ax = get_axes(ax)
    blocks = np.arange(1, len(desired) + 1)
    ax.plot(blocks, readout, "o-", color="tab:blue", ms=4, label="readout (free running)")
    if forced is not None:
        ax.plot(blocks, forced, ".:", color="tab:cyan", label="readout (teacher forced)")
    ax.plot(blocks, desired, "s-", color="tab:red", ms=3, label="desired force")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel("time (100 ms blocks)")
    ax.set_ylabel("force / force_scale")
    ax.legend(fontsize="x-small")
    return ax


def plot_demonstrations(demos, ax=None, straight=None):
    """Hand paths (m) of demonstrations, coloured by direction, targets marked; straight
    (force-free) reaches dashed."""
    ax = get_axes(ax)
    colours = {"up": "tab:green", "down": "tab:purple", "left": "tab:orange",
               "right": "tab:blue"}
    seen = set()
    for d in demos:
        name = d.force.direction
        ax.plot(*d.hand.T, color=colours[name], lw=1,
                label=None if name in seen else f"F_h {name}")
        seen.add(name)
        ax.plot(*d.target, "k*", ms=8)
    for s in straight or ():
        ax.plot(*s.hand.T, "k--", lw=0.8)
    ax.plot(*demos[0].start, "ko", ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("demonstrations: reach + F0·exp(−k t) along d (dashed: F0 = 0)",
                 fontsize="small")
    ax.legend(fontsize="x-small")
    return ax


def plot_planner(truth, estimate, shuffled, axes=None):
    """Planner estimates vs the demonstrators' F0 (N) and decay (1/s), with the shuffled control."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(8, 3.5))
    for k, (ax, name) in enumerate(zip(axes, ("start force F0 (N)", "decay rate k (1/s)"))):
        ax.plot(truth[:, k], estimate[:, k], "o", label="planner readout")
        ax.plot(truth[:, k], shuffled[:, k], "x", color="0.5", label="shuffled control")
        lo, hi = truth[:, k].min(), truth[:, k].max()
        ax.plot([lo, hi], [lo, hi], "k:", lw=0.8)
        ax.set_xlabel(f"demonstrated {name}")
        ax.set_ylabel("estimate")
        r2 = [r_squared(truth[:, k], e[:, k]) for e in (estimate, shuffled)]
        ax.set_title(f"planning liquid: {name.split(' (')[0]}, held out; R² {r2[0]:.2f} "
                     f"(shuffled {r2[1]:.2f})", fontsize="small")
        ax.legend(fontsize="x-small")
    return axes


def plot_dorsal(truth, estimate, raw, shuffled, ax=None):
    """Dorsal estimates of each held-out demonstration's start-force vector ``F0·d`` (N): truth
    (black arrows) vs the liquid readout, the raw-grid readout and the shuffled control."""
    ax = get_axes(ax)
    for k, t in enumerate(truth):
        ax.annotate("", xy=t, xytext=(0, 0), arrowprops=dict(arrowstyle="->", color="k"))
    ax.plot(*estimate.T, "o", color="tab:blue", label="dorsal LSM readout")
    ax.plot(*raw.T, "^", color="tab:green", label="raw grid readout")
    ax.plot(*shuffled.T, "x", color="0.5", label="shuffled control")
    for t, e in zip(truth, estimate):
        ax.plot([t[0], e[0]], [t[1], e[1]], ":", color="tab:blue", lw=0.8)
    lim = 1.15 * max(np.abs(truth).max(), 1.0)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.8", lw=0.5)
    ax.axvline(0, color="0.8", lw=0.5)
    ax.set_xlabel("F0·d, x (N)")
    ax.set_ylabel("F0·d, y (N)")
    ax.set_title("dorsal stream: start-force vector, held out", fontsize="small")
    ax.legend(fontsize="x-small")
    return ax


def plot_higher_order(result: dict, metrics: dict, straight=None):
    """Fig 17 from one seed's arrays: input (top) and readout vs desired per block (bottom) for
    the free-running attractor, demonstrations, planner estimates, dorsal readout, raster."""
    import matplotlib.pyplot as plt

    from analysis.plots.rasters import plot_raster

    fig = plt.figure(figsize=(15, 10), layout="constrained")
    grid = fig.add_gridspec(3, 3)
    top = fig.add_subplot(grid[0, 0])
    drive = result["free_drive"][0]
    top.plot(np.arange(len(drive)) / 10 + 0.05, drive, color="k", lw=1)
    top.set_ylabel("analog input (loop gain × readout)")
    top.set_xlabel("time (100 ms blocks)")
    top.set_title(f"(a) input to the attractor, F0 = {result['test_forces'][0, 0]:g} N, "
                  f"k = {result['test_forces'][0, 1]:g} /s", fontsize="small")
    bottom = fig.add_subplot(grid[1, 0], sharex=top)
    plot_attractor_blocks(result["desired"][0], result["free"][0], ax=bottom,
                          forced=result["forced"][0])
    bottom.set_title(f"teacher forced NRMSE {metrics['readout_nrmse']:.2f}, free running "
                     f"{metrics['free_running_nrmse_by_start'][0]:.2f}", fontsize="small")
    ax = fig.add_subplot(grid[2, 0])
    for k in range(len(result["free"])):
        ax.plot(np.arange(1, result["free"].shape[1] + 1), result["free"][k], "o-", ms=3,
                label=f"F0={result['test_forces'][k, 0]:g}, k={result['test_forces'][k, 1]:g}")
        ax.plot(np.arange(1, result["free"].shape[1] + 1), result["desired"][k], "--",
                color=ax.lines[-1].get_color(), lw=0.8)
    ax.set_xlabel("time (100 ms blocks)")
    ax.set_ylabel("force / force_scale")
    ax.set_title(f"every held-out start (free running; dashed: desired); worst NRMSE "
                 f"{metrics['free_running_nrmse_worst']:.2f}", fontsize="small")
    ax.legend(fontsize="x-small")
    plot_demonstrations(result["demos"], ax=fig.add_subplot(grid[0:2, 1]), straight=straight)
    plot_planner(result["planner_truth"], result["planner_estimate"],
                 result["planner_estimate_shuffled"], axes=[fig.add_subplot(grid[2, 1]),
                                                           fig.add_subplot(grid[2, 2])])
    plot_dorsal(result["dorsal_truth"], result["dorsal_estimate"],
                result["dorsal_estimate_raw_grid"], result["dorsal_estimate_shuffled"],
                ax=fig.add_subplot(grid[1, 2]))
    ax = fig.add_subplot(grid[0, 2])
    plot_raster(result["raster_i"] - result["attractor_start"], result["raster_t"] * second,
                ax=ax, ms=1)
    ax.axhline(result["attractor_size"] - 0.5, color="0.5", lw=0.6)
    ax.set_ylabel("neuron (attractor | planner)")
    rates = metrics.get("liquid_rate_hz", {})
    ax.set_title("both liquids, first free-running trial: "
                 + ", ".join(f"{k} {rates[k]:.0f} Hz" for k in ("attractor", "planner")
                             if k in rates), fontsize="small")
    return fig
