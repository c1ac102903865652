"""The hand/object distance LSM learns subtraction (docs/model.md §7, paper §5.4).

A 100-neuron liquid receives hand and target positions as analog currents; its ridge readout,
trained on 8 s of reach-like signals, must give ``target - hand`` on 4 s it has not seen with an
NRMSE bound, beat a readout trained on time-shuffled targets, and match, in the network, what the
fitted weights give offline.
"""

import numpy as np
import pytest
from brian2 import Network, NetworkOperation, StateMonitor, ms, second

from circuits.distance import (DistanceConfig, build_distance_circuit, distance_training_signals,
                               fit_distance_readout)
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import LiquidConfig
from spiking_obs.substrate.equations import DynamicSynapseConfig
from spiking_obs.substrate.readouts import LinearReadout, block_average, nrmse

SMALL = DistanceConfig(liquid=LiquidConfig(shape=(5, 5, 4),
                                           synapses=DynamicSynapseConfig(weight_scale=0.25)))
TRAIN_S, TEST_S = 8.0, 4.0


def _drive(circuit, hand, target):
    """Run the circuit on the signals; return the states sampled at each 10 ms write."""
    states = np.zeros((len(hand), circuit.n_neurons))
    step = [0]

    def tick(t):
        k, r = divmod(step[0], 100)
        step[0] += 1
        if r == 0 and k < len(hand):
            states[k] = circuit.states_now()
            circuit.set_positions(hand[k], target[k])

    op = NetworkOperation(tick, dt=None, when="start", name="test_distance_drive")
    mon = StateMonitor(circuit.readout, "out", record=[0, 2], dt=10 * ms, name="test_distance_out")
    net = Network(*circuit.objects, op, mon)
    return net, mon, states


def test_readout_learns_subtraction_on_held_out_signals():
    circuit = build_distance_circuit(SMALL, rng=2)
    hand, target = distance_training_signals(TRAIN_S + TEST_S, np.random.default_rng(4))
    net, mon, states = _drive(circuit, hand, target)
    net.run(TRAIN_S * second, namespace={})
    n = int(TRAIN_S / 0.01)
    ro = fit_distance_readout(states[:n], hand[:n], target[:n], alpha=1.0)
    circuit.set_weights(ro.weights, ro.bias)
    net.run(TEST_S * second, namespace={})

    truth = (target - hand)[n:-1]
    pred = ro.predict(states[n + 1:])
    err10 = nrmse(truth, pred)
    err100 = nrmse(block_average(truth, drop_partial=True), block_average(pred, drop_partial=True))
    print("NRMSE 10 ms", err10, "100 ms", err100)
    # measured at this seed (numpy): 10 ms 0.40 / 0.47, 100 ms 0.23 / 0.34 (dx / dy). Other
    # liquid/signal seeds of this 100-neuron liquid give 0.48–0.51 (dx) and 0.85–1.00 (dy) at
    # 10 ms, 0.28–0.35 / 0.43–0.70 at 100 ms: y is the weak axis; the bounds are for this seed
    assert np.all(err10 < 0.55)
    assert np.all(err100 < 0.4)
    assert np.all(err100 < err10)
    # chance level: the same liquid cannot learn targets shuffled in time
    shuffled = np.random.default_rng(0).permutation((target - hand)[:n - 1])
    control = LinearReadout(alpha=1.0).fit(states[1:n], shuffled)
    assert np.all(nrmse(truth, control.predict(states[n + 1:])) > 0.9)
    # the in-network readout units (20 ms membrane) follow the offline prediction
    online = np.asarray(mon.out[:, n + 1:]).T        # (samples, [dx, dy])
    a = np.exp(-10 / 20)
    ref = np.empty_like(pred)
    ref[0] = online[0]
    for k in range(1, len(pred)):
        ref[k] = a * ref[k - 1] + (1 - a) * pred[k]
    assert np.corrcoef(online[20:, 0], ref[20:, 0])[0, 1] > 0.9
    assert np.corrcoef(online[20:, 1], ref[20:, 1])[0, 1] > 0.9
    np.testing.assert_allclose(circuit.weights()[0], ro.weights)
    # weighting the samples near the target (near_weight) trades error far from it for error
    # near it, where the hand stops (held out, |target - hand| < 5 cm against > 20 cm)
    near = fit_distance_readout(states[:n], hand[:n], target[:n], alpha=1.0, near_weight=0.05)
    close, far = np.hypot(*truth.T) < 0.05, np.hypot(*truth.T) > 0.2
    err_plain, err_near = pred - truth, near.predict(states[n + 1:]) - truth
    print("near-target RMSE plain / weighted", rmse_of(err_plain[close]), rmse_of(err_near[close]),
          "far", rmse_of(err_plain[far]), rmse_of(err_near[far]))
    assert rmse_of(err_near[close]) < 0.9 * rmse_of(err_plain[close])
    assert rmse_of(err_near[far]) > rmse_of(err_plain[far])
    with pytest.raises(ConfigError, match="near_weight"):
        fit_distance_readout(states[:n], hand[:n], target[:n], near_weight=0.0)


