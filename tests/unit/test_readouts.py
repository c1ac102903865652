"""Liquid states, block averages, metrics and readouts (spiking_obs.substrate.readouts)."""

import numpy as np
import pytest
from brian2 import (Hz, NeuronGroup, Network, SpikeMonitor, StateMonitor, mV, ms, second)

from spiking_obs.errors import ConfigError, SpikingObsError
from spiking_obs.substrate.readouts import (ClassifierReadout, LinearReadout, NNReadout, NotFittedError,
                                  ReadoutError, block_average, liquid_states,
                                  liquid_states_from_monitor, nrmse, rmse, sample_times)


def reference_states(indices, times_s, n_neurons, sample_s, tau_s):
    """Independent loop: sum over spikes t_k <= t_j (to 1 ns) of exp(-(t_j - t_k)/tau)."""
    out = np.zeros((len(sample_s), n_neurons))
    for j, ts in enumerate(sample_s):
        for i, tk in zip(indices, times_s):
            if tk <= ts + 1e-9:
                out[j, i] += np.exp(-(ts - tk) / tau_s)
    return out


# --- liquid states --------------------------------------------------------------------------

def test_sample_times_match_a_state_monitor_grid():
    assert np.allclose(sample_times(200 * ms) / ms, np.arange(0, 200, 10))
    assert np.allclose(sample_times(205 * ms) / ms, np.arange(0, 210, 10))
    assert np.allclose(sample_times(100 * ms, 20 * ms, t_start=40 * ms) / ms, [40, 60, 80])


def test_states_equal_an_independent_loop():
    rng = np.random.default_rng(3)
    n = 7
    times = rng.uniform(-50, 400, 300)  # some before t_start, some after the last sample
    times[:20] = 10 * rng.integers(0, 30, 20)  # spikes exactly at sample times
    idx = rng.integers(0, n - 1, len(times))  # the last neuron stays silent
    t, states = liquid_states(idx, times * ms, n, 300 * ms, tau=30 * ms, sample_every=10 * ms,
                              t_start=20 * ms)
    assert np.allclose(t / ms, np.arange(20, 300, 10))
    ref = reference_states(idx, times * 1e-3, n, np.asarray(t / second), 0.03)
    assert states.shape == (28, n)
    np.testing.assert_allclose(states, ref, rtol=1e-10, atol=1e-12)
    assert np.all(states[:, -1] == 0)


def test_single_spike_kernel_and_convention():
    # spike at exactly a sample time counts with weight 1, then decays by exp(-dt/tau)
    t, s = liquid_states([0], [20 * ms], 1, 60 * ms, tau=10 * ms)
    np.testing.assert_allclose(s[:, 0], [0, 0, 1, np.exp(-1), np.exp(-2), np.exp(-3)])
    # a list of quantities is accepted like a Quantity array
    _, s_list = liquid_states([0], [20 * ms], 1, 60 * ms, tau=10 * ms)
    np.testing.assert_allclose(s_list, s)
    # order of spikes does not matter
    _, s1 = liquid_states([0, 1, 0], [5, 7, 31] * ms, 2, 50 * ms)
    _, s2 = liquid_states([0, 0, 1], [31, 5, 7] * ms, 2, 50 * ms)
    np.testing.assert_allclose(s1, s2)
    # two spikes of one neuron add
    _, s3 = liquid_states([0, 0], [20, 20] * ms, 1, 30 * ms, tau=10 * ms)
    np.testing.assert_allclose(s3[:, 0], [0, 0, 2])


def test_no_spikes_gives_zero_states():
    t, s = liquid_states(np.array([], dtype=int), np.array([]) * ms, 4, 100 * ms)
    assert s.shape == (10, 4) and np.all(s == 0)


