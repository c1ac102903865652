"""LIF neuron and Tsodyks–Markram synapse against analytic expectations; config validation."""

import dataclasses

import numpy as np
import pytest
from brian2 import (Hz, Network, NeuronGroup, SpikeGeneratorGroup, StateMonitor, Synapses, mV,
                    ms, nA, second, volt)

from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import LiquidConfig, SubstrateBuilder
from spiking_obs.substrate.equations import (DYNAMIC_SYNAPSE_MODEL, DYNAMIC_SYNAPSE_ON_PRE, LIF_EQUATIONS,
                                LIF_RESET, LIF_THRESHOLD, DynamicSynapseConfig, LIFConfig,
                                SynapseTypeConfig, draw_amplitudes, draw_positive, lif_rate,
                                tm_steady_state)


def isolated_liquid(n, lif=None):
    """A substrate of ``n`` unconnected neurons (every C = 0), no background current."""
    syn = DynamicSynapseConfig()
    syn = dataclasses.replace(syn, **{t: dataclasses.replace(getattr(syn, t), c=0.0)
                                      for t in ("ee", "ei", "ie", "ii")})
    b = SubstrateBuilder("iso", lif=lif, rng=0)
    b.add_liquid("liq", LiquidConfig(shape=(n, 1, 1), inhibitory_fraction=0.0, synapses=syn,
                                     i_background=(0 * nA, 0 * nA)))
    return b.build()


def reference_lif_rate(i_na, tau_ms=30.0, theta=15.0, reset=13.5, t_ref_ms=3.0, r_mohm=1.0):
    """f-I curve of a LIF neuron with refractoriness, written out independently (Hz)."""
    drive = i_na * r_mohm  # mV
    if drive <= theta:
        return 0.0
    isi_ms = t_ref_ms + tau_ms * np.log((drive - reset) / (drive - theta))
    return 1000.0 / isi_ms


def test_lif_rate_under_constant_current_matches_analytic_f_i_curve():
    currents = np.array([14.0, 15.2, 16.0, 18.0, 22.0, 30.0, 45.0])
    sub = isolated_liquid(len(currents))
    sub.neurons.I_ext = currents * nA
    sub.neurons.v = 0 * mV
    mon = sub.spike_monitor()
    net = Network(sub.objects, mon)
    net.run(1 * second, namespace={})
    # measure the steady ISI from the second spike on (the first starts from v = 0)
    for k, i_na in enumerate(currents):
        t = np.asarray(mon.t[mon.i == k] / ms)
        expected = reference_lif_rate(i_na)
        if expected == 0:
            assert len(t) == 0
            continue
        measured = 1000.0 / np.mean(np.diff(t[1:]))
        # spikes fall on the 0.1 ms grid: the ISI is rounded up by < dt
        assert measured == pytest.approx(expected, rel=0.03), (i_na, measured, expected)
        assert float(lif_rate(i_na * nA) / Hz) == pytest.approx(expected, rel=1e-9)


def test_trace_equals_offline_exponential_filter_of_the_spike_train():
    sub = isolated_liquid(2)
    sub.neurons.I_ext = [16.0, 25.0] * nA
    mon = sub.spike_monitor()
    st = sub.state_monitor("trace", "liq")
    net = Network(sub.objects, mon, st)
    net.run(300 * ms, namespace={})
    t = np.asarray(st.t / ms)
    for k in range(2):
        spikes = np.asarray(mon.t[mon.i == k] / ms)
        assert len(spikes) > 3
        # the +1 lands at the spike's step and a start-of-step monitor sees it one step later
        lag = t[:, None] - spikes[None, :] - 0.1
        offline = np.sum(np.where(lag >= -1e-9, np.exp(-np.maximum(lag, 0) / 30.0), 0.0), axis=1)
        np.testing.assert_allclose(st.trace[k], offline, atol=1e-6)


def _tm_reference(U, D, F, interval, n):
    """Markram, Wang & Tsodyks (1998) recursion as printed in Maass et al. (2002)."""
    u, r, amps = U, 1.0, []
    for _ in range(n):
        amps.append(u * r)
        r = 1 + (r - u * r - 1) * np.exp(-interval / D)
        u = U + u * (1 - U) * np.exp(-interval / F)
    return np.array(amps)


TM_CASES = [(0.5, 1.1, 0.05, 40.0),     # EE: depressing
            (0.05, 0.125, 1.2, 50.0),   # EI: facilitating (slow, so a faster train)
            (0.25, 0.7, 0.02, 40.0)]    # IE


