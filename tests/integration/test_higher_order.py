"""The higher-order circuit in Brian2: the free-running attractor readout follows the desired force
(an untrained one does not), and the dorsal stream's readout beats a shuffled control (quick
sizes, numpy target)."""

import numpy as np
import pytest

from analysis.experiments.higher_order import (OBJECT_TARGETS, START, Rig, probe_attractor,
                                               score_dorsal, train_attractor,
                                               watch_demonstrations)
from circuits.higher_order import build_higher_order_circuit
from spiking_obs.motor.force import (DIRECTIONS, HigherOrderForce, ReferenceReachConfig,
                                      demonstrate)
from spiking_obs.motor.primitives import fit_primitives
from spiking_obs.substrate.readouts import nrmse

#: Free-running NRMSE bound of the 0.6 s probe (measured in docs/higher_order.md §6).
FREE_NRMSE_BOUND = 0.5


def test_fixed_names_and_ports():
    c = build_higher_order_circuit(rng=3)
    names = sorted(o.name for o in c.objects)
    assert names == sorted(["higher_order_neurons", "higher_order_inputs", "higher_order_dynamic",
                            "higher_order_input", "higher_order_unit",
                            "higher_order_readout_weights", "higher_order_analog"])
    assert c.attractor.size == c.planner.size == 125
    # the analog synapses reach disjoint push/pull halves of both liquids
    j = np.asarray(c.analog_synapses.j[:])
    assert len(np.unique(j)) == len(j)
    assert np.all((j < c.attractor.stop) == (np.asarray(c.analog_synapses.from_out[:]) == 0))


@pytest.fixture(scope="module")
def attractor_rig():
    import brian2

    brian2.prefs.codegen.target = "numpy"
    brian2.defaultclock.dt = 0.1 * brian2.ms
    rig = Rig(seed=1, trial_s=0.6, dorsal_config=False)
    # the probe's object label only (fig17 trains under every label: 4x the trials)
    train_attractor(rig, f0s=(6.0, 12.0, 18.0), decays=(3.0, 6.0), labels=(0,))
    return rig


def test_free_running_readout_follows_the_desired_force(attractor_rig):
    """Bounds from seed 1 of this set-up (0.6 s trials, trained under label 0 only): see the
    printed values in docs/higher_order.md §6."""
    res = probe_attractor(attractor_rig, [(14.0, 4.5)])
    free, desired = res["free"][0], res["desired"][0]
    # the loop runs on its own readout: the analog input *is* the fed-back readout
    gain = attractor_rig.config.loop_gain
    assert res["free_drive"][0][0] == pytest.approx(gain * 14.0 / 20.0, rel=0.05)
    # it follows the desired force block by block, descending from the start force
    assert nrmse(desired, free) < FREE_NRMSE_BOUND, (free, desired)
    assert free[-1] < 0.45 * free[0]
    assert nrmse(desired, res["forced"][0]) < 0.3


def test_an_untrained_readout_falls_to_zero_and_fails(attractor_rig):
    """The control: with the readout's weights zeroed the unit only relaxes from the start value
    to 0 (in ~τ_readout), which fails the bound the trained readout meets."""
    rig = attractor_rig
    w = np.asarray(rig.circuit.readout_synapses.w_ro[:]).copy()
    b = float(rig.circuit.unit.out_bias[0])
    try:
        rig.circuit.readout_synapses.w_ro = 0.0
        rig.circuit.unit.out_bias = 0.0
        res = probe_attractor(rig, [(14.0, 4.5)])
    finally:
        rig.circuit.readout_synapses.w_ro = w
        rig.circuit.unit.out_bias = b
    assert nrmse(res["desired"][0], res["free"][0]) > FREE_NRMSE_BOUND


def test_online_readout_is_the_fitted_ridge(attractor_rig):
    """Brian2's readout unit computes w·trace + b of the fitted readout (low-passed)."""
    import brian2

    rig = attractor_rig
    t0, st, tr = rig.run_trial(HigherOrderForce(10.0, 3.0, rig.config.direction), closed=False)
    w = np.asarray(rig.circuit.readout_synapses.w_ro[:])
    b = float(rig.circuit.unit.out_bias[0])
    offline = st["attractor"] @ w + b
    a = np.exp(-10 * brian2.ms / rig.config.tau_readout)     # 10 ms samples through the unit
    low = np.empty_like(offline)
    low[0] = tr["out"][0]
    for k in range(1, len(offline)):
        low[k] = a * low[k - 1] + (1 - a) * offline[k - 1]
    assert np.corrcoef(low[5:], tr["out"][5:])[0, 1] > 0.95


