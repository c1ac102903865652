"""NWB export: spikes of named groups and state-variable traces round-trip through pynwb."""

import json

import numpy as np
import pytest

pynwb = pytest.importorskip("pynwb")

from brian2 import (Hz, Network, NeuronGroup, PoissonGroup, SpikeMonitor, StateMonitor,  # noqa: E402
                    ms, mV)

from spiking_obs.runner import reproduce  # noqa: E402
from spiking_obs.errors import ConfigError  # noqa: E402
from spiking_obs.runner.export import read_spikes, write_nwb  # noqa: E402
from spiking_obs.runner.reproduce import Outcome, reproduction, run_reproduction  # noqa: E402


@pytest.fixture
def recorded():
    """40 ms of a Poisson group (some neurons silent) and a leaky group's voltage."""
    src = PoissonGroup(6, rates=np.array([0, 200, 400, 0, 300, 100]) * Hz, name="export_src")
    cell = NeuronGroup(3, "dv/dt = (drive - v) / (5 * ms) : volt\ndrive : volt (constant)",
                       name="export_cell", method="exact")
    cell.drive = [1, 2, 3] * mV
    spikes = SpikeMonitor(src, name="export_spikes")
    trace = StateMonitor(cell, "v", record=True, name="export_v")
    Network(src, cell, spikes, trace, name="export_net").run(40 * ms, namespace={})
    return spikes, trace


def test_spikes_and_traces_round_trip_exactly(tmp_path, recorded):
    spikes, trace = recorded
    record = {"id": "figX", "title": "a test run", "settings": {"gain": 2.0},
              "params": {"n": 6}, "provenance": {"seed": 3, "package_version": "0.1.0"}}
    path = write_nwb(tmp_path / "run.nwb", {"spikes": {"src": spikes},
                                            "traces": {"cell_v": (trace, "v")}}, record=record)
    trains = spikes.spike_trains()
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        nwb = io.read()
        units = nwb.units
        assert len(units) == 6                              # silent neurons keep their row
        assert list(units["group"][:]) == ["src"] * 6
        for row in range(6):
            k = int(units["neuron_index"][row])
            np.testing.assert_array_equal(units["spike_times"][row], np.asarray(trains[k]))
        ts = nwb.acquisition["cell_v"]
        assert ts.unit == "V"  # the SI unit of the Brian2 quantity
        np.testing.assert_array_equal(ts.data[:], np.asarray(trace.v).T)
        np.testing.assert_array_equal(ts.timestamps[:], np.asarray(trace.t))
        meta = json.loads(nwb.notes)
        assert meta["settings"] == {"gain": 2.0} and meta["provenance"]["seed"] == 3
        assert nwb.session_description == "a test run"
    assert sum(len(t) for t in trains.values()) > 10 and len(trains[0]) == 0


def test_read_spikes_gives_back_indices_and_times(tmp_path, recorded):
    spikes, _ = recorded
    i, t = np.asarray(spikes.i[:]), np.asarray(spikes.t[:])
    path = write_nwb(tmp_path / "r.nwb", {"spikes": {"a": (i, spikes.t[:], 6), "b": (i[:5], t[:5])}})
    back = read_spikes(path)
    order = np.lexsort((i, t))
    back_order = np.lexsort(back["a"])
    np.testing.assert_array_equal(back["a"][1][back_order], t[order])
    np.testing.assert_array_equal(back["a"][0][back_order], i[order])
    assert back["b"][1].tolist() == sorted(t[:5].tolist())


@pytest.mark.parametrize("recordings, message", [
    ({"spike": {}}, "unknown key"),
    ({"spikes": {"g": ([0, 7], [0.1, 0.2], 3)}}, r"must lie in \[0, 3\)"),
    ({"spikes": {"g": "nope"}}, "expected a SpikeMonitor"),
    ({"traces": {"x": (np.arange(3), np.zeros(4))}}, "3 times for values of shape"),
])
def test_bad_recordings_are_config_errors(tmp_path, recordings, message):
    with pytest.raises(ConfigError, match=message):
        write_nwb(tmp_path / "bad.nwb", recordings)
    assert list(tmp_path.iterdir()) == []


def test_reproduce_export_writes_nwb_only_with_recordings(tmp_path):
    import matplotlib.pyplot as plt

    def with_rec(ctx):
        return Outcome(figure=plt.figure(), metrics={},
                       recordings={"spikes": {"g": ([0, 1, 0], [0.001, 0.002, 0.003], 2)}})

    def without(ctx):
        return Outcome(figure=plt.figure(), metrics={})

    try:
        reproduction("t_rec", "with")(with_rec)
        reproduction("t_norec", "without")(without)
        paths = run_reproduction("t_rec", tmp_path, target="numpy", export=("nwb",))
        assert paths["nwb"].name == "t_rec.nwb"
        assert read_spikes(paths["nwb"])["g"][1].tolist() == [0.001, 0.002, 0.003]
        assert json.loads(paths["json"].read_text())["export"] == {"nwb": "written"}
        paths = run_reproduction("t_norec", tmp_path, target="numpy", export=("nwb",))
        assert "nwb" not in paths
        assert json.loads(paths["json"].read_text())["export"] == {"nwb": "no recordings"}
    finally:
        reproduce._REGISTRY.pop("t_rec", None)
        reproduce._REGISTRY.pop("t_norec", None)
