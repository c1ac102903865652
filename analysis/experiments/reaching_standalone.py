"""The reaching experiment on the standalone engine: one ``cpp_standalone`` build, a run per trial.

:class:`StandaloneReachingExperiment` runs the protocol of
:class:`~analysis.experiments.reaching.ReachingExperiment` (distance training, policy training,
following; the same methods and results) on the Brian2 coupling of :mod:`circuits.reaching_loop`:
the circuit and the loop are built once under ``cpp_standalone`` and compiled
(:class:`spiking_obs.engine.StandaloneBuild`); each trial is one ``device.run(run_args=...)``
carrying the mode, the targets, the start state, a seed for the exploration draws and the
weights the previous run learned. Use it as a context manager (or call :meth:`close`): the build
holds Brian2's device until then.
"""

from __future__ import annotations

import resource
import time

import numpy as np
from brian2 import Network, StateMonitor, second

from analysis.experiments.reaching import (HELD_OUT_S, ReachingExperiment, ReachingTraining,
                                           reach_record)
from circuits.reaching import (REST_HAND, ReachingConfig, build_reaching_circuit, check_points,
                               start_state)
from circuits.reaching_loop import build_reaching_loop
from spiking_obs.config import check_array, check_int
from spiking_obs.engine import StandaloneBuild, register
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import rng_for, seed_brian2

__all__ = ["StandaloneReachingExperiment", "LONGEST_TRIAL_S"]

#: Simulated seconds the build's run lasts at least (every trial ends early, when decided): the
#: longest followed trajectory of fig16 (17 points) takes ~25 s, fig15's replay at paper size
#: (its 45.5 s of distance training played again, then the 5.5 s held out) 51 s. The build's
#: code depends on it, so one value lets fig15 and fig16 at both sizes share a build (a liquid of
#: another size or seed still recompiles what depends on it).
LONGEST_TRIAL_S = 60.0


