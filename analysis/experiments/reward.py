"""The reward-pathway experiment of Fig 11: critic neurons learn to predict the reward.

Per seed (:func:`train_critic`): build the reward pathway (:mod:`circuits.reward`), calibrate the
column-rate readouts on a run with random events, then train over ``n_trials`` successful trials —
predicting events at blocks 1, 2, 3 and a binary reward at block 4 — all in one ``run()``. Then two
probe trials with frozen weights: one rewarded (its column raster is recorded) and one with the
reward omitted (the dip in δ).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import brian2
import numpy as np
from brian2 import Network, SpikeMonitor, ms, second

from circuits.reward import (RewardConfig, Trial, TrialConfig, build_reward_pathway,
                             fit_rate_readouts)
from spiking_obs.engine import coupling, register
from spiking_obs.runner.progress import run_report
from spiking_obs.runtime import rng_for

from .sizes import SizeTable

__all__ = ["RewardSizes", "SIZES", "train_critic", "train_critics", "calibration_trial",
           "critic_result"]


@dataclass(frozen=True)
class RewardSizes:
    """Seeds, training trials, the trials of the snapshots, blocks per trial, blocks of the
    readout calibration and the critic's learning rate."""

    n_seeds: int
    n_trials: int
    snapshots: tuple
    n_blocks: int
    calibration_blocks: int
    critic_learning_rate: float

    def config(self) -> RewardConfig:
        """The pathway at these sizes (the critic's learning rate)."""
        return dataclasses.replace(RewardConfig(), critic_learning_rate=self.critic_learning_rate)

    def trial(self) -> TrialConfig:
        """The training trial at these sizes (its blocks)."""
        return TrialConfig(n_blocks=self.n_blocks)


#: The quick run (CI, numpy target) trains 10 trials of 5 blocks with a 3× larger critic learning
#: rate, so the same spread (block 4 → 3 → 2) happens by trial 10; snapshots at 1, 4, 7, 10.
SIZES = SizeTable(
    paper=RewardSizes(n_seeds=3, n_trials=30, snapshots=(1, 10, 20, 30), n_blocks=6,
                      calibration_blocks=10,
                      critic_learning_rate=RewardConfig().critic_learning_rate),
    quick=RewardSizes(n_seeds=1, n_trials=10, snapshots=(1, 4, 7, 10), n_blocks=5,
                      calibration_blocks=5, critic_learning_rate=0.18))


def calibration_trial(rng: np.random.Generator, config: RewardConfig, trial: TrialConfig,
                      calibration_blocks: int) -> Trial:
    """The readout calibration run's trial: each event on with probability 0.4 per block, every
    column driven at least twice, no reward, no learning."""
    events = rng.random((calibration_blocks, config.n_events)) < 0.4
    for k in range(config.n_events):        # every column must be driven at least twice
        events[(2 * k) % calibration_blocks, k] = True
        events[(2 * k + 1 + config.n_events) % calibration_blocks, k] = True
    return Trial(events=events, reward=np.zeros(calibration_blocks), learn=False,
                 event_duration=trial.event_duration)


def critic_result(training: dict, probe: dict, pathway, fit: dict, raster=None) -> dict:
    """:func:`train_critic`'s dict from the training and probe histories (``RewardPathway.history``
    of each), the pathway after the probe, the readout fit and the probe's raster ``(i, t)``."""
    out = {
        "output": training["output"][:, :, 0],
        "prediction": training["prediction"][:, :, 0],
        "delta": training["delta"][:, :, 0],
        "reward": training["reward"][:, :, 0],
        "features": training["features"],
        "probe_output": probe["output"][0, :, 0],
        "probe_prediction": probe["prediction"][0, :, 0],
        "probe_delta": probe["delta"][0, :, 0],
        "probe_reward": probe["reward"][0, :, 0],
        "omit_delta": probe["delta"][1, :, 0],
        "omit_output": probe["output"][1, :, 0],
        "probe_prediction_per_critic": probe["prediction"][0].T,   # (n_critics, n_blocks)
        "critic_weights": pathway.critic_weights,
        "readout_r2": fit["r2"],
        "column_starts": np.array([c.start for c in pathway.columns]),
    }
    if raster is not None:
        out["raster_i"], out["raster_t"] = raster
    return out


