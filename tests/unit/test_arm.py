"""The two-link arm against physics (energy, power balance) and an independent Lagrangian."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from spiking_obs.errors import ConfigError, PlantError, UnreachableTargetError
from spiking_obs.motor.arm import TwoLinkArm

angles = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)
speeds = st.floats(-5.0, 5.0, allow_nan=False)


# ---------------------------------------------------------------- an independent reference model
class LagrangianArm:
    """Dynamics from the kinetic energy of the two centres of mass, by finite differences only.

    Nothing here is taken from the closed form in the package: the kinetic energy is built from the
    CoM positions (differentiated along q̇ by the complex step) and the link spins, and the
    Euler-Lagrange equations are assembled numerically.
    """

    def __init__(self, l1, lc1, lc2, m1, m2, I1, I2, B):
        self.l1, self.lc1, self.lc2 = l1, lc1, lc2
        self.m1, self.m2, self.I1, self.I2 = m1, m2, I1, I2
        self.B = np.asarray(B, dtype=float) * (np.eye(2) if np.ndim(B) == 0 else 1)

    def com(self, q):
        q1, q12 = q[0], q[0] + q[1]
        p1 = self.lc1 * np.array([np.cos(q1), np.sin(q1)])
        p2 = self.l1 * np.array([np.cos(q1), np.sin(q1)]) + self.lc2 * np.array(
            [np.cos(q12), np.sin(q12)])
        return p1, p2

    def kinetic(self, q, dq, eps=1e-30):
        # CoM velocities v = dp/dq . dq by the complex step (exact to rounding, no cancellation)
        q, dq = np.asarray(q, float), np.asarray(dq, float)
        a1, a2 = self.com(q + 1j * eps * dq)
        v1, v2 = a1.imag / eps, a2.imag / eps
        w1, w2 = dq[0], dq[0] + dq[1]
        return 0.5 * (self.m1 * v1 @ v1 + self.m2 * v2 @ v2 + self.I1 * w1**2 + self.I2 * w2**2)

    def mass(self, q):
        # T is exactly quadratic in dq, so M follows from T at unit velocities (polarisation)
        e = np.eye(2)
        M = np.empty((2, 2))
        for i in range(2):
            M[i, i] = 2 * self.kinetic(q, e[i])
        M[0, 1] = M[1, 0] = self.kinetic(q, e[0] + e[1]) - 0.5 * (M[0, 0] + M[1, 1])
        return M

    def qdd(self, q, dq, tau, h=1e-5):
        q, dq = np.asarray(q, float), np.asarray(dq, float)
        Mdot = (self.mass(q + h * dq) - self.mass(q - h * dq)) / (2 * h)
        dTdq = np.array([(self.kinetic(q + h * e, dq) - self.kinetic(q - h * e, dq)) / (2 * h)
                         for e in np.eye(2)])
        rhs = np.asarray(tau, float) - self.B @ dq - Mdot @ dq + dTdq
        return np.linalg.solve(self.mass(q), rhs)


@pytest.mark.parametrize("params", [
    dict(),
    dict(l1=0.7, l2=1.3, m1=2.0, m2=0.6, lc1=0.3, lc2=0.9, I1=0.05, I2=0.02, damping=0.7),
])
def test_dynamics_match_independent_lagrangian(params):
    arm = TwoLinkArm(**params)
    p = dict(l1=1.0, lc1=0.5, lc2=0.5, m1=1.0, m2=1.0, I1=0.0, I2=0.0, damping=arm.damping)
    p.update({k: v for k, v in params.items() if k in p})
    ref = LagrangianArm(p["l1"], p["lc1"], p["lc2"], p["m1"], p["m2"], p["I1"], p["I2"],
                        arm.damping)
    rng = np.random.default_rng(1)
    for _ in range(25):
        q = rng.uniform(-math.pi, math.pi, 2)
        dq = rng.uniform(-3, 3, 2)
        tau = rng.uniform(-2, 2, 2)
        got = np.asarray(arm.dynamics(0.0, np.r_[q, dq], tau))
        np.testing.assert_allclose(got[:2], dq)
        np.testing.assert_allclose(got[2:], ref.qdd(q, dq, tau), rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose(arm.mass_matrix(q), ref.mass(q), rtol=1e-7, atol=1e-8)


def test_coriolis_vector_matches_lagrangian_terms():
    # C(q, dq) dq = Mdot dq - dT/dq, the velocity-product terms of the Euler-Lagrange equation
    arm = TwoLinkArm(damping=0.0)
    ref = LagrangianArm(1.0, 0.5, 0.5, 1.0, 1.0, 0.0, 0.0, 0.0)
    q, dq = np.array([0.4, -1.1]), np.array([1.3, -0.7])
    expected = arm.mass_matrix(q) @ ref.qdd(q, dq, np.zeros(2))
    np.testing.assert_allclose(-arm.coriolis(q, dq), expected, rtol=1e-5, atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(q1=angles, q2=angles)
def test_mass_matrix_symmetric_positive_definite(q1, q2):
    M = TwoLinkArm().mass_matrix([q1, q2])
    np.testing.assert_allclose(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0


def test_vectorised_over_leading_axes():
    arm = TwoLinkArm()
    rng = np.random.default_rng(2)
    q = rng.uniform(-3, 3, (4, 5, 2))
    dq = rng.uniform(-1, 1, (4, 5, 2))
    assert arm.mass_matrix(q).shape == (4, 5, 2, 2)
    assert arm.jacobian(q).shape == (4, 5, 2, 2)
    assert arm.forward_kinematics(q).shape == (4, 5, 2)
    assert arm.coriolis(q, dq).shape == (4, 5, 2)
    assert arm.energy(np.concatenate([q, dq], -1)).shape == (4, 5)
    np.testing.assert_allclose(arm.mass_matrix(q)[2, 3], arm.mass_matrix(q[2, 3]))


def test_one_configuration_agrees_with_the_vectorised_kinematics():
    """One configuration (the bridge's case, computed in float math) against the array code."""
    arm = TwoLinkArm(l1=0.9, l2=1.2)
    q = np.random.default_rng(4).uniform(-7, 7, (200, 2))
    elbows, hands = arm.joint_positions(q)
    jacobians = arm.jacobian(q)
    for k in range(len(q)):
        elbow, hand = arm.joint_positions(q[k])
        assert elbow.shape == hand.shape == (2,) and arm.jacobian(q[k]).shape == (2, 2)
        np.testing.assert_allclose(elbow, elbows[k], rtol=0, atol=1e-14)
        np.testing.assert_allclose(hand, hands[k], rtol=0, atol=1e-14)
        np.testing.assert_allclose(arm.forward_kinematics(list(q[k])), hands[k], rtol=0,
                                   atol=1e-14)
        np.testing.assert_allclose(arm.jacobian(q[k]), jacobians[k], rtol=0, atol=1e-14)


def _integrate(arm, y0, tau, t_end, n):
    ts = np.linspace(0, t_end, n)
    sol = solve_ivp(arm.dynamics, (0, t_end), y0, args=(tau,), t_eval=ts, rtol=1e-10, atol=1e-12)
    assert sol.success
    return ts, sol.y.T


def test_energy_conserved_without_torque_or_damping():
    arm = TwoLinkArm(damping=0.0)
    y = np.array([0.3, 1.9, 2.0, -3.0])
    e0 = arm.energy(y)
    energies = [e0]
    for _ in range(300):  # 3 s through the package's own step()
        y = arm.step(y, (0.0, 0.0))
        energies.append(arm.energy(y))
    drift = np.max(np.abs(np.array(energies) - e0)) / e0
    assert drift < 1e-6
    assert np.ptp(y[:2]) > 0  # it did move


def test_energy_decreases_monotonically_with_damping():
    arm = TwoLinkArm(damping=0.5)
    _, ys = _integrate(arm, np.array([0.3, 1.0, 2.0, -3.0]), (0.0, 0.0), 3.0, 301)
    e = arm.energy(ys)
    assert np.all(np.diff(e) < 0)
    assert e[-1] < 0.5 * e[0]


def test_power_balance():
    # dE/dt = tau . dq - dq^T B dq, checked by differentiating E along a solution numerically
    B = np.array([[0.8, 0.2], [0.2, 0.5]])
    arm = TwoLinkArm(damping=B)
    tau = np.array([0.7, -0.4])
    ts, ys = _integrate(arm, np.array([-0.5, 0.8, 1.0, 0.5]), tau, 1.0, 2001)
    e = arm.energy(ys)
    dedt = np.gradient(e, ts)
    dq = ys[:, 2:]
    power = dq @ tau - np.einsum("ni,ij,nj->n", dq, B, dq)
    np.testing.assert_allclose(dedt[5:-5], power[5:-5], atol=1e-4 * np.abs(power).max())


@pytest.mark.parametrize("elbow_up", [True, False])
def test_fk_ik_round_trip(elbow_up):
    arm = TwoLinkArm(l1=1.0, l2=0.8)
    rng = np.random.default_rng(3)
    r = rng.uniform(0.25, 1.75, 200)
    th = rng.uniform(-math.pi, math.pi, 200)
    xy = np.stack([r * np.cos(th), r * np.sin(th)], -1)
    q = arm.inverse_kinematics(xy, elbow_up=elbow_up)
    np.testing.assert_allclose(arm.forward_kinematics(q), xy, atol=1e-10)
    assert np.all(q[:, 1] <= 0) if elbow_up else np.all(q[:, 1] >= 0)
    # the two branches are mirror images through the shoulder-hand line
    other = arm.inverse_kinematics(xy, elbow_up=not elbow_up)
    np.testing.assert_allclose(other[:, 1], -q[:, 1], atol=1e-12)


def test_elbow_up_puts_elbow_above_line_to_target_on_x_axis():
    arm = TwoLinkArm()
    elbow, hand = arm.joint_positions(arm.inverse_kinematics([1.2, 0.0], elbow_up=True))
    assert elbow[1] > 0 and hand[1] == pytest.approx(0, abs=1e-12)
    np.testing.assert_allclose(np.hypot(*elbow), 1.0)


def test_jacobian_matches_finite_differences_of_fk():
    arm = TwoLinkArm(l1=0.9, l2=1.1)
    rng = np.random.default_rng(4)
    h = 1e-6
    for q in rng.uniform(-math.pi, math.pi, (20, 2)):
        fd = np.stack([(arm.forward_kinematics(q + h * e) - arm.forward_kinematics(q - h * e))
                       / (2 * h) for e in np.eye(2)], -1)
        np.testing.assert_allclose(arm.jacobian(q), fd, atol=1e-8)


def test_reachable_radii_and_unreachable_target():
    arm = TwoLinkArm(l1=1.0, l2=0.6)
    assert arm.reachable_radii == pytest.approx((0.4, 1.6))
    with pytest.raises(UnreachableTargetError, match=r"0\.4.*1\.6"):
        arm.inverse_kinematics([1.7, 0.0])
    with pytest.raises(UnreachableTargetError):
        arm.inverse_kinematics([[1.0, 0.0], [0.1, 0.1]])  # inside the hole
    with pytest.raises(UnreachableTargetError):
        arm.inverse_kinematics([np.nan, 0.0])
    q = arm.inverse_kinematics([1.6, 0.0])  # the boundary itself is reachable
    np.testing.assert_allclose(arm.forward_kinematics(q), [1.6, 0.0], atol=1e-12)


def test_step_matches_tight_reference_integration():
    arm = TwoLinkArm()
    y0 = np.array([0.2, 1.3, -0.5, 1.0])
    tau = np.array([0.9, -0.6])
    y = y0
    for _ in range(50):
        y = arm.step(y, tau, dt=0.01)
    _, ref = _integrate(arm, y0, tau, 0.5, 2)
    np.testing.assert_allclose(y, ref[-1], atol=1e-6)


@pytest.mark.parametrize("kwargs,name", [
    (dict(l1=0.0), "l1"), (dict(l2=-1.0), "l2"), (dict(m1=0.0), "m1"), (dict(m2=-2), "m2"),
    (dict(lc1=0.0), "lc1"), (dict(lc2=-0.1), "lc2"), (dict(I1=-0.1), "I1"), (dict(I2=-1), "I2"),
    (dict(damping=-0.1), "damping"), (dict(damping=[[1.0, 0.0], [0.0, -1.0]]), "damping"),
    (dict(damping=[[1.0, 0.5], [0.0, 1.0]]), "damping"), (dict(damping=[1.0, 2.0, 3.0]), "damping"),
    (dict(l1=float("nan")), "l1"),
])
def test_bad_parameters_raise_config_error(kwargs, name):
    with pytest.raises(ConfigError, match=f"TwoLinkArm.{name}"):
        TwoLinkArm(**kwargs)


def test_bad_torque_and_state_raise_plant_error():
    arm = TwoLinkArm()
    with pytest.raises(PlantError, match="torque"):
        arm.step([0, 1, 0, 0], (np.nan, 0.0))
    with pytest.raises(PlantError, match="torque"):
        arm.step([0, 1, 0, 0], (np.inf, 0.0))
    with pytest.raises(PlantError, match="torque"):
        arm.step([0, 1, 0, 0], (1.0, 2.0, 3.0))
    with pytest.raises(PlantError, match="state"):
        arm.step([0, np.nan, 0, 0], (0.0, 0.0))
    with pytest.raises(PlantError, match="state"):
        arm.step([0, 1, 0], (0.0, 0.0))
    with pytest.raises(PlantError, match="dt"):
        arm.step([0, 1, 0, 0], (0.0, 0.0), dt=0.0)


def test_diverging_integration_raises_plant_error():
    arm = TwoLinkArm(max_speed=50.0)
    with pytest.raises(PlantError, match="diverged"):
        arm.step([0.0, 1.0, 0.0, 0.0], (1e4, -1e4), dt=0.01)


def test_default_damping_settles_reach():
    # the reference reach of the damping docstring: a Cartesian spring of 60 N/m on the hand
    arm = TwoLinkArm()
    rng = np.random.default_rng(5)
    times = []
    for _ in range(6):
        start = rng.uniform(-0.5, 0.5, 2) + [1.0, 0.3]
        target = rng.uniform(-0.5, 0.5, 2) + [1.0, 0.3]
        y = np.r_[arm.inverse_kinematics(start), 0.0, 0.0]
        settled_at = None
        for i in range(200):
            x = arm.forward_kinematics(y[:2])
            y = arm.step(y, arm.jacobian(y[:2]).T @ (60.0 * (target - x)))
            close = np.linalg.norm(arm.forward_kinematics(y[:2]) - target) < 0.02
            settled_at = (settled_at or (i + 1) * 0.01) if close else None
        times.append(np.inf if settled_at is None else settled_at)
    assert np.median(times) < 1.1
    assert np.max(times) < 2.0