def test_states_equal_a_brian2_online_trace():
    """The offline filter equals an exactly integrated trace, incremented in the reset and
    recorded by StateMonitor(when='end') at the sample times."""
    rates = [0, 40, 120, 300, 600] * Hz
    eqs = """dv/dt = -v / (10*ms) : volt
             dx_state/dt = -x_state / tau_state : 1
             rate : Hz"""
    group = NeuronGroup(len(rates), eqs, threshold="rand() < rate * dt",
                        reset="v = 0*mV; x_state += 1", method="exact",
                        namespace={"tau_state": 30 * ms}, name="trace_probe")
    group.rate = rates
    spikes = SpikeMonitor(group, name="trace_probe_spikes")
    online = StateMonitor(group, "x_state", record=True, dt=10 * ms, when="end",
                          name="trace_probe_state")
    at_start = StateMonitor(group, "x_state", record=True, dt=10 * ms,
                            name="trace_probe_state_start")
    net = Network(group, spikes, online, at_start)
    net.run(500 * ms, namespace={})
    t, states = liquid_states(spikes.i[:], spikes.t[:], len(rates), 500 * ms)
    np.testing.assert_allclose(t / ms, online.t / ms)
    on_grid = np.isclose(np.mod(spikes.t / ms + 1e-6, 10), 1e-6, atol=1e-5)
    assert on_grid.sum() > 0, "the check needs spikes exactly at sample times"
    np.testing.assert_allclose(states, online.x_state.T, rtol=1e-9, atol=1e-9)
    # the default when="start" recording at t is the state at t - dt
    _, early = liquid_states(spikes.i[:], spikes.t[:], len(rates), 500 * ms - 0.1 * ms,
                             t_start=-0.1 * ms)
    np.testing.assert_allclose(early, at_start.x_state.T, rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(states - at_start.x_state.T)) > 0.5
    # and the monitor convenience, for one index range
    t2, sub = liquid_states_from_monitor(spikes, neurons=range(2, 5))
    np.testing.assert_allclose(sub, states[:, 2:5])
    _, sub2 = liquid_states_from_monitor(spikes, t_stop=500 * ms, neurons=(1, 3))
    np.testing.assert_allclose(sub2, states[:, 1:3])


@pytest.mark.parametrize("kwargs, field", [
    (dict(spike_times=np.array([1.0, 2.0])), "spike_times"),
    (dict(spike_times=[1, 2] * mV), "spike_times"),
    (dict(spike_times=[1 * ms, 2 * mV]), "spike_times"),
    (dict(t_stop=100), "t_stop"),
    (dict(tau=-1 * ms), "tau"),
    (dict(sample_every=0 * ms), "sample_every"),
    (dict(t_start=200 * ms), "t_stop"),
    (dict(spike_indices=[0, 5]), "spike_indices"),
    (dict(spike_indices=[0]), "spike_indices"),
    (dict(spike_indices=[0.5, 1]), "spike_indices"),
    (dict(n_neurons=0), "n_neurons"),
])
def test_liquid_states_bad_input(kwargs, field):
    args = dict(spike_indices=[0, 1], spike_times=[1, 2] * ms, n_neurons=2, t_stop=100 * ms)
    args.update(kwargs)
    with pytest.raises(ConfigError, match=field):
        liquid_states(**args)


def test_monitor_range_must_fit():
    group = NeuronGroup(3, "v : 1", threshold="False", name="silent_probe")
    mon = SpikeMonitor(group, name="silent_probe_spikes")
    Network(group, mon).run(1 * ms)
    with pytest.raises(ConfigError, match="neurons"):
        liquid_states_from_monitor(mon, neurons=(2, 5))
    with pytest.raises(ConfigError, match="monitor"):
        liquid_states_from_monitor(np.zeros(3))


# --- block averages -------------------------------------------------------------------------

def test_block_average():
    values = np.arange(25.0)
    np.testing.assert_allclose(block_average(values, drop_partial=True), [4.5, 14.5])
    with pytest.raises(ConfigError, match=r"25 samples along axis 0 are 2 block\(s\) of 10 and 5 "
                                          r"left over; pass drop_partial=True"):
        block_average(values)                                 # a partial block is never silent
    two = np.stack([values, -2 * values], axis=1)
    np.testing.assert_allclose(block_average(two, 5), [[2, -4], [7, -14], [12, -24], [17, -34],
                                                       [22, -44]])
    np.testing.assert_allclose(block_average(two.T, 5, axis=1), block_average(two, 5).T)
    t = block_average(np.arange(0, 300, 10) * ms)
    assert t.has_same_dimensions(ms)
    np.testing.assert_allclose(t / ms, [45, 145, 245])
    with pytest.raises(ConfigError, match="fewer than one block"):
        block_average(np.ones(9))
    with pytest.raises(ConfigError, match="samples_per_block"):
        block_average(np.ones(9), 0)


