"""Fig 11: dopamine-like critic neurons of the reward pathway learn to predict the reward.

Experiment (one per seed, :func:`simulate_fig11`): build the reward pathway
(:mod:`circuits.reward`), calibrate the column-rate readouts on a run with random events, then
train over ``n_trials`` successful trials — predicting events at blocks 1, 2, 3 and a binary reward
at block 4 — all in one ``run()``. Then two probe trials with frozen weights: one rewarded (its
column raster is recorded) and one with the reward omitted (the dip in δ).

Figure: (a) the critic's output (``r_t + P_t``, see :mod:`circuits.reward`) per block for the first
successful trial and after Nt trials; (b) after training, the reward (top) and the critic's
prediction ``P_t`` (bottom) — the neuron responds before the reward; δ per block across trials
(the transfer of the dopamine response); δ at the reward block per trial; δ of the probe trials
(omission dip); the liquid columns' raster of the rewarded probe trial.
"""

from __future__ import annotations

import dataclasses
import os

import brian2
import numpy as np
from brian2 import Network, SpikeMonitor, ms, second

from analysis.plots.reward import (plot_critic_snapshots, plot_delta_at_reward, plot_delta_by_block,
                               plot_delta_map, plot_reward_and_prediction)
from analysis.plots.rasters import plot_raster
from circuits.reward import (RewardConfig, Trial, TrialConfig, build_reward_pathway,
                             fit_rate_readouts)
from spiking_obs.runner.progress import run_report
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runtime import rng_for

__all__ = ["PAPER", "experiment_sizes", "simulate_fig11", "summarize", "plot_fig11", "run"]

PAPER = {
    "figure": "Fig 11",
    "reward_block": 4,
    "snapshots_Nt": [1, 10, 20, 30],
    "claim": "critic output at the reward block in the first successful trial; after 10 trials a "
             "small response at block 3; after 20 and 30 trials higher at block 3 and starting at "
             "block 2; after training the neuron responds before the reward",
}


def experiment_sizes(quick: bool) -> dict:
    """Sizes of the paper-size and quick runs.

    The quick run (CI, numpy target) trains 10 trials of 5 blocks with a 3× larger critic learning
    rate, so the same spread (block 4 → 3 → 2) happens by trial 10; snapshots at 1, 4, 7, 10.
    """
    if quick:
        return dict(n_seeds=1, n_trials=10, snapshots=(1, 4, 7, 10), n_blocks=5,
                    calibration_blocks=5, critic_learning_rate=0.18)
    return dict(n_seeds=3, n_trials=30, snapshots=(1, 10, 20, 30), n_blocks=6,
                calibration_blocks=10, critic_learning_rate=RewardConfig().critic_learning_rate)


