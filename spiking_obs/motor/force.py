"""The higher-order force and curved demonstrations (paper §4.6, Fig 4B; docs/model.md §8).

The higher-order control pathway bends a reach by adding, from movement onset, an extra force along
one primitive's direction that **decays to zero**, so the reaching force takes over and the hand
still arrives at the target::

    F_h(t) = F0 · exp(−k (t − t_onset)) · d      for t ≥ t_onset, 0 before   (N)

with start force ``F0`` (N, ≥ 0), decay rate ``k`` (1/s, > 0) and ``d`` one of the unit directions
of the primitives ``up, down, left, right``. Interpretation: the paper says only that the force
"is reduced progressively with time" and converges to zero; an exponential is the simplest
profile with one rate parameter, and it is what the attractor liquid's readout learns.

The force enters the arm through the **fitted primitive fields** of :mod:`spiking_obs.motor.primitives`:
a primitive at activation ``a`` exerts ≈ ``a`` newtons along its direction inside the fitted
workspace, so ``F_h`` is the activation ``F0·exp(−k t)`` of primitive ``d`` added to the reaching
activations, and the joint torque is ``PrimitiveSet.torque(q, a_reach + a_h)`` (eq 8's linear sum
of scaled primitives).

Demonstrations
--------------
A curved reach = a straight reach + the higher-order force. Until the agent's learned reaching
policy is wired in (``circuits/agent.py``), :func:`demonstrate` makes the reach with a **reference
controller in NumPy** on the real arm and primitives: a Cartesian spring ``F = K (target − hand)``
split onto the four primitives (``up = K·max(dy, 0)``, ``down = K·max(−dy, 0)``, ...), the same
force law the reaching actors learn. It stands for the learned policy and is replaced by it when
the agent exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spiking_obs.config import (
    check_choice,
    check_int,
    check_number,
    number,
    validate_fields,
)
from spiking_obs.errors import ConfigError
from spiking_obs.motor.primitives import PRIMITIVE_DIRECTIONS, PrimitiveSet

__all__ = ["DIRECTIONS", "HigherOrderForce", "ForceProfile", "AttractorForce",
           "ReferenceReachConfig", "Demonstration", "reference_activations", "demonstrate",
           "path_deviation", "sample_forces", "check_rate_range"]

#: The primitives a higher-order force may act along, in :class:`PrimitiveSet` order.
DIRECTIONS = tuple(PRIMITIVE_DIRECTIONS)


@dataclass(frozen=True)
class HigherOrderForce:
    """``F_h(t) = f0 · exp(−decay · (t − onset))`` along primitive ``direction`` (0 before onset).

    Attributes
    ----------
    f0 : float
        Start force (N), ≥ 0. 0 gives no force (a straight reach).
    decay : float
        Decay rate (1/s), > 0: the force falls to 1/e after ``1 / decay`` s.
    direction : str
        ``"up"``, ``"down"``, ``"left"`` or ``"right"``.
    onset : float
        Movement onset (s), ≥ 0; default 0.

    Raises
    ------
    ConfigError
        A negative or non-finite ``f0``, a non-positive ``decay``, an unknown direction.

    Examples
    --------
    >>> f = HigherOrderForce(f0=10.0, decay=2.0, direction="left")
    >>> round(f.magnitude(0.5), 3), f.vector(0.0).tolist()
    (3.679, [-10.0, 0.0])
    """

    f0: float
    decay: float
    direction: str
    onset: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "f0", check_number(self, "f0", self.f0, low=0.0))
        object.__setattr__(self, "decay", check_number(self, "decay", self.decay, low=0.0,
                                                       low_open=True))
        check_choice(self, "direction", self.direction, DIRECTIONS)
        object.__setattr__(self, "onset", check_number(self, "onset", self.onset, low=0.0))

    @property
    def index(self) -> int:
        """Index of :attr:`direction` among :data:`DIRECTIONS` (the primitive order)."""
        return DIRECTIONS.index(self.direction)

    @property
    def unit_vector(self) -> np.ndarray:
        """The direction's unit end-point vector ``d`` (shape (2,))."""
        return np.asarray(PRIMITIVE_DIRECTIONS[self.direction], dtype=float)

    def magnitude(self, t):
        """``|F_h(t)|`` (N) at time(s) ``t`` (s): a float for a scalar ``t``, else an array.

        Raises ConfigError for a non-finite ``t`` (a NaN time has no force).
        """
        ts = _times(self, t)
        dt = ts - self.onset
        m = np.where(dt >= 0, self.f0 * np.exp(-self.decay * np.maximum(dt, 0.0)), 0.0)
        return float(m) if m.ndim == 0 else m

    def vector(self, t) -> np.ndarray:
        """``F_h(t)`` (N), shape ``(2,)`` for a scalar ``t`` or ``(len(t), 2)``."""
        return np.multiply.outer(self.magnitude(t), self.unit_vector)

    def activations(self, t) -> np.ndarray:
        """Primitive activations (4,) realising ``F_h(t)``: the magnitude on :attr:`direction`."""
        a = np.zeros(len(DIRECTIONS))
        a[self.index] = self.magnitude(float(t))
        return a

    def torque(self, prims: PrimitiveSet, q, t, reaching_torque=None) -> np.ndarray:
        """Joint torque (N·m) of the force at posture ``q`` (rad), added to ``reaching_torque``.

        ``prims.torque(q, a_h(t))`` is the fitted field of primitive ``d`` scaled by ``|F_h(t)|``;
        eq 8 sums it linearly with the reaching torque (default zero).
        """
        if tuple(prims.names) != DIRECTIONS:
            raise ConfigError(f"HigherOrderForce.torque: primitives must be {DIRECTIONS}, got "
                              f"{prims.names}")
        tau = prims.torque(q, self.activations(t))
        return tau if reaching_torque is None else tau + np.asarray(reaching_torque, float)