# --- metrics ---------------------------------------------------------------------------------

def test_nrmse_reference_values():
    y = np.sin(np.linspace(0, 7, 200))
    assert nrmse(y, y) == 0
    assert nrmse(y, np.full_like(y, y.mean())) == pytest.approx(1.0)
    assert nrmse(y, y + 0.3) == pytest.approx(0.3 / np.std(y))
    assert rmse(y, y + 0.3) == pytest.approx(0.3)
    two = np.stack([y, 2 * y], axis=1)
    np.testing.assert_allclose(nrmse(two, two + [0.1, 0.1]), [0.1 / np.std(y), 0.05 / np.std(y)])
    with pytest.raises(ReadoutError, match="constant"):
        nrmse(np.ones(5), np.zeros(5))
    with pytest.raises(ReadoutError, match="shape"):
        nrmse(y, y[:-1])
    with pytest.raises(ReadoutError, match="NaN"):
        nrmse(y, np.where(y > 0.5, np.nan, y))


# --- readouts --------------------------------------------------------------------------------

def synthetic(n_samples=400, n_neurons=12, n_out=None, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.gamma(2.0, 1.0, (n_samples, n_neurons)) * rng.uniform(0.1, 5, n_neurons)
    w = rng.normal(0, 1, n_neurons if n_out is None else (n_neurons, n_out))
    b = 0.7 if n_out is None else rng.normal(0, 1, n_out)
    y = x @ w + b + noise * rng.normal(0, 1, (n_samples,) if n_out is None else (n_samples, n_out))
    return x, y, w, b


@pytest.mark.parametrize("standardize", [False, True])
def test_ridge_recovers_known_weights(standardize):
    x, y, w, b = synthetic(noise=0.01)
    ro = LinearReadout(alpha=1e-6, standardize=standardize).fit(x, y)
    np.testing.assert_allclose(ro.weights, w, atol=5e-3)
    assert ro.bias == pytest.approx(b, abs=2e-2)
    # copying the weights (as an online readout does) reproduces predict()
    np.testing.assert_allclose(x @ ro.weights + ro.bias, ro.predict(x), rtol=1e-10, atol=1e-10)
    assert ro.nrmse(x, y) < 0.01 and ro.score(x, y) > 0.999


def test_ridge_multi_output_weights_reproduce_predict():
    x, y, w, b = synthetic(n_out=3, noise=0.0)
    ro = LinearReadout(alpha=0.5, standardize=True).fit(x, y)
    assert ro.weights.shape == (12, 3) and ro.bias.shape == (3,)
    np.testing.assert_allclose(x @ ro.weights + ro.bias, ro.predict(x), rtol=1e-10, atol=1e-10)
    assert ro.predict(x).shape == (400, 3)


def test_ridge_penalty_shrinks_weights():
    x, y, _, _ = synthetic()
    small = LinearReadout(alpha=1e-6).fit(x, y)
    large = LinearReadout(alpha=1e4).fit(x, y)
    assert np.linalg.norm(large.weights) < 0.5 * np.linalg.norm(small.weights)


def test_ridge_sample_weights_equal_repeated_samples():
    """Integer sample weights give the fit of the data with each sample repeated that often."""
    x, y, _, _ = synthetic(noise=0.3)
    counts = np.random.default_rng(5).integers(0, 4, len(x))
    weighted = LinearReadout(alpha=0.7).fit(x, y, sample_weight=counts)
    repeated = LinearReadout(alpha=0.7).fit(np.repeat(x, counts, axis=0), np.repeat(y, counts))
    np.testing.assert_allclose(weighted.weights, repeated.weights, rtol=1e-8, atol=1e-10)
    assert weighted.bias == pytest.approx(repeated.bias, abs=1e-10)
    plain = LinearReadout(alpha=0.7).fit(x, y)
    assert not np.allclose(plain.weights, weighted.weights, atol=1e-3)
    for bad in (counts[:-1], -counts, np.zeros(len(x)), np.where(counts > 2, np.nan, counts)):
        with pytest.raises(ReadoutError, match="sample_weight"):
            LinearReadout().fit(x, y, sample_weight=bad)
    with pytest.raises(ReadoutError, match="sample_weight"):
        NNReadout(max_iter=5).fit(x, y, sample_weight=counts)


def test_readout_bad_input():
    x, y, _, _ = synthetic()
    ro = LinearReadout()
    with pytest.raises(NotFittedError, match="fit"):
        ro.predict(x)
    with pytest.raises(ValueError):  # NotFittedError is a ValueError too
        ro.weights
    assert not hasattr(ro, "weights")
    with pytest.raises(ReadoutError, match="2-D"):
        ro.fit(x[:, 0], y)
    with pytest.raises(ReadoutError, match="targets"):
        ro.fit(x, y[:-1])
    bad = x.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ReadoutError, match="NaN"):
        ro.fit(bad, y)
    with pytest.raises(ReadoutError, match="NaN"):
        ro.fit(x, np.where(y > 1, np.inf, y))
    ro.fit(x, y)
    with pytest.raises(ReadoutError, match="columns"):
        ro.predict(x[:, :5])
    with pytest.raises(ConfigError, match="alpha"):
        LinearReadout(alpha=-1)
    with pytest.raises(ConfigError, match="activation"):
        NNReadout(activation="sine")
    with pytest.raises(ConfigError, match="kind"):
        ClassifierReadout(kind="svm")
    assert issubclass(ReadoutError, SpikingObsError)


