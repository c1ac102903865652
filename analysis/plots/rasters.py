"""Seeing spiking activity: rasters, population rates, liquid states and block-averaged readouts.

Every function takes arrays or a Brian2 monitor, ``ax=None`` (a new figure when omitted),
``time_unit`` (``ms`` by default, named in the axis label) and ``**kwds`` passed to the underlying
matplotlib call, and returns the Axes — the brian2tools ``plot_raster`` convention. Nothing here
builds or runs a network.

Examples
--------
>>> import numpy as np
>>> from brian2 import ms
>>> ax = plot_raster([0, 1, 1], [5, 7, 20] * ms)
>>> ax.get_xlabel(), len(ax.lines[0].get_xdata())
('Time (ms)', 3)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from brian2 import Hz, Quantity, ms, second
from matplotlib.cbook import normalize_kwargs
from matplotlib.lines import Line2D

from spiking_obs.config import check_int, check_quantity
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.readouts import SAMPLES_PER_BLOCK, block_average

from analysis.plots.common import get_axes, merged, time_label, to_unit

__all__ = ["population_rate", "plot_raster", "plot_rates", "plot_states", "plot_block_outputs",
           "liquid_index_range", "plot_liquid_raster", "shade_windows"]


def _is_spike_monitor(obj) -> bool:
    return all(hasattr(obj, a) for a in ("i", "t", "source")) and not hasattr(obj, "rate")


def _is_rate_monitor(obj) -> bool:
    return hasattr(obj, "rate") and hasattr(obj, "t") and hasattr(obj, "smooth_rate")


def _spikes(spike_indices, spike_times, owner: str):
    """(indices, times) from a SpikeMonitor in ``spike_indices`` or from two arrays."""
    if _is_spike_monitor(spike_indices):
        if spike_times is not None:
            raise ConfigError(f"{owner}: give a SpikeMonitor or (spike_indices, spike_times), "
                              "not both")
        return np.asarray(spike_indices.i[:]), spike_indices.t[:]
    if spike_times is None:
        raise ConfigError(f"{owner}: spike_times is missing (or pass a SpikeMonitor)")
    idx = np.atleast_1d(np.asarray(spike_indices))
    if idx.ndim != 1 or len(idx) != len(np.atleast_1d(np.asarray(spike_times))):
        raise ConfigError(f"{owner}: expected one index per spike time, got {idx.shape} indices "
                          f"for {np.shape(spike_times)} times")
    return idx, spike_times


def _line_kwds(defaults: dict, kwds: dict) -> dict:
    # normalise aliases first so a caller's ``ms=3`` replaces our ``markersize``
    return merged(normalize_kwargs(defaults, Line2D), normalize_kwargs(kwds, Line2D))


def plot_raster(spike_indices, spike_times=None, ax=None, time_unit=ms, **kwds):
    """Raster plot: one dot per spike, time on x, neuron index on y.

    Parameters
    ----------
    spike_indices : array_like of int, or brian2.SpikeMonitor
        Neuron index of each spike, or a monitor (then ``spike_times`` is omitted).
    spike_times : Quantity (time), optional
        Time of each spike.
    ax : matplotlib Axes, optional
    time_unit : brian2 Unit, optional
        Unit of the x axis, ``ms`` by default.
    **kwds
        Passed to ``ax.plot`` (default: black dots, size 2, no line).

    Returns
    -------
    matplotlib Axes
    """
    idx, times = _spikes(spike_indices, spike_times, "plot_raster")
    t = to_unit(times, time_unit, "plot_raster.spike_times")
    ax = get_axes(ax)
    ax.plot(t, idx, **_line_kwds(dict(linestyle="none", marker=".", markersize=2, color="k"),
                                 kwds))
    ax.set_xlabel(time_label(time_unit))
    ax.set_ylabel("Neuron index")
    return ax


def population_rate(spike_times, n_neurons: int, t_stop, bin_width=10 * ms, t_start=0 * ms,
                    smooth_width=None) -> tuple[Quantity, Quantity]:
    """Mean firing rate per neuron in consecutive time bins, optionally Gaussian-smoothed.

    Parameters
    ----------
    spike_times : Quantity (time), shape (n_spikes,)
        Spike times of the population.
    n_neurons : int
        Population size (silent neurons included).
    t_stop, t_start : Quantity (time)
        Window; bins are ``[t_start + k*bin_width, t_start + (k+1)*bin_width)``, whole bins
        only (a trailing partial bin is dropped).
    bin_width : Quantity (time), optional
        10 ms by default.
    smooth_width : Quantity (time), optional
        Standard deviation of a Gaussian kernel (truncated at 3 s.d., normalised on the window so
        the edges are not biased low). None: no smoothing.

    Returns
    -------
    centres : Quantity (time), shape (n_bins,)
    rate : Quantity (Hz), shape (n_bins,)
    """
    owner = "population_rate"
    n_neurons = check_int(owner, "n_neurons", n_neurons)
    width = float(check_quantity(owner, "bin_width", bin_width, second, positive=True) / second)
    t0 = float(check_quantity(owner, "t_start", t_start, second) / second)
    t1 = float(check_quantity(owner, "t_stop", t_stop, second) / second)
    if t1 <= t0:
        raise ConfigError(f"{owner}.t_stop: must be > t_start={t_start!r}, got {t_stop!r}")
    t = to_unit(spike_times, second, f"{owner}.spike_times")
    # whole bins only (a trailing partial bin is dropped, as in block_average)
    n_bins = int(np.floor((t1 - t0) / width + 1e-9))
    if n_bins < 1:
        raise ConfigError(f"{owner}.bin_width: {bin_width!r} is longer than the window "
                          f"[{t_start!r}, {t_stop!r})")
    edges = t0 + width * np.arange(n_bins + 1)
    counts, _ = np.histogram(t, bins=edges)
    rate = counts / (n_neurons * width)
    if smooth_width is not None:
        sd = float(check_quantity(owner, "smooth_width", smooth_width, second, positive=True)
                   / second) / width
        half = max(int(np.ceil(3 * sd)), 1)
        kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sd) ** 2)
        norm = np.convolve(np.ones(n_bins), kernel, mode="same")
        rate = np.convolve(rate, kernel, mode="same") / norm
    return (edges[:-1] + width / 2) * second, rate * Hz


def plot_rates(spike_times, n_neurons: int | None = None, t_stop=None, ax=None, time_unit=ms,
               bin_width=10 * ms, t_start=0 * ms, smooth_width=None, **kwds):
    """Population firing rate over time (Hz per neuron).

    Parameters
    ----------
    spike_times : Quantity (time), or brian2.SpikeMonitor / PopulationRateMonitor
        Spike times of the population, or a monitor: a ``SpikeMonitor`` supplies the times,
        ``n_neurons`` (its source size) and ``t_stop`` (its clock); a ``PopulationRateMonitor``
        is plotted directly (smoothed with a Gaussian window if ``smooth_width`` is given).
    n_neurons : int, optional
        Population size; required with arrays.
    t_stop : Quantity (time), optional
        End of the window; required with arrays.
    ax, time_unit
        As in :func:`plot_raster`.
    bin_width, t_start, smooth_width
        See :func:`population_rate`.
    **kwds
        Passed to ``ax.plot``.

    Returns
    -------
    matplotlib Axes
    """
    ax = get_axes(ax)
    if _is_rate_monitor(spike_times):
        mon = spike_times
        rate = (mon.smooth_rate(window="gaussian", width=smooth_width) if smooth_width is not None
                else mon.rate[:])
        t = to_unit(mon.t[:], time_unit, "plot_rates.t")
        r = np.asarray(rate / Hz)
    else:
        if _is_spike_monitor(spike_times):
            mon = spike_times
            times = mon.t[:]
            n_neurons = len(mon.source) if n_neurons is None else n_neurons
            t_stop = Quantity(mon.clock.t) if t_stop is None else t_stop
        else:
            times = spike_times
            if n_neurons is None or t_stop is None:
                raise ConfigError("plot_rates: n_neurons and t_stop are required with an array "
                                  "of spike times")
        centres, rate = population_rate(times, n_neurons, t_stop, bin_width=bin_width,
                                        t_start=t_start, smooth_width=smooth_width)
        t = to_unit(centres, time_unit, "plot_rates.t")
        r = np.asarray(rate / Hz)
    ax.plot(t, r, **_line_kwds(dict(color="k"), kwds))
    ax.set_xlabel(time_label(time_unit))
    ax.set_ylabel("Rate (Hz)")
    return ax


def plot_states(sample_times, states=None, ax=None, time_unit=ms, variable: str = "trace",
                colorbar: bool = False, **kwds):
    """Heat map of liquid states: time on x, neuron on y, state value as colour.

    Parameters
    ----------
    sample_times : Quantity (time), shape (n_samples,), or brian2.StateMonitor
        Regularly spaced sample times (e.g. from :func:`spiking_obs.substrate.readouts.liquid_states`), or a
        monitor recording ``variable`` (then ``states`` is omitted).
    states : array_like, shape (n_samples, n_neurons)
        One row per sample time.
    ax, time_unit
        As in :func:`plot_raster`.
    variable : str, optional
        Recorded variable when a StateMonitor is given, ``"trace"`` by default.
    colorbar : bool, optional
        Add a colour bar labelled "Liquid state".
    **kwds
        Passed to ``ax.imshow`` (default: ``aspect="auto"``, ``origin="lower"``, nearest
        interpolation, "viridis").

    Returns
    -------
    matplotlib Axes
    """
    if states is None:
        mon = sample_times
        if not hasattr(mon, "record_variables"):
            raise ConfigError("plot_states: states are missing (or pass a StateMonitor)")
        times, values = mon.t[:], np.asarray(getattr(mon, variable)).T
    else:
        times, values = sample_times, np.asarray(states, dtype=float)
    t = to_unit(times, time_unit, "plot_states.sample_times")
    if values.ndim != 2 or values.shape[0] != len(t):
        raise ConfigError(f"plot_states: states must have shape (n_samples={len(t)}, n_neurons), "
                          f"got {values.shape}")
    step = t[1] - t[0] if len(t) > 1 else 1.0
    n = values.shape[1]
    ax = get_axes(ax)
    image = ax.imshow(values.T, **merged(dict(aspect="auto", origin="lower",
                                              interpolation="nearest", cmap="viridis",
                                              extent=(t[0] - step / 2, t[-1] + step / 2,
                                                      -0.5, n - 0.5)), kwds))
    if colorbar:
        ax.figure.colorbar(image, ax=ax, label="Liquid state")
    ax.set_xlabel(time_label(time_unit))
    ax.set_ylabel("Neuron index")
    return ax


def plot_block_outputs(sample_times, outputs, target=None, ax=None, time_unit=ms,
                       samples_per_block: int = SAMPLES_PER_BLOCK, ylabel: str = "Readout output",
                       label: str = "readout", **kwds):
    """A readout at its 10 ms resolution, its 100 ms block average and the target (Fig 15 style).

    Parameters
    ----------
    sample_times : Quantity (time), shape (n_samples,)
    outputs : array_like, shape (n_samples,)
        Readout output at each sample time.
    target : array_like, optional
        The desired output, at sample resolution (n_samples,) or one value per block (n_blocks,).
    ax, time_unit
        As in :func:`plot_raster`.
    samples_per_block : int, optional
        10 by default (10 ms samples → 100 ms blocks); an incomplete last block is dropped.
    ylabel, label : str
        Y-axis label and legend label of the readout.
    **kwds
        Passed to ``ax.plot`` of the block average.

    Returns
    -------
    matplotlib Axes
        Lines, in order: the sampled readout (thin, grey), its block average, then the target.
    """
    t = to_unit(sample_times, time_unit, "plot_block_outputs.sample_times")
    y = np.asarray(outputs, dtype=float)
    if y.shape != t.shape:
        raise ConfigError(f"plot_block_outputs: outputs must have shape {t.shape}, got {y.shape}")
    t_blocks = block_average(t, samples_per_block, drop_partial=True)
    y_blocks = block_average(y, samples_per_block, drop_partial=True)
    ax = get_axes(ax)
    ax.plot(t, y, color="0.6", linewidth=0.8, label=f"{label} (sample)")
    ax.plot(t_blocks, y_blocks, **_line_kwds(dict(color="C0", marker="o", markersize=4,
                                                  linewidth=1.5,
                                                  label=f"{label} (block average)"), kwds))
    if target is not None:
        z = np.asarray(target, dtype=float)
        if z.shape == t.shape:
            ax.plot(t, z, color="k", linestyle="--", linewidth=1.2, label="target")
        elif z.shape == t_blocks.shape:
            ax.plot(t_blocks, z, color="k", linestyle="--", marker="s", markersize=3,
                    label="target")
        else:
            raise ConfigError(f"plot_block_outputs: target must have shape {t.shape} (samples) "
                              f"or {t_blocks.shape} (blocks), got {z.shape}")
    ax.set_xlabel(time_label(time_unit))
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize="small")
    return ax


def _split_layer(name: str) -> tuple[str, int | None]:
    """``"col[3]"`` → ``("col", 3)``; any other name → ``(name, None)``."""
    if name.endswith("]") and "[" in name:
        base, _, k = name[:-1].rpartition("[")
        if k.isdigit():
            return base, int(k)
    return name, None


def _handle(substrate, name: str):
    """The :class:`spiking_obs.substrate.liquid.LiquidHandle` of ``name`` (``"col[k]"``: layer k of a
    column), or None when ``substrate`` has no ``liquid(name)`` method."""
    if not callable(getattr(substrate, "liquid", None)):
        return None
    base, layer = _split_layer(name)
    handle = substrate.liquid(base)
    return handle if layer is None else handle.layer(layer)


def _as_range(value, name: str) -> tuple[int, int]:
    if isinstance(value, slice):
        return int(value.start or 0), int(value.stop)
    if hasattr(value, "start") and hasattr(value, "stop"):
        return int(value.start), int(value.stop)
    if isinstance(value, Sequence) and len(value) == 2:
        return int(value[0]), int(value[1])
    raise ConfigError(f"plot_liquid_raster: the range of liquid {name!r} is {value!r}, expected "
                      "a range, a slice or (start, stop)")


def liquid_index_range(substrate, name: str) -> tuple[int, int]:
    """``(start, stop)`` of the liquid ``name`` inside its merged NeuronGroup.

    ``substrate`` is a :class:`spiking_obs.substrate.liquid.Substrate` (``name`` a liquid or column, or
    ``"column[k]"`` for layer k of a column), or a mapping ``name → range/slice/(start, stop)``.

    Raises
    ------
    ConfigError
        Unknown name, or no index ranges in ``substrate``.
    """
    handle = _handle(substrate, name)
    if handle is not None:
        return int(handle.start), int(handle.stop)
    if not isinstance(substrate, Mapping):
        raise ConfigError(f"plot_liquid_raster.substrate: expected a Substrate or a mapping of "
                          f"index ranges, got {type(substrate).__name__}")
    if name not in substrate:
        raise ConfigError(f"plot_liquid_raster.name: no liquid {name!r}; known: "
                          f"{sorted(substrate)}")
    return _as_range(substrate[name], name)


def plot_liquid_raster(monitor, substrate, name: str, ax=None, time_unit=ms, **kwds):
    """Raster of one liquid (or column layer) of a merged NeuronGroup, neurons numbered from 0.

    Parameters
    ----------
    monitor : brian2.SpikeMonitor
        Records the merged group (``substrate.spike_monitor()``), or — with a Substrate — the
        liquid's own subgroup.
    substrate : spiking_obs.substrate.liquid.Substrate or mapping
        Gives the liquid's index range, see :func:`liquid_index_range`.
    name : str
        The liquid's name (``"column[k]"`` for a layer); it becomes the title.
    ax, time_unit, **kwds
        As in :func:`plot_raster`.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    ::

        sub = builder.build()
        spikes = sub.spike_monitor()
        Network(sub.objects, spikes).run(500 * ms)
        plot_liquid_raster(spikes, sub, "attractor")
    """
    if not _is_spike_monitor(monitor):
        raise ConfigError(f"plot_liquid_raster.monitor: expected a SpikeMonitor, got {monitor!r}")
    handle = _handle(substrate, name)
    if handle is not None:
        idx, times = handle.spikes(monitor)
        size = int(handle.size)
    else:
        start, stop = liquid_index_range(substrate, name)
        all_idx = np.asarray(monitor.i[:])
        sel = (all_idx >= start) & (all_idx < stop)
        idx, times, size = all_idx[sel] - start, monitor.t[:][sel], stop - start
    ax = plot_raster(idx, times, ax=ax, time_unit=time_unit, **kwds)
    ax.set_ylim(-0.5, size - 0.5)
    ax.set_ylabel(f"Neuron index in {name}")
    ax.set_title(name)
    return ax


def shade_windows(windows, axes=None, time_unit=ms, labels=None, **kwds):
    """Shade time windows (stimulus on, reward block, presentation) on one or several Axes.

    Parameters
    ----------
    windows : Quantity (time), shape (n_windows, 2)
        ``(start, stop)`` of each window.
    axes : matplotlib Axes or sequence of Axes, optional
        Every panel sharing the time axis (a raster and its traces); a new figure when omitted.
    time_unit : brian2 Unit, optional
        Unit of the x axis, ``ms`` by default (as the panels were drawn).
    labels : sequence of str, optional
        One text per window, written at the top of the first Axes.
    **kwds
        Passed to ``ax.axvspan`` (default: light blue, alpha 0.25, behind the data).

    Returns
    -------
    list of matplotlib Axes
    """
    t = to_unit(windows, time_unit, "shade_windows.windows").reshape(-1, 2)
    if labels is not None and len(labels) != len(t):
        raise ConfigError(f"shade_windows.labels: expected {len(t)} labels (one per window), "
                          f"got {len(labels)}")
    axes = [get_axes(axes)] if axes is None or not isinstance(axes, Sequence | np.ndarray) \
        else list(np.ravel(axes))
    style = merged(dict(color="tab:blue", alpha=0.25, linewidth=0, zorder=0), kwds)
    for ax in axes:
        for start, stop in t:
            ax.axvspan(start, stop, **style)
    for (start, stop), text in zip(t, labels or ()):
        axes[0].text((start + stop) / 2, 1.0, text, transform=axes[0].get_xaxis_transform(),
                     ha="center", va="bottom", fontsize="small")
    return axes
