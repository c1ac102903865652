"""Closed-loop reaching: actors gate the motor primitives, the distance readout scales them.

The motor-control component of docs/model.md §2, §4, §7 as Brian2 objects coupled to the arm
through :class:`spiking_obs.motor.coupling.ArmBridge` every control period (10 ms):

* the hand/object distance LSM (:mod:`circuits.distance`) receives the hand position (the arm's true
  end point) and the current target as analog currents; its rectified readout units give the
  features ``f = (+dx, -dx, +dy, -dy, 1)`` (each clipped to [0, 1] at 0.5 m);
* the actor-critic of :mod:`spiking_obs.learning.actor_critic` reads those features: four binary
  **actors** (up, down, left, right) and one **critic** ``P``, all computed by Brian2;
* the joint torque is the linear sum of the active primitives, each scaled by the distance readout
  along its own axis (docs/model.md §4), plus an end-point viscosity::

      τ(q, q̇) = Σ_k  A_k · gain · min(|d_axis(k)|, feature_scale) · τ_k(q)  −  Jᵀ D J q̇

  where ``A_k ∈ {0, 1}`` is actor ``k``'s output, ``d`` the readout's (dx, dy), ``τ_k`` the
  fitted primitive's torque field (:class:`spiking_obs.motor.primitives.PrimitiveSet`) and ``D`` the
  hand-space damping (``endpoint_damping``). The policy is learned: nothing maps a direction to a
  primitive except the actor weights.

Learning: a time block lasts ``block`` (100 ms) or ends early when a target is reached; at its end
the critic, a rate unit ``P = max(0, wᵀ f)``, computes ``δ = r + γ P_t − P_{t−1}`` (``P_t = 0``
at the end of a trial) and learns (eq 10), the actors learn ``W += η_a δ e`` (eq 11 as
interpreted) with the eligibility ``e`` the λ-decaying sum over blocks of the block's mean
``f (A − π)`` over its control periods, and each actor draws one uniform ``ξ`` for the next
block; within the block its output follows the readout every control period,
``A = [ξ < σ(Wᵀ f / T)]`` (exploration off: ``A = [Wᵀ f > 0]``).

Training (paper §4.5): the eight-point square of :func:`spiking_obs.motor.trajectories.square_trajectory`,
trained backwards from the final point in four nested blocks
(:func:`~spiking_obs.motor.trajectories.training_blocks`); the **binary reward** arrives only when every
movement of a block succeeded (the hand came within ``train_tolerance`` of each target before
``movement_timeout``, :class:`MovementRules`); a block is passed by three successes in a row and
one more with exploration and learning off (``pass_greedy``, the experiment's
``ReachingTraining``). Online reaching (paper §5.5) presents a trajectory's points one by one
with exploration and learning off. The experiment (distance
training, policy training, following) is :mod:`analysis.experiments.reaching`; docs/reaching.md
records what was measured.

Brian2 objects (fixed names)
----------------------------
``distance.*``
    the distance LSM (``distance_neurons``, ``distance_dynamic``, ``distance_readout``,
    ``distance_readout_weights``), see :mod:`circuits.distance`.
``actor_critic.*`` (``reaching_critic``, ``reaching_actor``, ``reaching_critic_weights``,
``reaching_actor_weights``, ``reaching_dopamine``, with ``actor_inhibition`` ``reaching_opponents``)
    see :mod:`spiking_obs.learning.actor_critic`; on the control clock ``reaching_control_clock``.
``bridge.operation`` (``reaching_arm``)
    the arm bridge on the control clock; the :class:`ReachingController` runs in it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from brian2 import Clock, defaultclock, ms, second

from spiking_obs.learning.actor_critic import ActorCritic, ActorCriticConfig, build_actor_critic
from spiking_obs.config import (check_instance, check_quantity, choice, declared, nested, number,
                                validate_fields)
from spiking_obs.motor.coupling import ArmBridge
from spiking_obs.errors import ConfigError, UnreachableTargetError
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import PRIMITIVES, PrimitiveSet, fit_primitives
from spiking_obs.runtime import rng_for
from spiking_obs.motor.trajectories import DEFAULT_WORKSPACE, check_reachable

from .distance import (READOUT_UNITS, DistanceCircuit, DistanceConfig, build_distance_circuit,
                       declare_distance_circuit)

__all__ = ["PRIMITIVES", "CONTROL_PERIOD", "REST_HAND", "DISTANCE_FEATURES", "BIAS_FEATURE",
           "ReachingConfig", "MovementRules", "ReachingCircuit", "ReachingController",
           "DemonstratingController", "TrainingReport", "build_reaching_circuit",
           "declare_reaching_circuit", "save_reaching_policy", "load_reaching_policy",
           "POLICY_KIND"]

#: The default period at which the network and the arm exchange state and the actors re-evaluate.
CONTROL_PERIOD = 10 * ms
#: Where the hand rests when the controller's bridge is built (m).
REST_HAND = (0.0, 1.2)
#: The four rectified distance features (+dx, -dx, +dy, -dy) and the constant feature.
DISTANCE_FEATURES = slice(0, 4)
BIAS_FEATURE = 4
#: Each primitive's axis in the distance readout (0 = x, 1 = y), in actor order.
_AXIS = (1, 1, 0, 0)
#: Which rectified feature an ideal actor would follow (used only to *measure* the learned policy).
OWN_FEATURE = {"up": 2, "down": 3, "left": 1, "right": 0}
OPPOSITE_FEATURE = {"up": 3, "down": 2, "left": 0, "right": 1}
#: Each actor's opposite primitive (up/down, left/right), in actor order.
_OPPONENTS = (1, 0, 3, 2)


def _periods(owner, name, value, period, of: str = "the control period") -> int:
    """``value / period`` as an int, or a ConfigError if it is not a whole multiple (>= 1, or
    >= 0 for ``settle``)."""
    n = float(value / period)
    if n < 1 - 1e-9 and name != "settle" or abs(n - round(n)) > 1e-6:
        raise ConfigError(f"{owner}.{name}: must be a whole multiple of {of} {period!r}, got "
                          f"{value!r}")
    return int(round(n))


@dataclass(frozen=True)
class ReachingConfig:
    """Parameters of the reaching circuit (SI floats for the plant, quantities for the network).

    The training protocol and the task (distance-training seconds, pass rules, trial budget, the
    training square) are the experiment's,
    :class:`analysis.experiments.reaching.ReachingTraining`; when a movement counts as reached or
    failed is the controller's, :class:`MovementRules`.

    Attributes
    ----------
    distance : DistanceConfig
        The distance LSM.
    gain : float
        End-point force per metre of distance of each active primitive (N/m): 150 N/m. With the
        end-point damper the hand approaches a target like ``ḋ ≈ −(gain / D) d``; ``gain / D``
        (10 /s) sets the speed, so ``gain`` moves with ``endpoint_damping``; without the damper
        a high gain overshoots while the readout lags (docs/reaching.md).
    endpoint_damping : float
        Hand-space viscosity ``D`` (N·s/m) of the force law, the torque ``−Jᵀ D J q̇`` (15.0).
        Interpretation: the task-space spring of the gated primitives is under-damped by the arm's
        joint damping alone and the distance readout lags the hand by tens of ms, which turns the
        overshoot into loops; a damper at the hand lets the hand move along the applied force.
        Its size: the arm's own resistance at the hand is anisotropic (hand mass 0.2–1.7 kg,
        joint damping 1.3–12 N·s/m at the hand over the workspace), which bends a path towards
        the light direction; an isotropic ``D`` well above it straightens the paths
        (docs/reaching.md). Held over each control period, the damper must stay below
        ``m_min / period`` ≈ 19 N·s/m (the lightest hand mass, 0.19 kg, over 10 ms), beyond
        which it over-corrects the velocity every period.
    joint_damping : float
        Joint viscosity ``B`` (N·m·s/rad) of the arm the circuit builds when none is given (4.0,
        the plant's default).
    block : Quantity (time)
        Learning step (100 ms); a whole multiple of ``control_period``.
    control_period : Quantity (time)
        Period at which the network and the arm exchange state (10 ms).
    gamma : float
        TD discount (0.9).
    trace_decay : float
        λ of the actors' eligibility per block (0.7).
    actor_learning_rate, critic_learning_rate : float
        η_a (1.0) and η_c (0.3).
    temperature : float
        Exploration temperature ``T`` of the actors (0.5, in units of the drive).
    actor_inhibition : float
        Mutual inhibition β between opposite actors (up/down, left/right): each decides on its
        drive minus β times its opponent's (``reaching_opponents`` synapses). 0.0: off (no
        synapses), the actors independent as in the paper.
    critic_prior : float
        Initial critic weights: ``−critic_prior`` on each distance feature and ``+critic_prior``
        on the constant one (0.5), i.e. ``P = 0.5 (1 − Σ_j f_j)`` (the target proximity).
        Interpretation: the critic starts out predicting some reward near a target, so that
        early failures are worse than predicted and wrong actions are unlearned (from 0 the
        critic predicts ≈ 0 where every trial fails and δ ≈ 0 stops the actors learning).
        Every weight is then learned by TD.
    rectified_critic : bool
        The critic's prediction is a firing rate, ``P = max(0, wᵀ f)`` (True). The binary
        reward makes every value ``≥ 0``, but the linear prior is negative more than 0.5 m (in
        the features' L1 sum) from a target and TD pushes it lower while a block fails; a
        linear critic then ends a failed trial with ``δ = 0 − P_{t−1} > 0``, which rewards the
        actions that ran away. False: the linear critic (docs/reaching.md, "Seed 2's stall").
    settle : Quantity (time)
        Actors off at the start of a run so the distance readout catches up (100 ms); a whole
        multiple of ``control_period``.
    reevaluate : {"block", "online", "always"}
        When the actors' binary outputs follow the current readout. ``"block"``: an output is
        decided at the end of a block and held for the next. ``"online"``: so in training, but
        while following trajectories the actors re-evaluate ``A = [Wᵀ f > 0]`` every control
        period. ``"always"`` (default): in training too, each actor draws one uniform ``ξ`` per
        block and outputs ``A = [ξ < σ(Wᵀ f / T)]`` every control period; its eligibility is the
        mean of ``f (A − π)`` over the block's periods. Learning stays once per block.
    """

    distance: DistanceConfig = nested(DistanceConfig)  # noqa: RUF009 - a field()
    gain: float = number(150.0, low=0.0, low_open=True)
    endpoint_damping: float = number(15.0, low=0.0)
    joint_damping: float = number(4.0, low=0.0)
    block: Any = declared(100 * ms, check_quantity, unit=second, positive=True)
    control_period: Any = declared(CONTROL_PERIOD, check_quantity, unit=second, positive=True)
    gamma: float = number(0.9, low=0.0, high=1.0)
    trace_decay: float = number(0.7, low=0.0, high=1.0)
    actor_learning_rate: float = number(1.0, low=0.0)
    critic_learning_rate: float = number(0.3, low=0.0)
    temperature: float = number(0.5, low=0.0, low_open=True)
    actor_inhibition: float = number(0.0, low=0.0)
    critic_prior: float = number(0.5)
    rectified_critic: bool = choice(True, (True, False))
    settle: Any = declared(100 * ms, check_quantity, unit=second, nonnegative=True)
    reevaluate: str = choice("always", ("block", "online", "always"))

    def __post_init__(self):
        validate_fields(self)
        _periods("ReachingConfig", "block", self.block, self.control_period)
        _periods("ReachingConfig", "settle", self.settle, self.control_period)

    # cached: the controller reads them every control period (a Quantity division costs µs)
    @cached_property
    def periods_per_block(self) -> int:
        """Control periods in a full block."""
        return _periods("ReachingConfig", "block", self.block, self.control_period)

    @cached_property
    def settle_periods(self) -> int:
        """Control periods the actors stay off at the start of a trial."""
        return _periods("ReachingConfig", "settle", self.settle, self.control_period)

    @cached_property
    def control_period_s(self) -> float:
        """The control period in seconds (float)."""
        return float(self.control_period / second)

    def actor_critic_config(self) -> ActorCriticConfig:
        """The actors and critic: values at the block's end (the state the actions produced),
        threshold 0, the eligibility decaying by ``trace_decay`` across blocks."""
        return ActorCriticConfig(
            n_critics=1, n_actors=len(PRIMITIVES), gamma=self.gamma,
            critic_learning_rate=self.critic_learning_rate,
            actor_learning_rate=self.actor_learning_rate, threshold=0.0,
            temperature=self.temperature, trace_decay=self.trace_decay, averaged=False,
            opponents=_OPPONENTS if self.actor_inhibition > 0 else None,
            inhibition=self.actor_inhibition, rectified_critic=self.rectified_critic)


@dataclass(frozen=True)
class MovementRules:
    """When the controller counts a movement reached, failed or timed out (m and s).

    Attributes
    ----------
    train_tolerance : float
        Distance (m) at which a training movement counts as done (0.12: generous, so that an
        exploring agent succeeds by chance now and then).
    movement_timeout : float
        Seconds a training movement may take (2.0).
    runaway : float
        A training trial fails at once when the hand gets this much (m) farther from the target
        than it started (1.0 m).
    follow_tolerance : float
        Online reaching: distance (m) counted as "at the point" (0.02). The next point is shown
        once the hand has stayed this close for ``follow_hold``, so the hand turns towards it from
        up to this far away: the tolerance bounds the trajectory error from below.
    follow_hold : float
        Seconds the hand must stay within ``follow_tolerance`` before the next point (0.05).
    follow_timeout : float
        Seconds after which the next point is shown anyway (1.5).
    """

    train_tolerance: float = number(0.12, low=0.0, low_open=True)
    movement_timeout: float = number(2.0, low=0.0, low_open=True)
    runaway: float = number(1.0, low=0.0, low_open=True)
    follow_tolerance: float = number(0.02, low=0.0, low_open=True)
    follow_hold: float = number(0.05, low=0.0)
    follow_timeout: float = number(1.5, low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)


@dataclass
class TrainingReport:
    """What policy training did.

    Attributes
    ----------
    trials : int
        Trials used in all (the paper's "trials to convergence" when ``converged``).
    trials_per_block : list of int
    successes : list of bool
        Outcome of every trial, in order.
    converged : bool
        Every block was passed within ``max_trials``.
    simulated_s, wall_s : float
        Simulated and wall time of training (s).
    """

    trials: int = 0
    trials_per_block: list = field(default_factory=list)
    successes: list = field(default_factory=list)
    block_of_trial: list = field(default_factory=list)
    converged: bool = False
    simulated_s: float = 0.0
    wall_s: float = 0.0


class ReachingCircuit:
    """The built reaching circuit: named Brian2 objects, the arm and its primitives (no Network).

    Attributes
    ----------
    config : ReachingConfig
    distance : DistanceCircuit
    actor_critic : spiking_obs.learning.actor_critic.ActorCritic
    clock : brian2.Clock
        The control clock (``reaching_control_clock``).
    arm : TwoLinkArm
    primitives : PrimitiveSet
    """

    def __init__(self, config: ReachingConfig, distance: DistanceCircuit,
                 actor_critic: ActorCritic, clock: Clock, arm: TwoLinkArm,
                 primitives: PrimitiveSet):
        self.config = config
        self.distance = distance
        self.actor_critic = actor_critic
        self.clock = clock
        self.arm = arm
        self.primitives = primitives

    @property
    def objects(self) -> list:
        """The Brian2 objects of the circuit (the bridge's operation comes from the controller)."""
        return [*self.distance.objects, *self.actor_critic.objects]

    @property
    def actor_weights(self) -> np.ndarray:
        """Actor weights ``(4 features +dx, -dx, +dy, -dy) x (4 actors up, down, left, right)``."""
        return self.actor_critic.actor_matrix[DISTANCE_FEATURES].copy()

    @property
    def critic_weights(self) -> np.ndarray:
        """Critic synapse weights on the five features."""
        return self.actor_critic.critic_matrix[:, 0].copy()

    def set_actor_weights(self, weights) -> None:
        """Write ``(4 distance features x 4 actors)`` weights (the constant feature's stay)."""
        full = self.actor_critic.actor_matrix
        full[DISTANCE_FEATURES] = np.asarray(weights, dtype=float).reshape(4, len(PRIMITIVES))
        self.actor_critic.set_weights(actor=full)

    def policy_agreement(self) -> float:
        """Fraction of the 8 sign relations of an ideal gating the learned actor weights show.

        Each actor should be driven by its own direction's feature (positive weight) and
        suppressed by the opposite one (negative weight). Used to measure, never to act.
        """
        w = self.actor_weights
        good = sum(int(w[OWN_FEATURE[n], k] > 0) + int(w[OPPOSITE_FEATURE[n], k] < 0)
                   for k, n in enumerate(PRIMITIVES))
        return good / (2 * len(PRIMITIVES))


def _check_config(config, who: str) -> ReachingConfig:
    config = ReachingConfig() if config is None else config
    check_instance(who, "config", config, ReachingConfig)
    return config


def declare_reaching_circuit(merged, config: ReachingConfig | None = None, *, seed: int = 0):
    """Declare the circuit's distance liquid as part ``"distance"`` of a merged substrate
    (:class:`~spiking_obs.substrate.liquid.MergedSubstrateBuilder`), drawn from the generator
    :func:`build_reaching_circuit` gives it for ``seed``; then
    ``build_reaching_circuit(config, seed=seed, substrate=merged.build())``. Returns the part."""
    config = _check_config(config, "declare_reaching_circuit")
    return declare_distance_circuit(merged, config.distance,
                                    rng=rng_for(seed, "reaching", "distance"))


def build_reaching_circuit(config: ReachingConfig | None = None, *, seed: int = 0,
                           arm: TwoLinkArm | None = None,
                           primitives: PrimitiveSet | None = None,
                           substrate=None) -> ReachingCircuit:
    """Build the reaching circuit (never builds a Network, never runs).

    Parameters
    ----------
    config : ReachingConfig, optional
    seed : int
        Structure seed (liquid, primitive fit samples).
    arm : TwoLinkArm, optional
        Default ``TwoLinkArm(damping=config.joint_damping)``.
    primitives : PrimitiveSet, optional
        Default :func:`~spiking_obs.motor.primitives.fit_primitives` on ``arm``.
    substrate : spiking_obs.substrate.liquid.Substrate, optional
        A merged substrate holding the distance liquid :func:`declare_reaching_circuit` declared
        (same ``seed``): the distance readout binds to it. Default: a substrate of its own.
    """
    config = _check_config(config, "build_reaching_circuit")
    arm = TwoLinkArm(damping=config.joint_damping) if arm is None else arm
    primitives = (fit_primitives(arm, rng=rng_for(seed, "reaching", "primitives"))
                  if primitives is None else primitives)
    if tuple(primitives.names) != PRIMITIVES:
        raise ConfigError(f"build_reaching_circuit.primitives: expected primitives {PRIMITIVES}, "
                          f"got {primitives.names}")
    _periods("ReachingConfig", "control_period", config.control_period, defaultclock.dt,
             of="the simulation step defaultclock.dt")
    clock = Clock(dt=config.control_period, name="reaching_control_clock")
    distance = build_distance_circuit(config.distance, rng=rng_for(seed, "reaching", "distance"),
                                      clock=clock, substrate=substrate)
    ac = build_actor_critic(distance.readout, "feature", config.actor_critic_config(),
                            clock=clock, prefix="reaching", absorbing=True)
    critic = np.zeros((len(READOUT_UNITS), 1))
    critic[DISTANCE_FEATURES] = -config.critic_prior
    critic[BIAS_FEATURE] = config.critic_prior
    ac.set_weights(critic=critic)
    # the actors' threshold stays 0: their synapses from the constant feature do not learn
    ac.actor_weights.plastic = (np.asarray(ac.actor_weights.i[:]) != BIAS_FEATURE).astype(float)
    return ReachingCircuit(config, distance, ac, clock, arm, primitives)


def start_state(circuit: ReachingCircuit, xy) -> np.ndarray:
    """The arm state at rest with the hand at ``xy`` (the fitted elbow branch)."""
    q = circuit.arm.inverse_kinematics(np.asarray(xy, dtype=float))
    return np.r_[q, 0.0, 0.0]


def check_points(circuit: ReachingCircuit, points, what: str) -> np.ndarray:
    """``points`` (N, 2) as an array, or UnreachableTargetError naming the first bad one."""
    p = check_reachable(points, *circuit.arm.reachable_radii)
    outside = ~DEFAULT_WORKSPACE.contains(p)
    if np.any(outside):
        i = int(np.flatnonzero(outside)[0])
        ws = DEFAULT_WORKSPACE
        raise UnreachableTargetError(
            f"{what}: point {i} at ({p[i, 0]:.3f}, {p[i, 1]:.3f}) m is outside the workspace "
            f"the primitives were fitted on ({ws.r_min} <= r <= {ws.r_max} m, y >= {ws.y_min} m)")
    return p


#: The ``kind`` of a saved reaching policy (:func:`save_reaching_policy`).
POLICY_KIND = "reaching-policy"


def save_reaching_policy(path, circuit: ReachingCircuit, seed: int, **extra):
    """Write a trained circuit's policy (actor and critic weights, the distance readout) and its
    config and structure ``seed`` to ``path`` (:func:`spiking_obs.runner.trained.save_trained`).
    ``extra``: JSON-ready notes (e.g. training trials). Returns the path."""
    from spiking_obs.runner.trained import save_trained

    weights, bias = circuit.distance.weights()
    return save_trained(path, kind=POLICY_KIND, config=circuit.config, seed=seed, extra=extra,
                        arrays={"actor": circuit.actor_critic.actor_matrix,
                                "critic": circuit.actor_critic.critic_matrix,
                                "distance_weights": weights, "distance_bias": bias})


def load_reaching_policy(path, **build) -> ReachingCircuit:
    """Rebuild the circuit a :func:`save_reaching_policy` file was saved from (its config and seed)
    and install the saved weights; ``build``: further :func:`build_reaching_circuit` arguments."""
    from spiking_obs.runner.trained import load_trained

    saved = load_trained(path, kind=POLICY_KIND)
    circuit = build_reaching_circuit(saved.config, seed=saved.seed, **build)
    circuit.distance.set_weights(saved.arrays["distance_weights"], saved.arrays["distance_bias"])
    circuit.actor_critic.set_weights(critic=saved.arrays["critic"], actor=saved.arrays["actor"])
    return circuit


@dataclass
class Movement:
    """The per-trial state of the controller (one place, reset by :meth:`ReachingController.begin`).

    Attributes
    ----------
    mode : {"idle", "distance", "train", "follow"}
    targets : ndarray (N, 2)
        The points to reach, in order (m).
    k : int
        Index of the current target.
    periods, move_periods, block_periods : int
        Control periods since the trial, the current movement and the current block began.
    hold : int
        Consecutive periods within tolerance.
    d0 : float
        Distance (m) to the current target when its movement began.
    path, times, shown : list
        Hand positions (m), times (s) and the index of the target shown, one per control period.
    block_lengths : list of int
        Control periods of every block that ended (the first decision excluded).
    move_times : list of float
        Seconds each reached target's movement took.
    success : bool
    timeouts : int
        Points shown after ``follow_timeout`` rather than reached.
    """

    mode: str = "idle"
    targets: Any = None
    k: int = 0
    periods: int = 0
    move_periods: int = 0
    block_periods: int = 0
    hold: int = 0
    d0: float = 0.0
    path: list = field(default_factory=list)
    times: list = field(default_factory=list)
    shown: list = field(default_factory=list)
    block_lengths: list = field(default_factory=list)
    move_times: list = field(default_factory=list)
    success: bool = False
    timeouts: int = 0


class ReachingController:
    """The trial logic and the force law between the circuit and the arm (every control period).

    It decides which target is shown, when a movement is reached or failed, when a block ends
    and with what reward; the actor-critic's Brian2 code does the rest. Its ``bridge`` is the one
    :class:`~spiking_obs.motor.coupling.ArmBridge` of the circuit (on the control clock, the torque
    read after the network's code of the period).

    Parameters
    ----------
    circuit : ReachingCircuit
    on_done : callable, optional
        Called (no arguments) when a trial is decided, e.g. ``Network.stop``.
    rules : MovementRules, optional
        When a movement is reached, failed or timed out (default ``MovementRules()``); the
        experiment that runs the controller sets its own (``rules`` is a plain attribute).
    """

    def __init__(self, circuit: ReachingCircuit, on_done=None,
                 rules: MovementRules | None = None):
        self.circuit = circuit
        self.config = circuit.config
        self.on_done = on_done
        self.rules = MovementRules() if rules is None else rules
        # the config is frozen: its derived period counts once, not every control period
        self._settle_periods = self.config.settle_periods
        self._periods_per_block = self.config.periods_per_block
        self.movement = Movement()
        self.signal = None              # (hand, target) training signals of the distance mode
        self.states: list = []          # liquid states sampled in the distance mode
        self._out = circuit.distance.readout.variables["out"]
        self._outputs = circuit.actor_critic.actor.variables["output"]
        self.bridge = ArmBridge(circuit.arm, torque=self.torque, outputs=[self.on_period],
                                clock=circuit.clock, deferred=True,
                                y0=self.start_state(REST_HAND),
                                name="reaching_arm")

    def start_state(self, xy) -> np.ndarray:
        """The arm state at rest with the hand at ``xy`` (:func:`start_state`)."""
        return start_state(self.circuit, xy)

    def check_points(self, points, what: str) -> np.ndarray:
        """``points`` (N, 2) as an array (:func:`check_points`)."""
        return check_points(self.circuit, points, what)

    # -- trials ------------------------------------------------------------------------------
    def begin(self, mode: str, start=None, targets=None, greedy: bool = False) -> None:
        """Start a trial (``"train"``, ``"follow"``) or the distance training (``"distance"``).

        ``greedy``: a training trial (training's tolerances and timeouts) with exploration and
        learning off, the policy as it would follow (``pass_greedy``)."""
        cfg = self.config
        self.movement = Movement(mode=mode)
        ac = self.circuit.actor_critic
        if mode == "distance":
            self.states = []
            ac.begin_episode(learn=False, explore=False)
            self.bridge.frozen = True
            self.bridge.reset()
            return
        m = self.movement
        m.targets = np.asarray(targets, dtype=float)
        m.d0 = float(np.hypot(*(m.targets[0] - np.asarray(start, float))))
        train = mode == "train"
        reeval = cfg.reevaluate == "always" or (cfg.reevaluate == "online" and not train)
        ac.begin_episode(learn=train and not greedy, explore=train and not greedy,
                         reevaluate=reeval)
        self.bridge.frozen = False
        self.bridge.reset(self.start_state(start))

    def finish(self) -> None:
        """Back to idle after a run (the arm stays where it is)."""
        self.movement.mode = "idle"

    # -- the bridge's callables ----------------------------------------------------------------
    def torque(self, t, y) -> np.ndarray:
        """Joint torque: active primitives scaled by the readout distance along their axis, and
        the hand-space damper."""
        if self.movement.mode in ("idle", "distance"):
            return np.zeros(2)
        cfg = self.config
        # the readout and the actors' outputs as Brian2 computed them in the period being applied
        out = self._out.get_value()
        cap = cfg.distance.feature_scale
        scale = (min(abs(float(out[0])), cap), min(abs(float(out[2])), cap))   # |dx|, |dy|
        gain = cfg.gain
        activations = np.array([gain * a * scale[axis] for a, axis in
                                zip(self._outputs.get_value().tolist(), _AXIS)])
        tau = self.circuit.primitives.torque(y[:2], activations)
        if cfg.endpoint_damping:
            jac = self.circuit.arm.jacobian(y[:2])
            tau = tau - cfg.endpoint_damping * jac.T @ (jac @ y[2:])
        return tau

    def on_period(self, t, y) -> None:
        """Every control period: write positions into the distance LSM, judge the movement."""
        m = self.movement
        if m.mode == "distance":
            self._distance_step()
            return
        if m.mode == "idle":
            return
        cfg, rules = self.config, self.rules
        arm, distance = self.circuit.arm, self.circuit.distance
        hand = arm.forward_kinematics(y[:2])
        m.path.append(hand)
        m.times.append(t)
        m.shown.append(m.k)
        target = m.targets[m.k]
        distance.set_positions(hand, target)
        m.periods += 1
        m.move_periods += 1
        if m.periods <= self._settle_periods:
            return
        first = m.periods == self._settle_periods + 1
        m.block_periods += 1
        dist = float(np.hypot(target[0] - hand[0], target[1] - hand[1]))
        train = m.mode == "train"
        tol = rules.train_tolerance if train else rules.follow_tolerance
        m.hold = m.hold + 1 if dist < tol else 0
        hold_needed = 1 if train else max(1, int(round(rules.follow_hold / cfg.control_period_s)))
        reached = m.hold >= hold_needed
        elapsed = m.move_periods * cfg.control_period_s
        timeout = rules.movement_timeout if train else rules.follow_timeout
        failed = False
        if train and not reached:
            failed = (elapsed >= timeout or dist > m.d0 + rules.runaway
                      or not DEFAULT_WORKSPACE.contains(hand))
        if not train and not reached and elapsed >= timeout:
            reached = True  # online reaching: show the next point anyway
            m.timeouts += 1
        if first or reached or failed or m.block_periods >= self._periods_per_block:
            self._end_block(reached, failed, first)

    def _end_block(self, reached: bool, failed: bool, first: bool) -> None:
        """The block ends in this control period: tell the actor-critic (reward, last), restart
        the block clock, move on to the next target."""
        m = self.movement
        last = reached and m.k == len(m.targets) - 1
        terminal = last or failed
        self.circuit.actor_critic.end_block(1.0 if last else 0.0, last=terminal)
        self._close_block(reached, first)
        if terminal:
            m.success = last
            if self.on_done is not None:
                self.on_done()
            return
        if reached:
            m.k += 1
            m.move_periods = 0
            m.hold = 0
            m.d0 = float(np.hypot(*(m.targets[m.k] - m.path[-1])))

    def _close_block(self, reached: bool, first: bool) -> None:
        """The block clock's bookkeeping at a block's end: its length, the movement time of a
        reached target."""
        m = self.movement
        if not first:
            m.block_lengths.append(m.block_periods)
        m.block_periods = 0
        if reached:
            m.move_times.append(m.move_periods * self.config.control_period_s)

    def _distance_step(self) -> None:
        hand, target = self.signal
        k = len(self.states)
        if k < len(hand):
            self.states.append(self.circuit.distance.states_now())
            self.circuit.distance.set_positions(hand[k], target[k])


class DemonstratingController(ReachingController):
    """The reaching controller plus a known higher-order force, for a fixed-length reach.

    With :meth:`demonstrate` it runs the trained policy as :meth:`ReachingController.begin`
    ``("follow", ...)`` does (exploration and learning off, the distance LSM on the arm's true
    end point) and adds, from movement onset (the end of ``settle``, when the actors first
    act), the torque ``primitives.torque(q, a_h(t))`` of ``force`` (eq 8: the linear sum of the
    policy's and the force's primitive fields; ``a_h`` is the force's magnitude on its
    direction's primitive, :meth:`spiking_obs.motor.force.HigherOrderForce.activations`) at
    ``t = k · control_period`` in control period ``k`` after onset, held over the period like
    the policy's torque. The run does not end when the hand reaches the target or after
    ``follow_timeout``: the target stays shown and the policy keeps acting, so a run of any
    length records the whole reach. Until it reaches, a run is period by period the one
    :meth:`ReachingController.begin` ``("follow", ...)`` gives (no force): it reuses the same
    trial logic and changes only what happens at the target.

    Without :meth:`demonstrate` (training, following) it is a :class:`ReachingController`.

    Parameters
    ----------
    circuit : ReachingCircuit
    on_done : callable, optional
    """

    def __init__(self, circuit: ReachingCircuit, on_done=None,
                 rules: MovementRules | None = None):
        super().__init__(circuit, on_done=on_done, rules=rules)
        self.force = None           # the higher-order force of the current demonstration
        self.fixed_length = False   # a demonstration: the run never ends at the target

    def demonstrate(self, start, target, force) -> None:
        """Start a fixed-length reach from rest at ``start`` to ``target`` (m) with ``force``
        (a :class:`~spiking_obs.motor.force.HigherOrderForce` or ``ForceProfile``; ``None``:
        no force). Then ``run()`` the Network for as long as the record should be."""
        if force is not None and not hasattr(force, "activations"):
            raise ConfigError(f"DemonstratingController.force: expected a HigherOrderForce, "
                              f"a ForceProfile or None, got {force!r}")
        start, target = self.check_points([start, target], "demonstrate (start, target)")
        self.begin("follow", start, target[None])
        self.force = force
        self.fixed_length = True

    def finish(self) -> None:
        """Back to idle; the force is off until the next :meth:`demonstrate`."""
        super().finish()
        self.force = None
        self.fixed_length = False

    def onset_period(self) -> int:
        """Index, among the run's control periods, of the first one after ``settle``."""
        return self._settle_periods

    def torque(self, t, y) -> np.ndarray:
        """The policy's torque plus, from onset, the higher-order force's."""
        tau = super().torque(t, y)
        if self.force is None or self.movement.mode != "follow":
            return tau
        # the bridge reads the torque of period k after on_period counted k + 1 periods
        k = self.movement.periods - 1 - self._settle_periods
        if k < 0:
            return tau
        a = self.force.activations(k * self.config.control_period_s)
        return tau + self.circuit.primitives.torque(y[:2], a)

    def _end_block(self, reached: bool, failed: bool, first: bool) -> None:
        """As :meth:`ReachingController._end_block`, but a demonstration that reaches its
        target (or times out on it) ends the block only: the target stays shown."""
        m = self.movement
        if not (self.fixed_length and reached and m.k == len(m.targets) - 1):
            super()._end_block(reached, failed, first)
            return
        self.circuit.actor_critic.end_block(0.0, last=False)
        self._close_block(True, first)
        m.move_periods = 0
        m.hold = 0