def _times(owner, t) -> np.ndarray:
    """``t`` as a float array of times (s), or a ConfigError naming ``owner`` and the value."""
    try:
        ts = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{type(owner).__name__}.magnitude: t must be times in s, got {t!r}") \
            from None
    if not np.all(np.isfinite(ts)):
        raise ConfigError(f"{type(owner).__name__}.magnitude: t must be finite times in s, got "
                          f"{ts.tolist() if ts.size <= 5 else ts[:5].tolist()}")
    return ts


class ForceProfile:
    """A sampled higher-order force magnitude along one primitive (e.g. a recorded attractor
    readout): ``magnitudes[k]`` (N) holds over ``[k·dt, (k+1)·dt)``, the last value after.

    Has the :attr:`unit_vector`, :meth:`vector` and :meth:`activations` of
    :class:`HigherOrderForce` (the same functions of :meth:`magnitude`), so :func:`demonstrate`
    accepts it.
    """

    def __init__(self, magnitudes, direction: str, dt: float = 0.01):
        m = np.asarray(magnitudes, dtype=float).reshape(-1)
        if m.size == 0 or not np.all(np.isfinite(m)) or np.any(m < 0):
            raise ConfigError("ForceProfile.magnitudes: expected finite forces >= 0 N, got "
                              f"{m[:5]!r}")
        self.magnitudes = m
        self.direction = check_choice(self, "direction", direction, DIRECTIONS)
        self.dt = check_number(self, "dt", dt, low=0.0, low_open=True)

    index, unit_vector = HigherOrderForce.index, HigherOrderForce.unit_vector
    vector, activations = HigherOrderForce.vector, HigherOrderForce.activations

    def magnitude(self, t):
        """The magnitude (N) in force at time(s) ``t`` (s); ConfigError for a non-finite ``t``."""
        k = np.clip(np.floor(_times(self, t) / self.dt + 1e-9).astype(int), 0,
                    len(self.magnitudes) - 1)
        m = self.magnitudes[k]
        return float(m) if np.ndim(m) == 0 else m


