"""The Brian2↔arm bridge: causal zero-order hold, state written back, covert mode, clear errors."""

import numpy as np
import pytest
from brian2 import NeuronGroup, Network, StateMonitor, Synapses, ms, mV, nA, Mohm

from spiking_obs.motor.coupling import ArmBridge
from spiking_obs.errors import ConfigError, PlantError
from spiking_obs.motor.arm import TwoLinkArm

Y0 = np.array([0.3, 1.2, 0.0, 0.0])


def motor_group():
    return NeuronGroup(1, "tau1 : 1\ntau2 : 1", name="motor", namespace={})


def test_bridge_matches_direct_integration_with_held_torque():
    """Bridge trajectory == an independent loop of arm.step with the torques it recorded."""
    arm = TwoLinkArm()
    motor = motor_group()
    # torque changes inside the run: ramp written by a run_regularly at a different phase
    # the torque changes inside the run: a ramp updated every 1 ms at the *end* of a step, so the
    # bridge (at the start of the step at t) reads the value computed at t - 1 ms
    motor.run_regularly("tau1 = 0.2 + 0.5*sin(2*pi*t/(80*ms))\ntau2 = -0.1", dt=1 * ms,
                        when="end", name="motor_ramp")
    bridge = ArmBridge(arm, torque=(motor, ("tau1", "tau2")), y0=Y0)
    Network(motor, bridge.operation, *motor.contained_objects).run(100 * ms, namespace={})
    h = bridge.history()
    np.testing.assert_allclose(h["t"], np.arange(10) * 0.01, atol=1e-12)
    y = Y0.copy()
    for k in range(10):
        np.testing.assert_allclose(h["y"][k], y, rtol=0, atol=1e-12)
        y = arm.step(y, h["tau"][k], 0.01)
    np.testing.assert_allclose(bridge.state, y, atol=1e-12)
    expected_tau1 = 0.2 + 0.5 * np.sin(2 * np.pi * (h["t"] - 1e-3) / 0.08)
    np.testing.assert_allclose(h["tau"][1:, 0], expected_tau1[1:], atol=1e-9)
    np.testing.assert_allclose(h["hand"], arm.forward_kinematics(h["y"][:, :2]))


def test_state_is_written_into_brian2_variables_for_encoders():
    arm = TwoLinkArm()
    motor = motor_group()
    motor.tau1 = 0.4
    sense = NeuronGroup(1, "q1 : 1\nq2 : 1", name="sense", namespace={})

    def write(t, y):
        sense.q1 = y[0]
        sense.q2 = y[1]

    bridge = ArmBridge(arm, torque=(motor, ("tau1", "tau2")), outputs=[write], y0=Y0)
    mon = StateMonitor(sense, ["q1", "q2"], record=0, dt=10 * ms, when="end", name="sense_mon")
    Network(motor, sense, bridge.operation, mon).run(50 * ms, namespace={})
    np.testing.assert_allclose(mon.q1[0], bridge.history()["y"][:, 0], atol=1e-12)
    assert mon.q1[0][-1] > Y0[0]  # positive shoulder torque turns the shoulder forward


def test_small_spiking_network_drives_the_arm():
    """Two LIF pools spike into two leaky motor units whose values are the joint torques."""
    eqs = "dv/dt = (-v + R*I)/(30*ms) : volt (unless refractory)\nI : amp"
    pools = NeuronGroup(20, eqs, threshold="v > 15*mV", reset="v = 13.5*mV", refractory=3 * ms,
                        method="exact", name="pools", namespace={"R": 1 * Mohm, "mV": mV, "ms": ms})
    pools.I[:10] = 20 * nA   # pool 0 fires, pool 1 is silent
    pools.I[10:] = 0 * nA
    motor = NeuronGroup(1, "dtau1/dt = -tau1/(50*ms) : 1\ndtau2/dt = -tau2/(50*ms) : 1",
                        method="exact", name="motor", namespace={"ms": ms})
    syn = Synapses(pools, motor, "pool : integer (constant)",
                   on_pre={"p0": "tau1_post += 0.05*(pool == 0)", "p1": "tau2_post += 0.05*(pool == 1)"},
                   name="pool_to_motor")
    syn.connect()
    syn.pool = "i // 10"
    arm = TwoLinkArm()
    bridge = ArmBridge(arm, torque=(motor, ("tau1", "tau2")), y0=Y0)
    Network(pools, motor, syn, bridge.operation).run(300 * ms, namespace={})
    h = bridge.history()
    assert h["tau"][-1, 0] > 1.0 and h["tau"][-1, 1] == 0.0
    assert bridge.state[0] - Y0[0] > 0.02          # shoulder driven forward
    # the elbow only moves through coupling; it is not driven in the shoulder's direction alone
    assert np.all(np.isfinite(bridge.state))