def test_dorsal_readout_beats_shuffled_control():
    """16 demonstrations toward one object: 4 directions × F0 (7, 16 N) × decay (2, 5 /s); one of
    each direction held out. The liquid readout's start-force vector beats a shuffled control
    (whole-path readout, issue #24 §4: error ratio to shuffled 0.34, 0.34 on seed 2's two splits,
    0.30, 0.33 on seed 3's; 0.57-0.85 with the per-sample MLP before)."""
    import brian2

    brian2.prefs.codegen.target = "numpy"
    prims = fit_primitives(rng=np.random.default_rng(0), n_samples=800, n_test=100)
    reach = ReferenceReachConfig(duration=0.6)
    demos = [demonstrate(prims, START, OBJECT_TARGETS[1], HigherOrderForce(f0, k, d), reach,
                         object_label=1)
             for d in DIRECTIONS for f0 in (7.0, 16.0) for k in (2.0, 5.0)]
    rig = Rig(seed=2, trial_s=0.6, config=False)
    rows = watch_demonstrations(rig, demos)
    test_ids = {0, 7, 9, 14}       # (up 7 2), (down 16 5), (left 7 5), (right 16 2)
    out = score_dorsal(demos, rows, [test_ids], 20.0, seed=2, n=rig.n)
    err = np.linalg.norm(out["dorsal_estimate"] - out["dorsal_truth"], axis=1).mean()
    shuffled = np.linalg.norm(out["dorsal_estimate_shuffled"] - out["dorsal_truth"],
                              axis=1).mean()
    assert err < 0.5 * shuffled, (err, shuffled)


def test_analog_input_is_the_teacher_then_the_fed_back_readout():
    """Every step the analog synapses set each targeted neuron's I_ext to g (inv + (1 − 2 inv) s):
    s the teacher f0 exp(−k (t − onset)) (attractor, loop open) or the loop gain times the
    clipped readout (attractor, loop closed), and the clipped readout for the planner; recomputed
    here in NumPy from the unit's recorded ``out`` (the unit's parameters are shared: one value
    per step for every synapse)."""
    import brian2
    from brian2 import Network, StateMonitor, ms

    from circuits.higher_order import DRIVE_CLIP, HigherOrderConfig
    from spiking_obs.substrate.liquid import LiquidConfig

    brian2.prefs.codegen.target = "numpy"
    small = LiquidConfig(shape=(3, 3, 3))
    c = build_higher_order_circuit(HigherOrderConfig(attractor=small, planner=small), rng=5)
    c.readout_synapses.w_ro = np.random.default_rng(0).normal(0.0, 0.3, c.attractor.size)
    syn = c.analog_synapses
    j, g = np.asarray(syn.j[:]), np.asarray(syn.g_an_[:])
    inv, from_out = np.asarray(syn.inv[:]), np.asarray(syn.from_out[:])
    rows = StateMonitor(c.substrate.neurons, "I_ext", record=j, name="ho_test_iext")
    unit = StateMonitor(c.unit, "out", record=0, name="ho_test_out")
    net = Network(*c.objects, rows, unit)
    f0, k, onset, gain = 0.6, 4.0, 5 * ms, c.config.loop_gain
    for closed in (False, True):
        c.start_trial(HigherOrderForce(f0 * c.config.force_scale, k, c.config.direction),
                      net.t + onset, closed=closed)
        t_on = float(net.t + onset)
        net.run(30 * ms, namespace={})
    t, out = np.asarray(unit.t_[:]), np.asarray(unit.out[0])
    # the monitors record at a step's start: I_ext then is what the step before computed
    t, out, i_ext = t[:-1], out[:-1], np.asarray(rows.I_ext_)[:, 1:]
    fed = np.clip(out, 0.0, DRIVE_CLIP)
    closed_now = t >= 30e-3 - 1e-9
    start = np.where(closed_now, t_on, t_on - 30e-3)
    teacher = f0 * np.exp(-k * (t - start)) * (t >= start - 1e-9)
    drive = np.where(closed_now, gain * fed, teacher)
    signal = np.where(from_out[:, None] == 1.0, fed[None], drive[None])
    expected = g[:, None] * (inv[:, None] + (1 - 2 * inv[:, None]) * signal)
    np.testing.assert_allclose(i_ext, expected, rtol=1e-9, atol=1e-15)
    assert np.ptp(drive[~closed_now]) > 0.1 and np.ptp(fed[closed_now]) > 0.01   # both move