class AttractorForce(ForceProfile):
    """The higher-order force the attractor liquid's readout produced for start force ``f0`` (N)
    and decay rate ``decay`` (1/s), recorded then replayed along ``direction``.

    ``magnitudes[k]`` (N, ≥ 0) is the readout's force in control period ``k`` from movement onset
    (:meth:`ForceProfile.magnitude`: held over ``[k·dt, (k+1)·dt)``, the last value after): the
    readout unit's normalised output scaled back to newtons (``force_scale · clip(out, 0, 1.5)``,
    :mod:`circuits.higher_order`). Why recorded then replayed: the attractor has no arm feedback
    (its inputs are the start force, the decay rate, the object label and its own readout), so its
    output does not depend on the reach and can be run in a Brian2 run of its own first
    (:mod:`analysis.experiments.attractor`); coupling it live to the arm in one Network is issue 24
    §3. :attr:`analytic` is the force it stands for, ``f0 · exp(−decay · t)`` (the teacher of its
    training; a reference in the metrics, never applied by an execution).

    Parameters
    ----------
    magnitudes : array_like (n,)
        The recorded readout force per control period (N).
    f0, decay : float
        The parameters the attractor was driven with (N ≥ 0; 1/s > 0), as learned.
    direction : str
        The primitive it is applied along (:data:`DIRECTIONS`).
    dt : float
        Control period (s), default 0.01.
    """

    def __init__(self, magnitudes, f0: float, decay: float, direction: str, dt: float = 0.01):
        super().__init__(magnitudes, direction, dt)
        self.f0 = check_number(self, "f0", f0, low=0.0)
        self.decay = check_number(self, "decay", decay, low=0.0, low_open=True)

    @property
    def analytic(self) -> HigherOrderForce:
        """The analytic force of the same parameters (the attractor's teacher; a reference)."""
        return HigherOrderForce(self.f0, self.decay, self.direction)

    def __repr__(self) -> str:
        return (f"AttractorForce(f0={self.f0:.4g}, decay={self.decay:.4g}, "
                f"direction={self.direction!r}, {len(self.magnitudes)} periods)")


@dataclass(frozen=True)
class ReferenceReachConfig:
    """The NumPy reference reaching controller that stands in for the learned policy.

    Attributes
    ----------
    stiffness : float
        Cartesian spring constant ``K`` (N/m), default 40: the gain range (40–80 N/m) for which
        the arm's default damping settles a 0.5–0.9 m reach within ~1 s
        (:class:`spiking_obs.motor.arm.TwoLinkArm`).
    max_force : float
        Each primitive's activation is capped at this (N), default 30: keeps the torques inside
        what the fitted fields were fitted for on long reaches.
    duration : float
        Length of a demonstration (s), default 1.5 (the observation trials of the paper, §5.7).
    dt : float
        Control period (s), default 0.01.
    """

    stiffness: float = number(40.0, low=0.0, low_open=True)
    max_force: float = number(30.0, low=0.0, low_open=True)
    duration: float = number(1.5, low=0.0, low_open=True)
    dt: float = number(0.01, low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)
        if self.dt > self.duration:
            raise ConfigError(f"ReferenceReachConfig.dt: must be <= duration={self.duration}, "
                              f"got {self.dt}")

    @property
    def n_steps(self) -> int:
        """Control periods in a demonstration."""
        return int(round(self.duration / self.dt))


def reference_activations(hand, target, config: ReferenceReachConfig) -> np.ndarray:
    """Primitive activations (up, down, left, right) of the spring ``K (target − hand)``."""
    f = config.stiffness * (np.asarray(target, float) - np.asarray(hand, float))
    a = np.array([max(f[1], 0.0), max(-f[1], 0.0), max(-f[0], 0.0), max(f[0], 0.0)])
    return np.minimum(a, config.max_force)


@dataclass(frozen=True)
class Demonstration:
    """One demonstrated reach: the force that bent it and the arm's path.

    Attributes
    ----------
    force : HigherOrderForce or ForceProfile
    start, target : ndarray (2,)
        Hand start and target (m).
    time : ndarray (n + 1,)
        Times (s) from the start, one per control period.
    states : ndarray (n + 1, 4)
        Arm state ``(q1, q2, q̇1, q̇2)`` at each time.
    hand : ndarray (n + 1, 2)
        Hand positions (m).
    object_label : int
        Class of the object at the target (the ventral stream's label), -1 if none.
    """

    force: HigherOrderForce
    start: np.ndarray
    target: np.ndarray
    time: np.ndarray
    states: np.ndarray
    hand: np.ndarray
    object_label: int = -1

    @property
    def final_error(self) -> float:
        """Distance (m) from the last hand position to the target."""
        return float(np.linalg.norm(self.hand[-1] - self.target))

    @property
    def deviation(self) -> float:
        """Largest distance (m) of the path from the straight start–target line, signed (+ left
        of the direction of travel)."""
        return path_deviation(self.hand, self.start, self.target)