@register("reward", "runtime")
def train_critic(seed: int, config: RewardConfig | None = None,
                 trial: TrialConfig | None = None, n_trials: int = 30,
                 calibration_blocks: int = 10, record_raster: bool = True) -> dict:
    """Run the Fig 11 experiment for one seed and return its per-block arrays (the runtime
    engine; :func:`analysis.experiments.reward_standalone.train_critic_standalone` is the
    standalone one).

    Parameters
    ----------
    seed : int
        Seeds Brian2 (Poisson spikes) and the pathway's structure/exploration generators.
    config : RewardConfig, optional
    trial : TrialConfig, optional
        The training trial (reward at block 4 by default).
    n_trials : int
        Successful (rewarded) training trials.
    calibration_blocks : int
        Blocks of the readout calibration run (each event on with probability 0.4 per block).
    record_raster : bool
        Keep the columns' spikes of the rewarded probe trial.

    Returns
    -------
    dict of numpy arrays
        ``output``, ``prediction``, ``delta``, ``reward`` (n_trials, n_blocks) of critic P1;
        ``probe_*`` (n_blocks,) for the rewarded probe; ``omit_delta`` (n_blocks,);
        ``critic_weights`` (n_events, n_critics); ``readout_r2`` (n_events,);
        ``raster_i``, ``raster_t`` (s, from the probe's start) and ``column_starts``.
    """
    config = RewardConfig() if config is None else config
    trial = TrialConfig() if trial is None else trial
    brian2.seed(int(seed))
    rng = rng_for(int(seed), "fig11")
    pathway = build_reward_pathway(config, rng=rng)
    monitor = SpikeMonitor(pathway.substrate.neurons, name="reward_column_spikes")
    net = Network(pathway.objects, monitor, name="fig11_network")

    duration = pathway.queue([calibration_trial(rng, config, trial, calibration_blocks)])
    net.run(duration, namespace={}, **run_report())
    fit = fit_rate_readouts(pathway, monitor, 0 * ms, duration)
    pathway.clear_history()

    monitor.active = False
    duration = pathway.queue([trial.trial() for _ in range(n_trials)])
    net.run(duration, namespace={}, **run_report())
    training = pathway.history
    pathway.clear_history()

    monitor.active = True
    t_probe = net.t
    duration = pathway.queue([trial.trial(rewarded=True, learn=False),
                              trial.trial(rewarded=False, learn=False)])
    net.run(duration, namespace={}, **run_report())
    probe = pathway.history

    raster = None
    if record_raster:
        i = np.asarray(monitor.i[:])
        t = np.asarray(monitor.t[:] / second)
        in_probe = (t >= float(t_probe / second)) & (
            t < float(t_probe / second) + trial.n_blocks * float(config.block_duration / second))
        raster = (i[in_probe], t[in_probe] - float(t_probe / second))
    return critic_result(training, probe, pathway, fit, raster)


def train_critics(seed: int, sizes: RewardSizes, engine: str | None = None) -> dict:
    """:func:`train_critic` for seeds ``seed, seed + 1, …`` (``sizes.n_seeds``; the raster of the
    first only) on ``engine`` (:mod:`spiking_obs.engine`'s, default ``"runtime"``)."""
    import analysis.experiments.reward_standalone  # noqa: F401  (registers "standalone")

    run = coupling("reward", engine)
    config, trial = sizes.config(), sizes.trial()
    seeds = [int(seed) + k for k in range(sizes.n_seeds)]
    runs = [run(s, config, trial, sizes.n_trials, sizes.calibration_blocks,
                record_raster=(k == 0)) for k, s in enumerate(seeds)]
    return {"sizes": sizes, "config": config, "trial": trial, "seeds": seeds, "runs": runs}
