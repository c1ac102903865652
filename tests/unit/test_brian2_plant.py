"""The arm and the primitives' torque as Brian2 code against TwoLinkArm.step and PrimitiveSet."""

import numpy as np
import pytest
from brian2 import Clock, NeuronGroup, Network, StateMonitor, TimedArray, ms

from spiking_obs.engine import StandaloneBuild
from spiking_obs.errors import ConfigError
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.brian2_plant import (PLANT_EQUATIONS, build_plant, plant_values,
                                            primitive_values, primitive_variables, state_of,
                                            torque_code)
from spiking_obs.motor.primitives import fit_primitives

PERIOD = 10 * ms


def _torques(n, rng):
    """A torque sequence (N·m) held per period that moves the arm well across joint space:
    slow sinusoids with random phases plus a random jitter per period."""
    t = 0.01 * np.arange(n)[:, None]
    return (4.0 * np.sin(2 * np.pi * t / np.array([0.9, 0.6]) + rng.uniform(0, 6.3, 2))
            + rng.uniform(-0.5, 0.5, (n, 2)))


def _plant_network(arm, y0, torques):
    """The Brian2 plant under ``torques`` held per 10 ms period, and a monitor of each period's
    start."""
    ta1 = TimedArray(torques[:, 0], dt=PERIOD, name="test_tau1")
    ta2 = TimedArray(torques[:, 1], dt=PERIOD, name="test_tau2")
    clock = Clock(dt=PERIOD, name="test_control_clock")
    plant = build_plant(arm, name="test_plant", y0=y0, order=5,
                        namespace={"test_tau1": ta1, "test_tau2": ta2})
    plant.run_regularly("tau1 = test_tau1(t)\ntau2 = test_tau2(t)", clock=clock, when="start",
                        name="test_plant_torque")
    mon = StateMonitor(plant, ["q1", "q2", "w1", "w2", "hand_x", "hand_y"], record=0,
                       clock=clock, when="start", order=1, name="test_plant_monitor")
    return Network(plant, mon), mon, plant


def _recorded(mon):
    states = np.stack([mon.q1[0], mon.q2[0], mon.w1[0], mon.w2[0]], 1)
    return states, np.stack([mon.hand_x[0], mon.hand_y[0]], 1)


def _reference(arm, y0, torques):
    """TwoLinkArm.step (solve_ivp) under the same torques: the states at each period start."""
    ref = [y0]
    for tau in torques[:-1]:
        ref.append(arm.step(ref[-1], tau, 0.01))
    return np.array(ref)


def _check_against_reference(arm, y0, torques, mon, plant):
    states, hand = _recorded(mon)
    ref = _reference(arm, y0, torques)
    ref_hand = arm.forward_kinematics(ref[:, :2])
    travelled = np.hypot(*np.diff(ref_hand, axis=0).T).sum()
    assert travelled > 0.5                     # the arm really moved
    assert np.max(np.hypot(*(hand - ref_hand).T)) <= 1e-6
    assert np.max(np.abs(states - ref)) <= 1e-5
    final = arm.step(ref[-1], torques[-1], 0.01)
    assert np.allclose(state_of(plant), final, atol=1e-5)


def test_plant_matches_solve_ivp():
    """1.5 s of a torque sequence: the hand agrees with TwoLinkArm.step to 1e-6 m (joint and
    hand-space damping both on)."""
    arm = TwoLinkArm(endpoint_damping=2.0)
    y0 = np.array([1.2, -1.6, 0.0, 0.0])
    torques = _torques(150, np.random.default_rng(3))
    net, mon, plant = _plant_network(arm, y0, torques)
    net.run(len(torques) * PERIOD, namespace={})
    _check_against_reference(arm, y0, torques, mon, plant)


def test_plant_under_standalone_matches_solve_ivp():
    """The same under cpp_standalone (a build of its own: needs a C++ compiler)."""
    arm = TwoLinkArm(endpoint_damping=2.0)
    y0 = np.array([1.2, -1.6, 0.0, 0.0])
    torques = _torques(150, np.random.default_rng(3))
    with StandaloneBuild("test-plant") as build:
        net, mon, plant = _plant_network(arm, y0, torques)
        build.build(net, len(torques) * PERIOD)
        build.run()
        _check_against_reference(arm, y0, torques, mon, plant)


def test_torque_code_matches_primitive_set():
    """The Brian2 statements give PrimitiveSet.torque (and the hand damper) at random states."""
    arm = TwoLinkArm()
    prims = fit_primitives(arm, rng=np.random.default_rng(0), n_samples=400, n_test=10)
    rng = np.random.default_rng(1)
    n = 40
    q = rng.uniform(-np.pi, np.pi, (n, 2))
    w = rng.uniform(-2, 2, (n, 2))
    a = rng.uniform(-5, 5, (n, 4))
    model = PLANT_EQUATIONS + primitive_variables(prims) + "a0 : 1\na1 : 1\na2 : 1\na3 : 1\n"
    group = NeuronGroup(n, model, method="rk4", name="test_torque_group", namespace={})
    for key, value in {**plant_values(arm), **primitive_values(prims)}.items():
        setattr(group, key, value)
    group.q1, group.q2, group.w1, group.w2 = q[:, 0], q[:, 1], w[:, 0], w[:, 1]
    group.a0, group.a1, group.a2, group.a3 = a.T
    group.run_regularly(torque_code(prims, ["a0", "a1", "a2", "a3"], damping="7.5"),
                        when="start", name="test_torque_code")
    group.active = True
    net = Network(group)
    net.run(0.1 * ms, namespace={})
    for r in range(n):
        jac = arm.jacobian(q[r])
        want = prims.torque(q[r], a[r]) - 7.5 * jac.T @ (jac @ w[r])
        got = [group.tau1[r], group.tau2[r]]
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9)


def test_torque_code_refuses_wrong_activations():
    prims = fit_primitives(rng=np.random.default_rng(0), n_samples=200, n_test=10)
    with pytest.raises(ConfigError, match="4 Brian2 expressions"):
        torque_code(prims, ["a0", "a1"])
    with pytest.raises(ConfigError, match="PrimitiveSet"):
        torque_code(None, ["a0"] * 4)


def test_plant_values_refuses_other_plants():
    with pytest.raises(ConfigError, match="TwoLinkArm"):
        plant_values(object())
