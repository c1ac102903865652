"""Fig 11: dopamine-like critic neurons of the reward pathway learn to predict the reward.

Experiment (one per seed): :func:`analysis.experiments.reward.train_critic`. Figure: (a) the
critic's output (``r_t + P_t``, see :mod:`circuits.reward`) per block for the first successful
trial and after Nt trials; (b) after training, the reward (top) and the critic's prediction
``P_t`` (bottom) — the neuron responds before the reward; δ per block across trials (the transfer
of the dopamine response); δ at the reward block per trial; δ of the probe trials (omission dip);
the liquid columns' raster of the rewarded probe trial.

Runs on either engine (``--engine runtime|standalone``, :mod:`spiking_obs.engine`): on the
standalone one the trial logic is Brian2 code (:mod:`circuits.reward_loop`) and the calibration,
the training and the probe trials are three ``device.run`` calls of one build per seed
(:mod:`analysis.experiments.reward_standalone`).
"""

from __future__ import annotations

import dataclasses
import os

import brian2
from brian2 import ms

from analysis.experiments.reward import SIZES, train_critics
from analysis.metrics.reward import critic_metrics
from analysis.plots.reward import plot_critic_training
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {
    "figure": "Fig 11",
    "reward_block": 4,
    "snapshots_Nt": [1, 10, 20, 30],
    "claim": "critic output at the reward block in the first successful trial; after 10 trials a "
             "small response at block 3; after 20 and 30 trials higher at block 3 and starting at "
             "block 2; after training the neuron responds before the reward",
}


def simulate(ctx) -> dict:
    return train_critics(ctx.seed, SIZES.pick(ctx.quick), engine=ctx.engine)


def summarize(result) -> dict:
    trial = result["trial"]
    return critic_metrics(result["runs"], result["sizes"].snapshots, trial.reward_block,
                          trial.reward)


def plot(result):
    config = result["config"]
    return plot_critic_training(result["runs"], result["sizes"].snapshots,
                                result["trial"].reward_block, config.n_events, config.column.size)


@reproduction("fig11", "Dopamine-like critic neurons: reward prediction transfers to earlier "
                       "blocks", order=11, headline=("trial_block3_exceeds_half_reward.mean",
                       "trial_block2_exceeds_half_reward.mean", "omission_delta_at_reward.mean"),
              engines=("runtime", "standalone"))
def run(ctx) -> Outcome:
    """Reproduce Fig 11 (paper size, or ``ctx.quick``)."""
    result = simulate(ctx)
    config, trial, seeds = result["config"], result["trial"], result["seeds"]
    params = {"seeds": seeds, **dataclasses.asdict(result["sizes"]),
              "gamma_per_critic": list(config.gammas),
              "actor_learning_rate": config.actor_learning_rate,
              "event_rate_Hz": float(config.event_rate / brian2.Hz),
              "block_duration_ms": float(config.block_duration / ms),
              "reward_block": trial.reward_block, "event_blocks": list(trial.event_blocks),
              "event_duration_ms": float(trial.event_duration / ms)}
    arrays = {f"seed{s}_{key}": val
              for s, r in zip(seeds, result["runs"]) for key, val in r.items()}
    return Outcome(figure=plot(result), metrics=summarize(result), paper=PAPER, params=params,
                   arrays=arrays)


if __name__ == "__main__":  # pragma: no cover
    from spiking_obs.runner.reproduce import run_reproduction

    print(run_reproduction("fig11", os.environ.get("OUT", "results"), quick=True))
