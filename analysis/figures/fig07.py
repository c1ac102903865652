"""Fig. 7: the spatio-temporal dynamics of an event travelling up four liquid columns.

Four liquid columns (ten layers of ten LIF neurons, static synapses with 5 ms of delay per layer,
docs/model.md §3) are built in one merged substrate. Each column has its own Poisson event source (five
neurons, 100 Hz while the event is on, 2 Hz otherwise); the four "stereotypical" events differ in
onset and duration. The figure shows each column's activity per layer over time (layer-wise
population rate, 1 ms bins), a raster of one column, and the measured onset latency per layer
against the designed 5 ms per layer.

Metrics: the designed delay per layer (5 ms) and the measured layer-to-layer latency — the
difference of the first spike times of successive layers, which adds the time the membrane takes
to reach threshold to the synaptic delay — as mean, s.d. and per layer; the same from the centre of
mass of each layer's response; the fraction of (event, layer) pairs reached; spikes per neuron per
event; spikes outside events (false activity).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from brian2 import Hz, Network, ms, nA

from analysis.plots.rasters import plot_raster
from spiking_obs.substrate.encoders import PoissonEventConfig
from spiking_obs.substrate.liquid import ColumnConfig, SubstrateBuilder
from spiking_obs.runner.progress import progress
from spiking_obs.runner.export import substrate_recordings
from spiking_obs.runner.reproduce import Outcome, reproduction

N_COLUMNS = 4
N_LAYERS = 10
WIDTH = 10
N_SOURCES = 5
LAYER_DELAY_MS = 5.0
# (onset after the trial start, duration) of the four stereotypical events, ms
EVENTS_MS = ((20.0, 10.0), (40.0, 20.0), (60.0, 5.0), (80.0, 40.0))
TRIAL_MS = 220.0
BIN_MS = 1.0
# below the 18 nA of Maass's inputs: one baseline spike (0.9 mV) cannot fire a column neuron
# (1.5-2 mV below threshold), two or three coincident event spikes do
INPUT_WEIGHT_NA = 12.0
# each layer-1 neuron hears three of the five sources, so baseline coincidences stay private
INPUT_P = 0.6


def build_columns(rng):
    """Four 10-layer columns and one event source per column, in one substrate."""
    b = SubstrateBuilder("fig07", rng=rng)
    cfg = ColumnConfig(n_layers=N_LAYERS, width=WIDTH, layer_delay=LAYER_DELAY_MS * ms)
    ev = PoissonEventConfig(rate_on=100 * Hz, rate_off=2 * Hz)
    for c in range(N_COLUMNS):
        b.add_column(f"col{c}", cfg)
        b.add_poisson_events(f"event{c}", N_SOURCES, ev)
        b.connect(f"event{c}", f"col{c}", layer=0, p=INPUT_P, weight=INPUT_WEIGHT_NA * nA)
    return b.build()


def layer_activity(i_local, t_ms, t0_ms, n_bins) -> np.ndarray:
    """Population rate (Hz per neuron) of every layer in ``BIN_MS`` bins from ``t0_ms``."""
    layer = i_local // WIDTH
    b = np.floor((t_ms - t0_ms) / BIN_MS).astype(int)
    ok = (b >= 0) & (b < n_bins)
    act = np.zeros((N_LAYERS, n_bins))
    np.add.at(act, (layer[ok], b[ok]), 1.0)
    return act / (WIDTH * BIN_MS * 1e-3)


@reproduction("fig07", "Spatio-temporal dynamics of an event through four liquid columns", order=7,
              headline=(("measured_layer_latency_ms_mean", None, "layer_delay_ms"),
                        "fraction_layers_reached"))
def run(ctx) -> Outcome:
    n_trials = 2 if ctx.quick else 20
    sub = build_columns(ctx.rng("fig07", "columns"))
    mon = sub.spike_monitor()
    net = Network(sub.objects, mon, name="fig07_net")
    trial = TRIAL_MS * ms
    with progress(total=n_trials, desc="fig07 trials", unit="trial") as bar:
        for k in range(n_trials):
            t0 = k * trial
            for c, (onset, dur) in enumerate(EVENTS_MS):
                sub.input(f"event{c}").set_event(t0 + onset * ms, t0 + (onset + dur) * ms)
            net.run(trial, namespace={})
            bar.advance(simulated_s=float(trial))

    n_bins = int(round(TRIAL_MS / BIN_MS))
    activity = np.zeros((N_COLUMNS, N_LAYERS, n_bins))
    first = np.full((N_COLUMNS, n_trials, N_LAYERS), np.nan)
    centre = np.full((N_COLUMNS, n_trials, N_LAYERS), np.nan)
    spikes_per_event = np.zeros((N_COLUMNS, n_trials, N_LAYERS))
    false_spikes = 0
    for c, (onset, dur) in enumerate(EVENTS_MS):
        i, t = sub[f"col{c}"].spikes(mon)
        t = np.asarray(t / ms)
        for k in range(n_trials):
            t0 = k * TRIAL_MS
            in_trial = (t >= t0) & (t < t0 + TRIAL_MS)
            activity[c] += layer_activity(i[in_trial], t[in_trial], t0, n_bins) / n_trials
            # the event's response: from its onset to its end plus the transit up the column
            win = in_trial & (t >= t0 + onset) & (t < t0 + onset + dur + 20 * LAYER_DELAY_MS)
            false_spikes += int(np.sum(in_trial & ~win))
            for layer in range(N_LAYERS):
                sel = win & (i // WIDTH == layer)
                spikes_per_event[c, k, layer] = np.sum(sel) / WIDTH
                if np.any(sel):
                    first[c, k, layer] = t[sel].min() - t0
                    centre[c, k, layer] = t[sel].mean() - t0

    lat_first = np.diff(first, axis=-1)           # (column, trial, layer step)
    lat_centre = np.diff(centre, axis=-1)
    reached = np.isfinite(first)
    per_layer = np.nanmean(lat_first.reshape(-1, N_LAYERS - 1), axis=0)
    onset_latency = first[..., 0] - np.array([e[0] for e in EVENTS_MS])[:, None]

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
    i, t = sub["col3"].spikes(mon)
    keep = t < trial
    plot_raster(i[keep], t[keep], ax=ax, markersize=2)
    for layer in range(1, N_LAYERS):
        ax.axhline(layer * WIDTH - 0.5, color="0.85", lw=0.5)
    ax.set_ylabel("neuron (layer × 10 + index)")
    ax.set_title("column 4, first trial")
    ax = fig.add_subplot(grid[1, 2:])
    mean_first = np.nanmean(first.reshape(-1, N_LAYERS), axis=0)
    ax.plot(np.arange(1, N_LAYERS + 1), mean_first - mean_first[0], "o-",
            label=f"measured first spike (mean {np.nanmean(lat_first):.2f} ms/layer)")
    ax.plot(np.arange(1, N_LAYERS + 1), LAYER_DELAY_MS * np.arange(N_LAYERS), "k--",
            label="designed synaptic delay (5 ms/layer)")
    ax.set_xlabel("layer")
    ax.set_ylabel("onset after layer 1 (ms)")
    ax.legend(loc="upper left")
    ax.set_title("latency up the column")

    metrics = {
        "designed_layer_delay_ms": LAYER_DELAY_MS,
        "measured_layer_latency_ms_mean": float(np.nanmean(lat_first)),
        "measured_layer_latency_ms_sd": float(np.nanstd(lat_first)),
        "measured_layer_latency_ms_per_layer": [float(x) for x in per_layer],
        "membrane_latency_ms_mean": float(np.nanmean(lat_first) - LAYER_DELAY_MS),
        "centre_of_mass_latency_ms_mean": float(np.nanmean(lat_centre)),
        "transit_layer1_to_layer10_ms_mean": float(np.nanmean(first[..., -1] - first[..., 0])),
        "input_to_layer1_latency_ms_mean": float(np.nanmean(onset_latency)),
        "fraction_layers_reached": float(np.mean(reached)),
        "spikes_per_neuron_per_event_mean": float(np.mean(spikes_per_event)),
        "spikes_per_neuron_per_event_layer1": float(np.mean(spikes_per_event[..., 0])),
        "spikes_per_neuron_per_event_layer10": float(np.mean(spikes_per_event[..., -1])),
        "spikes_outside_events": false_spikes,
        "n_trials": n_trials,
    }
    paper = {"n_layers": N_LAYERS, "layer_delay_ms": LAYER_DELAY_MS, "n_columns": N_COLUMNS,
             "input_rate_hz": "> 80 (event on)"}
    params = {"width": WIDTH, "n_sources": N_SOURCES, "events_ms": [list(e) for e in EVENTS_MS],
              "trial_ms": TRIAL_MS, "bin_ms": BIN_MS, "event_rate_hz": 100.0,
              "baseline_rate_hz": 2.0, "input_weight_nA": INPUT_WEIGHT_NA,
              "column_weight_nA": float(ColumnConfig().synapse_weight / nA), "input_p": INPUT_P,
              "column_p_connect": ColumnConfig().p_connect}
    arrays = {"activity_hz": activity, "first_spike_ms": first, "centre_of_mass_ms": centre,
              "spikes_per_neuron_per_event": spikes_per_event,
              "spike_i": np.asarray(mon.i[:]), "spike_t_ms": np.asarray(mon.t[:] / ms),
              "column_start": np.array([sub[f"col{c}"].start for c in range(N_COLUMNS)]),
              "time_ms": (np.arange(n_bins) + 0.5) * BIN_MS}
    recordings = substrate_recordings(sub, mon, pathway="columns",
                                      names=[f"col{c}" for c in range(N_COLUMNS)])
    return Outcome(figure=fig, metrics=metrics, paper=paper, params=params, arrays=arrays,
                   recordings=recordings)
