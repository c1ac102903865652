"""NWB export: spikes of named groups and state-variable traces round-trip through pynwb."""

import json

import numpy as np
import pytest

pynwb = pytest.importorskip("pynwb")

from brian2 import (Hz, Network, NeuronGroup, PoissonGroup, SpikeMonitor, StateMonitor,  # noqa: E402
                    ms, mV)

from spiking_obs.runner import reproduce  # noqa: E402
from spiking_obs.errors import ConfigError  # noqa: E402
from spiking_obs.runner.export import (arm_recordings, merge_recordings, read_spikes,  # noqa: E402
                                     validate_nwb, write_nwb)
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
        assert ts.unit == "volts"  # the NWB name of the Brian2 quantity's SI unit
        np.testing.assert_array_equal(ts.data[:], np.asarray(trace.v).T)
        np.testing.assert_allclose(ts.get_timestamps()[:], np.asarray(trace.t), rtol=1e-9)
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


def _lab_recordings():
    """Two liquids' spikes with their units metadata, trials, blocks, rewards and an arm."""
    t = np.linspace(0.0, 0.2, 21)
    states = np.column_stack([np.sin(t), np.cos(t), np.cos(t), -np.sin(t)])
    hand = np.column_stack([np.cos(t), 1.0 + np.sin(t)])
    spikes = {"liq": ([0, 1, 1, 3], [0.010, 0.020, 0.050, 0.060], 4),
              "col": ([0, 0], [0.030, 0.090], 2)}
    units = {"liq": {"pathway": "reward", "positions": np.arange(12.0).reshape(4, 3),
                     "excitatory": [True, True, True, False]}}
    intervals = {"trials": {"start_time": [0.0, 0.1], "stop_time": [0.1, 0.2], "rewarded": [1, 0]},
                 "blocks": {"start_time": [0.0, 0.05], "stop_time": [0.05, 0.1], "block": [0, 1]},
                 "rewards": {"start_time": [0.04], "stop_time": [0.05], "reward": [1.0]}}
    return merge_recordings({"spikes": spikes, "units": units, "intervals": intervals},
                            arm_recordings(t, states, hand))


def test_a_lab_file_has_units_columns_intervals_and_the_arm_and_is_valid(tmp_path):
    record = {"id": "figX", "title": "t", "provenance": {"started_at": "2026-01-02T03:04:05+00:00"}}
    path = write_nwb(tmp_path / "lab.nwb", _lab_recordings(), record=record)
    assert validate_nwb(path) == []
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        nwb = io.read()
        assert nwb.session_start_time.isoformat() == "2026-01-02T03:04:05+00:00"
        units = nwb.units.to_dataframe()
        liq = units[units.group == "liq"]
        assert list(liq.pathway) == ["reward"] * 4 and list(liq.excitatory) == [1, 1, 1, 0]
        assert np.asarray(liq.position.iloc[3]).tolist() == [9.0, 10.0, 11.0]
        assert np.isnan(np.asarray(units[units.group == "col"].position.iloc[0])).all()
        assert list(nwb.trials.to_dataframe().rewarded) == [1, 0]
        assert list(nwb.intervals["blocks"].to_dataframe().block) == [0, 1]
        assert nwb.intervals["rewards"].to_dataframe().reward.tolist() == [1.0]
        position = nwb.processing["behavior"]["Position"]
        assert position["hand"].unit == "meters" and position["hand"].data.shape == (21, 2)
        assert position["arm_joint_angles"].unit == "radians"
        assert nwb.acquisition["arm_joint_speeds"].data.shape == (21, 2)


def test_intervals_recorded_out_of_time_order_are_written_in_order_and_keep_their_index(tmp_path):
    """Two networks of one run (or a restored one) record trials whose times go back: the file
    holds them in ascending start time, valid, with the index each had in the record."""
    trials = {"start_time": [1.0, 2.0, 0.5, 1.5], "stop_time": [2.0, 3.0, 1.5, 2.5],
              "total_reward": [1.0, 0.0, 2.0, 3.0]}
    path = write_nwb(tmp_path / "two.nwb", {"intervals": {"trials": trials, "rewards": trials}},
                     record={"id": "figX"})
    assert validate_nwb(path) == []
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        table = io.read().trials.to_dataframe()
        assert table.start_time.tolist() == [0.5, 1.0, 1.5, 2.0]
        assert table.recorded_index.tolist() == [2, 0, 3, 1]
        assert table.total_reward.tolist() == [2.0, 1.0, 3.0, 0.0]


def test_to_neo_gives_spike_trains_for_elephant(tmp_path):
    neo = pytest.importorskip("neo")
    elephant = pytest.importorskip("elephant")
    from spiking_obs.runner.export import to_neo

    recordings = _lab_recordings()
    path = write_nwb(tmp_path / "lab.nwb", recordings)
    for trains in (to_neo(path), to_neo(recordings)):
        assert len(trains) == 6 and all(isinstance(s, neo.SpikeTrain) for s in trains)
        by_name = {s.name: s for s in trains}
        np.testing.assert_allclose(by_name["liq[1]"].magnitude, [0.020, 0.050])
        assert by_name["liq[2]"].size == 0 and by_name["col[0]"].annotations["group"] == "col"
        isi = elephant.statistics.isi(by_name["liq[1]"])
        assert float(isi.rescale("s").magnitude[0]) == pytest.approx(0.03)
