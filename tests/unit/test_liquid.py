"""Structure and dynamics of merged liquids and columns."""

import numpy as np
import pytest
from brian2 import Hz, Network, mV, ms, nA, second

from spiking_obs.substrate.encoders import PoissonEventConfig, PopulationCodeConfig
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import (ColumnConfig, LiquidConfig, MergedSubstrateBuilder,
                                SubstrateBuilder, grid_positions,
                                lambda_connectivity)
from spiking_obs.substrate.equations import DynamicSynapseConfig


def full_agent(prefix="agent", seed=0):
    """Six liquids of 125-200 neurons, two columns and their inputs (the agent's size)."""
    b = SubstrateBuilder(prefix, rng=seed)
    shapes = [(5, 5, 5), (5, 5, 5), (5, 5, 6), (5, 5, 7), (5, 5, 8), (5, 5, 8)]
    for k, shape in enumerate(shapes):
        b.add_liquid(f"liq{k}", LiquidConfig(shape=shape))
    b.add_column("col_a", ColumnConfig())
    b.add_column("col_b", ColumnConfig(width=8))
    b.add_poisson_events("events", 10)
    b.add_population_code("arm", PopulationCodeConfig(n_dims=2))
    b.connect("events", "col_a", layer=0, source_index=range(5))
    b.connect("events", "col_b", layer=0, source_index=range(5, 10))
    for k in range(6):
        b.connect("arm", f"liq{k}", p=0.2)
    b.connect("liq0", "liq1", p=0.05, weight=5 * nA)
    b.add_analog_input("hand", "liq2", gain=2 * nA, fraction=0.5)
    return b.build()


