"""Fig. 7: the spatio-temporal dynamics of an event travelling up four liquid columns.

Experiment: :mod:`analysis.experiments.columns`. Figure: each column's activity per layer over time
(layer-wise population rate, 1 ms bins), a raster of one column, and the measured onset latency per
layer against the designed 5 ms per layer. Metrics
(:func:`analysis.metrics.columns.column_metrics`): the designed and the measured layer-to-layer latency (first spikes, which adds the membrane's rise
to the synaptic delay; centre of mass), the fraction of (event, layer) pairs reached, spikes per
neuron per event, spikes outside events.
"""

from __future__ import annotations

import numpy as np
from brian2 import ms, nA

from analysis.experiments.columns import (BIN_MS, EVENTS_MS, INPUT_P, INPUT_WEIGHT_NA,
                                          LAYER_DELAY_MS, N_COLUMNS, N_LAYERS, N_SOURCES, SIZES,
                                          TRIAL_MS, WIDTH, run_columns)
from analysis.metrics.columns import column_metrics, column_responses
from analysis.plots.columns import plot_columns
from spiking_obs.substrate.liquid import ColumnConfig
from spiking_obs.runner.export import substrate_recordings
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {"n_layers": N_LAYERS, "layer_delay_ms": LAYER_DELAY_MS, "n_columns": N_COLUMNS,
         "input_rate_hz": "> 80 (event on)"}


def simulate(ctx) -> dict:
    return run_columns(SIZES.pick(ctx.quick), ctx.rng("fig07", "columns"))


def summarize(result) -> dict:
    return column_metrics(column_responses(result), result["sizes"].n_trials)


def plot(result):
    return plot_columns(result, column_responses(result))


@reproduction("fig07", "Spatio-temporal dynamics of an event through four liquid columns", order=7,
              headline=(("measured_layer_latency_ms_mean", None, "layer_delay_ms"),
                        "fraction_layers_reached"))
def run(ctx) -> Outcome:
    result = simulate(ctx)
    resp = column_responses(result)
    sub, mon = result["substrate"], result["monitor"]
    params = {"width": WIDTH, "n_sources": N_SOURCES, "events_ms": [list(e) for e in EVENTS_MS],
              "trial_ms": TRIAL_MS, "bin_ms": BIN_MS, "event_rate_hz": 100.0,
              "baseline_rate_hz": 2.0, "input_weight_nA": INPUT_WEIGHT_NA,
              "column_weight_nA": float(ColumnConfig().synapse_weight / nA), "input_p": INPUT_P,
              "column_p_connect": ColumnConfig().p_connect}
    arrays = {"activity_hz": resp["activity"], "first_spike_ms": resp["first"],
              "centre_of_mass_ms": resp["centre"],
              "spikes_per_neuron_per_event": resp["spikes_per_event"],
              "spike_i": np.asarray(mon.i[:]), "spike_t_ms": np.asarray(mon.t[:] / ms),
              "column_start": np.array([sub[f"col{c}"].start for c in range(N_COLUMNS)]),
              "time_ms": (np.arange(resp["n_bins"]) + 0.5) * BIN_MS}
    recordings = substrate_recordings(sub, mon, pathway="columns", names=list(result["spikes"]))
    return Outcome(figure=plot(result), metrics=summarize(result), paper=PAPER, params=params,
                   arrays=arrays, recordings=recordings)
