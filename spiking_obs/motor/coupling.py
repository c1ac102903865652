"""The one bridge between the Brian2 network and the arm.

Everything that couples network and plant goes through :class:`ArmBridge`: it is a Brian2
``network_operation`` on the default clock that, every control period (10 ms by default),

1. writes the arm's current state ``y(t)`` into Brian2 variables through the ``outputs`` callables
   (encoders: population codes, analog inputs, the hand position...),
2. reads the torque command ``τ(t)`` from the network (the ``torque`` callable, or two variables of
   a group), and
3. advances the arm over ``[t, t + period]`` with :meth:`TwoLinkArm.step` (``solve_ivp``, torque held),

so the network always sees the state at the start of the current period (causal, zero-order hold).
By default it runs on the default clock with a step counter (a clock of its own would cost a few
µs on every step); a circuit that already has a control clock (the actor-critic's) passes it as
``clock`` and the bridge is called once per period only (docs/performance.md).

With ``deferred=True`` the torque is read *after* the network's code of the period has run: at
each call the bridge first advances the arm over the previous period with the torque the network
decided then, and then writes the new state. The network's decision of a period (e.g. an actor's
output computed in Brian2's ``groups`` slot) then drives the arm over that same period.

In ``frozen`` (covert) mode the torque is still read and recorded but the arm does not move: the
observation phase of the model requires that the arm stays still.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence

import numpy as np
from brian2 import Clock, NetworkOperation, Quantity, ms, second

from spiking_obs import recording
from spiking_obs.config import check_quantity
from spiking_obs.errors import ConfigError, PlantError

__all__ = ["ArmBridge"]

TorqueSource = Callable[[float, np.ndarray], np.ndarray] | tuple


def _accepts_two_args(fn: Callable) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # builtins without a signature: trust them
        return True
    try:
        sig.bind(0.0, np.zeros(4))
    except TypeError:
        return False
    return True


class ArmBridge:
    """Couple a :class:`~spiking_obs.motor.arm.TwoLinkArm` to a Brian2 network.

    Parameters
    ----------
    arm : TwoLinkArm
        The plant (anything with ``step(y, tau, dt)`` and ``forward_kinematics(q)``).
    torque : callable or (group, (name1, name2))
        ``torque(t, y) -> array of 2`` joint torques in N·m, given the time ``t`` in seconds and
        the arm state ``y = (q1, q2, dq1, dq2)``; it typically reads Brian2 variables (actor
        outputs) and evaluates motor primitives at ``y[:2]``. A tuple ``(group, ("tau1", "tau2"))``
        reads element 0 of those two variables of ``group`` (in N·m, unitless).
    outputs : sequence of callables
        Each ``fn(t, y)`` is called with the current state at every control period, before the
        torque is read, to write the state into Brian2 variables.
    period : Quantity
        Control period (default 10 ms); a positive multiple of ``defaultclock.dt``. Ignored
        when ``clock`` is given (its ``dt`` is the period).
    clock : brian2.Clock, optional
        Run on this clock, once per tick (default: on ``defaultclock`` with a step counter).
    deferred : bool
        Read the torque after the network's code of the period (see the module docstring).
    y0 : array-like of 4, optional
        Initial state (default: ``q = (0, π/2)``, at rest).
    name : str
        Fixed name of the network operation (automatic names force recompiles).
    frozen : bool
        Covert mode: read and record torques, but keep the arm still.

    Attributes
    ----------
    operation : brian2.NetworkOperation
        Add it to the ``Network``.
    state : ndarray
        The arm state now.

    Examples
    --------
    >>> from brian2 import NeuronGroup, Network, ms
    >>> from spiking_obs.motor.arm import TwoLinkArm
    >>> motor = NeuronGroup(1, "tau1 : 1\\ntau2 : 1", name="motor")
    >>> motor.tau1 = 0.5
    >>> bridge = ArmBridge(TwoLinkArm(), torque=(motor, ("tau1", "tau2")))
    >>> Network(motor, bridge.operation).run(100 * ms, namespace={})
    >>> bridge.history()["t"].shape
    (10,)
    """

    def __init__(self, arm, *, torque: TorqueSource, outputs: Sequence[Callable] = (),
                 period: Quantity = 10 * ms, y0=None, name: str = "arm_bridge",
                 frozen: bool = False, clock: Clock | None = None, deferred: bool = False):
        self.arm = arm
        self._read_torque = self._torque_reader(torque)
        self.outputs = list(outputs)
        for i, fn in enumerate(self.outputs):
            if not callable(fn) or not _accepts_two_args(fn):
                raise ConfigError(f"ArmBridge.outputs[{i}]: expected a callable fn(t, y), got {fn!r}")
        self.period = check_quantity("ArmBridge", "period",
                                     period if clock is None else clock.dt, second, positive=True)
        self._period_s = float(self.period / second)
        self.deferred = bool(deferred)
        self._pending: tuple | None = None
        self.frozen = bool(frozen)
        self._y0 = self._check_state(np.array([0.0, np.pi / 2, 0.0, 0.0]) if y0 is None else y0)
        self.state = self._y0.copy()
        self._steps_per_period: int | None = None
        self._step = 0
        self._t: list[float] = []
        self._y: list[np.ndarray] = []
        self._tau: list[np.ndarray] = []
        self._clock_t = None           # the clock's time array (s), bound at the first call
        rec = recording.active()
        if rec is not None:  # reproduce --export nwb: the arm's state and hand, every period
            rec.add_bridge(self)
        if clock is None:
            self.operation = NetworkOperation(self._tick, dt=None, when="start", name=name)
        else:
            self._steps_per_period = 1
            self.operation = NetworkOperation(self._tick, clock=clock, when="start", name=name)

    @staticmethod
    def _check_state(y) -> np.ndarray:
        y = np.asarray(y, dtype=float).reshape(-1)
        if y.shape != (4,):
            raise ConfigError(f"ArmBridge.y0: expected 4 values (q1, q2, dq1, dq2), got shape {y.shape}")
        if not np.all(np.isfinite(y)):
            raise PlantError(f"ArmBridge.y0: state must be finite, got {y.tolist()}")
        return y

    @staticmethod
    def _torque_reader(torque) -> Callable[[float, np.ndarray], np.ndarray]:
        if isinstance(torque, tuple):
            if len(torque) != 2 or len(torque[1]) != 2:
                raise ConfigError("ArmBridge.torque: expected (group, (name1, name2)), "
                                  f"got {torque!r}")
            group, names = torque
            missing = [n for n in names if n not in getattr(group, "variables", {})]
            if missing:
                raise ConfigError(f"ArmBridge.torque: group {getattr(group, 'name', group)!r} has no "
                                  f"variable(s) {missing}")
            v1, v2 = (group.variables[n] for n in names)
            return lambda t, y: np.array([v1.get_value()[0], v2.get_value()[0]], dtype=float)
        if callable(torque):
            if not _accepts_two_args(torque):
                raise ConfigError("ArmBridge.torque: the callable must accept (t, y) — time in "
                                  f"seconds and the arm state — got {torque!r}")
            return torque
        raise ConfigError(f"ArmBridge.torque: expected a callable torque(t, y) or "
                          f"(group, (name1, name2)), got {torque!r}")

    def _tick(self):
        if self._clock_t is None:
            clock = self.operation.clock
            # the time as a float (s) straight from the clock's array: ``clock.t`` would build a
            # Quantity on every call
            self._clock_t = clock.variables["t"].get_value()
            if self._steps_per_period is None:
                n = float(self.period / clock.dt)
                if abs(n - round(n)) > 1e-6 or round(n) < 1:
                    raise ConfigError(f"ArmBridge.period: must be a positive multiple of dt="
                                      f"{clock.dt!r}, got {self.period!r}")
                self._steps_per_period = int(round(n))
        step, self._step = self._step, self._step + 1
        if step % self._steps_per_period:
            return
        t_s = float(self._clock_t[0])
        if self.deferred:
            if self._pending is not None:
                self._advance(*self._pending)
            for fn in self.outputs:
                fn(t_s, self.state)
            self._pending = (t_s, self.state)
            return
        y = self.state
        for fn in self.outputs:
            fn(t_s, y)
        self._advance(t_s, y)

    def _advance(self, t_s: float, y: np.ndarray) -> None:
        """Read the torque for the period that began at ``t_s`` in state ``y``; step the arm."""
        tau = np.asarray(self._read_torque(t_s, y), dtype=float).reshape(-1)
        if tau.shape != (2,) or not (math.isfinite(tau[0]) and math.isfinite(tau[1])):
            raise PlantError(f"ArmBridge.torque: expected 2 finite joint torques (N·m) at "
                             f"t={t_s:.4f} s, got {tau.tolist()}")
        self._t.append(t_s)
        self._y.append(y.copy())
        self._tau.append(tau)
        if not self.frozen:
            self.state = np.asarray(self.arm.step(y, tau, self._period_s), dtype=float)

    def reset(self, y0=None) -> None:
        """Put the arm back at ``y0`` (default: the initial state), restart the step counter and
        clear the history. Call it between trials (``Network.restore`` does not reach the arm)."""
        self.state = self._y0.copy() if y0 is None else self._check_state(y0)
        rec = recording.active()
        if rec is not None and self._t:
            rec.keep_arm(self.history())
        self._step = 0
        self._pending = None
        self._t.clear()
        self._y.clear()
        self._tau.clear()

    def history(self) -> dict[str, np.ndarray]:
        """What the bridge saw, one row per control period.

        Returns
        -------
        dict
            ``t`` (s), ``y`` (n×4: q1, q2 in rad, dq1, dq2 in rad/s, at the start of the period),
            ``tau`` (n×2, N·m, held over the period) and ``hand`` (n×2, m).
        """
        y = np.array(self._y).reshape(-1, 4)
        hand = np.array([self.arm.forward_kinematics(q) for q in y[:, :2]]).reshape(-1, 2)
        return {"t": np.array(self._t), "y": y, "tau": np.array(self._tau).reshape(-1, 2),
                "hand": hand}
