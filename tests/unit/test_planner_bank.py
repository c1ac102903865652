"""The planning liquid's copies (PlannerBank) and the planner learner's update (numpy target)."""

import numpy as np
import pytest
from brian2 import Network, second

from circuits.higher_order import HigherOrderConfig, build_higher_order_circuit, build_planner_bank
from circuits.observation import ObservationConfig, PlannerLearner, PlannerLearnerConfig
from spiking_obs.errors import ConfigError


def _planner_synapses(circuit):
    """The circuit's planner-internal dynamic synapses as (i, j) -> A, written independently."""
    h, dyn = circuit.planner, circuit.substrate.dynamic_synapses
    i, j = np.asarray(dyn.i[:]), np.asarray(dyn.j[:])
    keep = (i >= h.start) & (i < h.stop) & (j >= h.start) & (j < h.stop)
    return dict(zip(zip(i[keep] - h.start, j[keep] - h.start), np.asarray(dyn.A_[:])[keep]))


def test_every_copy_is_the_circuits_planner():
    config = HigherOrderConfig()
    bank = build_planner_bank(config, 3, rng=5, prefix="test_bank")
    ref = _planner_synapses(build_higher_order_circuit(config, rng=5, prefix="test_ref"))
    n = bank.size
    assert n == 125 and len(bank.neurons) == 3 * n
    i, j = np.asarray(bank.dynamic_synapses.i[:]), np.asarray(bank.dynamic_synapses.j[:])
    a = np.asarray(bank.dynamic_synapses.A_[:])
    assert np.all(i // n == j // n)                     # no synapse between copies
    for c in range(3):
        sel = i // n == c
        assert dict(zip(zip(i[sel] - c * n, j[sel] - c * n), a[sel])) == ref


def test_copies_with_the_same_inputs_differ_only_by_spike_noise():
    bank = build_planner_bank(HigherOrderConfig(force_scale=40.0), 4, rng=1, prefix="test_bank2")
    net = Network(*bank.objects, name="test_bank_net")
    bank.start_trial([0.0, 0.0, 30.0, 30.0], 3.0, 1, 0 * second, rng=0)
    bank.set_som_labels([0, 0, 80, 80])
    net.run(0.3 * second, namespace={})
    s = bank.states().mean(axis=1)
    assert np.all(np.isfinite(s)) and np.all(s > 0)
    assert np.all(np.asarray(bank.neurons.I_ext_[:bank.size]) >= 0)
    with pytest.raises(ConfigError, match="set_som_labels"):
        bank.set_som_labels([0, 0, 81, 0])


def test_planner_learner_targets_round_trip_and_step():
    config = ObservationConfig()
    learner = PlannerLearner(config, 9)
    u = learner.to_target(24.0, 3.0)
    assert u == pytest.approx([24.0 / 40.0, 8.0 / (40.0 / 1.5)])
    assert learner.from_target(u) == pytest.approx((24.0, 3.0))
    learner.direction, learner.f0, learner.decay = "up", 20.0, 3.5
    labels = np.zeros((1, config.n_steps), dtype=int)
    # the step is the difference of the two readouts (clipped), whatever their common bias
    bias = np.array([0.3, -0.2])
    learner.update_from_planner(labels, labels, bias + [0.05, 0.0], bias)
    assert learner.to_target(learner.f0, learner.decay) == pytest.approx(
        learner.to_target(20.0, 3.5) + [0.05, 0.0])
    learner.update_from_planner(labels, labels, bias + [1.0, 0.0], bias)
    assert learner.f0 == pytest.approx(20.0 + 40.0 * (0.05 + config.planner.max_step))


def test_planner_sequence_features_are_block_means_in_order():
    from circuits.higher_order import planner_sequence_features

    s = np.arange(2 * 25 * 2, dtype=float).reshape(2, 25, 2)   # 2 copies, 25 samples, 2 neurons
    f = planner_sequence_features(s, samples_per_block=10)    # the 5 samples left over are dropped
    assert f.shape == (2, 4)
    np.testing.assert_allclose(f[0], [9, 10, 29, 30])
    np.testing.assert_allclose(f[1], [59, 60, 79, 80])
    with pytest.raises(ConfigError, match="planner_sequence_features"):
        planner_sequence_features(s[:, :5], samples_per_block=10)


def test_planner_steps_fall_as_robbins_monro_and_stop_when_the_readouts_agree():
    config = ObservationConfig(planner=PlannerLearnerConfig(anneal=2.0, min_step=0.01))
    learner = PlannerLearner(config, 9)
    learner.direction, learner.f0, learner.decay = "up", 20.0, 3.5
    labels = np.zeros((1, config.n_steps), dtype=int)
    diff = np.array([0.06, -0.03])
    u = learner.to_target(20.0, 3.5)
    # hand-computed rates 1, 1/(1 + 1/2), 1/(1 + 2/2), 1/(1 + 3/2) for steps 1..4
    for k, rate in enumerate([1.0, 2 / 3, 1 / 2, 2 / 5]):
        learner.update_from_planner(labels, labels, diff, [0.0, 0.0])
        u = u + rate * diff
        assert learner.to_target(learner.f0, learner.decay) == pytest.approx(u), k
    # readouts that differ by less than 0.01 on both targets: no step, and none counted (the
    # next step's rate below is step 5's, 1/3; counted, it would be 2/7)
    before = (learner.f0, learner.decay)
    learner.update_from_planner(labels, labels, [0.009, -0.009], [0.0, 0.0])
    assert (learner.f0, learner.decay) == before
    # a difference of 0.015 is taken though the step (rate 1/3: 0.005) is below 0.01: the
    # criterion is the readouts' difference, not the annealed step (on the step, the learner
    # stopped after a few trials while the readouts still disagreed)
    learner.update_from_planner(labels, labels, [0.015, 0.0], [0.0, 0.0])
    u = u + np.array([0.015, 0.0]) / 3
    assert learner.to_target(learner.f0, learner.decay) == pytest.approx(u)
    constant = PlannerLearner(ObservationConfig(planner=PlannerLearnerConfig(anneal=None)), 9)
    constant.direction, constant.f0, constant.decay = "up", 20.0, 3.5
    for _ in range(3):
        constant.update_from_planner(labels, labels, diff, [0.0, 0.0])
    assert constant.to_target(constant.f0, constant.decay) == pytest.approx(
        constant.to_target(20.0, 3.5) + 3 * diff)


def test_the_planner_executes_its_lowest_sse_or_its_settled_parameters():
    """``executes="lowest_sse"`` keeps the trial whose labels came closest; ``"settled"`` the
    parameters after the last step, which the readouts' difference moved away from it."""
    config = ObservationConfig()
    labels, near = np.zeros((1, config.n_steps), dtype=int), np.ones((1, config.n_steps), int)
    for executes in ("lowest_sse", "settled"):
        learner = PlannerLearner(ObservationConfig(planner=PlannerLearnerConfig(
            executes=executes)), 9)
        learner.direction, learner.f0, learner.decay = "up", 20.0, 3.5
        learner.update_from_planner(labels, labels, [0.1, 0.0], [0.0, 0.0])   # SSE 0 at 20 N
        learner.update_from_planner(near, labels, [0.1, 0.0], [0.0, 0.0])     # worse, stepped on
        settled = (learner.f0, learner.decay)
        assert settled[0] == pytest.approx(20.0 + 40.0 * (0.1 + 0.1 * 2 / 3))
        assert (learner.settled().f0, learner.settled().decay) == settled
        want = (20.0, 3.5) if executes == "lowest_sse" else settled
        assert (learner.learned().f0, learner.learned().decay) == pytest.approx(want), executes
    with pytest.raises(ConfigError, match="executes"):
        PlannerLearnerConfig(executes="last")


def test_within_rehearsals_keeps_the_parameters_where_the_readout_was_trained():
    """A weak, fast target (3 N, decay 12 /s) is kept at 0.5–15 /s, 0–40 N by default, at the
    rehearsal ranges (5–40 N, 1.5–7.5 /s) with ``within_rehearsals``."""
    wide = PlannerLearner(ObservationConfig(), 9)
    u = wide.to_target(3.0, 12.0)
    assert wide.from_target(u) == pytest.approx((3.0, 12.0))
    inside = PlannerLearner(ObservationConfig(planner=PlannerLearnerConfig(
        within_rehearsals=True)), 9)
    assert inside.from_target(u) == pytest.approx((5.0, 7.5))   # 5 N / (3 N / 12 /s) = 20 → 7.5
    assert inside.from_target(inside.to_target(24.0, 3.0)) == pytest.approx((24.0, 3.0))


def _fitted_circuit(config, seed, prefix, weight):
    """A circuit with a readout installed by hand: every attractor neuron weighs ``weight``."""
    from types import SimpleNamespace
    circuit = build_higher_order_circuit(config, rng=seed, prefix=prefix)
    n = circuit.attractor.size
    circuit.set_weights(SimpleNamespace(weights=np.full(n, weight), bias=0.0))
    return circuit


def test_every_attractor_copy_is_the_trained_attractor():
    from circuits.higher_order import build_attractor_bank
    config = HigherOrderConfig(force_scale=40.0)
    circuit = _fitted_circuit(config, 5, "test_abank_ref", 0.01)
    bank = build_attractor_bank(circuit, 3, prefix="test_abank")
    n = bank.size
    h, dyn = circuit.attractor, circuit.substrate.dynamic_synapses
    i, j = np.asarray(dyn.i[:]), np.asarray(dyn.j[:])
    keep = (i >= h.start) & (i < h.stop) & (j >= h.start) & (j < h.stop)
    ref = dict(zip(zip(i[keep] - h.start, j[keep] - h.start), np.asarray(dyn.A_[:])[keep]))
    bi, bj = np.asarray(bank.dynamic_synapses.i[:]), np.asarray(bank.dynamic_synapses.j[:])
    a = np.asarray(bank.dynamic_synapses.A_[:])
    assert n == h.size and np.all(bi // n == bj // n)
    for c in range(3):
        sel = bi // n == c
        assert dict(zip(zip(bi[sel] - c * n, bj[sel] - c * n), a[sel])) == ref
    # every copy's readout weighs the trained weights, onto its own unit
    w = np.asarray(bank.readout_synapses.w_ro[:])
    assert np.all(np.asarray(bank.readout_synapses.j[:]) == np.arange(3 * n) // n)
    assert np.allclose(w, 0.01)
    with pytest.raises(ConfigError, match="fitted"):
        build_attractor_bank(build_higher_order_circuit(config, rng=5, prefix="test_abank_u"), 2)


def test_the_planners_analog_input_is_the_attractors_readout():
    """Linked, the planning liquid's analog input is the attractor copy's readout, not the
    analytic target: a readout of zero weights (the unit decays from its start value) and one
    of positive weights give different inputs, and both differ from ``F0 exp(−k t)``. Copies
    told the same parameters share copy 0's readout."""
    from brian2 import StateMonitor, ms
    from circuits.higher_order import build_attractor_bank
    config = HigherOrderConfig(force_scale=40.0)
    inputs = {}
    for weight in (0.0, 0.02):
        tag = f"{int(weight * 100)}"
        circuit = _fitted_circuit(config, 5, f"test_link_ref{tag}", weight)
        att = build_attractor_bank(circuit, 2, prefix=f"test_link_a{tag}")
        planner = build_planner_bank(config, 2, rng=1, prefix=f"test_link_p{tag}")
        att.link(planner, f"test_link_a{tag}")
        mon = StateMonitor(planner.neurons, "u_an", record=[0, planner.size], dt=10 * ms,
                           name=f"test_link_mon{tag}")
        umon = StateMonitor(att.unit, "out", record=True, dt=10 * ms, name=f"test_link_u{tag}")
        net = Network(*att.objects, *planner.objects, mon, umon, name=f"test_link_net{tag}")
        att.start_trial([20.0, 30.0], [3.0, 5.0], 1, rng=0)
        planner.start_trial([20.0, 30.0], [3.0, 5.0], 1, net.t, rng=0)
        planner.set_som_labels([0, 1])
        net.run(0.3 * second, namespace={})
        u = np.asarray(mon.u_an)[:, 1:]
        # the planner reads each copy's own unit (one step later: the summed variable)
        assert np.allclose(u, np.clip(np.asarray(umon.out)[:, 1:], 0, 1.5), atol=0.02)
        inputs[weight] = u
        # copies told the same parameters read one attractor run (copy 0's)
        att.start_trial(25.0, 4.0, 1, rng=1)
        planner.start_trial(25.0, 4.0, 1, net.t, rng=1)
        n0 = len(umon.t)
        net.run(0.1 * second, namespace={})
        u = np.asarray(mon.u_an)[:, n0 + 1:]
        out0 = np.clip(np.asarray(umon.out)[0, n0 + 1:], 0, 1.5)
        assert np.allclose(u, out0[None], atol=0.02)
        if weight > 0:   # the units differ by their liquids' spikes; the planner reads one
            assert not np.allclose(np.asarray(umon.out)[1, n0 + 1:], out0, atol=0.02)
    t = np.arange(1, 30) * 0.01
    analytic = np.array([[20.0], [30.0]]) / 40.0 * np.exp(-np.array([[3.0], [5.0]]) * t)
    assert np.abs(inputs[0.0] - inputs[0.02]).max() > 0.05
    assert np.abs(inputs[0.02] - analytic).max() > 0.05
