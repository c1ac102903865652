"""Two-link planar arm, Corke's ``twolink`` (Spong, Hutchinson & Vidyasagar); docs/model.md §1.

The arm moves in the horizontal plane (gravity does no work), with the shoulder at the origin.
Joint angles ``q = (q1, q2)`` are in radians: ``q1`` the shoulder angle from the +x axis, ``q2`` the
elbow angle relative to the upper arm. The dynamics are

    M(q) q̈ + C(q, q̇) q̇ + B q̇ + J(q)ᵀ D J(q) q̇ = τ

with the Spong closed form (point masses at ``lc1``, ``lc2`` plus inertias ``I1``, ``I2`` about the
centres of mass), ``B`` the joint viscosity and ``D`` an optional end-point (hand) viscosity, a
damper acting on the hand's velocity ``ẋ = J q̇``::

    M11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I1 + I2
    M12 = M21 = m2 (lc2² + l1 lc2 cos q2) + I2
    M22 = m2 lc2² + I2
    h   = -m2 l1 lc2 sin q2
    C(q, q̇) q̇ = (h (2 q̇1 q̇2 + q̇2²),  -h q̇1²)

Units are SI throughout: m, kg, kg·m², rad, rad/s, N·m, N·m·s/rad, s.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from spiking_obs.config import check_number
from spiking_obs.errors import ConfigError, PlantError, UnreachableTargetError

__all__ = ["TwoLinkArm", "DEFAULT_DAMPING"]


def _all_finite(values) -> bool:
    """Whether every float of the list ``values`` is finite (cheaper than NumPy for a few)."""
    return all(map(math.isfinite, values))

#: Default joint viscous damping (N·m·s/rad), see :class:`TwoLinkArm`.
DEFAULT_DAMPING = 4.0


class TwoLinkArm:
    """A two-link planar arm in the horizontal plane with joint viscous damping.

    Parameters
    ----------
    l1, l2 : float
        Link lengths (m), > 0. Default 1 m each (reach 2 m).
    m1, m2 : float
        Link masses (kg), > 0. Default 1 kg each.
    lc1, lc2 : float
        Distance of each link's centre of mass from its proximal joint (m), > 0. Default 0.5 m
        (mid-link).
    I1, I2 : float
        Link inertias about their centres of mass (kg·m²), >= 0. Default 0 (point masses), as in
        Corke's ``twolink``.
    damping : float or array_like (2, 2)
        Joint viscous damping ``B`` (N·m·s/rad): a scalar means ``B = b·I``; a 2×2 matrix must be
        symmetric positive semi-definite. The toolbox model has none (``B = 0``), but a force-field
        controller needs dissipation to settle. The default ``4.0`` makes a force-field reach
        settle within ~1 s: driving the hand with a Cartesian spring ``F = k (x* − x)`` of
        stiffness ``k = 40–80 N/m`` (primitive activations proportional to the hand–target
        distance, ``a = k·d`` with unit-force primitives), 0.5–0.9 m reaches come within 2 cm of the
        target in a median 0.84–0.93 s (slowest 1.2–1.5 s); ``B = 2`` leaves them under-damped
        (median 1.4 s, ringing), ``B = 8`` over-damped at 40 N/m (median 1.1 s). The velocity
        time constants ``M/B`` are then 0.06 s (elbow) and 0.13–0.63 s (shoulder). Checked in
        ``tests/unit/test_arm.py::test_default_damping_settles_reach``.
    endpoint_damping : float
        End-point viscosity ``D`` (N·s/m), >= 0: a damper on the hand's velocity, the torque
        ``−J(q)ᵀ D J(q) q̇``, isotropic in the plane. Default 0 (none). Joint damping ``B`` damps
        the hand anisotropically (``J⁻ᵀ B J⁻¹`` in the plane) and so bends the hand's path
        under a force field; a hand-space damper lets the hand move along the applied force
        (velocity ≈ ``F / D`` once the inertia has been overcome), the way the viscosity of the
        muscles acts at the hand. ``docs/primitives.md`` measures what it does to reaching.
    max_speed : float
        Joint speed (rad/s) above which an integration is declared diverged (``PlantError``).
        Default 1e3 rad/s, far above anything a bounded torque produces in 10 ms.

    Raises
    ------
    ConfigError
        A non-positive length or mass, a negative inertia or damping (the message names it).

    Examples
    --------
    >>> arm = TwoLinkArm()
    >>> y = (0.3, 1.2, 0.0, 0.0)
    >>> y = arm.step(y, tau=(0.1, -0.05), dt=0.01)
    >>> arm.forward_kinematics(y[:2])  # doctest: +SKIP
    """

    def __init__(self, l1: float = 1.0, l2: float = 1.0, m1: float = 1.0, m2: float = 1.0,
                 lc1: float = 0.5, lc2: float = 0.5, I1: float = 0.0, I2: float = 0.0,
                 damping=DEFAULT_DAMPING, endpoint_damping: float = 0.0,
                 max_speed: float = 1e3):
        own = "TwoLinkArm"
        self.l1 = check_number(own, "l1", l1, low=0.0, low_open=True)
        self.l2 = check_number(own, "l2", l2, low=0.0, low_open=True)
        self.m1 = check_number(own, "m1", m1, low=0.0, low_open=True)
        self.m2 = check_number(own, "m2", m2, low=0.0, low_open=True)
        self.lc1 = check_number(own, "lc1", lc1, low=0.0, low_open=True)
        self.lc2 = check_number(own, "lc2", lc2, low=0.0, low_open=True)
        self.I1 = check_number(own, "I1", I1, low=0.0)
        self.I2 = check_number(own, "I2", I2, low=0.0)
        self.max_speed = check_number(own, "max_speed", max_speed, low=0.0, low_open=True)
        self.endpoint_damping = check_number(own, "endpoint_damping", endpoint_damping, low=0.0)
        self.damping = self._check_damping(damping)
        b = self.damping
        self._b11, self._b12, self._b21, self._b22 = (float(b[0, 0]), float(b[0, 1]),
                                                      float(b[1, 0]), float(b[1, 1]))
        # constant parts of M(q), precomputed once for the float-math dynamics
        self._a = self.m1 * lc1**2 + self.m2 * (self.l1**2 + self.lc2**2) + self.I1 + self.I2
        self._c = self.m2 * self.l1 * self.lc2
        self._d = self.m2 * self.lc2**2 + self.I2

    @staticmethod
    def _check_damping(damping) -> np.ndarray:
        try:
            arr = np.array(damping, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"TwoLinkArm.damping: expected a number or a 2x2 matrix, "
                              f"got {damping!r}") from None
        if arr.ndim == 0:
            arr = float(arr) * np.eye(2)
            scalar = True
        elif arr.shape == (2, 2):
            scalar = False
        else:
            raise ConfigError(f"TwoLinkArm.damping: expected a number or a 2x2 matrix, "
                              f"got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ConfigError(f"TwoLinkArm.damping: must be finite, got {damping!r}")
        if scalar and arr[0, 0] < 0:
            raise ConfigError(f"TwoLinkArm.damping: must be >= 0 N·m·s/rad, got {damping!r}")
        if not scalar:
            if not np.allclose(arr, arr.T, atol=1e-12):
                raise ConfigError(f"TwoLinkArm.damping: a 2x2 damping matrix must be symmetric, "
                                  f"got {arr.tolist()}")
            if np.linalg.eigvalsh(arr).min() < -1e-12:
                raise ConfigError(f"TwoLinkArm.damping: must be positive semi-definite (no "
                                  f"negative damping), got {arr.tolist()}")
        arr.setflags(write=False)
        return arr

    def __repr__(self) -> str:
        b = self.damping
        damp = f"{b[0, 0]:g}" if np.allclose(b, b[0, 0] * np.eye(2)) else str(b.tolist())
        extra = (f", endpoint_damping={self.endpoint_damping:g}" if self.endpoint_damping
                 else "")
        return (f"TwoLinkArm(l1={self.l1:g}, l2={self.l2:g}, m1={self.m1:g}, m2={self.m2:g}, "
                f"lc1={self.lc1:g}, lc2={self.lc2:g}, I1={self.I1:g}, I2={self.I2:g}, "
                f"damping={damp}{extra})")

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Inertia matrix ``M(q)`` (kg·m²), shape ``(..., 2, 2)``, for ``q`` of shape ``(..., 2)``.
        """
        q = np.asarray(q, dtype=float)
        c2 = np.cos(q[..., 1])
        m11 = self._a + 2.0 * self._c * c2
        m12 = self._d + self._c * c2
        m22 = np.full_like(c2, self._d)
        return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)

    def coriolis(self, q, dq) -> np.ndarray:
        """Coriolis/centrifugal torque vector ``C(q, q̇) q̇`` (N·m), shape ``(..., 2)``.

        This is the *vector* (already multiplied by ``q̇``), not the matrix ``C``.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        h = -self._c * np.sin(q[..., 1])
        d1, d2 = dq[..., 0], dq[..., 1]
        return np.stack([h * (2.0 * d1 * d2 + d2 * d2), -h * d1 * d1], -1)

    def dynamics(self, t: float, y, tau) -> list[float]:
        """Time derivative ``dy/dt`` of the state ``y = (q1, q2, q̇1, q̇2)`` under torque ``tau``.

        Usable directly by :func:`scipy.integrate.solve_ivp` (``args=(tau,)``). Plain float math:
        this is called a few dozen times per control period.

        Parameters
        ----------
        t : float
            Time (s); unused (the plant is autonomous).
        y : sequence of 4 floats
            Joint angles (rad) and velocities (rad/s).
        tau : sequence of 2 floats
            Joint torques (N·m), shoulder then elbow.

        Returns
        -------
        list of 4 floats
            ``(q̇1, q̇2, q̈1, q̈2)`` in rad/s and rad/s².
        """
        if isinstance(y, np.ndarray):
            y = y.tolist()   # Python floats: the same IEEE arithmetic, without NumPy scalars
        q2, d1, d2 = y[1], y[2], y[3]
        c2 = math.cos(q2)
        s2 = math.sin(q2)
        m11 = self._a + 2.0 * self._c * c2
        m12 = self._d + self._c * c2
        m22 = self._d
        h = -self._c * s2
        r1 = tau[0] - h * (2.0 * d1 * d2 + d2 * d2) - self._b11 * d1 - self._b12 * d2
        r2 = tau[1] + h * d1 * d1 - self._b21 * d1 - self._b22 * d2
        if self.endpoint_damping:
            e1, e2 = self._endpoint_damping_torque(y[0], q2, d1, d2)
            r1 -= e1
            r2 -= e2
        det = m11 * m22 - m12 * m12
        return [d1, d2, (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det]

    def _endpoint_damping_torque(self, q1: float, q2: float, d1: float, d2: float):
        """``Jᵀ D J q̇`` (N·m) in float math, the hand damper's torque (subtracted)."""
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        j11 = -self.l1 * s1 - self.l2 * s12
        j12 = -self.l2 * s12
        j21 = self.l1 * c1 + self.l2 * c12
        j22 = self.l2 * c12
        vx = j11 * d1 + j12 * d2
        vy = j21 * d1 + j22 * d2
        k = self.endpoint_damping
        return k * (j11 * vx + j21 * vy), k * (j12 * vx + j22 * vy)

    def energy(self, y) -> np.ndarray | float:
        """Kinetic energy ``½ q̇ᵀ M(q) q̇`` (J) of state(s) ``y`` of shape ``(..., 4)``."""
        y = np.asarray(y, dtype=float)
        c2 = np.cos(y[..., 1])
        d1, d2 = y[..., 2], y[..., 3]
        m11 = self._a + 2.0 * self._c * c2
        m12 = self._d + self._c * c2
        e = 0.5 * (m11 * d1 * d1 + 2.0 * m12 * d1 * d2 + self._d * d2 * d2)
        return float(e) if e.ndim == 0 else e

    def step(self, y, tau, dt: float = 0.01) -> np.ndarray:
        """Integrate one control period holding the torque constant.

        Parameters
        ----------
        y : array_like (4,)
            State ``(q1, q2, q̇1, q̇2)`` (rad, rad/s).
        tau : array_like (2,)
            Joint torques (N·m), held constant over the period.
        dt : float
            Period (s), > 0. Default 10 ms (the control period).

        Returns
        -------
        numpy.ndarray (4,)
            The state after ``dt``. Angles are not wrapped (the joints turn freely).

        Raises
        ------
        PlantError
            A non-finite torque or state, a failed integration, or a diverged one (non-finite or
            faster than ``max_speed``).

        Notes
        -----
        ``solve_ivp`` with RK45 (Dormand–Prince), ``rtol=1e-7``, ``atol=1e-9``: with zero torque
        and damping the kinetic energy drifts by < 1e-9 (relative) over 3 s of 10 ms steps, at
        ~0.1 ms per call (measured 95–110 µs on the 2-core dev machine).
        """
        y0 = self._check_state(y)
        tau = self._check_torque(tau)
        if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
            raise PlantError(f"TwoLinkArm.step: dt must be a finite time > 0 s, got {dt!r}")
        self._check_impulse(y0, tau, float(dt))
        sol = solve_ivp(self.dynamics, (0.0, float(dt)), y0, method="RK45", args=(tau,),
                        rtol=1e-7, atol=1e-9)
        if not sol.success:
            raise PlantError(f"TwoLinkArm.step: integration failed ({sol.message}) from state "
                             f"{y0.tolist()} under torque {list(tau)} N·m")
        y1 = sol.y[:, -1]
        _, _, s1, s2 = values = y1.tolist()
        if not (_all_finite(values) and abs(s1) <= self.max_speed and abs(s2) <= self.max_speed):
            raise PlantError(f"TwoLinkArm.step: integration diverged: state {values} "
                             f"(joint speed limit {self.max_speed:g} rad/s) from {y0.tolist()} "
                             f"under torque {list(tau)} N·m")
        return y1

    def _check_impulse(self, y0: np.ndarray, tau: tuple[float, float], dt: float) -> None:
        """Refuse a torque that certainly drives the joints past ``max_speed`` within ``dt``.

        Through the largest inertia ``λ_max(M(q))`` the impulse ``|τ|·dt`` alone changes the joint
        speed by at least ``|τ|·dt/λ_max``; above twice ``max_speed`` the step would diverge
        anyway, and ``solve_ivp`` would first spend seconds shrinking its steps to find out.
        """
        norm = math.hypot(*tau)
        if norm * dt <= 2.0 * self.max_speed * self._d:  # λ_max >= M22 = d: no eigenvalues needed
            return
        lam = float(np.linalg.eigvalsh(self.mass_matrix(y0[:2]))[-1])
        if norm * dt / lam > 2.0 * self.max_speed:
            limit = 2.0 * self.max_speed * lam / dt
            raise PlantError(f"TwoLinkArm.step: torque {list(tau)} N·m over dt={dt:g} s would drive "
                             f"the joints past max_speed={self.max_speed:g} rad/s; expected "
                             f"|tau| <= {limit:.3g} N·m at this posture")

    @staticmethod
    def _check_state(y) -> np.ndarray:
        try:
            y0 = np.array(y, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise PlantError(f"TwoLinkArm: state must be 4 numbers (q1, q2, dq1, dq2), "
                             f"got {y!r}") from None
        if y0.shape != (4,):
            raise PlantError(f"TwoLinkArm: state must be 4 numbers (q1, q2, dq1, dq2), "
                             f"got shape {np.shape(y)}")
        if not _all_finite(y0.tolist()):
            raise PlantError(f"TwoLinkArm: non-finite state {y0.tolist()}")
        return y0

    @staticmethod
    def _check_torque(tau) -> tuple[float, float]:
        try:
            t = np.asarray(tau, dtype=float).reshape(-1).tolist()
        except (TypeError, ValueError):
            raise PlantError(f"TwoLinkArm: torque must be 2 numbers (N·m), got {tau!r}") from None
        if len(t) != 2:
            raise PlantError(f"TwoLinkArm: torque must be 2 numbers (N·m), got shape "
                             f"{np.shape(tau)}")
        if not _all_finite(t):
            raise PlantError(f"TwoLinkArm: non-finite torque {t} N·m")
        return t[0], t[1]

    # ------------------------------------------------------------------ kinematics
    def joint_positions(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Elbow and hand positions (m), each ``(..., 2)``, for ``q`` of shape ``(..., 2)``."""
        q = np.asarray(q, dtype=float)
        if q.shape == (2,):   # one configuration (every control period): plain float math
            q1, q2 = q.tolist()
            q12 = q1 + q2
            ex, ey = self.l1 * math.cos(q1), self.l1 * math.sin(q1)
            return (np.array([ex, ey]),
                    np.array([ex + self.l2 * math.cos(q12), ey + self.l2 * math.sin(q12)]))
        q1 = q[..., 0]
        q12 = q1 + q[..., 1]
        elbow = np.stack([self.l1 * np.cos(q1), self.l1 * np.sin(q1)], -1)
        hand = elbow + np.stack([self.l2 * np.cos(q12), self.l2 * np.sin(q12)], -1)
        return elbow, hand

    def forward_kinematics(self, q) -> np.ndarray:
        """Hand (end-point) position ``(x, y)`` (m), shape ``(..., 2)``, for ``q`` ``(..., 2)``.

        Raises
        ------
        PlantError
            A non-finite joint angle (a NaN posture has no hand position).
        """
        if not np.all(np.isfinite(np.asarray(q, dtype=float))):
            raise PlantError(f"TwoLinkArm.forward_kinematics: q must be finite joint angles (rad), "
                             f"got {np.asarray(q, dtype=float).tolist()}")
        return self.joint_positions(q)[1]

    def jacobian(self, q) -> np.ndarray:
        """Hand Jacobian ``∂(x, y)/∂q`` (m/rad), shape ``(..., 2, 2)``."""
        q = np.asarray(q, dtype=float)
        if q.shape == (2,):   # one configuration: plain float math
            q1, q2 = q.tolist()
            s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
            j12, j22 = -self.l2 * s12, self.l2 * c12
            return np.array([[-self.l1 * math.sin(q1) - self.l2 * s12, j12],
                             [self.l1 * math.cos(q1) + self.l2 * c12, j22]])
        q1 = q[..., 0]
        q12 = q1 + q[..., 1]
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q12), np.cos(q12)
        j11 = -self.l1 * s1 - self.l2 * s12
        j12 = -self.l2 * s12
        j21 = self.l1 * c1 + self.l2 * c12
        j22 = self.l2 * c12
        return np.stack([np.stack([j11, j12], -1), np.stack([j21, j22], -1)], -2)

    @property
    def reachable_radii(self) -> tuple[float, float]:
        """``(r_min, r_max) = (|l1 − l2|, l1 + l2)`` (m): the annulus the hand can reach."""
        return abs(self.l1 - self.l2), self.l1 + self.l2

    def inverse_kinematics(self, xy, elbow_up: bool = True) -> np.ndarray:
        """Joint angles (rad) placing the hand at ``xy`` (m), shape ``(..., 2)``.

        Parameters
        ----------
        xy : array_like (..., 2)
            Target hand position(s) (m).
        elbow_up : bool
            ``True`` picks the branch with ``q2 <= 0`` (for a target on the +x axis the elbow is
            above the shoulder–hand line), ``False`` the branch with ``q2 >= 0``.

        Returns
        -------
        numpy.ndarray (..., 2)
            ``(q1, q2)`` with ``q1`` in (-π, π] and ``q2`` in [-π, π].

        Raises
        ------
        UnreachableTargetError
            A target outside the annulus ``reachable_radii``, or a NaN/inf coordinate.
        """
        xy = np.asarray(xy, dtype=float)
        if xy.shape[-1:] != (2,):
            raise PlantError(f"TwoLinkArm.inverse_kinematics: xy must have a last axis of 2, "
                             f"got shape {xy.shape}")
        r_min, r_max = self.reachable_radii
        finite = np.all(np.isfinite(xy), axis=-1)
        if not np.all(finite):
            first = xy[~finite][0] if xy.ndim > 1 else xy
            raise UnreachableTargetError(
                f"TwoLinkArm.inverse_kinematics: xy must be finite, got {first.tolist()} m; "
                f"expected targets with r_min={r_min:g} m <= r <= r_max={r_max:g} m")
        r = np.hypot(xy[..., 0], xy[..., 1])
        tol = 1e-9 * r_max
        bad = (r > r_max + tol) | (r < r_min - tol)
        if np.any(bad):
            first = xy[bad][0] if xy.ndim > 1 else xy
            raise UnreachableTargetError(
                f"TwoLinkArm.inverse_kinematics: target {np.asarray(first).tolist()} m (radius "
                f"{float(np.hypot(*first)):.4g} m) is outside the reachable annulus "
                f"r_min={r_min:g} m <= r <= r_max={r_max:g} m")
        c2 = (r * r - self.l1**2 - self.l2**2) / (2.0 * self.l1 * self.l2)
        q2 = np.arccos(np.clip(c2, -1.0, 1.0))
        if elbow_up:
            q2 = -q2
        q1 = np.arctan2(xy[..., 1], xy[..., 0]) - np.arctan2(self.l2 * np.sin(q2),
                                                            self.l1 + self.l2 * np.cos(q2))
        q1 = np.angle(np.exp(1j * q1))  # wrap to (-π, π]
        return np.stack([q1, q2], -1)