def rmse_of(err) -> float:
    """Root mean square length of error vectors (m)."""
    return float(np.sqrt((np.asarray(err) ** 2).sum(axis=1).mean()))


def test_rectified_units_and_bad_inputs():
    circuit = build_distance_circuit(SMALL, rng=2)
    w = np.zeros((circuit.n_neurons, 2))
    circuit.set_weights(w, [0.2, -0.7])
    Network(*circuit.objects).run(200 * ms, namespace={})
    # the units relax to ±bias through their 20 ms membrane; features are rectified, clipped
    np.testing.assert_allclose(circuit.output(), [0.2, -0.7], atol=1e-3)
    np.testing.assert_allclose(circuit.features(), [0.4, 0.0, 0.0, 1.0, 1.0], atol=2e-3)
    with pytest.raises(ConfigError, match="set_weights"):
        circuit.set_weights(np.zeros((3, 2)), [0, 0])
    with pytest.raises(ConfigError, match="bounds"):
        DistanceConfig(bounds=((1.0, -1.0), (0.0, 1.0)))
    with pytest.raises(ConfigError, match="input_gain"):
        DistanceConfig(input_gain=4.0)
    with pytest.raises(ConfigError, match="near_weight"):
        DistanceConfig(near_weight=-0.05)


def test_readout_on_a_control_clock_is_the_exact_low_pass_of_the_sampled_state():
    """With ``clock`` the readout units run once per period: their output is the analytic
    solution of the 20 ms membrane driven by the liquid state sampled at each period,
    ``out_k = a out_(k-1) + (1 - a)(W · trace_k + b)``, ``a = exp(-10 ms / 20 ms)``."""
    from brian2 import Clock

    clock = Clock(dt=10 * ms, name="test_distance_clock")
    circuit = build_distance_circuit(SMALL, rng=2, clock=clock)
    rng = np.random.default_rng(1)
    w = rng.normal(0, 0.05, (circuit.n_neurons, 2))
    circuit.set_weights(w, [0.1, -0.2])
    circuit.set_positions((0.0, 1.0), (0.3, 1.2))
    mon = StateMonitor(circuit.readout, "out", record=[0, 2], clock=clock, when="start",
                       name="test_distance_clocked_out")
    tr = StateMonitor(circuit.substrate.neurons, "trace", record=True, clock=clock,
                      when="start", name="test_distance_clocked_trace")
    Network(*circuit.objects, mon, tr).run(300 * ms, namespace={})
    assert circuit.readout.clock is clock and circuit.readout_synapses.clock is clock
    states = np.asarray(tr.trace).T[:, circuit.liquid.slice]
    out = np.asarray(mon.out).T
    drive = states @ w + np.array([0.1, -0.2])
    a = np.exp(-10 / 20)
    np.testing.assert_allclose(out[1:], a * out[:-1] + (1 - a) * drive[:-1], rtol=1e-9,
                               atol=1e-12)
    assert np.ptp(drive[5:], axis=0).min() > 0      # the liquid state does vary
