"""The reward-pathway experiment of Fig 11 on the standalone engine: one build, three runs.

:func:`train_critic_standalone` runs the protocol of
:func:`~analysis.experiments.reward.train_critic` (the readout calibration, the training trials,
the two probe trials; the same result) on the Brian2 trial logic of :mod:`circuits.reward_loop`:
the pathway is built once under ``cpp_standalone`` (:class:`spiking_obs.engine.StandaloneBuild`)
and each of the three stages is one ``device.run(run_args=...)`` carrying the stage's events,
rewards and learning flag, a seed for its spikes and exploration draws, and what the earlier
stages gave: the fitted readout weights, then the learned critic and actor weights. Every run
starts from the built state of the columns (the runtime engine carries it between its runs).
"""

from __future__ import annotations

import brian2
import numpy as np
from brian2 import Network, SpikeMonitor, second

from circuits.reward import RewardConfig, TrialConfig, build_reward_pathway, fit_rate_readouts
from circuits.reward_loop import build_reward_loop
from spiking_obs.engine import StandaloneBuild, register
from spiking_obs.runtime import rng_for

from .reward import calibration_trial, critic_result

__all__ = ["train_critic_standalone"]


@register("reward", "standalone")
def train_critic_standalone(seed: int, config: RewardConfig | None = None,
                            trial: TrialConfig | None = None, n_trials: int = 30,
                            calibration_blocks: int = 10, record_raster: bool = True,
                            directory: str | None = None) -> dict:
    """:func:`~analysis.experiments.reward.train_critic` on the standalone engine (the same
    parameters and result).

    ``directory``: the project directory (default: a slot of
    :func:`spiking_obs.engine.standalone_directory`).
    """
    config = RewardConfig() if config is None else config
    trial = TrialConfig() if trial is None else trial
    n_neurons = config.n_events * config.column.size
    build = StandaloneBuild(f"reward-{n_neurons}", directory=directory)
    try:
        brian2.seed(int(seed))
        rng = rng_for(int(seed), "fig11")
        pathway = build_reward_pathway(config, rng=rng)
        calibration = calibration_trial(rng, config, trial, calibration_blocks)
        stages = {"calibration": [calibration],
                  "training": [trial.trial() for _ in range(n_trials)],
                  "probe": [trial.trial(rewarded=True, learn=False),
                            trial.trial(rewarded=False, learn=False)]}
        blocks = {k: sum(t.n_blocks for t in v) for k, v in stages.items()}
        loop = build_reward_loop(pathway, slots=max(blocks.values()))
        monitor = SpikeMonitor(pathway.substrate.neurons, name="reward_column_spikes")
        net = Network(*loop.objects, monitor, name="fig11_network")
        build.build(net, loop.duration(loop.slots))
        seeds = rng_for(int(seed), "fig11", "brian2", "runs")
        ac = pathway.actor_critic
        carried: dict = {}

        def run(stage):
            build.run({**carried, **loop.run_args(stages[stage],
                                                   seed=int(seeds.integers(2**31)))})

        run("calibration")
        window = blocks["calibration"] * config.block_duration + config.sample_interval
        fit = fit_rate_readouts(pathway, monitor, 0 * second, window, install=False)
        carried[pathway.readout_synapses.w_ro] = fit["w_ro"]
        carried[pathway.readout.rate_bias] = fit["rate_bias"]

        run("training")
        training = loop.history(blocks["training"], trial.n_blocks)
        carried[ac.critic_weights.w] = np.asarray(ac.critic_weights.w[:]).copy()
        if ac.actor is not None:
            carried[ac.actor_weights.w] = np.asarray(ac.actor_weights.w[:]).copy()

        run("probe")
        probe = loop.history(blocks["probe"], trial.n_blocks)
        raster = None
        if record_raster:       # the rewarded probe trial: the run's first n_blocks blocks
            i = np.asarray(monitor.i[:])
            t = np.asarray(monitor.t[:] / second)
            first = t < trial.n_blocks * float(config.block_duration / second)
            raster = (i[first], t[first])
        return critic_result(training, probe, pathway, fit, raster)
    finally:
        build.close()