def path_deviation(path, start, target) -> float:
    """Signed largest perpendicular distance (m) of ``path`` from the line start → target.

    Positive to the left of the direction of travel. ``(n, 2)`` path in metres.
    """
    p = np.asarray(path, float)
    s, e = np.asarray(start, float), np.asarray(target, float)
    u = e - s
    n = np.linalg.norm(u)
    if n == 0:
        raise ConfigError("path_deviation: start and target coincide")
    u /= n
    perp = (p - s) @ np.array([-u[1], u[0]])
    return float(perp[np.argmax(np.abs(perp))])


def demonstrate(prims: PrimitiveSet, start, target, force: HigherOrderForce,
                config: ReferenceReachConfig | None = None, object_label: int = -1
                ) -> Demonstration:
    """Reach from ``start`` to ``target`` (m) with the reference controller plus ``force``.

    The arm starts at rest at ``start`` (elbow-up inverse kinematics); every control period the
    torque is ``prims.torque(q, reference_activations + force.activations(t))``, held over the
    period (:meth:`TwoLinkArm.step`).

    Raises
    ------
    ConfigError
        ``start`` or ``target`` not two finite coordinates.
    UnreachableTargetError
        A point outside the arm's reach.
    """
    config = ReferenceReachConfig() if config is None else config
    if not isinstance(force, (HigherOrderForce, ForceProfile)):
        raise ConfigError(f"demonstrate.force: expected a HigherOrderForce or ForceProfile, got "
                          f"{force!r}")
    s, e = (np.asarray(p, dtype=float).reshape(-1) for p in (start, target))
    for name, p in (("start", s), ("target", e)):
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"demonstrate.{name}: expected two finite coordinates (m), got {p}")
    arm = prims.arm
    y = np.r_[arm.inverse_kinematics(s), 0.0, 0.0]
    n = config.n_steps
    states = np.empty((n + 1, 4))
    states[0] = y
    time = config.dt * np.arange(n + 1)
    for k in range(n):
        hand = arm.forward_kinematics(y[:2])
        a = reference_activations(hand, e, config) + force.activations(time[k])
        y = arm.step(y, prims.torque(y[:2], a), config.dt)
        states[k + 1] = y
    hand = np.array([arm.forward_kinematics(q) for q in states[:, :2]])
    return Demonstration(force, s, e, time, states, hand, int(object_label))


def sample_forces(n: int, rng: np.random.Generator, *, f0_range=(4.0, 12.0),
                  decay_range=(2.0, 6.0), directions=DIRECTIONS) -> list[HigherOrderForce]:
    """``n`` forces with ``f0`` and ``decay`` uniform in their ranges, directions in turn.

    Directions cycle through ``directions`` (so every one appears) in a shuffled order.
    """
    n = check_int("sample_forces", "n", n, minimum=1)
    check_rate_range("sample_forces", "f0_range", f0_range, strict=False)
    check_rate_range("sample_forces", "decay_range", decay_range, strict=False)
    dirs = [directions[k % len(directions)] for k in range(n)]
    rng.shuffle(dirs)
    f0 = rng.uniform(*f0_range, size=n)
    k = rng.uniform(*decay_range, size=n)
    return [HigherOrderForce(float(a), float(b), d) for a, b, d in zip(f0, k, dirs)]


def check_rate_range(owner, field: str, value, *, strict: bool = True) -> tuple[float, float]:
    """A ``(low, high)`` pair of finite numbers with ``0 < low < high`` (``strict``) or
    ``0 <= low <= high``; a :class:`ConfigError` naming ``owner.field`` otherwise."""
    try:
        lo, hi = (float(x) for x in value)
        ok = math.isfinite(lo) and math.isfinite(hi) and (
            0 < lo < hi if strict else 0 <= lo <= hi)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        rule = "0 < low < high" if strict else "0 <= low <= high"
        who = owner if isinstance(owner, str) else type(owner).__name__
        raise ConfigError(f"{who}.{field}: expected (low, high) with {rule}, got {value!r}")
    return lo, hi
