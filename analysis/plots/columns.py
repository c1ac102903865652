"""Plots of the liquid-column experiment (Fig 7)."""

from __future__ import annotations

import numpy as np
from brian2 import ms

from analysis.experiments.columns import (EVENTS_MS, LAYER_DELAY_MS, N_COLUMNS, N_LAYERS,
                                          TRIAL_MS, WIDTH)
from analysis.plots.rasters import plot_raster

__all__ = ["plot_columns"]


def plot_columns(res: dict, resp: dict):
    """Fig 7: each column's activity per layer over the trial (top); a raster of column 4's first
    trial; the measured onset per layer against the designed delay."""
    import matplotlib.pyplot as plt

    activity, first = resp["activity"], resp["first"]
    fig = plt.figure(figsize=(14, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, N_COLUMNS)
    vmax = np.percentile(activity, 99.5)
    for c, (onset, dur) in enumerate(EVENTS_MS):
        ax = fig.add_subplot(grid[0, c])
        im = ax.imshow(activity[c], aspect="auto", origin="lower", cmap="magma",
                       extent=(0, TRIAL_MS, 0.5, N_LAYERS + 0.5), vmin=0, vmax=vmax)
        ax.axvspan(onset, onset + dur, ymin=0, ymax=0.03, color="tab:cyan")
        ax.set_title(f"column {c + 1}: event {onset:.0f}–{onset + dur:.0f} ms")
        ax.set_xlabel("time in trial (ms)")
        ax.set_ylabel("layer")
    fig.colorbar(im, ax=fig.axes, label="rate per neuron (Hz)", shrink=0.6)
    ax = fig.add_subplot(grid[1, :2])
    i, t = res["spikes"]["col3"]
    keep = t < TRIAL_MS * ms
    plot_raster(i[keep], t[keep], ax=ax, markersize=2)
    for layer in range(1, N_LAYERS):
        ax.axhline(layer * WIDTH - 0.5, color="0.85", lw=0.5)
    ax.set_ylabel("neuron (layer × 10 + index)")
    ax.set_title("column 4, first trial")
    ax = fig.add_subplot(grid[1, 2:])
    mean_first = np.nanmean(first.reshape(-1, N_LAYERS), axis=0)
    lat = np.nanmean(np.diff(first, axis=-1))
    ax.plot(np.arange(1, N_LAYERS + 1), mean_first - mean_first[0], "o-",
            label=f"measured first spike (mean {lat:.2f} ms/layer)")
    ax.plot(np.arange(1, N_LAYERS + 1), LAYER_DELAY_MS * np.arange(N_LAYERS), "k--",
            label="designed synaptic delay (5 ms/layer)")
    ax.set_xlabel("layer")
    ax.set_ylabel("onset after layer 1 (ms)")
    ax.legend(loc="upper left")
    ax.set_title("latency up the column")
    return fig
