"""Fig. 7 at quick size on the numpy target: files written, the event travels up every column."""

import json

import numpy as np

from spiking_obs.reproduce import run_reproduction


def test_fig07_quick_reproduction(tmp_path):
    paths = run_reproduction("fig07", tmp_path, seed=0, quick=True, target="numpy")
    for key in ("png", "json", "npz"):
        assert paths[key].exists()
    record = json.loads(paths["json"].read_text())
    m = record["metrics"]
    assert m["designed_layer_delay_ms"] == 5.0
    # measured latency = 5 ms synaptic delay + the membrane's rise to threshold
    assert 5.0 < m["measured_layer_latency_ms_mean"] < 8.5
    assert all(5.0 < x < 9.0 for x in m["measured_layer_latency_ms_per_layer"])
    assert m["fraction_layers_reached"] >= 0.7
    data = np.load(paths["npz"])
    first = data["first_spike_ms"]                    # (column, trial, layer)
    assert first.shape[0] == 4 and first.shape[2] == 10
    # activity peaks later in higher layers (centre of mass of the layer response)
    centre = np.nanmean(data["centre_of_mass_ms"], axis=1)
    assert np.all(np.diff(centre, axis=-1) > 0)
