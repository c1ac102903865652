"""Fig. 15: the hand/object distance LSM after training (paper §5.4, docs/model.md §7).

Experiment: :func:`analysis.experiments.reaching.distance_readout` (a ridge readout of a 200-neuron
liquid learns ``target - hand``; 5.5 s of held-out signals). Figure: the inputs (top), the readout
at 10 ms, offline and what the Brian2 readout units output with the fitted weights installed
(low-passed by their 20 ms membrane, so it lags), middle; its 100 ms average against the true
difference (bottom). Metrics: :func:`analysis.metrics.reaching.distance_metrics`.

Runs on either engine (``--engine runtime|standalone``, :mod:`spiking_obs.engine`): on the
standalone one the training run and the replay are two ``device.run`` calls of one build, and the
replay starts from the liquid's built state rather than from the end of the training run.
"""

from __future__ import annotations

from analysis.experiments.reaching import SIZES, distance_readout
from analysis.metrics.reaching import distance_errors, distance_metrics
from analysis.plots.reaching import plot_distance_readout
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {"claim": "the LSM can learn to calculate with high accuracy the distance (§5.4)"}


def simulate(ctx) -> dict:
    return distance_readout(ctx.seed, SIZES.pick(ctx.quick), engine=ctx.engine)


def summarize(result) -> dict:
    return distance_metrics(result)


def plot(result, metrics=None):
    return plot_distance_readout(distance_errors(result),
                                 summarize(result) if metrics is None else metrics)


@reproduction("fig15", "Hand/object distance LSM: readout of target - hand", order=15,
              headline=("nrmse_10ms_dx", "nrmse_10ms_dy", "nrmse_100ms_dx", "nrmse_100ms_dy"),
              engines=("runtime", "standalone"))
def run(ctx):
    result = simulate(ctx)
    metrics = summarize(result)
    e, distance = distance_errors(result), result["experiment"].config.distance
    return Outcome(
        figure=plot(result, metrics), metrics=metrics, paper=PAPER,
        params={"liquid_shape": list(distance.liquid.shape), "input_gain": distance.input_gain,
                "input_fraction": distance.input_fraction, "ridge_alpha": distance.ridge_alpha},
        arrays={"t_ms": e["t_ms"], "hand": e["hand"][1:], "target": e["target"][1:],
                "truth": e["truth"], "readout_10ms": e["pred"], "readout_brian2": e["online"]})
