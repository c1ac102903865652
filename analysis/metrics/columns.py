"""Metrics of the liquid-column experiment (Fig 7): activity per layer, latency up the column."""

from __future__ import annotations

import numpy as np
from brian2 import ms

from analysis.experiments.columns import (BIN_MS, EVENTS_MS, LAYER_DELAY_MS, N_COLUMNS, N_LAYERS,
                                          TRIAL_MS, WIDTH)

__all__ = ["layer_activity", "column_responses", "column_metrics"]


def layer_activity(i_local, t_ms, t0_ms, n_bins) -> np.ndarray:
    """Population rate (Hz per neuron) of every layer in ``BIN_MS`` bins from ``t0_ms``."""
    layer = i_local // WIDTH
    b = np.floor((t_ms - t0_ms) / BIN_MS).astype(int)
    ok = (b >= 0) & (b < n_bins)
    act = np.zeros((N_LAYERS, n_bins))
    np.add.at(act, (layer[ok], b[ok]), 1.0)
    return act / (WIDTH * BIN_MS * 1e-3)


def column_responses(res: dict) -> dict:
    """Per column, trial and layer: the first spike and the centre of mass (ms after the trial
    start) and the spikes per neuron in each event's window; the trial-averaged activity; the
    spikes outside the windows."""
    n_trials = res["sizes"].n_trials
    n_bins = int(round(TRIAL_MS / BIN_MS))
    activity = np.zeros((N_COLUMNS, N_LAYERS, n_bins))
    first = np.full((N_COLUMNS, n_trials, N_LAYERS), np.nan)
    centre = np.full((N_COLUMNS, n_trials, N_LAYERS), np.nan)
    spikes_per_event = np.zeros((N_COLUMNS, n_trials, N_LAYERS))
    false_spikes = 0
    for c, (onset, dur) in enumerate(EVENTS_MS):
        i, t = res["spikes"][f"col{c}"]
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
    return {"activity": activity, "first": first, "centre": centre,
            "spikes_per_event": spikes_per_event, "false_spikes": false_spikes, "n_bins": n_bins}


def column_metrics(resp: dict, n_trials: int) -> dict:
    """The designed and measured layer-to-layer latency (first spikes; centre of mass), the
    fraction of (event, layer) pairs reached, spikes per neuron per event, false activity."""
    first, spikes_per_event = resp["first"], resp["spikes_per_event"]
    lat_first = np.diff(first, axis=-1)           # (column, trial, layer step)
    lat_centre = np.diff(resp["centre"], axis=-1)
    per_layer = np.nanmean(lat_first.reshape(-1, N_LAYERS - 1), axis=0)
    onset_latency = first[..., 0] - np.array([e[0] for e in EVENTS_MS])[:, None]
    return {
        "designed_layer_delay_ms": LAYER_DELAY_MS,
        "measured_layer_latency_ms_mean": float(np.nanmean(lat_first)),
        "measured_layer_latency_ms_sd": float(np.nanstd(lat_first)),
        "measured_layer_latency_ms_per_layer": [float(x) for x in per_layer],
        "membrane_latency_ms_mean": float(np.nanmean(lat_first) - LAYER_DELAY_MS),
        "centre_of_mass_latency_ms_mean": float(np.nanmean(lat_centre)),
        "transit_layer1_to_layer10_ms_mean": float(np.nanmean(first[..., -1] - first[..., 0])),
        "input_to_layer1_latency_ms_mean": float(np.nanmean(onset_latency)),
        "fraction_layers_reached": float(np.mean(np.isfinite(first))),
        "spikes_per_neuron_per_event_mean": float(np.mean(spikes_per_event)),
        "spikes_per_neuron_per_event_layer1": float(np.mean(spikes_per_event[..., 0])),
        "spikes_per_neuron_per_event_layer10": float(np.mean(spikes_per_event[..., -1])),
        "spikes_outside_events": resp["false_spikes"],
        "n_trials": n_trials,
    }