def test_frozen_bridge_records_torques_but_arm_stays_still():
    motor = motor_group()
    motor.tau1 = 1.0
    bridge = ArmBridge(TwoLinkArm(), torque=(motor, ("tau1", "tau2")), y0=Y0, frozen=True)
    Network(motor, bridge.operation).run(50 * ms, namespace={})
    h = bridge.history()
    assert np.all(h["tau"][:, 0] == 1.0)
    np.testing.assert_array_equal(h["y"], np.tile(Y0, (5, 1)))
    np.testing.assert_array_equal(bridge.state, Y0)


def test_reset_restarts_counter_and_history():
    motor = motor_group()
    motor.tau1 = 0.3
    bridge = ArmBridge(TwoLinkArm(), torque=(motor, ("tau1", "tau2")), y0=Y0)
    net = Network(motor, bridge.operation)
    net.run(30 * ms, namespace={})
    bridge.reset()
    np.testing.assert_array_equal(bridge.state, Y0)
    assert bridge.history()["t"].size == 0
    net.run(20 * ms, namespace={})
    assert bridge.history()["t"].size == 2


def test_bad_inputs_raise_clear_errors():
    arm = TwoLinkArm()
    motor = motor_group()
    with pytest.raises(ConfigError, match="must accept \\(t, y\\)"):
        ArmBridge(arm, torque=lambda: (0, 0))
    with pytest.raises(ConfigError, match="no variable\\(s\\) \\['nope'\\]"):
        ArmBridge(arm, torque=(motor, ("tau1", "nope")))
    with pytest.raises(ConfigError, match="ArmBridge.period"):
        ArmBridge(arm, torque=(motor, ("tau1", "tau2")), period=-1 * ms)
    with pytest.raises(ConfigError, match="ArmBridge.period"):
        ArmBridge(arm, torque=(motor, ("tau1", "tau2")), period=10 * mV)
    with pytest.raises(PlantError, match="finite"):
        ArmBridge(arm, torque=(motor, ("tau1", "tau2")), y0=[0, np.nan, 0, 0])
    # a period that is not a multiple of dt is caught when the clock is known
    bridge = ArmBridge(arm, torque=(motor, ("tau1", "tau2")), period=10.05 * ms)
    with pytest.raises(ConfigError, match="multiple of dt"):
        Network(motor, bridge.operation).run(1 * ms, namespace={})
    # a NaN torque from the network is a PlantError, not a silent NaN state
    bridge = ArmBridge(arm, torque=lambda t, y: (np.nan, 0.0), name="arm_bridge_nan")
    with pytest.raises(PlantError, match="2 finite joint torques"):
        Network(bridge.operation).run(1 * ms, namespace={})


@pytest.mark.parametrize("deferred", [False, True])
def test_bridge_on_a_control_clock_applies_the_decision_of_its_period(deferred):
    """On a given clock the bridge runs once per tick. Deferred, the torque of each period is
    what the network computed in that period (after the bridge wrote the state); otherwise the
    value from the period before. Either way the arm follows arm.step with those torques."""
    from brian2 import Clock

    clock = Clock(dt=10 * ms, name="test_control_clock")
    motor = NeuronGroup(1, "tau1 : 1\ntau2 : 1\nk : 1", clock=clock, name="motor_clocked",
                        namespace={})
    # the network's "decision" of each period: written in the groups slot of the tick
    motor.run_regularly("k += 1\ntau1 = 0.05*k\ntau2 = -0.02*k", when="groups",
                        name="motor_decide")
    arm = TwoLinkArm()
    bridge = ArmBridge(arm, torque=(motor, ("tau1", "tau2")), clock=clock, deferred=deferred,
                       y0=Y0, name="bridge_clocked")
    Network(motor, bridge.operation, *motor.contained_objects).run(100 * ms, namespace={})
    h = bridge.history()
    n = len(h["t"])
    assert n == (9 if deferred else 10)           # deferred: the last period is still pending
    k = np.arange(1, n + 1) if deferred else np.arange(n)
    np.testing.assert_allclose(h["tau"][:, 0], 0.05 * k, atol=1e-12)
    y = Y0.copy()
    for tau in h["tau"]:
        y = arm.step(y, tau, 0.01)
    np.testing.assert_allclose(bridge.state, y, atol=1e-12)
