"""The reaching experiment: one Network of the reaching circuit and the arm, and what is run on it.

:class:`ReachingExperiment` owns the ``Network`` (the circuit of :mod:`circuits.reaching` builds
objects only) and runs the three stages of the paper's motor-control experiments: the distance
readout's training (§5.4, fig15), the actors' training on the square (§4.5) and online reaching
(§5.5, fig16). Trials are single ``run()`` calls that the controller ends with ``Network.stop()``
once the trial is decided; the arm is put at the trial's start between runs. The protocol and the
task are :class:`ReachingTraining`; the sizes of Figs 15 and 16 are :data:`SIZES`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from brian2 import Network, StateMonitor, second

from circuits.distance import DistanceConfig, distance_training_signals, fit_distance_readout
from circuits.reaching import (MovementRules, ReachingCircuit, ReachingConfig, ReachingController,
                               TrainingReport, build_reaching_circuit, check_points)
from spiking_obs.config import check_array, choice, integer, nested, number, validate_fields
from spiking_obs.engine import Closing, coupling, register
from spiking_obs.errors import ConfigError
from spiking_obs.motor.trajectories import (TrainingBlock, Workspace, circular_trajectory,
                                            random_points_trajectory, random_test_trajectories,
                                            square_trajectory, training_blocks)
from spiking_obs.runner.progress import progress
from spiking_obs.runtime import frozen_gc, rng_for, seed_brian2
from spiking_obs.substrate.equations import DynamicSynapseConfig
from spiking_obs.substrate.liquid import LiquidConfig

from .sizes import SizeTable

__all__ = ["ReachingExperiment", "ReachingTraining", "ReachingSizes", "SIZES", "HELD_OUT_S",
           "COMPLEX_WORKSPACE", "quick_config", "quick_blocks", "distance_readout",
           "train_and_follow", "reaching_experiment", "reach_record"]

#: Seconds of distance-training signals kept out of the fit (fig15's test window).
HELD_OUT_S = 5.5


@dataclass(frozen=True)
class ReachingTraining:
    """How the reaching experiment trains and tests a circuit: the protocol and the task.

    Attributes
    ----------
    circuit : ReachingConfig
        The circuit trained.
    distance_training : float
        Seconds of training signals for the distance readout (30 s).
    pass_streak : int
        Consecutive successes that pass a training block (3).
    pass_movement_time : float or None
        Stricter pass rule: a successful trial counts towards the streak only if each of its
        movements reached its target within this many seconds (None: off, every success counts).
        The reward stays the binary one; only when a block is passed changes.
    pass_greedy : bool
        Stricter pass rule: once a block's streak is complete, one more trial of it runs with
        exploration and learning off (the policy as it follows trajectories); the block passes
        only if that trial succeeds too, else the streak starts again (True; False: off).
        Interpretation of "finishes a trial successfully": the learned policy, not a lucky
        exploration, performs the block (docs/reaching.md, "Seed 2's stall").
    max_trials : int
        Give up training after this many trials in all (400).
    square_center, square_side : (float, float), float
        The training square (m).
    rules : MovementRules
        When a movement counts as reached, failed or timed out, in training and following (the
        controller's, :class:`circuits.reaching.MovementRules`).
    """

    circuit: ReachingConfig = nested(ReachingConfig)  # noqa: RUF009 - a field()
    distance_training: float = number(30.0, low=0.0, low_open=True)
    pass_streak: int = integer(3)
    pass_movement_time: float | None = number(None, low=0.0, low_open=True, optional=True)
    pass_greedy: bool = choice(True, (True, False))
    max_trials: int = integer(400)
    square_center: tuple = (0.0, 1.2)
    square_side: float = number(0.5, low=0.0, low_open=True)
    rules: MovementRules = nested(MovementRules)  # noqa: RUF009 - a field()

    def __post_init__(self):
        validate_fields(self)
        check_array(self, "square_center", self.square_center, (2,))   # (x, y) m, finite


def reaching_experiment(config: ReachingTraining | ReachingConfig | None = None, *, seed: int = 0,
                        engine: str | None = None, **kwds):
    """The reaching experiment on ``engine`` (:mod:`spiking_obs.engine`: ``"runtime"``, the
    default, or ``"standalone"``); use it as a context manager."""
    import analysis.experiments.reaching_standalone  # noqa: F401  (registers "standalone")

    return coupling("reaching", engine)(config, seed=seed, **kwds)


@register("reaching", "runtime")
class ReachingExperiment(Closing):
    """The reaching circuit, its controller and the ``Network`` they run in (the runtime engine).

    Parameters
    ----------
    config : ReachingTraining or ReachingConfig, optional
        The protocol and the circuit (a bare ``ReachingConfig``: its circuit with the default
        protocol). ``config`` is then the circuit's config, ``training`` the protocol.
    seed : int
        Structure seed (liquid, primitive fit samples, training signals) and Brian2's seed
        (exploration draws, derived from it).
    circuit : ReachingCircuit, optional
        A circuit built elsewhere (default :func:`~circuits.reaching.build_reaching_circuit`).
    monitors : sequence of Brian2 objects
        Extra objects (monitors) for the network.

    Examples
    --------
    >>> exp = ReachingExperiment(ReachingTraining(distance_training=5.0), seed=0)  # doctest: +SKIP
    >>> exp.train_distance()                                                     # doctest: +SKIP
    >>> report = exp.train_policy()                                              # doctest: +SKIP
    >>> path = exp.follow([(0.0, 1.0), (0.2, 1.1)])["hand"]                      # doctest: +SKIP
    """

    def __init__(self, config: ReachingTraining | ReachingConfig | None = None, *, seed: int = 0,
                 circuit: ReachingCircuit | None = None, monitors=()):
        self.seed = int(seed)
        if config is None or isinstance(config, ReachingConfig):
            config = ReachingTraining(**({} if config is None else {"circuit": config}))
        if not isinstance(config, ReachingTraining):
            raise ConfigError(f"ReachingExperiment.config: expected a ReachingTraining or a "
                              f"ReachingConfig, got {config!r}")
        self.training = config
        self.circuit = build_reaching_circuit(config.circuit, seed=self.seed) if circuit is None \
            else circuit
        self.config = self.circuit.config
        self.controller = ReachingController(self.circuit)
        self.network = Network(*self.circuit.objects, self.controller.bridge.operation,
                               *monitors, name="reaching_network")
        self.controller.on_done = self.network.stop
        seed_brian2(self.seed, "reaching", "brian2")
        self.simulated_s = 0.0
        self.wall_s = 0.0

    engine = "runtime"

    def set_actor_weights(self, weights) -> None:
        """Actor weights ``(4 distance features x 4 actors)`` (the constant feature's stay)."""
        self.circuit.set_actor_weights(weights)

    @property
    def controller(self) -> ReachingController:
        """The controller in the network; one installed here follows ``training.rules``."""
        return self._controller

    @controller.setter
    def controller(self, controller: ReachingController) -> None:
        controller.rules = self.training.rules
        self._controller = controller

    @property
    def distance(self):
        return self.circuit.distance

    @property
    def bridge(self):
        return self.controller.bridge

    def _run(self, duration_s: float, profile: bool = False) -> None:
        start = time.perf_counter()
        t0 = float(self.network.t / second)
        with frozen_gc():
            self.network.run(duration_s * second, namespace={}, profile=profile)
        self.controller.finish()
        self.simulated_s += float(self.network.t / second) - t0
        self.wall_s += time.perf_counter() - start

    def train_distance(self, duration: float | None = None) -> dict:
        """Train the distance readout on synthetic hand/target signals (arm frozen).

        Runs ``duration`` s (default ``training.distance_training``) plus :data:`HELD_OUT_S`, fits
        the ridge readout and installs it in the network.

        Returns
        -------
        dict
            ``hand``, ``target`` (n, 2) signals, ``states`` (n, n_neurons), ``prediction`` (n, 2)
            offline readout at 10 ms, ``n_train`` samples used for training, ``readout``.
        """
        duration = self.training.distance_training if duration is None else duration
        total = duration + HELD_OUT_S
        hand, target = distance_training_signals(total, rng_for(self.seed, "reaching", "signals"),
                                                 period=self.config.control_period_s)
        states = np.zeros((len(hand), self.distance.n_neurons))
        sampled = self._distance_states(hand, target)
        states[:len(sampled)] = sampled
        n_train = int(round(duration / self.config.control_period_s))
        ro = fit_distance_readout(states[:n_train], hand[:n_train], target[:n_train],
                                  alpha=self.config.distance.ridge_alpha,
                                  near_weight=self.config.distance.near_weight)
        self._install_readout(ro.weights, ro.bias)
        pred = np.full((len(hand), 2), np.nan)
        pred[1:] = ro.predict(states[1:])
        return {"hand": hand, "target": target, "states": states, "prediction": pred,
                "n_train": n_train, "readout": ro}

    # -- what the engine does (the standalone experiment overrides these) ----------------------
    def _distance_states(self, hand, target) -> np.ndarray:
        """Run the distance mode on the signals (arm frozen); the liquid states, one a period."""
        ctl = self.controller
        ctl.signal = (hand, target)
        ctl.begin("distance")
        self._run(len(hand) * self.config.control_period_s)
        return np.array(ctl.states).reshape(-1, self.distance.n_neurons)

    def _install_readout(self, weights, bias) -> None:
        self.distance.set_weights(weights, bias)

    def _movement(self, mode: str, start, targets, duration_s: float, *, greedy: bool = False,
                  profile: bool = False):
        """Run one trial (``"train"``) or one trajectory (``"follow"``); its Movement."""
        self.controller.begin(mode, start, targets, greedy=greedy)
        self._run(duration_s, profile=profile)
        return self.controller.movement

    @property
    def movement(self):
        """The Movement of the last trial or trajectory."""
        return self.controller.movement

    def replay_distance(self, hand, target) -> np.ndarray:
        """Drive the (fitted) distance LSM with ``hand``/``target`` signals, arm frozen, and return
        what the Brian2 readout units output, ``(dx, dy)`` per control period (a monitor of their
        ``out`` at the start of each period: row ``k`` has seen the positions of row ``k − 1``).
        """
        mon = StateMonitor(self.distance.readout, "out", record=[0, 2], clock=self.circuit.clock,
                           when="start", order=-1, name="reaching_readout_monitor")
        self.network.add(mon)
        try:
            self.controller.signal = (np.asarray(hand, float), np.asarray(target, float))
            self.controller.begin("distance")
            self._run(len(hand) * self.config.control_period_s)
        finally:
            self.network.remove(mon)
        return np.asarray(mon.out).T[:len(hand)]

    def run_trial(self, block: TrainingBlock, greedy: bool = False) -> bool:
        """One training trial of ``block`` (exploring, learning; ``greedy``: neither): did every
        movement succeed?"""
        targets = check_points(self.circuit, block.targets, "run_trial")
        cfg = self.config
        return bool(self._movement(
            "train", block.start, targets,
            float(cfg.settle / second) + len(targets) * self.training.rules.movement_timeout + 0.2,
            greedy=greedy).success)

    def trial_passes(self, ok: bool) -> bool:
        """Does the trial just run count towards its block's streak (``pass_movement_time``)?"""
        limit = self.training.pass_movement_time
        times = self.movement.move_times
        return ok and (limit is None or max(times, default=0.0) <= limit)

    def train_policy(self, blocks=None, progress=None) -> TrainingReport:
        """Train the actors on the square, backwards in nested blocks (paper §4.5).

        Parameters
        ----------
        blocks : list of TrainingBlock, optional
            Default: :func:`training_blocks` of the training square (four blocks).
        progress : callable, optional
            Called with the simulated seconds of each trial (e.g. a progress bar's advance).
        """
        if not self.distance.fitted:
            raise ConfigError("ReachingExperiment.train_policy: train the distance readout "
                              "first (train_distance())")
        cfg = self.training
        if blocks is None:
            blocks = training_blocks(square_trajectory(cfg.square_center, cfg.square_side))
        report = TrainingReport()
        sim0, wall0 = self.simulated_s, self.wall_s
        for block in blocks:
            streak, used = 0, 0
            while streak < cfg.pass_streak and report.trials < cfg.max_trials:
                ok = self._counted_trial(block, report, progress)
                used += 1
                streak = streak + 1 if self.trial_passes(ok) else 0
                if (streak == cfg.pass_streak and cfg.pass_greedy
                        and report.trials < cfg.max_trials):
                    used += 1
                    if not self._counted_trial(block, report, progress, greedy=True):
                        streak = 0
            report.trials_per_block.append(used)
            if streak < cfg.pass_streak:
                break
        else:
            report.converged = True
        report.simulated_s = self.simulated_s - sim0
        report.wall_s = self.wall_s - wall0
        return report

    def _counted_trial(self, block, report, progress, greedy: bool = False) -> bool:
        """Run one trial of ``block`` and record it in ``report``."""
        s0 = self.simulated_s
        ok = self.run_trial(block, greedy=greedy)
        if progress is not None:
            progress(self.simulated_s - s0)
        report.trials += 1
        report.successes.append(ok)
        report.block_of_trial.append(block.index)
        return ok

    def follow(self, points, start=None, profile: bool = False) -> dict:
        """Online reaching: follow ``points`` in order with the trained policy (no learning).

        Parameters
        ----------
        points : array_like (N, 2)
            Target points (m), all inside the workspace.
        start : (float, float), optional
            Where the hand starts (default ``points[0]``; the hand then visits ``points[1:]``).

        Returns
        -------
        dict
            ``hand`` (M, 2) path sampled every control period, ``t`` (M,) s, ``target`` (M, 2)
            the point shown then, ``points`` (N, 2),
            ``timeouts`` (points shown after ``rules.follow_timeout`` rather than reached),
            ``block_lengths`` (control periods of each block).
        """
        pts = check_points(self.circuit, points, "follow")
        if start is None:
            start, targets = pts[0], pts[1:]
        else:
            start = check_points(self.circuit, [start], "follow.start")[0]
            targets = pts
        if len(targets) == 0:
            raise ConfigError("follow: need at least two points (a start and a target)")
        cfg = self.config
        timeout = self.training.rules.follow_timeout
        m = self._movement(
            "follow", start, targets,
            float(cfg.settle / second) + len(targets) * (timeout + 0.05) + 0.1,
            profile=profile)
        return {"hand": np.array(m.path), "t": np.array(m.times), "points": pts,
                "target": targets[np.array(m.shown, dtype=int)].reshape(-1, 2),
                "timeouts": m.timeouts, "block_lengths": list(m.block_lengths),
                "success": m.success}


#: Random points stay in the region the distance readout was trained on.
COMPLEX_WORKSPACE = Workspace(r_min=0.7, r_max=1.6, y_min=0.6)


@dataclass(frozen=True)
class ReachingSizes:
    """The sizes of Figs 15 and 16."""

    training: ReachingTraining      # Fig 16's circuit and protocol
    blocks: tuple | None            # Fig 16's training task (None: the square's four blocks)
    n_tests: int                    # Fig 16's random test trajectories
    n_random_points: int            # points of its random complex trajectory
    n_cone_points: int              # points of its cone
    distance_fit_s: float           # seconds of distance training of Fig 15's equal-weight fit


def _quick_blocks() -> tuple:
    """Single movements to one target from its four sides, each side twice (so the later blocks
    must not undo the earlier ones): eight one-movement blocks."""
    target = np.array([(0.1, 1.15)], dtype=float)
    starts = ((-0.25, 1.15), (0.4, 1.2), (0.1, 1.45), (0.05, 0.9))
    blocks = tuple(TrainingBlock(index=i + 1, start=np.array(s, dtype=float), targets=target)
                   for i, s in enumerate(starts))
    return blocks + blocks


#: ``--quick``: a 100-neuron liquid, 6 s of distance training, at most 150 trials of the reduced
#: task (one target from its four sides); a point counts as reached within 3 cm (the small
#: readout's bias near a target is 2–4 cm). The readout is fitted with equal sample weights
#: (``near_weight=None``): with 600 samples the near-target weighting leaves the hand short of
#: most points (docs/reaching.md).
SIZES = SizeTable(
    paper=ReachingSizes(training=ReachingTraining(), blocks=None, n_tests=100, n_random_points=10,
                        n_cone_points=17, distance_fit_s=40.0),
    quick=ReachingSizes(
        training=ReachingTraining(
            circuit=ReachingConfig(distance=DistanceConfig(
                liquid=LiquidConfig(shape=(5, 5, 4),
                                    synapses=DynamicSynapseConfig(weight_scale=0.25)),
                near_weight=None)),
            distance_training=6.0, max_trials=150, rules=MovementRules(follow_tolerance=0.03)),
        blocks=_quick_blocks(), n_tests=4, n_random_points=4, n_cone_points=5,
        distance_fit_s=8.0))


def quick_config() -> ReachingTraining:
    """The circuit and protocol of ``--quick`` (``SIZES.quick.training``)."""
    return SIZES.quick.training


def quick_blocks() -> list[TrainingBlock]:
    """The reduced training task of ``--quick`` (``SIZES.quick.blocks``)."""
    return list(SIZES.quick.blocks)


def distance_readout(seed: int, sizes: ReachingSizes, engine: str | None = None) -> dict:
    """Fig 15: the distance readout fitted with equal sample weights on ``distance_fit_s`` s,
    then the held-out signals played again through the network with the fitted weights.

    ``engine``: :mod:`spiking_obs.engine`'s (default ``"runtime"``); the experiment runs inside
    :func:`reaching_experiment` and is closed on return. On the runtime engine the replay
    continues from the liquid's state after the training run, on the standalone engine it
    starts from the built state (every run does).

    Returns the training dict of :meth:`ReachingExperiment.train_distance` plus ``experiment``
    (closed) and ``online`` (what the Brian2 readout units output on the held-out signals)."""
    # the equal-weight fit (the LSM's subtraction as the paper measures it); the reaching
    # circuit weights the near-target samples instead (DistanceConfig.near_weight)
    training = ReachingTraining(circuit=ReachingConfig(distance=DistanceConfig(near_weight=None)),
                                distance_training=sizes.distance_fit_s)
    with reaching_experiment(training, seed=seed, engine=engine) as session:
        data = session.train_distance()
        n = data["n_train"]
        online = session.replay_distance(data["hand"][n:], data["target"][n:])
    return {**data, "experiment": session, "online": online}


def _complex_trajectories(rng, sizes: ReachingSizes):
    while True:  # random points, kept where the readout was trained (|x| <= 1 m)
        pts = random_points_trajectory(sizes.n_random_points, rng, workspace=COMPLEX_WORKSPACE)
        if np.all(np.abs(pts[:, 0]) <= 1.0):
            break
    circle = circular_trajectory((0.0, 1.15), 0.35, sizes.n_cone_points, turns=1.0,
                                 end_radius=0.15)
    return pts, circle


def train_and_follow(seed: int, sizes: ReachingSizes, engine: str | None = None) -> dict:
    """Fig 16: train one agent and test it; return the raw arrays (every path, every trajectory).

    ``engine``: :mod:`spiking_obs.engine`'s (default ``"runtime"``); the experiment runs inside
    :func:`reaching_experiment` and is closed on return.

    Returns
    -------
    dict
        ``tests`` (list of follow results: ``points``, ``hand``, ``timeouts``, ...),
        ``complex`` (two follow results), ``report`` (TrainingReport), ``distance`` (the
        distance-training dict), ``experiment`` (the experiment, closed), ``policy``
        (``sign_agreement``, ``actor_weights``, ``critic_weights`` after training),
        ``follow_simulated_s``, ``follow_wall_s``, ``wall_s``.
    """
    start = time.perf_counter()
    with reaching_experiment(sizes.training, seed=seed, engine=engine) as exp:
        distance = exp.train_distance()
        with progress(total=sizes.training.max_trials, desc=f"fig16 training (seed {seed})",
                      unit="trial") as bar:
            report = exp.train_policy(None if sizes.blocks is None else list(sizes.blocks),
                                      progress=lambda s: bar.advance(simulated_s=s))
        rng = rng_for(seed, "fig16", "trajectories")
        tests = random_test_trajectories(sizes.n_tests, rng)
        complex_pts = _complex_trajectories(rng, sizes)
        sim0, wall0 = exp.simulated_s, exp.wall_s
        with progress(total=len(tests) + 2, desc=f"fig16 following (seed {seed})",
                      unit="trajectory") as bar:
            runs = {"complex": [], "tests": []}
            for kind, trajectories in (("complex", complex_pts), ("tests", tests)):
                for pts in trajectories:
                    s0 = exp.simulated_s
                    runs[kind].append(exp.follow(pts))
                    bar.advance(simulated_s=exp.simulated_s - s0)
        policy = {"sign_agreement": exp.circuit.policy_agreement(),
                  "actor_weights": exp.circuit.actor_weights,
                  "critic_weights": exp.circuit.critic_weights}
    return {**runs, "report": report, "distance": distance, "experiment": exp, "policy": policy,
            "follow_simulated_s": exp.simulated_s - sim0, "follow_wall_s": exp.wall_s - wall0,
            "wall_s": time.perf_counter() - start}


def reach_record(who: str, arm, states, n_periods: int, dt: float) -> tuple:
    """A reach's record from its ``n_periods + 1`` arm states ``(n + 1, 4)`` (one a control
    period of ``dt`` s from movement onset): ``(time (n + 1,) s, states, hand (n + 1, 2) m)``,
    the hand by ``arm``'s forward kinematics; a ConfigError (``who``) if the states are not
    ``n_periods + 1``. Shared by both engines' reaches of the trained policy."""
    states = np.asarray(states, float)
    if len(states) != n_periods + 1:
        raise ConfigError(f"{who}: recorded {len(states)} states, expected {n_periods + 1}")
    hand = np.array([arm.forward_kinematics(q) for q in states[:, :2]])
    return dt * np.arange(n_periods + 1), states, hand
