"""The reaching experiment: one Network of the reaching circuit and the arm, and what is run on it.

:class:`ReachingExperiment` owns the ``Network`` (the circuit of :mod:`circuits.reaching` builds
objects only) and runs the three stages of the paper's motor-control experiments: the distance
readout's training (§5.4, fig15), the actors' training on the square (§4.5) and online reaching
(§5.5, fig16). Trials are single ``run()`` calls that the controller ends with ``Network.stop()``
once the trial is decided; the arm is put at the trial's start between runs.
"""

from __future__ import annotations

import time

import brian2
import numpy as np
from brian2 import Network, StateMonitor, second

from circuits.distance import distance_training_signals, fit_distance_readout
from circuits.reaching import (ReachingCircuit, ReachingConfig, ReachingController, TrainingReport,
                               build_reaching_circuit)
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import frozen_gc, rng_for
from spiking_obs.motor.trajectories import TrainingBlock, square_trajectory, training_blocks

__all__ = ["ReachingExperiment", "HELD_OUT_S"]

#: Seconds of distance-training signals kept out of the fit (fig15's test window).
HELD_OUT_S = 5.5


class ReachingExperiment:
    """The reaching circuit, its controller and the ``Network`` they run in.

    Parameters
    ----------
    config : ReachingConfig, optional
    seed : int
        Structure seed (liquid, primitive fit samples, training signals) and Brian2's seed
        (exploration draws, derived from it).
    circuit : ReachingCircuit, optional
        A circuit built elsewhere (default :func:`~circuits.reaching.build_reaching_circuit`).
    monitors : sequence of Brian2 objects
        Extra objects (monitors) for the network.

    Examples
    --------
    >>> exp = ReachingExperiment(ReachingConfig(distance_training=5.0), seed=0)  # doctest: +SKIP
    >>> exp.train_distance()                                                     # doctest: +SKIP
    >>> report = exp.train_policy()                                              # doctest: +SKIP
    >>> path = exp.follow([(0.0, 1.0), (0.2, 1.1)])["hand"]                      # doctest: +SKIP
    """

    def __init__(self, config: ReachingConfig | None = None, *, seed: int = 0,
                 circuit: ReachingCircuit | None = None, monitors=()):
        self.seed = int(seed)
        self.circuit = build_reaching_circuit(config, seed=self.seed) if circuit is None \
            else circuit
        self.config = self.circuit.config
        self.controller = ReachingController(self.circuit)
        self.network = Network(*self.circuit.objects, self.controller.bridge.operation,
                               *monitors, name="reaching_network")
        self.controller.on_done = self.network.stop
        brian2.seed(int(rng_for(self.seed, "reaching", "brian2").integers(2**31)))
        self.simulated_s = 0.0
        self.wall_s = 0.0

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

        Runs ``duration`` s (default ``config.distance_training``) plus :data:`HELD_OUT_S`, fits
        the ridge readout and installs it in the network.

        Returns
        -------
        dict
            ``hand``, ``target`` (n, 2) signals, ``states`` (n, n_neurons), ``prediction`` (n, 2)
            offline readout at 10 ms, ``n_train`` samples used for training, ``readout``.
        """
        duration = self.config.distance_training if duration is None else duration
        total = duration + HELD_OUT_S
        ctl = self.controller
        ctl.signal = distance_training_signals(total, rng_for(self.seed, "reaching", "signals"),
                                               period=self.config.control_period_s)
        hand, target = ctl.signal
        ctl.begin("distance")
        self._run(total)
        states = np.zeros((len(hand), self.distance.n_neurons))
        states[:len(ctl.states)] = np.array(ctl.states)
        n_train = int(round(duration / self.config.control_period_s))
        ro = fit_distance_readout(states[:n_train], hand[:n_train], target[:n_train],
                                  alpha=self.config.distance.ridge_alpha,
                                  near_weight=self.config.distance.near_weight)
        self.distance.set_weights(ro.weights, ro.bias)
        pred = np.full((len(hand), 2), np.nan)
        pred[1:] = ro.predict(states[1:])
        return {"hand": hand, "target": target, "states": states, "prediction": pred,
                "n_train": n_train, "readout": ro}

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
        targets = self.controller.check_points(block.targets, "run_trial")
        self.controller.begin("train", block.start, targets, greedy=greedy)
        cfg = self.config
        self._run(float(cfg.settle / second) + len(targets) * cfg.movement_timeout + 0.2)
        return bool(self.controller.movement.success)

    def trial_passes(self, ok: bool) -> bool:
        """Does the trial just run count towards its block's streak (``pass_movement_time``)?"""
        limit = self.config.pass_movement_time
        times = self.controller.movement.move_times
        return ok and (limit is None or max(times, default=0.0) <= limit)

    def train_policy(self, blocks=None, progress=None) -> TrainingReport:
        """Train the actors on the square, backwards in nested blocks (paper §4.5).

        Parameters
        ----------
        blocks : list of TrainingBlock, optional
            Default: :func:`training_blocks` of the configured square (four blocks).
        progress : callable, optional
            Called with the simulated seconds of each trial (e.g. a progress bar's advance).
        """
        if not self.distance.fitted:
            raise ConfigError("ReachingExperiment.train_policy: train the distance readout "
                              "first (train_distance())")
        cfg = self.config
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
            ``timeouts`` (points shown after ``follow_timeout`` rather than reached),
            ``block_lengths`` (control periods of each block).
        """
        ctl = self.controller
        pts = ctl.check_points(points, "follow")
        if start is None:
            start, targets = pts[0], pts[1:]
        else:
            start = ctl.check_points([start], "follow.start")[0]
            targets = pts
        if len(targets) == 0:
            raise ConfigError("follow: need at least two points (a start and a target)")
        ctl.begin("follow", start, targets)
        cfg = self.config
        self._run(float(cfg.settle / second) + len(targets) * (cfg.follow_timeout + 0.05) + 0.1,
                  profile=profile)
        m = ctl.movement
        return {"hand": np.array(m.path), "t": np.array(m.times), "points": pts,
                "target": targets[np.array(m.shown, dtype=int)].reshape(-1, 2),
                "timeouts": m.timeouts, "block_lengths": list(m.block_lengths),
                "success": m.success}
