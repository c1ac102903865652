"""Plots of the state-estimation pathway and the ventral stream: arrays in, Axes out.

Every function takes arrays (metres for positions), ``ax=None`` (a new figure when omitted) and
``**kwds`` passed to the main matplotlib call, and returns the Axes. Nothing here builds networks.
"""

from __future__ import annotations

import numpy as np

from analysis.plots.common import get_axes

__all__ = ["plot_positions", "plot_trajectory_pair", "plot_som_labels", "plot_energy_grids",
           "plot_confusion", "plot_forward_model", "plot_observation_models",
           "plot_symbolic_maps", "plot_ventral"]


def _xy(points) -> np.ndarray:
    return np.asarray(points, dtype=float).reshape(-1, 2)


def _workspace_axes(ax, legend: bool = True):
    """Label ``ax`` as the workspace (x, y in m, equal aspect), with a legend if ``legend``."""
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="box")
    if legend:
        ax.legend(loc="best", fontsize="small")
    return ax


def plot_positions(actual, predicted, ax=None, **kwds):
    """Actual (red crosses) vs predicted (blue circles) hand positions (m), as in paper Fig. 12."""
    ax = get_axes(ax)
    a, p = _xy(actual), _xy(predicted)
    ax.plot(a[:, 0], a[:, 1], "x", color="tab:red", label="actual", **kwds)
    ax.plot(p[:, 0], p[:, 1], "o", mfc="none", color="tab:blue", label="forward model", **kwds)
    return _workspace_axes(ax)


def plot_trajectory_pair(true_xy, perceived_xy, ax=None, **kwds):
    """A true trajectory (black line) and its perceived estimate (blue dots), m (paper Fig. 13)."""
    ax = get_axes(ax)
    t, p = _xy(true_xy), _xy(perceived_xy)
    ax.plot(t[:, 0], t[:, 1], "-", color="k", lw=1.5, label="demonstrated")
    ax.plot(p[:, 0], p[:, 1], ".", color="tab:blue", ms=3, label="perceived", **kwds)
    return _workspace_axes(ax)


def plot_som_labels(prototypes, training_xy, ax=None, **kwds):
    """SOM label positions (red circles) over training positions (black crosses), m (Fig. 14)."""
    ax = get_axes(ax)
    w, x = _xy(prototypes), _xy(training_xy)
    ax.plot(x[:, 0], x[:, 1], "+", color="k", ms=3, alpha=0.4, label="training positions")
    ax.plot(w[:, 0], w[:, 1], "o", mfc="none", color="tab:red", label="labels", **kwds)
    return _workspace_axes(ax, legend=False)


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


def _panels(n: int, figsize):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, n, figsize=figsize, layout="constrained", sharex=True, sharey=True)
    return fig, np.atleast_1d(axes)


def plot_forward_model(res: dict, metrics: dict, every: int = 10):
    """Fig 12: held-out end points, and every ``every`` samples along the reaches."""
    import matplotlib.pyplot as plt

    test, predicted = res["test"], res["predicted"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
    plot_positions(test.xy[:, -1], predicted[:, -1], ax=axes[0])
    axes[0].set_title(f"end points of {len(test.xy)} held-out reaches (RMSE "
                      f"{100 * metrics['rmse_endpoints_m']:.1f} cm)")
    plot_positions(test.xy[:, ::every], predicted[:, ::every], ax=axes[1], ms=4)
    axes[1].set_title(f"every {every * 10} ms along the reaches (RMSE "
                      f"{100 * metrics['rmse_m']:.1f} cm)")
    return fig


def plot_observation_models(res: dict, metrics: dict):
    """Fig 13: the demonstrated and perceived curve, one panel per noise σ."""
    fig, axes = _panels(len(res["levels"]), (14, 4.8))
    for ax, sigma in zip(axes, res["levels"]):
        plot_trajectory_pair(res["demonstrated"], res["perceived"][sigma], ax=ax)
        ax.set_title(f"σ = {sigma:g} m: RMSE "
                     f"{1000 * metrics[f'rmse_demo_m_sigma_{sigma:g}']:.1f} mm")
    return fig


def plot_symbolic_maps(res: dict, metrics: dict):
    """Fig 14: each map's labels over the training positions."""
    fig, axes = _panels(len(res["maps"]), (15, 5))
    for ax, (n_labels, som) in zip(axes, res["maps"].items()):
        plot_som_labels(som.prototypes, res["training_xy"][::5], ax=ax)
        ax.set_title(f"{n_labels} labels: quantisation error "
                     f"{100 * metrics[f'quantization_error_m_{n_labels}']:.1f} cm")
    return fig


def plot_ventral(sim: dict, readouts: dict):
    """The ventral stream: example images and energy grids; the liquid raster with the images
    shaded; the confusion matrix; the class read after the image has gone (per window)."""
    import matplotlib.pyplot as plt
    from brian2 import ms

    from analysis.plots.rasters import plot_raster

    config, data, train = sim["config"], sim["data"], sim["train"]
    fig = plt.figure(figsize=(15, 8), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1, 1.3])
    ax_img = top.subplots(1, data.n_classes + len(config.front.orientations))
    for k in range(data.n_classes):
        first = int(np.flatnonzero(train.labels == k)[0])
        ax_img[k].imshow(train.images[first], cmap="gray")
        ax_img[k].set_title(data.class_names[k], fontsize="small")
        ax_img[k].set_xticks([])
        ax_img[k].set_yticks([])
    plot_energy_grids(sim["grids"][0], config.front.orientations, axes=ax_img[data.n_classes:])
    top.suptitle("example images; Gabor energy grids of the first "
                 f"({data.class_names[sim['labels'][0]]})")
    ax_raster, ax_conf, ax_mem = bottom.subplots(1, 3, width_ratios=[2, 1, 1])
    period_ms, shown_ms = float(config.period / ms), float(config.presentation / ms)
    keep = np.asarray(sim["spike_t"] / ms) < 6 * period_ms
    plot_raster(sim["spike_i"][keep], sim["spike_t"][keep], ax=ax_raster, ms=1)
    for k in range(6):
        ax_raster.axvspan(k * period_ms, k * period_ms + shown_ms, color="tab:cyan", alpha=0.15,
                          lw=0)
    ax_raster.set_ylabel("liquid neuron")
    ax_raster.set_title("liquid raster, first 6 images (shaded: image shown)")
    accuracy = readouts["metrics"]["accuracy"]
    plot_confusion(readouts["confusion"], data.class_names, ax=ax_conf)
    ax_conf.set_title(f"held-out accuracy {100 * accuracy:.0f} % (chance "
                      f"{100 / data.n_classes:.0f} %)")
    after, chance = readouts["after"], 1.0 / data.n_classes
    centres = [0.5 * (a + b) for a, b in after]
    for name, style, label in (("liquid", "o-", "liquid"),
                               ("raw", "s--", "input spikes, same filter")):
        ax_mem.plot(centres, [after[w][name] for w in after], style, label=label)
    ax_mem.axhline(chance, color="0.6", lw=0.8, ls=":", label="chance")
    ax_mem.set_xlabel("window centre after the image's offset (ms)")
    ax_mem.set_ylabel("held-out accuracy")
    ax_mem.set_ylim(0, 1.05)
    ax_mem.legend(fontsize="small")
    ax_mem.set_title("the class after the image has gone")
    return fig