def test_merged_build_has_few_objects_and_contiguous_named_ranges():
    sub = full_agent()
    names = [o.name for o in sub.objects]
    assert len(sub.objects) == 5
    assert all(n.startswith("agent_") for n in names) and len(set(names)) == 5
    sizes = {"liq0": 125, "liq1": 125, "liq2": 150, "liq3": 175, "liq4": 200, "liq5": 200,
             "col_a": 100, "col_b": 80}
    stop = 0
    for name, size in sizes.items():
        h = sub[name]
        assert (h.start, h.size) == (stop, size)
        assert len(h.group) == size and h.group.name == f"agent_{name}"
        assert h.positions.shape == (size, 3)
        np.testing.assert_array_equal(sub.neurons.x[h.slice], h.positions[:, 0])
        stop = h.stop
    assert len(sub.neurons) == stop
    # 20 % inhibitory in liquids, none in columns; refractoriness follows the type
    for k in range(6):
        h = sub[f"liq{k}"]
        assert np.sum(~h.is_excitatory) == round(0.2 * h.size)
        refr = np.asarray(sub.neurons.tau_refrac[h.slice] / ms)
        np.testing.assert_allclose(refr, np.where(h.is_excitatory, 3.0, 2.0))
    assert sub["col_a"].is_excitatory.all()
    # recurrent synapses stay inside their liquid
    i, j = np.asarray(sub.dynamic_synapses.i[:]), np.asarray(sub.dynamic_synapses.j[:])
    owner = np.searchsorted([sub[n].stop for n in sizes], np.arange(stop), side="right")
    assert np.array_equal(owner[i], owner[j])
    # column synapses go one layer up with 5 ms delay
    col = sub["col_a"]
    si, sj = np.asarray(sub.static_synapses.i[:]), np.asarray(sub.static_synapses.j[:])
    in_col = (si >= col.start) & (si < col.stop)
    assert np.all((sj[in_col] - col.start) // 10 == (si[in_col] - col.start) // 10 + 1)
    np.testing.assert_allclose(sub.static_synapses.delay[in_col] / ms, 5.0)
    # the liquid -> liquid projection only from excitatory neurons
    src = si[(si >= sub["liq0"].start) & (si < sub["liq0"].stop)]
    assert len(src) and sub["liq0"].is_excitatory[src - sub["liq0"].start].all()
    # dynamic synapse delays: EE 1.5 ms, others 0.8 ms
    exc = np.asarray(sub.neurons.is_exc[:]) > 0.5
    delay = np.asarray(sub.dynamic_synapses.delay[:] / ms)
    ee = exc[i] & exc[j]
    np.testing.assert_allclose(delay[ee], 1.5)
    np.testing.assert_allclose(delay[~ee], 0.8)
    # inhibitory synapses negative and routed to I_inh
    a = np.asarray(sub.dynamic_synapses.A[:] / nA)
    assert np.all(a[~exc[i]] <= 0) and np.all(a[exc[i]] >= 0)
    np.testing.assert_array_equal(np.asarray(sub.dynamic_synapses.exc_syn[:]), exc[i])


def test_lambda_connectivity_matches_c_exp_minus_d_over_lambda_squared():
    pos = grid_positions((10, 10, 10))
    rng = np.random.default_rng(1)
    exc = rng.random(len(pos)) < 0.8
    cfg = DynamicSynapseConfig()
    pre, post, tidx = lambda_connectivity(pos, exc, cfg, rng)
    assert not np.any(pre == post)
    d2 = np.sum((pos[:, None] - pos[None]) ** 2, axis=-1)
    for t, c in enumerate([0.3, 0.2, 0.4, 0.1]):
        pre_exc, post_exc = t < 2, t % 2 == 0
        for dist2 in (1.0, 2.0, 4.0):
            pairs = (d2 == dist2) & (exc[:, None] == pre_exc) & (exc[None, :] == post_exc)
            n_pairs = int(pairs.sum())
            drawn = np.zeros_like(pairs)
            drawn[pre, post] = True
            n_conn = int((drawn & pairs).sum())
            p = c * np.exp(-dist2 / 4.0)
            sd = np.sqrt(n_pairs * p * (1 - p))
            assert abs(n_conn - n_pairs * p) < 4 * sd + 1, (t, dist2, n_conn, n_pairs * p)


def test_same_seed_gives_identical_network_and_other_seed_differs():
    a, b, c = full_agent("s1", 3), full_agent("s2", 3), full_agent("s3", 4)
    for attr in ("dynamic_synapses", "static_synapses", "input_synapses"):
        sa, sb, sc = getattr(a, attr), getattr(b, attr), getattr(c, attr)
        np.testing.assert_array_equal(sa.i[:], sb.i[:])
        np.testing.assert_array_equal(sa.j[:], sb.j[:])
        assert len(sa) != len(sc) or not np.array_equal(sa.i[:], sc.i[:])
    np.testing.assert_array_equal(a.dynamic_synapses.U[:], b.dynamic_synapses.U[:])
    np.testing.assert_array_equal(a.neurons.I_bg[:], b.neurons.I_bg[:])
    np.testing.assert_array_equal(a.neurons.v[:], b.neurons.v[:])


def _small(prefix, seed):
    b = SubstrateBuilder(prefix, rng=seed)
    b.add_liquid("liq", LiquidConfig(shape=(5, 5, 5)))
    b.add_column("col", ColumnConfig(n_layers=4))
    b.add_poisson_events("drive", 20, PoissonEventConfig(rate_on=40 * Hz, rate_off=0 * Hz))
    b.connect("drive", "liq", p=0.2)
    b.connect("drive", "col", layer=0, p=0.3)
    return b.build()


def test_same_seed_and_target_give_identical_spikes(brian2_defaults):
    import brian2

    trains = []
    for run in range(2):
        brian2.seed(7)
        sub = _small(f"rep{run}", 5)
        sub.input("drive").set_event(10 * ms, 80 * ms)
        mon = sub.spike_monitor()
        Network(sub.objects, mon).run(100 * ms, namespace={})
        trains.append((np.asarray(mon.i[:]), np.asarray(mon.t[:] / ms)))
    assert len(trains[0][0]) > 50
    np.testing.assert_array_equal(trains[0][0], trains[1][0])
    np.testing.assert_array_equal(trains[0][1], trains[1][1])


def test_liquid_is_silent_without_input_and_responds_to_it():
    sub = _small("quiet", 1)
    mon = sub.spike_monitor()
    net = Network(sub.objects, mon)
    net.run(100 * ms, namespace={})
    # background current is subthreshold: nothing but the initial condition transient
    assert len(mon.i) == 0
    sub.input("drive").set_event(100 * ms, 200 * ms)
    net.run(100 * ms, namespace={})
    liq_i, liq_t = sub["liq"].spikes(mon)
    col_i, _ = sub["col"].spikes(mon)
    assert len(liq_i) + len(col_i) == len(mon.i)
    assert len(liq_i) > 125 and np.all(liq_t >= 100 * ms)


def test_event_travels_up_the_column_one_layer_per_delay_plus_latency():
    b = SubstrateBuilder("colt", rng=2)
    b.add_column("col", ColumnConfig(n_layers=10, width=10))
    b.add_poisson_events("ev", 5, PoissonEventConfig(rate_on=200 * Hz, rate_off=0 * Hz))
    b.connect("ev", "col", layer=0)
    sub = b.build()
    sub.input("ev").set_event(20 * ms, 30 * ms)
    mon = sub.spike_monitor()
    Network(sub.objects, mon).run(110 * ms, namespace={})
    first = []
    for layer in sub["col"].layers():
        _, t = layer.spikes(mon)
        assert len(t) >= 5, layer.name  # every layer is reached
        first.append(float(np.min(t / ms)))
    lat = np.diff(first)
    # 5 ms synaptic delay plus the membrane's rise to threshold (~1-3 ms), every layer
    assert np.all(lat >= 5.0) and np.all(lat < 9.0), lat
    assert first[0] >= 20.0


def test_analog_input_writes_current_into_its_targets_only():
    sub = full_agent("an")
    hand = sub.input("hand")
    liq = sub["liq2"]
    hand.set_value(0.5)
    i_ext = np.asarray(sub.neurons.I_ext[liq.slice] / nA)
    expected = np.zeros(liq.size)
    expected[hand.targets] = 1.0
    np.testing.assert_allclose(i_ext, expected)
    assert len(hand.targets) == round(0.5 * liq.size)
    assert np.all(np.asarray(sub.neurons.I_ext[:liq.start] / nA) == 0)
    with pytest.raises(ConfigError, match="value"):
        hand.set_value(float("nan"))


def test_bad_declarations_raise_config_error():
    with pytest.raises(ConfigError, match=r"LiquidConfig\.shape"):
        LiquidConfig(shape=(0, 5, 5))
    with pytest.raises(ConfigError, match=r"ColumnConfig\.width"):
        ColumnConfig(width=0)
    with pytest.raises(ConfigError, match=r"ColumnConfig\.p_connect"):
        ColumnConfig(p_connect=1.5)
    with pytest.raises(ConfigError, match=r"ColumnConfig\.layer_delay"):
        ColumnConfig(layer_delay=5 * mV)
    with pytest.raises(ConfigError, match=r"layer_delay.*multiple of dt"):
        SubstrateBuilder("b", rng=0).add_column("c", ColumnConfig(layer_delay=5.05 * ms))
    b = SubstrateBuilder("b", rng=0)
    b.add_liquid("liq")
    b.add_poisson_events("ev", 3)
    with pytest.raises(ConfigError, match="already declared"):
        b.add_liquid("liq")
    with pytest.raises(ConfigError, match="target"):
        b.connect("ev", "nowhere")
    with pytest.raises(ConfigError, match="layer"):
        b.connect("ev", "liq", layer=0)
    with pytest.raises(ConfigError, match=r"\.p"):
        b.connect("ev", "liq", p=-0.1)
    with pytest.raises(ConfigError, match="delay"):
        b.connect("ev", "liq", delay=-1 * ms)
    with pytest.raises(ConfigError, match="delay"):
        b.connect("ev", "liq", delay=0.25 * second / 1000 * 1.01)
    with pytest.raises(ConfigError, match=r"add_poisson_events.*\.n"):
        b.add_poisson_events("empty", 0)
    with pytest.raises(ConfigError, match="no liquid"):
        SubstrateBuilder("e", rng=0).build()
    sub = b.build()
    with pytest.raises(ConfigError, match="no liquid or column 'x'"):
        sub["x"]


def test_subgroup_monitor_and_reset_state():
    sub = _small("sg", 2)
    sub.input("drive").set_event(0 * ms, 60 * ms)
    full = sub.spike_monitor()
    part = sub.spike_monitor("liq_spikes", liquid="liq")
    net = Network(sub.objects, full, part)
    net.run(60 * ms, namespace={})
    i_full, t_full = sub["liq"].spikes(full)
    i_part, t_part = sub["liq"].spikes(part)
    assert len(i_full) > 0
    np.testing.assert_array_equal(i_full, i_part)
    np.testing.assert_array_equal(np.asarray(t_full), np.asarray(t_part))
    assert np.asarray(sub.neurons.trace[:]).max() > 0
    assert np.asarray(sub.dynamic_synapses.x_res[:]).min() < 1
    w_before = np.asarray(sub.dynamic_synapses.A[:]).copy()
    sub.reset_state(np.random.default_rng(0))
    assert np.all(np.asarray(sub.neurons.trace[:]) == 0)
    assert np.all(np.asarray(sub.dynamic_synapses.x_res[:]) == 1)
    assert np.all(np.asarray(sub.inputs.event_stop[:]) == 0)
    np.testing.assert_array_equal(np.asarray(sub.dynamic_synapses.A[:]), w_before)
    v = np.asarray(sub.neurons.v[sub["liq"].slice] / mV)
    assert np.all((v >= 13.5) & (v <= 15.0))
    # columns go back to rest, R_in I_bg
    col = sub["col"].slice
    np.testing.assert_allclose(np.asarray(sub.neurons.v[col] / mV),
                               np.asarray(sub.neurons.I_bg[col] / nA), rtol=1e-9)


def _pathway(b, k):
    b.add_liquid("liquid", LiquidConfig(shape=(3, 3, 3 + k)))
    b.add_poisson_events("events", 4 + k)
    b.connect("events", "liquid", p=0.5)
    b.add_analog_input("drive", "liquid", gain=2 * nA, fraction=0.5)
    return b


def _rows(syn, pre_lo, pre_hi, post_lo):
    """(i - pre_lo, j - post_lo, w or A) of the synapses whose source is in [pre_lo, pre_hi)."""
    i, j = np.asarray(syn.i[:]), np.asarray(syn.j[:])
    sel = (i >= pre_lo) & (i < pre_hi)
    w = syn.A_[:] if "A" in syn.variables else syn.w_[:]
    return i[sel] - pre_lo, j[sel] - post_lo, np.asarray(w)[sel]


def test_merged_parts_are_drawn_as_their_own_builds():
    """Each part of a merged substrate has the connectivity, parameters and inputs that the same
    declarations in a builder of its own draw from the same seed (a reference built apart)."""
    merged = MergedSubstrateBuilder("both")
    for k in range(2):
        _pathway(merged.part(f"p{k}", np.random.default_rng(10 + k)), k)
    whole = merged.build()
    assert [o.name for o in whole.objects] == ["both_neurons", "both_inputs", "both_dynamic",
                                               "both_input"]
    for k in range(2):
        alone = _pathway(SubstrateBuilder(f"p{k}", rng=np.random.default_rng(10 + k)), k).build()
        part = whole.part(f"p{k}")
        a, b = part.span
        assert part["liquid"].group.name == f"p{k}_liquid" and part.own_neurons.name == f"p{k}_neurons"
        for var in ("v", "I_bg", "tau_refrac", "is_exc", "x", "z"):
            np.testing.assert_array_equal(getattr(whole.neurons, var + "_")[a:b],
                                          getattr(alone.neurons, var + "_")[:])
        for got, want in zip(_rows(whole.dynamic_synapses, a, b, a),
                             _rows(alone.dynamic_synapses, 0, len(alone.neurons), 0)):
            np.testing.assert_array_equal(got, want)
        r0 = part.input("events").start
        for got, want in zip(_rows(whole.input_synapses, r0, r0 + 4 + k, a),
                             _rows(alone.input_synapses, 0, 4 + k, 0)):
            np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(part.input("drive").gain_vector,
                                      alone.input("drive").gain_vector)
        assert part.rng.random() == alone.rng.random()   # both generators left in one state


def test_merged_builder_refuses_misuse():
    merged = MergedSubstrateBuilder("m")
    part = _pathway(merged.part("p", 0), 0)
    with pytest.raises(ConfigError, match="part of the merged builder"):
        part.build()
    with pytest.raises(ConfigError, match="already a part"):
        merged.part("p", 1)
    sub = merged.build()
    with pytest.raises(ConfigError, match="no part 'q'"):
        sub.part("q")
    with pytest.raises(ConfigError, match="already built"):
        merged.build()