def simulate_fig11(seed: int, config: RewardConfig | None = None,
                   trial: TrialConfig | None = None, n_trials: int = 30,
                   calibration_blocks: int = 10, record_raster: bool = True) -> dict:
    """Run the Fig 11 experiment for one seed and return its per-block arrays.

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

    events = rng.random((calibration_blocks, config.n_events)) < 0.4
    for k in range(config.n_events):        # every column must be driven at least twice
        events[(2 * k) % calibration_blocks, k] = True
        events[(2 * k + 1 + config.n_events) % calibration_blocks, k] = True
    duration = pathway.queue([Trial(events=events, reward=np.zeros(calibration_blocks),
                                    learn=False, event_duration=trial.event_duration)])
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

    i = np.asarray(monitor.i[:])
    t = np.asarray(monitor.t[:] / second)
    in_probe = (t >= float(t_probe / second)) & (
        t < float(t_probe / second) + trial.n_blocks * float(config.block_duration / second))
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
    if record_raster:
        out["raster_i"] = i[in_probe]
        out["raster_t"] = t[in_probe] - float(t_probe / second)
    return out


def _first_trial_above(values: np.ndarray, level: float):
    above = np.nonzero(values > level)[0]
    return int(above[0]) + 1 if above.size else None


def summarize(results: list[dict], snapshots, reward_block: int, reward: float = 1.0) -> dict:
    """Metrics of several seeds: means and spreads (s.d. over seeds)."""
    b = reward_block - 1
    out = {}
    snap = {}
    for nt in snapshots:
        vals = np.array([r["output"][nt - 1] for r in results])
        snap[str(nt)] = {"mean": vals.mean(0), "sd": vals.std(0)}
    out["critic_output_per_block"] = snap
    d_rew = np.array([r["delta"][:, b] for r in results])
    out["delta_at_reward_per_trial"] = {"mean": d_rew.mean(0), "sd": d_rew.std(0)}
    for blk in (reward_block - 1, reward_block - 2):
        if blk < 1:
            continue
        trials = [_first_trial_above(r["output"][:, blk - 1], 0.5 * reward) for r in results]
        ok = [x for x in trials if x is not None]
        out[f"trial_block{blk}_exceeds_half_reward"] = {
            "per_seed": trials, "mean": float(np.mean(ok)) if ok else None,
            "sd": float(np.std(ok)) if ok else None, "n_reached": len(ok)}
    dip = np.array([r["omit_delta"][b] for r in results])
    kept = np.array([r["probe_delta"][b] for r in results])
    out["omission_delta_at_reward"] = {"mean": float(dip.mean()), "sd": float(dip.std())}
    out["probe_delta_at_reward"] = {"mean": float(kept.mean()), "sd": float(kept.std())}
    pre = np.array([r["probe_prediction"][:b].max() for r in results])
    out["probe_prediction_before_reward_max"] = {"mean": float(pre.mean()),
                                                 "sd": float(pre.std())}
    out["readout_r2_min"] = float(min(r["readout_r2"].min() for r in results))
    # P1–P3 differ in their discount: after training, each one's probe prediction per block
    per = np.array([r["probe_prediction_per_critic"] for r in results])
    out["probe_prediction_per_critic"] = {"mean": per.mean(0), "sd": per.std(0)}
    return out


def plot_fig11(results: list[dict], snapshots, reward_block: int, n_events: int, column_size: int):
    """The Fig 11 figure from the arrays of :func:`simulate_fig11` (the first seed's raster)."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(15, 10), layout="constrained")
    grid = fig.add_gridspec(3, 4)
    mean_out = {nt: np.mean([r["output"][nt - 1] for r in results], axis=0) for nt in snapshots}
    plot_critic_snapshots(mean_out, axes=[fig.add_subplot(grid[0, k]) for k in range(4)],
                          reward_block=reward_block)
    fig.axes[0].set_title(f"(a) {fig.axes[0].get_title()}")
    sub = grid[1, 0].subgridspec(2, 1)
    top = fig.add_subplot(sub[0])
    bottom = fig.add_subplot(sub[1], sharex=top)
    first = results[0]
    plot_reward_and_prediction(first["probe_reward"], first["probe_prediction"],
                               axes=[top, bottom])
    top.set_title("(b) after training", loc="left")
    ax = plot_delta_map(first["delta"], ax=fig.add_subplot(grid[1, 1]))
    ax.set_title("δ per block across trials")
    d_rew = np.array([r["delta"][:, reward_block - 1] for r in results])
    ax = plot_delta_at_reward(d_rew.mean(0), ax=fig.add_subplot(grid[1, 2]),
                              spread=d_rew.std(0) if len(results) > 1 else None, marker=".")
    ax.set_title(f"δ at the reward block ({len(results)} seed(s))")
    ax = plot_delta_by_block(first["delta"], trials=list(snapshots),
                             ax=fig.add_subplot(grid[1, 3]))
    ax.set_title("δ per block (training trials)")
    ax = fig.add_subplot(grid[2, 0])
    ax.plot(np.arange(1, len(first["probe_delta"]) + 1), first["probe_delta"], "o-",
            label="rewarded")
    ax.plot(np.arange(1, len(first["omit_delta"]) + 1), first["omit_delta"], "s--",
            color="tab:red", label="reward omitted")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.axvline(reward_block, color="tab:red", ls=":", lw=0.8)
    ax.set_xlabel("time block (100 ms)")
    ax.set_ylabel("δ (a.u.)")
    ax.set_title("probe trials after training")
    ax.legend(fontsize="small")
    ax = fig.add_subplot(grid[2, 1:])
    if "raster_i" in first:
        i = first["raster_i"] - first["column_starts"][0]
        plot_raster(i, first["raster_t"] * second, ax=ax, ms=1.5)
        for k in range(1, n_events):
            ax.axhline(k * column_size - 0.5, color="0.6", lw=0.6)
        ax.set_ylabel("column neuron (column 1 at bottom)")
        ax.set_title("liquid columns, rewarded probe trial")
    return fig


@reproduction("fig11", "Dopamine-like critic neurons: reward prediction transfers to earlier "
                       "blocks", order=11, headline=("trial_block3_exceeds_half_reward.mean",
                       "trial_block2_exceeds_half_reward.mean", "omission_delta_at_reward.mean"))
def run(ctx) -> Outcome:
    """Reproduce Fig 11 (paper size, or ``ctx.quick``)."""
    sizes = experiment_sizes(ctx.quick)
    config = dataclasses.replace(RewardConfig(),
                                 critic_learning_rate=sizes["critic_learning_rate"])
    trial = TrialConfig(n_blocks=sizes["n_blocks"])
    seeds = [int(ctx.seed) + k for k in range(sizes["n_seeds"])]
    results = [simulate_fig11(s, config, trial, sizes["n_trials"], sizes["calibration_blocks"],
                              record_raster=(k == 0)) for k, s in enumerate(seeds)]
    metrics = summarize(results, sizes["snapshots"], trial.reward_block, trial.reward)
    fig = plot_fig11(results, sizes["snapshots"], trial.reward_block, config.n_events,
                     config.column.size)
    params = {"seeds": seeds, **sizes, "gamma_per_critic": list(config.gammas),
              "actor_learning_rate": config.actor_learning_rate,
              "event_rate_Hz": float(config.event_rate / brian2.Hz),
              "block_duration_ms": float(config.block_duration / ms),
              "reward_block": trial.reward_block, "event_blocks": list(trial.event_blocks),
              "event_duration_ms": float(trial.event_duration / ms)}
    arrays = {}
    for k, r in enumerate(results):
        for key, val in r.items():
            arrays[f"seed{seeds[k]}_{key}"] = val
    return Outcome(figure=fig, metrics=metrics, paper=PAPER, params=params, arrays=arrays)


if __name__ == "__main__":  # pragma: no cover
    from spiking_obs.runner.reproduce import run_reproduction

    print(run_reproduction("fig11", os.environ.get("OUT", "results"), quick=True))
