"""A linear readout learns functions of analog inputs from a 125-neuron liquid (docs/model.md §3, §7).

Two smooth random signals u1, u2 in [0, 1] (changed every 10 ms) drive a 5×5×5 liquid of the
substrate as analog currents, each into a random half of its neurons. The liquid state (spikes
filtered by exp(-t/30 ms), sampled every 10 ms) is computed offline from the spike monitor; ridge
readouts are trained on the first 6 s and tested on the last 2 s on

* the difference u1 - u2 (the hand/object distance readout of Fig 15), and
* u1 delayed by 50 ms (fading memory).

Numbers measured with these seeds (numpy target): difference NRMSE 0.23 per 10 ms sample, 0.12 on
100 ms block averages; delayed input 0.36; across three structure/signal seeds 0.22–0.26 and
0.24–0.36. A readout trained on time-shuffled targets gives NRMSE ≈ 1, the chance level.
"""

import numpy as np
from brian2 import Network, StateMonitor, ms, nA, network_operation, second

from spiking_obs.substrate.liquid import LiquidConfig, SubstrateBuilder
from spiking_obs.substrate.readouts import (LinearReadout, block_average, liquid_states_from_monitor,
                                  nrmse)

DURATION = 8.0  # s
PERIOD = 100  # steps of 0.1 ms between input updates (10 ms)
TRAIN = 600  # samples (6 s) for training, the rest for testing
DELAY = 5  # samples: 50 ms


def smooth_signal(rng, n):
    """Sum of four sinusoids (0.3–2 Hz, random phases) sampled every 10 ms, scaled to [0, 1]."""
    t = np.arange(n) * 0.01
    f = rng.uniform(0.3, 2.0, 4)
    phase = rng.uniform(0, 2 * np.pi, 4)
    s = np.sin(2 * np.pi * f[:, None] * t + phase[:, None]).sum(axis=0)
    return (s - s.min()) / (s.max() - s.min())


def test_linear_readout_learns_difference_and_delay_of_analog_inputs():
    n = int(round(DURATION / 0.01))
    rng = np.random.default_rng(7)
    u1, u2 = smooth_signal(rng, n), smooth_signal(rng, n)

    builder = SubstrateBuilder("readout_it", rng=3)
    builder.add_liquid("liq", LiquidConfig(shape=(5, 5, 5)))
    builder.add_analog_input("u1", "liq", gain=2 * nA, fraction=0.5)
    builder.add_analog_input("u2", "liq", gain=2 * nA, fraction=0.5)
    sub = builder.build()
    in1, in2 = sub.input("u1"), sub.input("u2")
    step = [0]

    # on the default clock with a step counter (a clock of its own costs every step)
    @network_operation(name="readout_it_drive")
    def drive():
        k, r = divmod(step[0], PERIOD)
        if r == 0 and k < n:
            in1.set_value(u1[k])
            in2.set_value(u2[k])
        step[0] += 1

    spikes = sub.spike_monitor()
    online = StateMonitor(sub.neurons, "trace", record=sub["liq"].indices, dt=10 * ms,
                          when="end", name="readout_it_trace")
    Network(sub.objects, spikes, drive, online).run(DURATION * second, namespace={})

    times, states = liquid_states_from_monitor(spikes, neurons=sub["liq"])
    assert states.shape == (n, 125)
    # the offline state is the model's own online trace, recorded after the resets
    np.testing.assert_allclose(states, online.trace.T, rtol=1e-9, atol=1e-9)
    rate = spikes.num_spikes / (125 * DURATION)
    assert 2 < rate < 100, f"liquid rate {rate:.1f} Hz out of a working range"

    # the state at sample j has seen the input value set at sample j-1 for a full 10 ms
    idx = np.arange(n)
    train = (idx >= 20) & (idx < TRAIN)  # skip the onset transient
    test = idx >= TRAIN

    target = np.r_[np.nan, (u1 - u2)[:-1]]
    ro = LinearReadout(alpha=10.0).fit(states[train], target[train])
    err = ro.nrmse(states[test], target[test])
    err_block = nrmse(block_average(target[test], drop_partial=True), block_average(ro.predict(states[test]), drop_partial=True))
    print(f"difference: NRMSE {err:.3f} (10 ms), {err_block:.3f} (100 ms blocks)")
    assert err < 0.4
    assert err_block < err

    delayed = np.r_[np.full(1 + DELAY, np.nan), u1[: n - 1 - DELAY]]
    ro_d = LinearReadout(alpha=10.0).fit(states[train], delayed[train])
    err_d = ro_d.nrmse(states[test], delayed[test])
    print(f"u1 delayed 50 ms: NRMSE {err_d:.3f}")
    assert err_d < 0.5

    # control: the same readout cannot learn a target unrelated to the liquid's input
    shuffled = np.random.default_rng(0).permutation(target[train])
    ro_s = LinearReadout(alpha=10.0).fit(states[train], shuffled)
    err_s = ro_s.nrmse(states[test], target[test])
    print(f"shuffled-target control: NRMSE {err_s:.3f}")
    assert err_s > 0.9
    # weights copied as an online readout would use them give the same output
    np.testing.assert_allclose(states[test] @ ro.weights + ro.bias, ro.predict(states[test]))