def test_tsodyks_markram_psc_amplitudes_reach_analytic_steady_state():
    """Three synapses (EE, EI, IE means) driven by periodic trains in one network."""
    n_spikes = 100
    idx, times = [], []
    for k, (_, _, _, rate_hz) in enumerate(TM_CASES):
        idx.append(np.full(n_spikes, k))
        times.append(5.0 + np.arange(n_spikes) * 1000.0 / rate_hz)
    idx, times = np.concatenate(idx), np.concatenate(times)
    pre = SpikeGeneratorGroup(len(TM_CASES), idx, times * ms, name="tm_pre")
    post = NeuronGroup(len(TM_CASES), LIF_EQUATIONS, threshold=LIF_THRESHOLD, reset=LIF_RESET,
                       refractory="tau_refrac", method="exponential_euler", name="tm_post",
                       namespace={})
    # a current that does not decay and a neuron that never fires: the jumps are the PSCs
    post.tau_m = 30 * ms
    post.tau_exc = 1e6 * second
    post.tau_inh = 1e6 * second
    post.tau_state = 30 * ms
    post.v_thresh = 1 * volt
    post.R_in = 1e-9 * volt / nA
    syn = Synapses(pre, post, DYNAMIC_SYNAPSE_MODEL, on_pre=DYNAMIC_SYNAPSE_ON_PRE,
                   name="tm_syn", namespace={})
    syn.connect(i=[0, 1, 2], j=[0, 1, 2])
    syn.A = 1 * nA
    syn.U = [c[0] for c in TM_CASES]
    syn.D = [c[1] for c in TM_CASES] * second
    syn.F = [c[2] for c in TM_CASES] * second
    syn.exc_syn = 1
    syn.delay = 1.5 * ms
    syn.x_res = 1
    # sampled every 1 ms, between arrivals (x.5 ms): one jump per sample interval at most
    mon = StateMonitor(post, "I_exc", record=True, dt=1 * ms, name="tm_mon")
    net = Network(pre, post, syn, mon)
    net.run((times.max() + 5) * ms, namespace={})
    for k, (U, D, F, rate_hz) in enumerate(TM_CASES):
        interval = 1.0 / rate_hz
        jumps = np.diff(np.asarray(mon.I_exc[k] / nA))
        amps = jumps[jumps > 1e-9]
        assert len(amps) == n_spikes
        np.testing.assert_allclose(amps, _tm_reference(U, D, F, interval, n_spikes), rtol=1e-6)
        ef, ed = np.exp(-interval / F), np.exp(-interval / D)
        u_ss = U / (1 - (1 - U) * ef)
        r_ss = (1 - ed) / (1 - (1 - u_ss) * ed)
        assert amps[-1] == pytest.approx(u_ss * r_ss, rel=1e-3)
        assert tm_steady_state(U, D * second, F * second, interval * second) == pytest.approx(
            (u_ss, r_ss))


def test_parameter_draws_follow_maass_2002_distributions():
    rng = np.random.default_rng(0)
    u = draw_positive(rng, 0.5, 0.5, 100_000, upper=1.0)
    assert np.all((u > 0) & (u <= 1))
    d = draw_positive(rng, 1.1, 0.5, 100_000)
    # N(m, m/2) with the 2.3 % non-positive draws replaced by uniform(0, 2m) draws:
    # E = m Phi(2) + (m/2) phi(2) + m Phi(-2)
    from scipy.stats import norm
    expected = 1.1 * (norm.cdf(2) + 0.5 * norm.pdf(2) + norm.cdf(-2))
    assert np.all(d > 0) and np.mean(d) == pytest.approx(expected, rel=0.01)
    a = draw_amplitudes(rng, -19.0, 1.0, 100_000)
    assert np.all(a < 0)
    assert np.mean(a) == pytest.approx(-19.0, rel=0.02)
    assert np.std(a) == pytest.approx(19.0, rel=0.03)


@pytest.mark.parametrize("cls,kwargs,field", [
    (LIFConfig, {"tau_m": 5 * mV}, "LIFConfig.tau_m"),
    (LIFConfig, {"tau_state": -1 * ms}, "LIFConfig.tau_state"),
    (LIFConfig, {"v_reset": 16 * mV}, "LIFConfig.v_reset"),
    (LIFConfig, {"i_background_high": 13 * nA}, "LIFConfig.i_background_high"),
    (LIFConfig, {"r_in": 1 * nA}, "LIFConfig.r_in"),
    (SynapseTypeConfig, dict(c=1.2, U=0.5, D=1 * second, F=1 * second, A=1 * nA, delay=1 * ms),
     "SynapseTypeConfig.c"),
    (SynapseTypeConfig, dict(c=0.2, U=0.0, D=1 * second, F=1 * second, A=1 * nA, delay=1 * ms),
     "SynapseTypeConfig.U"),
    (SynapseTypeConfig, dict(c=0.2, U=0.5, D=1 * second, F=1 * second, A=1 * nA, delay=-1 * ms),
     "SynapseTypeConfig.delay"),
    (SynapseTypeConfig, dict(c=0.2, U=0.5, D=1 * mV, F=1 * second, A=1 * nA, delay=1 * ms),
     "SynapseTypeConfig.D"),
    (DynamicSynapseConfig, {"lam": 0.0}, "DynamicSynapseConfig.lam"),
])
def test_bad_model_configurations_raise_config_error_naming_the_field(cls, kwargs, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        cls(**kwargs)


def test_inhibitory_amplitude_sign_is_checked():
    bad = SynapseTypeConfig(c=0.4, U=0.25, D=0.7 * second, F=0.02 * second, A=19 * nA,
                            delay=0.8 * ms)
    with pytest.raises(ConfigError, match=r"DynamicSynapseConfig\.ie\.A"):
        DynamicSynapseConfig(ie=bad)


def test_delay_not_a_multiple_of_dt_is_rejected_by_the_builder():
    syn = DynamicSynapseConfig()
    syn = dataclasses.replace(syn, ee=dataclasses.replace(syn.ee, delay=1.55 * ms))
    with pytest.raises(ConfigError, match=r"ee.*delay.*multiple of dt"):
        SubstrateBuilder("bad", rng=0).add_liquid("liq", LiquidConfig(synapses=syn))
