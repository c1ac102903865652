"""Raster, rate, state and block-output plots (analysis.plots.rasters)."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from brian2 import (Hz, NeuronGroup, nA, Network, PoissonGroup, PopulationRateMonitor, SpikeMonitor,
                    StateMonitor, ms, second)

from analysis.plots.rasters import (liquid_index_range, plot_block_outputs, plot_liquid_raster,
                              plot_raster, plot_rates, plot_states, population_rate,
                              shade_windows)
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.readouts import liquid_states


@pytest.fixture
def recorded():
    """A small Poisson population run for 200 ms, with spike, rate and trace monitors."""
    group = PoissonGroup(20, rates=np.linspace(10, 200, 20) * Hz, name="raster_poisson")
    probe = NeuronGroup(20, "dtr/dt = -tr / (30*ms) : 1", method="exact", name="raster_probe")
    spikes = SpikeMonitor(group, name="raster_spikes")
    rate = PopulationRateMonitor(group, name="raster_rate")
    state = StateMonitor(probe, "tr", record=True, dt=10 * ms, name="raster_state")
    Network(group, probe, spikes, rate, state).run(200 * ms, namespace={})
    return spikes, rate, state


def test_raster_from_arrays_and_monitor(recorded):
    spikes, _, _ = recorded
    ax = plot_raster(spikes.i[:], spikes.t[:], color="r")
    line = ax.lines[0]
    assert len(line.get_xdata()) == spikes.num_spikes > 0
    np.testing.assert_allclose(line.get_xdata(), spikes.t / ms)
    np.testing.assert_array_equal(line.get_ydata(), spikes.i[:])
    assert line.get_color() == "r"
    assert ax.get_xlabel() == "Time (ms)" and ax.get_ylabel() == "Neuron index"
    # a monitor, another time unit, an existing Axes and an alias kwd that overrides our default
    _, ax2 = plt.subplots()
    out = plot_raster(spikes, ax=ax2, time_unit=second, ms=5)
    assert out is ax2 and ax2.get_xlabel() == "Time (s)"
    np.testing.assert_allclose(ax2.lines[0].get_xdata(), spikes.t / second)
    assert ax2.lines[0].get_markersize() == 5


def test_raster_bad_input():
    with pytest.raises(ConfigError, match="spike_times"):
        plot_raster([0, 1], [1.0, 2.0])  # unitless times
    with pytest.raises(ConfigError, match="one index per spike"):
        plot_raster([0, 1, 2], [1, 2] * ms)
    with pytest.raises(ConfigError, match="missing"):
        plot_raster([0, 1])


def test_population_rate_counts_spikes():
    # 4 neurons; 8 spikes in [0, 10) ms and 2 in [10, 20) ms
    times = np.r_[np.linspace(0.5, 9.5, 8), [12, 15]] * ms
    centres, rate = population_rate(times, 4, 20 * ms, bin_width=10 * ms)
    np.testing.assert_allclose(centres / ms, [5, 15])
    np.testing.assert_allclose(rate / Hz, [8 / (4 * 0.01), 2 / (4 * 0.01)])
    # smoothing keeps a constant rate constant (edge-normalised) and conserves its level
    flat = np.arange(0.5, 100, 1.0) * ms
    _, smooth = population_rate(flat, 1, 100 * ms, bin_width=5 * ms, smooth_width=10 * ms)
    np.testing.assert_allclose(smooth / Hz, 1000.0)
    with pytest.raises(ConfigError, match="bin_width"):
        population_rate(times, 4, 20 * ms, bin_width=0 * ms)
    with pytest.raises(ConfigError, match="longer than the window"):
        population_rate(times, 4, 20 * ms, bin_width=30 * ms)
    centres, _ = population_rate(times, 4, 25 * ms, bin_width=10 * ms)  # partial bin dropped
    np.testing.assert_allclose(centres / ms, [5, 15])


def test_plot_rates_from_arrays_and_monitors(recorded):
    spikes, rate_mon, _ = recorded
    ax = plot_rates(spikes.t[:], n_neurons=20, t_stop=200 * ms, bin_width=20 * ms)
    assert len(ax.lines[0].get_xdata()) == 10
    assert ax.get_ylabel() == "Rate (Hz)" and ax.get_xlabel() == "Time (ms)"
    # the mean over bins equals the mean rate of the population
    mean_rate = spikes.num_spikes / (20 * 0.2)
    assert np.mean(ax.lines[0].get_ydata()) == pytest.approx(mean_rate)
    ax2 = plot_rates(spikes, bin_width=20 * ms)
    np.testing.assert_allclose(ax2.lines[0].get_ydata(), ax.lines[0].get_ydata())
    ax3 = plot_rates(rate_mon, smooth_width=5 * ms)
    assert len(ax3.lines[0].get_xdata()) == len(rate_mon.t)
    with pytest.raises(ConfigError, match="required"):
        plot_rates(spikes.t[:])


def test_plot_states_heatmap(recorded):
    spikes, _, state = recorded
    t, states = liquid_states(spikes.i[:], spikes.t[:], 20, 200 * ms)
    ax = plot_states(t, states, colorbar=True, cmap="magma")
    image = ax.images[0]
    assert image.get_array().shape == (20, 20)  # neurons x samples
    np.testing.assert_allclose(image.get_array(), states.T)
    assert image.get_cmap().name == "magma"
    assert ax.get_xlabel() == "Time (ms)" and ax.get_ylabel() == "Neuron index"
    left, right, _, _ = image.get_extent()
    assert (left, right) == pytest.approx((-5, 195))
    ax2 = plot_states(state, variable="tr")
    assert ax2.images[0].get_array().shape == (20, len(state.t))
    with pytest.raises(ConfigError, match="shape"):
        plot_states(t, states[:-1])


def test_plot_block_outputs():
    t = np.arange(0, 550, 10) * ms  # 55 samples -> 5 blocks, last 5 samples dropped
    target = np.sin(np.asarray(t / second) * 4)
    outputs = target + 0.1 * np.cos(np.arange(55))
    ax = plot_block_outputs(t, outputs, target, color="C3")
    sampled, blocks, tgt = ax.lines
    assert len(sampled.get_xdata()) == 55 and len(blocks.get_xdata()) == 5
    np.testing.assert_allclose(blocks.get_xdata(), [45, 145, 245, 345, 445])
    np.testing.assert_allclose(blocks.get_ydata(), outputs[:50].reshape(5, 10).mean(axis=1))
    assert len(tgt.get_xdata()) == 55 and blocks.get_color() == "C3"
    assert ax.get_xlabel() == "Time (ms)" and ax.get_ylabel() == "Readout output"
    assert ax.get_legend() is not None
    ax2 = plot_block_outputs(t, outputs, target[:50].reshape(5, 10).mean(axis=1))
    assert len(ax2.lines[2].get_xdata()) == 5
    with pytest.raises(ConfigError, match="target"):
        plot_block_outputs(t, outputs, target[:7])
    with pytest.raises(ConfigError, match="outputs"):
        plot_block_outputs(t, outputs[:-1])


def test_liquid_raster_selects_one_liquid(recorded):
    spikes, _, _ = recorded
    substrate = {"first": range(0, 5), "second": (5, 12), "third": slice(12, 20)}
    ax = plot_liquid_raster(spikes, substrate, "second")
    idx = np.asarray(spikes.i[:])
    sel = (idx >= 5) & (idx < 12)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), idx[sel] - 5)
    np.testing.assert_allclose(ax.lines[0].get_xdata(), spikes.t[sel] / ms)
    assert ax.get_title() == "second" and ax.get_ylim() == (-0.5, 6.5)
    assert liquid_index_range(substrate, "third") == (12, 20)

    with pytest.raises(ConfigError, match="no liquid"):
        plot_liquid_raster(spikes, substrate, "fourth")
    with pytest.raises(ConfigError, match="Substrate or a mapping"):
        liquid_index_range(object(), "first")


def test_liquid_raster_from_a_substrate():
    from spiking_obs.substrate.liquid import ColumnConfig, LiquidConfig, SubstrateBuilder

    b = SubstrateBuilder("raster_sub", rng=1)
    b.add_liquid("liq", LiquidConfig(shape=(2, 2, 3)))
    b.add_column("col", ColumnConfig(n_layers=3, width=4))
    sub = b.build()
    sub.neurons.I_bg = 20 * nA  # drive everything above threshold: every neuron fires
    spikes = sub.spike_monitor()
    liq_spikes = sub.spike_monitor("liq_spikes", liquid="liq")
    Network(sub.objects, spikes, liq_spikes).run(20 * ms, namespace={})
    ax = plot_liquid_raster(spikes, sub, "col[1]")
    counts = np.bincount(np.asarray(spikes.i[:]), minlength=len(sub.neurons))
    lo = sub["col"].start + 4
    assert len(ax.lines[0].get_xdata()) == counts[lo:lo + 4].sum() > 0
    assert set(ax.lines[0].get_ydata()) == {0, 1, 2, 3}
    assert liquid_index_range(sub, "liq") == (sub["liq"].start, sub["liq"].stop)
    # a monitor on the liquid's own subgroup gives the same raster
    whole = plot_liquid_raster(spikes, sub, "liq").lines[0]
    own = plot_liquid_raster(liq_spikes, sub, "liq").lines[0]
    assert len(own.get_xdata()) > 0
    np.testing.assert_array_equal(own.get_ydata(), whole.get_ydata())
    np.testing.assert_allclose(own.get_xdata(), whole.get_xdata())
    with pytest.raises(ConfigError, match="no liquid"):
        plot_liquid_raster(spikes, sub, "nothing")


def test_shade_windows_spans_every_panel():
    fig, axes = plt.subplots(2, 1, sharex=True)
    shade_windows([[100, 150], [300, 350]] * ms, axes, labels=["A", "B"])
    for ax in axes:
        spans = [p.get_x() for p in ax.patches]
        assert spans == [100, 300]
        assert [p.get_width() for p in ax.patches] == [50, 50]
    assert [t.get_text() for t in axes[0].texts] == ["A", "B"]
    with pytest.raises(ConfigError, match="labels"):
        shade_windows([[0, 1]] * ms, axes[0], labels=["A", "B"])
    with pytest.raises(ConfigError, match="windows"):
        shade_windows([[0, 1]], axes[0])
    plt.close(fig)


def test_agent_reach_figure_has_the_raster_the_force_and_the_paths(recorded):
    """analysis.plots.observation.plot_agent_reach: the liquid's raster with the onset marked,
    the applied force against the references on one time axis from onset, the hand paths
    (around a demonstration, or plain with start/target marks)."""
    from analysis.plots.observation import plot_agent_reach

    spikes, _, _ = recorded
    applied, ref = np.linspace(20, 2, 15), 20 * np.exp(-3 * 0.01 * np.arange(15))
    paths = [("executed", np.c_[np.linspace(0, 0.6, 16), np.linspace(0.9, 1.4, 16)], "b-")]
    for reference in (None, paths[0][1] + 0.01):
        fig, (ax_r, ax_f, ax_p) = plot_agent_reach(
            spikes, {"attractor": (0, 20)}, 0.05, applied, 0.01, [("analytic", ref, "r--")],
            paths, reference, marks=[((0.6, 1.4), "k*")])
        assert len(ax_r.lines[0].get_xdata()) == len(spikes.i)
        assert ax_r.lines[1].get_xdata()[0] == pytest.approx(0.05)      # the onset
        assert ax_f.lines[0].get_xdata()[0] == pytest.approx(0.05)      # the force from onset
        np.testing.assert_allclose(ax_f.lines[1].get_ydata(), ref)
        labels = ax_p.get_legend_handles_labels()[1]
        assert "executed" in labels and (reference is None) != ("demonstrated" in labels)
        plt.close(fig)