@pytest.mark.parametrize("kind", ["logistic", "ridge"])
def test_classifier_separates_classes_and_weights_are_linear(kind):
    rng = np.random.default_rng(1)
    centres = rng.uniform(0, 4, (3, 10))
    labels = rng.integers(0, 3, 600)
    x = centres[labels] + rng.normal(0, 0.5, (600, 10))
    ro = ClassifierReadout(kind=kind).fit(x[:400], labels[:400])
    assert ro.score(x[400:], labels[400:]) > 0.9
    np.testing.assert_array_equal(ro.classes, [0, 1, 2])
    np.testing.assert_allclose(x @ ro.weights + ro.bias, ro.decision_function(x), atol=1e-9)
    if kind == "logistic":
        np.testing.assert_allclose(ro.predict_proba(x).sum(axis=1), 1)
    else:
        with pytest.raises(ReadoutError, match="logistic"):
            ro.predict_proba(x)
    with pytest.raises(ReadoutError, match="two classes"):
        ClassifierReadout().fit(x, np.zeros(600))


def test_binary_classifier_weights_are_a_vector():
    rng = np.random.default_rng(2)
    x = rng.normal(0, 1, (300, 5))
    labels = np.where(x @ [1, -1, 0, 0, 2] > 0, "right", "left")
    ro = ClassifierReadout(standardize=False, alpha=0.01).fit(x, labels)
    assert ro.weights.shape == (5,) and isinstance(ro.bias, float)
    assert ro.score(x, labels) > 0.95
    np.testing.assert_array_equal(ro.predict(x), np.where(x @ ro.weights + ro.bias > 0,
                                                          ro.classes[1], ro.classes[0]))


def test_nn_readout_learns_a_nonlinear_function_reproducibly():
    rng = np.random.default_rng(4)
    x = rng.uniform(-2, 2, (800, 2))
    y = np.sin(2 * x[:, 0]) * x[:, 1]
    lin = LinearReadout().fit(x[:600], y[:600])
    nn = NNReadout(hidden_layer_sizes=(30,), max_iter=600, learning_rate_init=0.01)
    nn.fit(x[:600], y[:600])
    assert nn.nrmse(x[600:], y[600:]) < 0.3 < lin.nrmse(x[600:], y[600:])
    again = NNReadout(hidden_layer_sizes=(30,), max_iter=600, learning_rate_init=0.01)
    again.fit(x[:600], y[:600])
    np.testing.assert_array_equal(nn.predict(x[600:]), again.predict(x[600:]))
    assert nn.predict(x[:3]).shape == (3,)
    assert isinstance(nn.converged, bool)
