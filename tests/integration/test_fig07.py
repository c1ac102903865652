"""Fig. 7 at quick size on the numpy target: files written, the event travels up every column.

The layer-to-layer latency is measured here again, from the raw spikes of the ``.npz`` (not from
the figure's metrics), and compared with the synaptic delay the columns are built with: a layer
cannot fire before the spike of the layer below has crossed the delay, and the membrane's rise to
threshold adds a little more. Over seeds 0–4 at quick size the mean latency is 6.56–6.70 ms, the
smallest single step 6.1–6.2 ms, the steady layers (3–10) 6.3–6.5 ms.
"""

import json

import numpy as np
import pytest

from analysis.experiments import columns
from spiking_obs.runner.export import read_spikes, validate_nwb
from spiking_obs.runner.reproduce import run_reproduction


def _first_spikes(spike_i, spike_t_ms, column_start, n_trials):
    """First spike time (ms after the trial start) per (column, trial, layer) in each event window."""
    first = np.full((columns.N_COLUMNS, n_trials, columns.N_LAYERS), np.nan)
    size = columns.N_LAYERS * columns.WIDTH
    for c, (onset, dur) in enumerate(columns.EVENTS_MS):
        mine = (spike_i >= column_start[c]) & (spike_i < column_start[c] + size)
        layer = (spike_i[mine] - column_start[c]) // columns.WIDTH
        t = spike_t_ms[mine]
        for k in range(n_trials):
            t_rel = t - k * columns.TRIAL_MS
            window = (t_rel >= onset) & (t_rel < onset + dur + 20 * columns.LAYER_DELAY_MS)
            for n in range(columns.N_LAYERS):
                sel = window & (layer == n)
                if np.any(sel):
                    first[c, k, n] = t_rel[sel].min()
    return first


def test_fig07_quick_reproduction(tmp_path):
    paths = run_reproduction("fig07", tmp_path, seed=0, quick=True, target="numpy",
                             export=("nwb",))
    for key in ("png", "json", "npz", "nwb"):
        assert paths[key].exists()
    assert validate_nwb(paths["nwb"]) == []      # pynwb's validator and NWB Inspector
    assert sorted(read_spikes(paths["nwb"])) == ["col0", "col1", "col2", "col3"]
    m = json.loads(paths["json"].read_text())["metrics"]
    data = np.load(paths["npz"])
    first = _first_spikes(data["spike_i"], data["spike_t_ms"], data["column_start"],
                          m["n_trials"])
    np.testing.assert_allclose(first, data["first_spike_ms"], equal_nan=True)

    latency = np.diff(first, axis=-1)                  # (column, trial, layer step), ms
    delay = columns.LAYER_DELAY_MS
    # causality through the delay, plus at least ~1 ms of membrane rise (measured 1.1-1.2 ms)
    assert np.nanmin(latency) > delay + 0.8
    assert delay + 1.2 < np.nanmean(latency) < delay + 2.1
    steady = np.nanmean(latency[..., 2:].reshape(-1, columns.N_LAYERS - 3), axis=0)
    assert np.all((steady > delay + 1.0) & (steady < delay + 2.0))
    assert m["measured_layer_latency_ms_mean"] == pytest.approx(np.nanmean(latency))
    assert m["fraction_layers_reached"] >= 0.7
    # activity peaks later in higher layers (centre of mass of the layer response)
    centre = np.nanmean(data["centre_of_mass_ms"], axis=1)
    assert np.all(np.diff(centre, axis=-1) > 0)
