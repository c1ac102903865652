"""Covert observation pathway: the agent rehearses its own movement while its arm stays still.

Paper §5.7, docs/model.md §0, §5, §8 (the protocol: docs/observation.md). During observation the
agent perceives the demonstrator's hand (observation model → egocentric estimate → SOM labels),
and **covertly** simulates its own movement with its current higher-order parameters: its motor
commands drive an *internal model* of its arm, whose joint angles the forward model turns into a
hand estimate and the SOM into labels. The real arm's bridge is frozen (it reads and records the
rehearsed motor command but never moves). Comparing covert with perceived labels, the agent adjusts
only the higher-order parameters ``(F0, decay)`` of the force ``F_h(t) = F0·exp(−decay·t)·d``
(:class:`spiking_obs.motor.force.HigherOrderForce`).

Parts
-----
:class:`StateEstimation`
    The agent's forward model, observation model and symbolic map, trained on its own reaches
    (:func:`train_state_estimation`).
:func:`motor_torque`
    The motor command: the reaching controller on the *estimated* hand plus the higher-order
    force, through the fitted primitives. The reaching part is the reference controller of
    :mod:`spiking_obs.motor.force` (a Cartesian spring split onto the four primitives), standing
    in for the learned reaching policy until the agent wires it in.
:class:`InternalArmModel`
    A Brian2 ``NetworkOperation`` (fixed name) that steps ``K`` copies of the agent's arm, one per
    rehearsed candidate force, every control period and records their covert labels: the
    candidates of one trial are rehearsed side by side in one ``run()``.
:class:`PlannerLearner`, :class:`CovertPlanner`
    The default learner, the spiking higher-order pathway: copies of the planning liquid
    (:class:`circuits.higher_order.PlannerBank`) read covert and perceived label sequences; the
    liquid's readout, trained on the agent's own covert rehearsals, moves the parameters by the
    difference of its two readings.
:class:`CovertDorsal`, :func:`dorsal_rehearsal_forces`, :func:`fit_dorsal_direction_readout`,
:func:`dorsal_direction`
    The direction from the dorsal stream: copies of it (:class:`circuits.dorsal.DorsalBank`)
    watch the agent's own covert movements of trial 1, which train its readout of the extra
    force, and the perceived demonstration, whose estimated force gives the direction.
:class:`HigherOrderLearner`
    The NumPy reference learner (``learner="lm"``): Levenberg–Marquardt on the label residuals,
    central differences from the rehearsed candidates; the direction is chosen in the first
    trial from probes along each primitive (both learners).
:func:`build_observation_pathway`
    The frozen real-arm bridge and the internal model, as named Brian2 objects for one Network.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from brian2 import Clock, NetworkOperation, second

from circuits.state_estimation import (ForwardModel, ForwardModelConfig, JointCodeConfig,
                                       ObservationModel, ObservationModelConfig, SymbolicMap,
                                       SymbolicMapConfig, encode_joint_angles, reach_movements)
from circuits.dorsal import fit_dorsal_readout
from circuits.higher_order import fit_planner_sequence_readout, planner_sequence_features
from spiking_obs.config import (check_array, check_int, check_number, choice, declared, integer,
                                nested, number, validate_fields)
from spiking_obs.motor.force import check_rate_range
from spiking_obs.motor.coupling import ArmBridge
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import (DIRECTIONS, ForceProfile, HigherOrderForce,
                                      ReferenceReachConfig, reference_activations)
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import PRIMITIVE_DIRECTIONS
from spiking_obs.runtime import rng_for

__all__ = ["ObservationConfig", "PlannerLearnerConfig", "DorsalDirectionConfig", "StateEstimation",
           "train_state_estimation", "motor_torque",
           "InternalArmModel", "HigherOrderLearner", "PlannerLearner", "CovertPlanner",
           "CovertDorsal", "dorsal_rehearsal_forces", "fit_dorsal_direction_readout",
           "dorsal_direction",
           "PERCEIVED", "SILENT", "ObservationPathway", "Percept",
           "build_observation_pathway"]


@dataclass(frozen=True)
class PlannerLearnerConfig:
    """The spiking higher-order learner (``ObservationConfig.learner="planner"``).

    Attributes
    ----------
    copies : int
        Copies of the planning liquid simulated side by side (32): the rehearsals of one run.
    window : float
        The part of a covert trial (s) the planning liquid reads (0.8: the force has fallen to
        below a fifth of its start by then for every decay of the rehearsal range but the
        slowest; the rest of the path is the reaching controller's). At most
        ``ObservationConfig.trial_duration``.
    f0_range, decay_range : (float, float)
        Where the agent's own training rehearsals draw ``F0`` (N) and ``decay`` (1/s): wider than
        any demonstration, inside ``ObservationConfig.f0_bounds`` / ``decay_bounds``.
    rate : float
        η of the update ``u ← u + η (readout(perceived) − readout(covert))`` (1: step by the
        whole difference the readout sees).
    max_step : float
        Largest change of a normalised target in one trial (0.25).
    anneal : float or None
        The step size falls as ``η_k = rate / (1 + (k − 1) / anneal)`` over the planner's steps
        ``k = 1, 2, …`` (trial 2 takes step 1): 2 (trials) — the first step is whole, the tenth
        a sixth. Why: each step is the difference of two readouts of spiking copies, so it
        carries their spike noise; a constant rate keeps the parameters wandering about the
        solution by that noise for ever, a falling one (a Robbins–Monro schedule) averages it
        out and lets them settle. ``None``: a constant rate.
    min_step : float
        No step is taken when the two readouts differ by less than this on both normalised
        targets (0.01: 0.4 N of start force, 0.27 N·s of impulse): they no longer tell the
        perceived from the covert labels by more than a label-invisible change. It tests the
        readouts' difference, not the step: tested on the step, which the falling rate makes
        small, it stopped the learner after 4–8 trials at paper size while the readouts still
        differed by 1 N, the same sign every trial (issue 21's paper-size run).
    alpha : float
        Ridge penalty of the planner's readout (100; :func:`fit_planner_sequence_readout`).
    seen_rehearsals : bool
        The planning liquid reads the agent's own rehearsals as it sees a demonstration
        (opt-in; default False): each copy's hand path through the observation model, with its
        noise σ and the percept's smoothing, then the map's labels
        (:meth:`InternalArmModel.planned_hands`), so the readout is fitted on, and in the
        observation trials compares, sequences of the same kind as the perceived one. Default:
        the rehearsals' noise-free covert labels. Measured (docs/observation.md, session 15):
        at quick size (6 trials) it roughly halves the errors against the prior; at paper size
        (40 trials) it did not help — executed 0.76 against 0.82 × prior-only, but the start
        force, decay, straight-reach rule and convergence no better or worse — so it is opt-in
        for now (that comparison crosses package versions). An interpretation either way: the
        paper does not say how the covert sequence is presented to the planning liquid.
    executes : {"lowest_sse", "settled"}
        Which parameters the agent executes after observation (:meth:`PlannerLearner.learned`):
        ``"lowest_sse"`` (default), those of the trial whose covert labels came closest to the
        perceived ones; ``"settled"``, those the planner holds after its last step, where its
        two readouts agree — the planning readout's answer, which the paper's agent uses. The
        lowest SSE fits the perceived labels' noise too: it is often a trial of the first few,
        which the planner then left (issue 21's paper-size runs). Both are reported
        (``f0_error_n`` and ``settled_f0_error_n``, docs/observation.md). Measured (session
        16, paper size): the settled parameters execute as well, their start force is as
        good, their decay worse (weak, fast forces' decays drift past the rehearsal range), so
        the default stays; at quick size (6 trials) they execute a little better.
    within_rehearsals : bool
        Keep the planner's parameters inside ``f0_range`` and ``decay_range``, where its readout
        (and the attractor) was trained, instead of ``ObservationConfig.f0_bounds`` /
        ``decay_bounds`` (0–40 N, 0.5–15 /s; opt-in, default False). Why one would: a readout
        says little outside the range it was fitted on, and a weak, fast force's decay drifted
        to the 15 /s bound there (issue 21's paper-size runs). The demonstrations are drawn
        inside these ranges, so a clamp never moves a parameter away from the demonstrated
        value; it changes the steps that follow, though.
    """

    copies: int = integer(32, minimum=2)
    window: float = number(0.8, low=0.0, low_open=True)
    f0_range: tuple[float, float] = declared((5.0, 40.0), check_rate_range)
    decay_range: tuple[float, float] = declared((1.5, 7.5), check_rate_range)
    rate: float = number(1.0, low=0.0, low_open=True)
    max_step: float = number(0.25, low=0.0, low_open=True)
    anneal: float | None = number(2.0, low=0.0, low_open=True, optional=True)
    min_step: float = number(0.01, low=0.0)
    alpha: float = number(100.0, low=0.0)
    seen_rehearsals: bool = choice(False, (False, True))
    executes: str = choice("lowest_sse", ("lowest_sse", "settled"))
    within_rehearsals: bool = choice(False, (False, True))

    def __post_init__(self):
        validate_fields(self)


@dataclass(frozen=True)
class DorsalDirectionConfig:
    """The force's direction from the dorsal stream (``ObservationConfig.direction_source=
    "dorsal"``: :class:`CovertDorsal`, :func:`dorsal_direction`).

    Attributes
    ----------
    rehearsals : int
        The agent's own rehearsals in trial 1 that train the dorsal readout, random ``F0`` and
        ``decay`` (the planner's rehearsal ranges), the four directions in turn (16); the
        straight reach and the four probes of the trial train it too.
    watchers : int
        Copies of the dorsal stream that watch the perceived demonstration (4): the estimate is
        their mean (each copy's inputs are Poisson: more copies, less noise).
    from_sample : int
        The first 10 ms state sample of the planner's window that trains and reads the dorsal
        readout (10: the first 100 ms carry no bend yet). Inside the planner's window.
    min_force, margin : float
        The dorsal estimate is *ambiguous* (the probes decide) when its projection on the best
        direction is below ``min_force`` (N) or exceeds the second best by less than
        ``margin`` (N).
    """

    rehearsals: int = integer(16, minimum=4)
    watchers: int = integer(4, minimum=1)
    from_sample: int = integer(10, minimum=0)
    min_force: float = number(5.0, low=0.0)
    margin: float = number(2.0, low=0.0)

    def __post_init__(self):
        validate_fields(self)

    @property
    def copies(self) -> int:
        """Copies of the dorsal stream: the straight reach, the four probes, the rehearsals and
        the watchers (25)."""
        return 1 + len(DIRECTIONS) + self.rehearsals + self.watchers


@dataclass(frozen=True)
class ObservationConfig:
    """The observation protocol and the higher-order learner.

    Attributes
    ----------
    trial_duration : float
        Length of an observation (and execution) trial (s), 1.5 (paper §5.7).
    period : float
        Control period (s), 0.01: the arm, the labels and the motor command are updated every
        10 ms.
    samples_per_block : int
        Control periods per 100 ms time block (the SSE's unit of time).
    reach : ReferenceReachConfig
        The reaching controller's spring and force cap.
    f0_init, decay_init : float
        The agent's higher-order parameters before observation: no extra force (a straight
        reach, ``F0 = 0`` N) and a mid-range decay (3.5 /s).
    probe_f0 : float
        Start force (N) of the first trial's four probes, one along each primitive, that choose
        the direction.
    step_f0, step_decay : float
        Half-widths of the central differences (N, 1/s). Wide, because the labels are discrete:
        a difference must move some labels to see a slope.
    max_step : (float, float)
        Largest change of ``(F0, decay)`` in one trial.
    f0_bounds, decay_bounds : (float, float)
        Where the parameters are kept (N; 1/s).
    damping : float
        Levenberg–Marquardt's initial damping (relative to ``diag(JᵀJ)``).
    min_step : (float, float)
        A proposed change of ``(F0, decay)`` smaller than this on both (N, 1/s) is not taken:
        the learner has converged and keeps rehearsing its best parameters.
    learner : str
        ``"planner"`` (default): the spiking higher-order pathway — the planning liquid's
        readout, trained on the agent's own covert rehearsals, compares what it makes of the
        perceived and of the covert labels (:class:`PlannerLearner`). ``"lm"``: the NumPy
        reference, a Levenberg–Marquardt fit of ``(F0, decay)`` on the label residuals
        (:class:`HigherOrderLearner`).
    planner : PlannerLearnerConfig
        The planner learner's liquid copies, window, rehearsal ranges and update rule.
    direction_source : str
        Where the planner learner takes the force's direction from: ``"dorsal"`` (default) — the
        dorsal stream's estimate of the demonstration's extra force (:class:`CovertDorsal`,
        :func:`dorsal_direction`), its readout trained on the agent's own covert rehearsals of
        trial 1, with the probes' choice as the fallback when the estimate is ambiguous;
        ``"probes"``: the label probes of trial 1 (:class:`HigherOrderLearner`). The ``"lm"``
        learner always uses the probes.
    dorsal : DorsalDirectionConfig
        The dorsal direction's rehearsals, watchers and ambiguity thresholds.
    smoothing : int
        The perceived trajectory the agent keeps is the centred moving average of its views over
        this many control periods (5: 50 ms). Interpretation: the paper's agent keeps track of the
        demonstration "with very good accuracy" at σ = 0.05 m; single views are σ off, and a
        short average of consecutive views (shorter than the movement's own time scale, ~0.3 s)
        is the simplest estimate of a smooth movement from them.
    """

    trial_duration: float = number(1.5, low=0.0, low_open=True)
    period: float = 0.01
    samples_per_block: int = integer(10)
    reach: ReferenceReachConfig = nested(ReferenceReachConfig)  # noqa: RUF009 - a field()
    f0_init: float = 0.0
    decay_init: float = 3.5
    probe_f0: float = number(20.0, low=0.0, low_open=True)
    step_f0: float = number(3.0, low=0.0, low_open=True)
    step_decay: float = number(0.75, low=0.0, low_open=True)
    max_step: tuple[float, float] = declared((10.0, 2.0), check_array, shape=(2,))
    f0_bounds: tuple[float, float] = declared((0.0, 40.0), check_array, shape=(2,))
    decay_bounds: tuple[float, float] = declared((0.5, 15.0), check_rate_range)
    damping: float = number(0.1, low=0.0, low_open=True)
    min_step: tuple[float, float] = declared((0.2, 0.05), check_array, shape=(2,))
    smoothing: int = integer(5)
    learner: str = choice("planner", ("planner", "lm"))
    planner: PlannerLearnerConfig = nested(PlannerLearnerConfig)  # noqa: RUF009 - a field()
    direction_source: str = choice("dorsal", ("dorsal", "probes"))
    dorsal: DorsalDirectionConfig = nested(DorsalDirectionConfig)  # noqa: RUF009 - a field()

    def __post_init__(self):
        validate_fields(self)
        check_number(self, "period", self.period, low=0.0, low_open=True,
                     high=self.trial_duration)
        if self.n_steps % self.samples_per_block:
            raise ConfigError(f"ObservationConfig.samples_per_block: must divide the trial's "
                              f"{self.n_steps} control periods, got {self.samples_per_block}")
        if not 0 <= self.f0_bounds[0] < self.f0_bounds[1]:
            raise ConfigError(f"ObservationConfig.f0_bounds: expected 0 <= low < high (N), got "
                              f"{self.f0_bounds!r}")
        check_number(self, "f0_init", self.f0_init, low=self.f0_bounds[0], high=self.f0_bounds[1])
        check_number(self, "decay_init", self.decay_init, low=self.decay_bounds[0],
                     high=self.decay_bounds[1])
        check_number(self, "planner.window", self.planner.window, low=0.0, low_open=True,
                     high=self.trial_duration)
        check_int(self, "dorsal.from_sample", self.dorsal.from_sample, minimum=0,
                  maximum=self.planner_blocks * self.samples_per_block - 1)

    @property
    def n_steps(self) -> int:
        """Control periods in a trial (150)."""
        return int(round(self.trial_duration / self.period))

    @property
    def planner_blocks(self) -> int:
        """100 ms blocks of the planner's window (8)."""
        return int(round(self.planner.window / (self.period * self.samples_per_block)))

    @property
    def time(self) -> np.ndarray:
        """The trial's control-period start times (s), shape (n_steps,)."""
        return self.period * np.arange(self.n_steps)


# --------------------------------------------------------------------------------- state estimation
#: Joint ranges (rad) of the elbow-up branch (``q2 ≤ 0``) over the task workspace — shoulder
#: 0.74…3.92, elbow −2.53…−1.11 — the branch the motor primitives are fitted on and the
#: demonstrations use; the forward model's population code spans them.
ELBOW_UP_RANGE = ((0.0, 1.5 * np.pi), (-np.pi, 0.0))

@dataclass
class StateEstimation:
    """The agent's state-estimation pathway: forward model, observation model, symbolic map."""

    forward: ForwardModel
    observation: ObservationModel
    som: SymbolicMap

    @property
    def side(self) -> int:
        return self.som.config.side

    def perceive_point(self, xy_demonstrator, n_views: int) -> np.ndarray:
        """The egocentric estimate (m, (2,)) of a still point of the demonstrator's side (its
        resting hand, the object) from the mean of ``n_views`` noisy views of it."""
        n = check_int("StateEstimation.perceive_point", "n_views", n_views, minimum=1)
        views = np.tile(np.asarray(xy_demonstrator, dtype=float).reshape(1, 2), (n, 1))
        return self.observation.observe(views).mean(axis=0)

    def perceive_demonstration(self, hand_demonstrator, object_demonstrator, arm,
                               smoothing: int = 1, rest_views: int = 20) -> Percept:
        """Everything the agent takes from watching a demonstration (:class:`Percept`): the
        perceived hand path and its labels (:meth:`perceive`), the start of the hand from
        ``rest_views`` views of it at rest before it moves, the object's position from as many
        views as the path has samples, and the start posture: ``arm``'s elbow-up inverse
        kinematics of the perceived start (brought inside the reachable annulus), at rest."""
        hand = np.asarray(hand_demonstrator, dtype=float)
        path, labels = self.perceive(hand, smoothing)
        start = self.perceive_point(hand[0], rest_views)
        target = self.perceive_point(object_demonstrator, len(hand))
        q = arm.inverse_kinematics(_reachable(start, arm), elbow_up=True)
        return Percept(path, labels, start, np.r_[q, 0.0, 0.0], target)

    def perceive(self, hand_demonstrator, smoothing: int = 1, rng=None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """The egocentric estimate (m, (T, 2)) and labels (T,) of a demonstrated hand path.

        ``smoothing`` (control periods, odd): a centred moving average of the per-view estimates
        (shrunk at the ends), the perceived trajectory the agent keeps; 1 keeps every view as it is.
        ``rng``: the views' noise generator (:meth:`ObservationModel.perceive`; default the
        observation model's own).
        """
        estimate = self.observation.observe(hand_demonstrator, rng)
        if smoothing > 1:
            estimate = _moving_average(estimate, int(smoothing))
        return estimate, self.som.label(estimate)


@dataclass(frozen=True)
class Percept:
    """What the agent perceived of a demonstration: all that reaches its learner, its covert
    rehearsals and its execution (no ground truth of the demonstration does).

    Attributes
    ----------
    hand : ndarray (T, 2)
        The egocentric estimate of the demonstrator's hand (m), one per control period.
    labels : ndarray (T,)
        Its SOM labels.
    start : ndarray (2,)
        The perceived start of the hand (m).
    start_state : ndarray (4,)
        The start posture of the rehearsals and the execution: the inverse kinematics of
        ``start``, at rest.
    target : ndarray (2,)
        The perceived object position (m): the target of the rehearsals and the execution.
    """

    hand: np.ndarray
    labels: np.ndarray
    start: np.ndarray
    start_state: np.ndarray
    target: np.ndarray

    def __post_init__(self):
        for name in ("hand", "start", "start_state", "target"):
            value = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value)):
                raise ConfigError(f"Percept.{name}: expected finite values, got {value!r}")

    @property
    def key(self) -> str:
        """A digest of what was perceived (keys the draws of the trials made from it)."""
        data = b"".join(np.ascontiguousarray(np.asarray(getattr(self, k), float)).tobytes()
                        for k in ("hand", "start", "target"))
        return hashlib.sha256(data).hexdigest()[:16]


def _reachable(xy, arm) -> np.ndarray:
    """``xy`` (m) moved radially inside ``arm``'s reachable annulus if it lies outside."""
    xy = np.asarray(xy, dtype=float)
    r_min, r_max = arm.reachable_radii
    r = float(np.hypot(*xy))
    inside = float(np.clip(r, r_min * (1 + 1e-6) + 1e-9, r_max * (1 - 1e-6)))
    return xy if r == inside else (xy * inside / r if r > 0 else np.array([inside, 0.0]))


def _moving_average(x: np.ndarray, window: int) -> np.ndarray:
    half = window // 2
    csum = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), x]), axis=0)
    idx = np.arange(len(x))
    lo, hi = np.maximum(idx - half, 0), np.minimum(idx + half + 1, len(x))
    return (csum[hi] - csum[lo]) / (hi - lo)[:, None]


def train_state_estimation(rng, *, noise_sd: float = 0.05, n_labels: int = 81,
                           n_reaches: int = 60, forward: ForwardModel | None = None,
                           arm: TwoLinkArm | None = None, map_rng=None) -> StateEstimation:
    """Train the three models on the agent's own reaches (and the demonstrator's, for the
    observation model) as in :mod:`circuits.state_estimation`, on the elbow-up branch
    (:data:`ELBOW_UP_RANGE`: the primitives' and the demonstrations' postures).

    ``forward`` reuses a trained forward model (the one the agent has; only the observation model
    depends on the noise and only the map on its size); ``arm`` gives the postures (default
    :class:`~spiking_obs.motor.arm.TwoLinkArm`). ``n_reaches`` point-to-point reaches train
    each model. ``map_rng`` trains the map (default: the generator of the other two, after
    them): a map of its own generator does not depend on the perception noise, so every noise
    condition of one agent labels its own movements alike.
    """
    gen = rng_for(rng, "state-estimation")
    arm = TwoLinkArm() if arm is None else arm
    if forward is None:
        code = JointCodeConfig(joint_range=ELBOW_UP_RANGE)
        xy = reach_movements(n_reaches, rng=gen).flat_xy()
        forward = ForwardModel(ForwardModelConfig(code=code), rng=gen)
        forward.fit(arm.inverse_kinematics(xy, elbow_up=True))
    om = ObservationModel(ObservationModelConfig(noise_sd=noise_sd), rng=gen)
    om.fit(reach_movements(n_reaches, rng=gen).flat_xy())
    gen = gen if map_rng is None else rng_for(map_rng, "map")
    som = SymbolicMap(SymbolicMapConfig(n_labels=n_labels), rng=gen)
    xy = reach_movements(n_reaches, rng=gen).flat_xy()
    # the rate noise from this call's generator, not the (shared) forward model's own
    q = arm.inverse_kinematics(xy, elbow_up=True)
    rates = encode_joint_angles(q, forward.config.code, gen)
    som.fit(forward.predict_rates(rates))
    return StateEstimation(forward, om, som)


def motor_torque(prims, q, hand_estimate, target, force: HigherOrderForce, t: float,
                 reach: ReferenceReachConfig) -> np.ndarray:
    """Joint torque (N·m): reaching activations on the estimated hand + ``force`` at time ``t``."""
    a = reference_activations(hand_estimate, target, reach) + force.activations(t)
    return prims.torque(q, a)


# --------------------------------------------------------------------------------- internal model
class InternalArmModel:
    """``K`` internal copies of the agent's arm rehearsing candidate forces (covert movement).

    Every control period: the forward model estimates each copy's hand from its joint angles (on
    the population code's mean rates: a rehearsal is deterministic, so two rehearsals of the same
    parameters give the same labels and the learner can compare them), the map labels it, and
    the motor command (:func:`motor_torque` on the estimate) advances the copy by one period
    (:meth:`TwoLinkArm.step`). Candidate 0's command is :meth:`command`, the one the (frozen)
    real arm's bridge reads.

    Trials follow each other inside one ``run()``: when a rehearsal has its ``n_steps`` periods,
    the ``on_trial_end`` callback of :meth:`start` gets the model (read :meth:`labels`,
    :meth:`hands`) and returns the next trial's forces (or ``None`` to rest); the copies go back to
    the start posture.

    ``driven=True`` makes it the agent's one internal copy (:mod:`circuits.agent`, covert mode):
    no operation of its own; a controller resets it (:meth:`reset`), labels it (:meth:`label_now`)
    and steps it with its own motor command (:meth:`step`) every period. Either way the copies'
    labels and hands are read with :meth:`labels` and :meth:`hands`.

    Parameters
    ----------
    prims : spiking_obs.motor.primitives.PrimitiveSet
        The motor primitives (and their arm, the internal model's plant).
    models : StateEstimation
    config : ObservationConfig
    name : str
        Fixed name of the network operation.
    clock : brian2.Clock, optional
        The control clock (one tick per period; default: a clock of its own, ``name + "_clock"``):
        it has nothing to do between periods.
    driven : bool
        Stepped by a controller instead of its own operation (``operation`` is then ``None``);
        default False.
    """

    def __init__(self, prims, models: StateEstimation, config: ObservationConfig,
                 name: str = "observation_internal_model", clock: Clock | None = None,
                 driven: bool = False):
        self.prims, self.models, self.config = prims, models, config
        self.arm = prims.arm
        self.forces: list[HigherOrderForce] = []
        self.target = np.zeros(2)
        self._start = np.zeros(4)
        self._states = np.zeros((0, 4))
        self._labels: list[np.ndarray] = []
        self._hands: list[np.ndarray] = []
        self._path: list[np.ndarray] = []     # copy 0's state at each label (driven use)
        self._torque0 = np.zeros(2)
        self._on_trial_end = None
        #: Optional ``rehearse(start_state, target, force) -> states (n_steps + 1, 4)``: the
        #: copies follow these precomputed states (e.g. the trained reaching policy's covert
        #: reach, made between runs) instead of the reference controller's.
        self.rehearse = None
        self._plan: np.ndarray | None = None
        self.operation = None
        if not driven:
            clock = Clock(config.period * second, name=f"{name}_clock") if clock is None \
                else clock
            # order −1: the copies advance before the real arm's bridge reads the command
            self.operation = NetworkOperation(self._tick, clock=clock, when="start", order=-1,
                                              name=name)

    def start(self, start_state, target, forces, on_trial_end=None) -> None:
        """Start rehearsing: every copy at ``start_state`` (4,), reaching ``target`` (m) with its
        own force of ``forces`` (one :class:`HigherOrderForce` per candidate)."""
        self._start = np.asarray(start_state, dtype=float)
        self.target = np.asarray(target, dtype=float)
        self._on_trial_end = on_trial_end
        self._reset(forces)

    def _reset(self, forces) -> None:
        self.forces = [] if forces is None else list(forces)
        if forces is not None and (not self.forces or not all(
                isinstance(f, HigherOrderForce) for f in self.forces)):
            raise ConfigError(f"InternalArmModel: expected a non-empty list of "
                              f"HigherOrderForce, got {forces!r}")
        self._states = np.tile(self._start, (len(self.forces), 1))
        self._labels.clear()
        self._hands.clear()
        self._path.clear()
        self._plan = None
        if self.rehearse is not None and self.forces:
            self._plan = np.stack([np.asarray(self.rehearse(self._start, self.target, f), float)
                                   for f in self.forces])
            if self._plan.shape[1:] != (self.config.n_steps + 1, 4):
                raise ConfigError(f"InternalArmModel.rehearse: expected states of shape "
                                  f"({self.config.n_steps + 1}, 4) per force, got "
                                  f"{self._plan.shape[1:]}")

    # -- driven by a controller (the agent's covert mode) ---------------------------------------
    @property
    def state(self) -> np.ndarray:
        """Copy 0's state ``(q1, q2, dq1, dq2)`` (rad, rad/s)."""
        return self._states[0]

    def reset(self, state) -> None:
        """One copy at ``state`` (4,), no forces, the records cleared (``driven`` use)."""
        self._start = np.asarray(state, dtype=float).copy()
        self._reset(None)
        self._states = self._start[None].copy()

    def label_now(self) -> int:
        """Estimate and label copy 0's hand now (recorded as a period of :meth:`labels`)."""
        hands = self.models.forward.predict(self._states[:, :2], noise=False)
        labels = self.models.som.label(hands)
        self._hands.append(hands)
        self._labels.append(labels)
        self._path.append(self._states[0].copy())
        return int(labels[0])

    def planned_hands(self) -> np.ndarray:
        """The hand (m) of every copy at each period it will be labelled, from the precomputed
        rehearsal (:attr:`rehearse`), shape ``(K, n_steps, 2)``: the arm's hand, not the
        forward model's estimate — what a view of the copy would show."""
        if self._plan is None:
            raise ConfigError("InternalArmModel.planned_hands: no precomputed rehearsal; set "
                              "rehearse (e.g. reference_rehearsal) and start() first")
        q = self._plan[:, :self.config.n_steps, :2].copy()
        q[:, 0] = self._start[:2]              # period 0 labels the start posture itself
        return self.arm.forward_kinematics(q)

    def reference_rehearsal(self, start_state, target, force) -> np.ndarray:
        """The reference controller's rehearsal of ``force`` made ahead, as :meth:`_tick` makes
        it period by period (for :attr:`rehearse`): states ``(n_steps + 1, 4)``."""
        y = np.asarray(start_state, dtype=float).copy()
        states = [y]
        for i in range(self.config.n_steps):
            hand = self.models.forward.predict(y[None, :2], noise=False)[0]
            tau = motor_torque(self.prims, y[:2], hand, target, force, i * self.config.period,
                               self.config.reach)
            y = self.arm.step(y, tau, self.config.period)
            states.append(y)
        return np.array(states)

    def path(self) -> np.ndarray:
        """Copy 0's state ``(q1, q2, q̇1, q̇2)`` at each period :meth:`label_now` labelled, shape
        ``(T, 4)`` (rad, rad/s; ``driven`` use, since the last :meth:`reset`)."""
        return np.array(self._path, dtype=float).reshape(-1, 4)

    def label_states(self, states) -> np.ndarray:
        """The labels :meth:`label_now` gives copy 0 at each of ``states`` ``(T, 4)``: the map's
        label of the forward model's noise-free estimate of the hand, shape ``(T,)`` (to label
        a copy's path recorded elsewhere, e.g. by the standalone engine)."""
        q = np.asarray(states, dtype=float).reshape(-1, 4)[:, :2]
        return np.asarray(self.models.som.label(self.models.forward.predict(q, noise=False)), int)

    def step(self, tau) -> None:
        """Advance copy 0 over one period with joint torque ``tau`` (N·m), held."""
        self._states[0] = self.arm.step(self._states[0], tau, self.config.period)

    def finish(self) -> None:
        """End the current trial (call after the last ``run()``): hands it to the callback."""
        if self.forces and len(self._labels) == self.config.n_steps and self._on_trial_end:
            self._reset(self._on_trial_end(self))

    def _tick(self, t):
        if len(self._labels) == self.config.n_steps:
            self.finish()
        if not self.forces:
            return
        t_s = len(self._labels) * self.config.period
        hands = self.models.forward.predict(self._states[:, :2], noise=False)
        self._hands.append(hands)
        self._labels.append(self.models.som.label(hands))
        if self._plan is not None:            # the precomputed covert reach's next states
            self._states = self._plan[:, len(self._labels)].copy()
            return
        for k, force in enumerate(self.forces):
            y = self._states[k]
            tau = motor_torque(self.prims, y[:2], hands[k], self.target, force, t_s,
                               self.config.reach)
            if k == 0:
                self._torque0 = tau
            self._states[k] = self.arm.step(y, tau, self.config.period)

    def command(self, t, y) -> np.ndarray:
        """The rehearsed motor command (candidate 0) for the real arm's (frozen) bridge."""
        return self._torque0

    def current_labels(self) -> np.ndarray:
        """The covert labels of the period now running, one per candidate (K,)."""
        return self._labels[-1]

    def current_hands(self) -> np.ndarray:
        """The forward-model hand estimates (m) of the period now running, shape (K, 2)."""
        return self._hands[-1]

    def labels(self) -> np.ndarray:
        """Covert labels, shape (K, T): one row per candidate, one column per control period."""
        return np.array(self._labels, dtype=int).reshape(-1, len(self._states)).T

    def hands(self) -> np.ndarray:
        """Forward-model hand estimates (m), shape (K, T, 2)."""
        return np.array(self._hands).reshape(-1, len(self._states), 2).transpose(1, 0, 2)


# --------------------------------------------------------------------------------- learner
class HigherOrderLearner:
    """Adjust ``(F0, decay)`` (and, in the first trial, the direction) from label residuals.

    One observation trial rehearses several candidates side by side (:meth:`candidates`):

    * trial 1: the current parameters and one probe along each primitive at ``probe_f0``; the
      direction whose probe gives the smallest SSE is kept (if no probe beats the straight reach,
      the best probe is still kept: a demonstration is curved by definition);
    * later trials: the current parameters and the central-difference pairs
      ``F0 ± step_f0``, ``decay ± step_decay``.

    :meth:`update` takes the covert labels of every candidate and the perceived labels. The
    residual of a candidate is ``r = (g(c_t) − g(p_t)) / √n`` over all control periods (grid
    coordinates, :func:`analysis.metrics.observation.label_grid`; ``n`` periods per block), so
    ``‖r‖²`` is the SSE of :func:`analysis.metrics.observation.sse_per_trial`. A
    Levenberg–Marquardt step ``Δ = −(JᵀJ + λ diag(JᵀJ) + ε I)⁻¹ Jᵀ r`` (clipped to ``max_step``)
    from the best parameters seen follows, with ``J`` from the central differences of the trial
    that found them. If the current SSE is not below the best, ``λ`` grows ×4 and a shorter step
    from the best is proposed at once (else ``λ`` shrinks ÷2); a step below ``min_step`` is not
    taken: the learner has converged and rehearses its best parameters from then on.
    """

    def __init__(self, config: ObservationConfig, side: int):
        self.config, self.side = config, int(side)
        self.f0, self.decay = float(config.f0_init), float(config.decay_init)
        self.direction: str | None = None
        self.damping = float(config.damping)
        self.best = (np.inf, self.f0, self.decay)
        self._jac = np.zeros((0, 2))
        self._r0 = np.zeros(0)
        self.trial = 0
        self.probe_sse = np.full(len(DIRECTIONS), np.nan)

    def take_direction(self, direction: str) -> None:
        """After trial 1, follow ``direction`` (e.g. the dorsal stream's) instead of the best
        probe's: the best SSE seen becomes that direction's probe's."""
        k = DIRECTIONS.index(direction)
        self.direction = direction
        self.f0 = self.config.probe_f0
        self.best = (float(self.probe_sse[k]), self.f0, self.decay)

    def prior(self) -> HigherOrderForce:
        """The parameters the learner starts stepping from once it has a direction (``probe_f0``
        and ``decay_init`` along it): what it would execute if it never took a step."""
        return self.force(self.config.probe_f0, self.config.decay_init)

    def force(self, f0=None, decay=None, direction=None) -> HigherOrderForce:
        """The force of the current (or given) parameters."""
        return HigherOrderForce(self.f0 if f0 is None else f0,
                                self.decay if decay is None else decay,
                                direction or self.direction or DIRECTIONS[0])

    def candidates(self) -> list[HigherOrderForce]:
        """The forces to rehearse in the next trial; the first is the current parameters'."""
        c = self.config
        if self.direction is None:
            return [self.force()] + [self.force(c.probe_f0, direction=d) for d in DIRECTIONS]
        lo_f, hi_f = c.f0_bounds
        lo_k, hi_k = c.decay_bounds
        return [self.force(),
                self.force(f0=min(self.f0 + c.step_f0, hi_f)),
                self.force(f0=max(self.f0 - c.step_f0, lo_f)),
                self.force(decay=min(self.decay + c.step_decay, hi_k)),
                self.force(decay=max(self.decay - c.step_decay, lo_k))]

    def _residuals(self, covert, perceived) -> np.ndarray:
        grid = np.stack(np.divmod(covert, self.side), -1) - np.stack(
            np.divmod(perceived, self.side), -1)[None]
        return grid.reshape(len(covert), -1) / np.sqrt(self.config.samples_per_block)

    def update(self, covert, perceived) -> float:
        """Learn from one trial; returns the SSE of the current parameters (candidate 0)."""
        covert = np.asarray(covert)
        r = self._residuals(covert, np.asarray(perceived))
        sse = np.sum(r**2, axis=1)
        self.trial += 1
        if self.direction is None:
            self.probe_sse = sse[1:1 + len(DIRECTIONS)]
            best = int(np.argmin(sse[1:]))
            self.direction = DIRECTIONS[best]
            self.f0 = self.config.probe_f0
            self.best = (float(sse[1 + best]), self.f0, self.decay)
            return float(sse[0])
        if sse[0] < self.best[0] or self._jac.size == 0:
            forces = self.candidates()
            h = np.array([forces[1].f0 - forces[2].f0, forces[3].decay - forces[4].decay])
            self._jac = np.stack([(r[1] - r[2]) / max(h[0], 1e-9),
                                  (r[3] - r[4]) / max(h[1], 1e-9)], 1)
            self._r0 = r[0]
            self.best = (float(sse[0]), self.f0, self.decay)
            self.damping = max(self.damping / 2, 1e-3)
        elif (self.f0, self.decay) != self.best[1:]:
            _, self.f0, self.decay = self.best
            self.damping *= 4
        else:
            return float(sse[0])                  # converged: the best again, no step
        self._step()
        return float(sse[0])

    def _step(self) -> None:
        """Levenberg–Marquardt step from the best parameters' residuals and slopes."""
        if self._jac.size == 0:
            return
        jtj = self._jac.T @ self._jac
        a = jtj + self.damping * np.diag(np.diag(jtj)) + 1e-6 * np.eye(2)
        step = -np.linalg.solve(a, self._jac.T @ self._r0)
        step = np.clip(step, -np.asarray(self.config.max_step), self.config.max_step)
        if np.all(np.abs(step) < self.config.min_step):
            return                                # converged: keep rehearsing the best
        _, f0, decay = self.best
        self.f0 = float(np.clip(f0 + step[0], *self.config.f0_bounds))
        self.decay = float(np.clip(decay + step[1], *self.config.decay_bounds))

    def learned(self) -> HigherOrderForce:
        """The best parameters seen (the ones the agent executes)."""
        _, f0, decay = self.best
        return self.force(f0, decay)


# --------------------------------------------------------------------------------- planner
#: Source codes of :class:`CovertPlanner`: a copy reads the perceived labels, or none.
PERCEIVED, SILENT = -1, -2


class _CovertFeed:
    """A ``NetworkOperation`` that, every control period after the internal model, feeds each
    copy of a bank from its source (:meth:`_feed`) and samples the copies' states."""

    _lowest = SILENT          # the smallest source code a copy may have
    _item: tuple = ()         # the shape of one period's perceived value
    _dtype = int
    _order = 0                # the operation's order among the control clock's

    def __init__(self, bank, internal: InternalArmModel, config: ObservationConfig, name: str,
                 clock: Clock):
        self.bank, self.internal, self.config = bank, internal, config
        self.sources = np.full(bank.n_copies, self._lowest)
        self.perceived = np.zeros((config.n_steps, *self._item), dtype=self._dtype)
        self._samples: list[np.ndarray] = []
        self.operation = NetworkOperation(self._tick, clock=clock, when="start",
                                          order=self._order, name=name)

    def start(self, sources, perceived) -> None:
        """Set each copy's source (``(n_copies,)`` ints) and the perceived values (T, ...)."""
        src = np.asarray(sources, dtype=int).reshape(-1)
        if src.shape != (self.bank.n_copies,) or np.any(src < self._lowest):
            raise ConfigError(f"{type(self).__name__}.sources: expected {self.bank.n_copies} "
                              f"ints >= {self._lowest}, got {sources!r}")
        self.sources = src
        self.perceived = np.asarray(perceived, dtype=self._dtype)
        self._samples = []

    def _tick(self, t):
        self._feed(min(len(self._samples), len(self.perceived) - 1))
        self._samples.append(self.bank.states())

    def _feed(self, k: int) -> None:
        raise NotImplementedError


class CovertPlanner(_CovertFeed):
    """Feeds label sequences to the copies of the planning liquid (a ``NetworkOperation``).

    Every control period (after the internal model, which has just labelled its copies), copy
    ``c`` of the :class:`circuits.higher_order.PlannerBank` gets the SOM label of its source:
    ``sources[c] = k ≥ 0`` the covert label of the internal model's candidate ``k``,
    :data:`PERCEIVED` the perceived label of the period, :data:`SILENT` nothing; then the
    copies' states are sampled (10 ms samples, :meth:`features` per 100 ms block). The perceived
    labels of :meth:`start` are one sequence ``(T,)`` for every :data:`PERCEIVED` copy, or one
    per copy ``(T, n_copies)`` (e.g. each copy's own view of a rehearsal).
    """

    _order = 0

    def _feed(self, k: int) -> None:
        covert = self.internal.current_labels()
        src = self.sources
        labels = np.where(src >= 0, covert[np.clip(src, 0, len(covert) - 1)],
                          np.where(src == PERCEIVED, self.perceived[k], -1))
        self.bank.set_som_labels(labels)

    def features(self) -> np.ndarray:
        """:func:`circuits.higher_order.planner_sequence_features` of every copy, shape
        ``(n_copies, n_blocks · n_neurons)``."""
        states = np.array(self._samples).transpose(1, 0, 2)
        return planner_sequence_features(states, self.config.samples_per_block)


class CovertDorsal(_CovertFeed):
    """Feeds hand paths to the copies of the dorsal stream (a ``NetworkOperation``).

    Every control period (after the internal model), copy ``c`` of the
    :class:`circuits.dorsal.DorsalBank` sees the hand of its source in its grid:
    ``sources[c] = k ≥ 0`` the forward-model hand of the internal model's candidate ``k`` (the
    agent's own covert movement), :data:`PERCEIVED` the perceived (egocentric) hand of the
    demonstration at that period (m); then the copies' states are sampled (10 ms samples).
    """

    _lowest = PERCEIVED
    _item = (2,)
    _dtype = float
    _order = 1

    def _feed(self, k: int) -> None:
        covert = self.internal.current_hands()
        src = self.sources
        own = covert[np.clip(src, 0, len(covert) - 1)]
        self.bank.set_hands(np.where((src >= 0)[:, None], own, self.perceived[k][None]))

    def states(self) -> np.ndarray:
        """The copies' sampled states, shape ``(n_copies, n_samples, n_neurons)``."""
        return np.array(self._samples).transpose(1, 0, 2)


def dorsal_rehearsal_forces(config: ObservationConfig, rng) -> list[HigherOrderForce]:
    """The forces that train the dorsal readout in trial 1 (besides the straight reach and the
    probes): ``config.dorsal.rehearsals`` of them, the directions in turn, ``F0`` uniform and
    ``decay`` log-uniform in the planner's rehearsal ranges."""
    n = config.dorsal.rehearsals
    f0 = rng.uniform(*config.planner.f0_range, size=n)
    decay = np.exp(rng.uniform(*np.log(config.planner.decay_range), size=n))
    return [HigherOrderForce(float(a), float(b), DIRECTIONS[k % len(DIRECTIONS)])
            for k, (a, b) in enumerate(zip(f0, decay))]


def fit_dorsal_direction_readout(states, forces, config: ObservationConfig, force_scale: float,
                                 seed: int = 0):
    """The dorsal readout trained on the agent's own movements: every 10 ms state of copy ``c``
    (``states`` ``(n, n_samples, n_neurons)``, from ``config.dorsal.from_sample`` on) → the
    start-force vector ``F0 · d`` of the force ``forces[c]`` that made the movement
    (:func:`circuits.dorsal.fit_dorsal_readout`, one tanh layer of 30)."""
    x = np.asarray(states, float)[:, config.dorsal.from_sample:]
    y = np.array([f.f0 * f.unit_vector for f in forces])
    return fit_dorsal_readout(x.reshape(-1, x.shape[-1]), np.repeat(y, x.shape[1], axis=0),
                              force_scale, seed=seed)


def dorsal_direction(readout, states, config: ObservationConfig, force_scale: float
                     ) -> tuple[str | None, np.ndarray]:
    """The direction the dorsal stream sees in watched ``states`` (``(n, n_samples,
    n_neurons)``): the readout's force estimate (N, (2,)), averaged over the samples from
    ``config.dorsal.from_sample`` on and over the copies, projected on each primitive's
    direction; the best, or ``None`` when ambiguous (``config.dorsal.min_force``, ``margin``).
    Returns ``(direction or None, estimate)``."""
    x = np.asarray(states, float)[:, config.dorsal.from_sample:]
    est = readout.predict(x.reshape(-1, x.shape[-1])).mean(axis=0) * force_scale
    proj = np.array([est @ np.asarray(PRIMITIVE_DIRECTIONS[d], float) for d in DIRECTIONS])
    order = np.argsort(proj)[::-1]
    best, second = proj[order[0]], proj[order[1]]
    ok = best >= config.dorsal.min_force and best - second >= config.dorsal.margin
    return (DIRECTIONS[order[0]] if ok else None), est


class PlannerLearner(HigherOrderLearner):
    """Learn the higher-order parameters through the planning liquid (the spiking pathway).

    * Trial 1 finds the direction from probes, as :class:`HigherOrderLearner`.
    * **Rehearsals**: the agent rehearses its own reach along that direction with random
      ``(F0, decay)`` (:meth:`rehearsal_forces`), feeds each rehearsal's covert labels to a copy
      of the planning liquid and fits its feed-forward readout (:meth:`fit`) from the liquid's
      states to the parameters that made the rehearsal — what a movement looks like → what made
      it.
    * Observation trials rehearse the current parameters; the same liquid reads the perceived
      and the covert labels, and the parameters move by the difference of the two readouts
      (:meth:`update_from_planner`): ``u ← u + η_k (R(perceived) − R(covert))``. Both readouts
      carry the same bias of the readout at this point, so the difference cancels it; the step
      is zero when the liquid cannot tell the two label sequences apart. The rate ``η_k`` of
      the ``k``-th step falls (``PlannerLearnerConfig.anneal``), so the parameters settle, and
      no step is taken when the readouts differ by less than ``min_step``.

    The readout's target ``u`` is ``(F0 / F_max, J / J_max)`` with ``J = F0 / decay`` the
    force's impulse (N·s): the start force fixes how fast the path leaves the straight reach,
    the impulse how far it bends in all, and both show in the labels; ``decay`` alone does not
    (a strong, fast-decaying force and a weak, slow one bend a path alike), so it is not a
    target. ``F_max``, ``J_max`` are the largest values of the rehearsal ranges.
    """

    def __init__(self, config: ObservationConfig, side: int):
        super().__init__(config, side)
        c = config
        self._scale = np.array([c.planner.f0_range[1],
                                c.planner.f0_range[1] / c.planner.decay_range[0]])
        self.readout = None
        self.steps = 0

    def candidates(self) -> list[HigherOrderForce]:
        """Trial 1: the current parameters and the probes; later: the current parameters."""
        return super().candidates() if self.direction is None else [self.force()]

    def learned(self) -> HigherOrderForce:
        """The parameters the agent executes (``PlannerLearnerConfig.executes``): the lowest
        SSE's, or the settled ones (:meth:`settled`)."""
        return self.settled() if self.config.planner.executes == "settled" else super().learned()

    def settled(self) -> HigherOrderForce:
        """The parameters after the last step: where the planner's readouts came to agree."""
        return self.force()

    def to_target(self, f0, decay) -> np.ndarray:
        """The readout's target ``(F0 / F_max, (F0 / decay) / J_max)`` (shape (..., 2))."""
        f0, decay = np.asarray(f0, float), np.asarray(decay, float)
        return np.stack([f0, f0 / decay], axis=-1) / self._scale

    def from_target(self, u) -> tuple[float, float]:
        """``(F0, decay)`` of a target, inside the bounds (``ObservationConfig.f0_bounds``,
        ``decay_bounds``; the rehearsal ranges with ``PlannerLearnerConfig.within_rehearsals``)."""
        c = self.config
        f0_bounds = (max(c.f0_bounds[0], 1e-3), c.f0_bounds[1])
        decay_bounds = c.decay_bounds
        if c.planner.within_rehearsals:
            f0_bounds, decay_bounds = c.planner.f0_range, c.planner.decay_range
        f0, impulse = np.asarray(u, float) * self._scale
        f0 = float(np.clip(f0, *f0_bounds))
        decay = float(np.clip(f0 / max(impulse, 1e-6), *decay_bounds))
        return f0, decay

    def rehearsal_forces(self, n: int, rng) -> list[HigherOrderForce]:
        """``n`` forces along the direction, ``F0`` and ``decay`` uniform in the rehearsal
        ranges (log-uniform decay: equal weight to fast and slow)."""
        c = self.config
        f0 = rng.uniform(*c.planner.f0_range, size=n)
        decay = np.exp(rng.uniform(*np.log(c.planner.decay_range), size=n))
        return [self.force(float(a), float(b)) for a, b in zip(f0, decay)]

    def fit(self, features, forces) -> None:
        """Fit the readout on rehearsals: ``features`` ``(n, n_features)`` (one state sequence
        per rehearsal), the rehearsed ``forces`` (n)."""
        y = self.to_target([f.f0 for f in forces], [f.decay for f in forces])
        self.readout = fit_planner_sequence_readout(features, y, self.config.planner.alpha)

    def estimate(self, features) -> np.ndarray:
        """The readout's target estimate from copies' ``features`` ``(n, n_features)``: the
        mean over the copies."""
        return self.readout.predict(np.asarray(features, float)).mean(axis=0)

    def update_from_planner(self, covert, perceived, est_perceived, est_covert) -> float:
        """One observation trial: the SSE of the current parameters (kept as the best if it is
        the lowest so far), then the step from the two readouts; returns the SSE."""
        r = self._residuals(np.asarray(covert)[:1], np.asarray(perceived))
        sse = float(np.sum(r**2))
        self.trial += 1
        if sse < self.best[0]:
            self.best = (sse, self.f0, self.decay)
        difference = np.asarray(est_perceived) - np.asarray(est_covert)
        if np.all(np.abs(difference) < self.config.planner.min_step):
            return sse                            # the readouts tell them apart no more: keep
        step = np.clip(self.rate() * difference, -self.config.planner.max_step,
                       self.config.planner.max_step)
        self.steps += 1
        self.f0, self.decay = self.from_target(self.to_target(self.f0, self.decay) + step)
        return sse

    def rate(self) -> float:
        """η of the next step (``PlannerLearnerConfig.rate``, falling with the steps taken so far)."""
        c = self.config
        if c.planner.anneal is None:
            return float(c.planner.rate)
        return float(c.planner.rate / (1.0 + self.steps / c.planner.anneal))


# --------------------------------------------------------------------------------- pathway
class ObservationPathway:
    """The named Brian2 objects of the covert pathway and the real arm, in two modes.

    * :meth:`observe` (covert): the real arm's bridge is frozen and reads the rehearsed command of
      the internal model, which runs;
    * :meth:`execute`: the internal model is off; the real arm moves under the motor command on
      its own forward-model hand estimate (the state estimation of execution).

    Attributes
    ----------
    bridge : ArmBridge
        The real arm.
    internal : InternalArmModel
        The internal arm copies.
    """

    def __init__(self, prims, models: StateEstimation, config: ObservationConfig, prefix: str):
        self.prims, self.models, self.config = prims, models, config
        self.clock = Clock(config.period * second, name=f"{prefix}_control_clock")
        self.internal = InternalArmModel(prims, models, config, name=f"{prefix}_internal_model",
                                         clock=self.clock)
        self.bridge = ArmBridge(prims.arm, torque=self._command, clock=self.clock,
                                name=f"{prefix}_arm", frozen=True)
        self._target = np.zeros(2)
        self._force: HigherOrderForce | None = None
        self._t0: float | None = None
        self.estimates: list[np.ndarray] = []

    @property
    def objects(self) -> list:
        return [self.bridge.operation, self.internal.operation]

    @property
    def covert(self) -> bool:
        return self.bridge.frozen

    def _command(self, t, y) -> np.ndarray:
        if self.covert:
            return self.internal.command(t, y)
        if self._t0 is None:      # the force's time runs from the trial's start (movement onset)
            self._t0 = t
        forward = self.models.forward
        rates = encode_joint_angles(y[:2], forward.config.code, self._rng)
        hand = forward.predict_rates(rates)
        self.estimates.append(hand)
        return motor_torque(self.prims, y[:2], hand, self._target, self._force, t - self._t0,
                            self.config.reach)

    def observe(self, agent_state, start_state, target, forces, on_trial_end) -> None:
        """Set up covert trials: the real arm frozen at ``agent_state``, the internal copies at
        ``start_state`` (the demonstration's start posture) rehearsing ``forces``, then what
        ``on_trial_end`` returns (:meth:`InternalArmModel.start`)."""
        self.bridge.frozen = True
        self.bridge.reset(agent_state)
        self.internal.operation.active = True
        self.internal.start(start_state, target, forces, on_trial_end)

    def execute(self, start_state, target, force, rng=None) -> None:
        """Set up an execution trial: the real arm at ``start_state`` reaching ``target`` with
        ``force`` (a :class:`~spiking_obs.motor.force.HigherOrderForce` or a recorded
        :class:`~spiking_obs.motor.force.ForceProfile`, e.g. the attractor's readout); ``rng``
        draws the proprioceptive code's rate noise (eq 12) of this trial."""
        if not isinstance(force, (HigherOrderForce, ForceProfile)):
            raise ConfigError(f"ObservationPathway.execute.force: expected a HigherOrderForce or "
                              f"a ForceProfile, got {force!r}")
        self.internal.operation.active = False
        self.bridge.frozen = False
        self.bridge.reset(start_state)
        self._target, self._force = np.asarray(target, dtype=float), force
        self._t0 = None
        self._rng = rng_for(rng, "execution")
        self.estimates = []


def build_observation_pathway(prims, models: StateEstimation,
                              config: ObservationConfig | None = None,
                              prefix: str = "observation") -> ObservationPathway:
    """The real arm's bridge and the internal model, named ``f"{prefix}_arm"`` and
    ``f"{prefix}_internal_model"``, on one 10 ms control clock ``f"{prefix}_control_clock"``
    (add :attr:`ObservationPathway.objects` to one Network)."""
    config = ObservationConfig() if config is None else config
    return ObservationPathway(prims, models, config, prefix)