@register("reaching", "standalone")
class StandaloneReachingExperiment(ReachingExperiment):
    """The reaching circuit and its Brian2 coupling, built once under ``cpp_standalone``.

    Parameters
    ----------
    config : ReachingTraining or ReachingConfig, optional
        The protocol and the circuit, as :class:`~analysis.experiments.reaching.ReachingExperiment`
        (``training.rules`` become the loop's movement rules).
    seed : int
        As :class:`~analysis.experiments.reaching.ReachingExperiment`; each run's ``rand()`` is
        seeded from it and the run's index.
    monitors : sequence of Brian2 objects
        Extra monitors (build them after this object's device is active: pass a callable
        ``monitors(circuit) -> list``).
    directory : str, optional
        The project directory (default: a slot of :func:`spiking_obs.engine.standalone_directory`).
    name : str, optional
        The build's name, its project directories' folder (default ``"reaching-<neurons>"``):
        a process whose other Brian2 objects differ generates other code object names (a
        trained runtime policy alive beside it: ``..._codeobject_1``), so a build of its own
        stays warm instead of recompiling the other's.

    Attributes
    ----------
    build : spiking_obs.engine.StandaloneBuild
        Its ``timings`` hold the build's and the last run's seconds.
    loop : circuits.reaching_loop.ReachingLoop
    run_overhead_s : list of float
        Per run, the wall seconds of ``device.run`` minus the simulation loop's own time.
    run_cpu_s : list of float
        Per run, the CPU seconds of the compiled program (start, loop, results).
    run_loop_s : list of float
        Per run, the CPU seconds of its simulation loop alone (Brian2's ``_last_run_time``).
    """

    engine = "standalone"

    def __init__(self, config: ReachingTraining | ReachingConfig | None = None, *, seed: int = 0,
                 circuit=None, monitors=(), directory: str | None = None,
                 name: str | None = None):
        if circuit is not None:
            raise ConfigError("StandaloneReachingExperiment.circuit: the circuit is built under "
                              "the standalone device; pass a config instead")
        self.seed = int(seed)
        if config is None or isinstance(config, ReachingConfig):
            config = ReachingTraining(**({} if config is None else {"circuit": config}))
        if not isinstance(config, ReachingTraining):
            raise ConfigError(f"StandaloneReachingExperiment.config: expected a ReachingTraining "
                              f"or a ReachingConfig, got {config!r}")
        self.training = config
        n = int(np.prod(config.circuit.distance.liquid.shape))
        self.build = StandaloneBuild(name or f"reaching-{n}", directory=directory)
        try:
            self._build(config, monitors)
        except BaseException:
            self.build.close()
            raise

    def _build(self, training: ReachingTraining, monitors) -> None:
        seed_brian2(self.seed, "reaching", "brian2")
        self.circuit = build_reaching_circuit(training.circuit, seed=self.seed)
        self.config = self.circuit.config
        period = self.config.control_period_s
        distance_s = training.distance_training + HELD_OUT_S
        longest = max(distance_s, LONGEST_TRIAL_S) + 0.1
        self.loop = build_reaching_loop(self.circuit, slots=int(np.ceil(longest / period)) + 2,
                                        rules=training.rules)
        extra = monitors(self.circuit) if callable(monitors) else list(monitors)
        # what the Brian2 readout units output, as ReachingExperiment.replay_distance monitors it
        self.readout_monitor = StateMonitor(
            self.circuit.distance.readout, "out", record=[0, 2], clock=self.circuit.clock,
            when="start", order=-1, name="reaching_readout_monitor")
        self.network = Network(*self.circuit.objects, *self.loop.objects, self.readout_monitor,
                               *extra, name="reaching_network")
        ac = self.circuit.actor_critic
        ac.begin_episode(learn=False, explore=False)       # every run starts from this state
        self._seeds = rng_for(self.seed, "reaching", "brian2", "runs")
        ac_w, cr_w = ac.actor_weights, ac.critic_weights
        ro = self.circuit.distance
        self._keys = {"actor_w": ac_w.w, "critic_w": cr_w.w, "w_ro": ro.readout_synapses.w_ro,
                      "out_bias": ro.readout.out_bias, "critic_learn": ac.critic.learn,
                      "actor_learn": ac.actor.learn, "explore": ac.actor.explore,
                      "reevaluate": ac.actor.reevaluate}
        self._ij = {k: (np.asarray(s.i[:]), np.asarray(s.j[:])) for k, s in
                    (("actor_w", ac_w), ("critic_w", cr_w))}
        self._carried: dict = {}
        self._last = None
        self._played = None     # the distance signals of the last run, if it was a distance run
        self.simulated_s = 0.0
        self.wall_s = 0.0
        self.run_overhead_s: list[float] = []
        self.run_cpu_s: list[float] = []
        self.run_loop_s: list[float] = []
        self.build.build(self.network, longest * second)

    # -- the context -----------------------------------------------------------------------
    def close(self) -> None:
        """Give Brian2's device back and let go of the Brian2 objects (read what you need from
        the circuit first: a later build in this process then generates the same code and
        recompiles nothing)."""
        self.build.close()
        self.network = self.loop = self.circuit = self.readout_monitor = None
        self._keys, self._carried = {}, {}

    @property
    def bridge(self):
        raise ConfigError("StandaloneReachingExperiment: the standalone engine has no ArmBridge "
                          "(the arm is the Brian2 group loop.group)")

    # -- weights -----------------------------------------------------------------------------
    def set_actor_weights(self, weights) -> None:
        """Actor weights ``(4 distance features x 4 actors)`` for the following runs (the
        constant feature's stay 0)."""
        full = np.zeros((self.circuit.actor_critic.n_features, 4))
        full[:4] = np.asarray(weights, dtype=float).reshape(4, 4)
        i, j = self._ij["actor_w"]
        self._carried[self._keys["actor_w"]] = full[i, j]

    def set_actor_matrix(self, matrix) -> None:
        """Every actor weight, ``(n_features x 4)`` (the constant feature's too: a trained
        policy's :attr:`ActorCritic.actor_matrix <spiking_obs.learning.actor_critic.ActorCritic.
        actor_matrix>`), for the following runs."""
        shape = (self.circuit.actor_critic.n_features, 4)
        full = check_array("StandaloneReachingExperiment.set_actor_matrix", "matrix", matrix,
                           shape)
        i, j = self._ij["actor_w"]
        self._carried[self._keys["actor_w"]] = full[i, j]

    def _install_readout(self, weights, bias) -> None:
        w_ro, out_bias = self.circuit.distance.readout_values(weights, bias)
        self._carried[self._keys["w_ro"]] = w_ro
        self._carried[self._keys["out_bias"]] = out_bias
        self.circuit.distance.fitted = True

    def _carry(self) -> None:
        """Carry what the run learned into the next run."""
        for name in ("actor_w", "critic_w"):
            self._carried[self._keys[name]] = np.asarray(self._keys[name][:]).copy()

    # -- runs ----------------------------------------------------------------------------------
    def _execute(self, args: dict) -> int:
        start = time.perf_counter()
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        self.build.run({**self._carried, **args})
        wall = time.perf_counter() - start
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        self.run_cpu_s.append(cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime)
        ticks = len(self.loop.monitor.t)
        sim = ticks * self.config.control_period_s
        self.simulated_s += sim
        self.wall_s += wall
        loop = self.build.last_loop_s                   # the simulation loop's CPU seconds
        self.run_loop_s.append(loop)
        self.run_overhead_s.append(wall - loop)
        self._carry()
        return ticks

    def _distance_states(self, hand, target) -> np.ndarray:
        args = self.loop.trial_args("distance", start_state=start_state(
            self.circuit, REST_HAND), targets=target, signal=hand,
            seed=int(self._seeds.integers(2**31)))
        args.update(self._mode(learn=False, explore=False, reevaluate=False))
        self._execute(args)
        self._played = (np.asarray(hand, float), np.asarray(target, float))
        return np.asarray(self.loop.states.trace).T[:len(hand)].copy()

    def _mode(self, *, learn: bool, explore: bool, reevaluate: bool) -> dict:
        k = self._keys
        return {k["critic_learn"]: float(learn), k["actor_learn"]: float(learn),
                k["explore"]: float(explore), k["reevaluate"]: float(reevaluate)}

    def _movement(self, mode: str, start, targets, duration_s: float, *, greedy: bool = False,
                  profile: bool = False, seed: int | None = None, extra: dict | None = None):
        cfg = self.config
        train = mode == "train"
        reeval = cfg.reevaluate == "always" or (cfg.reevaluate == "online" and not train)
        targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        start = np.asarray(start, dtype=float)
        seed = int(self._seeds.integers(2**31)) if seed is None else int(seed)
        args = self.loop.trial_args(mode, start_state=start_state(self.circuit, start),
                                    targets=targets, seed=seed,
                                    d0=float(np.hypot(*(targets[0] - start))))
        args[self.loop.group.max_ticks] = float(int(np.ceil(duration_s / cfg.control_period_s
                                                            - 1e-9)))
        args.update(self._mode(learn=train and not greedy, explore=train and not greedy,
                               reevaluate=reeval))
        args.update(extra or {})
        self._played = None
        self._execute(args)
        self._last = self.loop.movement(mode, targets)
        return self._last

    @property
    def movement(self):
        return self._last

    def reach(self, start, target, force=None, n_periods: int = 150, *, seed: int = 0) -> tuple:
        """A fixed-length reach from rest at ``start`` to ``target`` (m) under ``force``: what
        :meth:`circuits.reaching.DemonstratingController.demonstrate` runs on the runtime engine
        (the policy following the target, exploration and learning off, plus the force from
        movement onset through the circuit's primitives; the run does not end at the target).

        ``force``: a :class:`~spiking_obs.motor.force.HigherOrderForce`, a
        :class:`~spiking_obs.motor.force.ForceProfile` or ``None``
        (:meth:`~circuits.reaching_loop.ReachingLoop.force_args`); ``seed`` seeds the run's
        ``rand()``. Runs ``settle`` plus ``n_periods + 1`` control periods; returns
        ``(time (n + 1,) s from onset, states (n + 1, 4), hand (n + 1, 2) m)``, row ``k`` at
        ``k`` control periods after movement onset (row 0: at rest at ``start``).
        """
        n = check_int("StandaloneReachingExperiment.reach", "n_periods", n_periods, minimum=1)
        start, target = check_points(self.circuit, [start, target], "reach (start, target)")
        cfg = self.config
        onset, dt = cfg.settle_periods, cfg.control_period_s
        self._movement("follow", start, target[None], (onset + n + 1) * dt, seed=seed,
                       extra=self.loop.force_args(force))
        return reach_record("StandaloneReachingExperiment.reach", self.circuit.arm,
                            self.loop.arm_states()[onset:], n, dt)

    def replay_distance(self, hand, target) -> np.ndarray:
        """As :meth:`ReachingExperiment.replay_distance`: what the Brian2 readout units output on
        the signals, one a control period.

        A run starts from the built liquid state; the runtime engine's replay continues from
        where the previous run left the liquid. So when the previous run was a distance run (as
        in fig15, the training run), this run plays its signals again first (the liquid has no
        noise: it reaches the same state) and returns the outputs over ``hand``/``target``; the
        readout units alone differ there, for their first ~0.1 s (they now ran with the fitted
        weights). Otherwise (a movement ran since, or the signals do not fit the build's arrays)
        the replay starts from the built state.
        """
        hand, target = np.asarray(hand, float), np.asarray(target, float)
        skip, played = 0, self._played
        if played is not None and len(played[0]) + len(hand) <= self.loop.slots:
            skip = len(played[0])
            hand_all, target_all = np.r_[played[0], hand], np.r_[played[1], target]
        else:
            hand_all, target_all = hand, target
        self._distance_states(hand_all, target_all)
        return np.asarray(self.readout_monitor.out).T[skip:skip + len(hand)].copy()
