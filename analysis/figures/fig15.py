"""Fig. 15: the hand/object distance LSM after training (paper §5.4, docs/model.md §7).

A 200-neuron liquid (:mod:`circuits.distance`) receives the hand and target positions as analog
currents; a ridge readout of its state (10 ms samples) learns ``target - hand`` per axis
(:func:`analysis.experiments.reaching.distance_readout`). The readout is trained on reach-like
signals (targets jumping across the workspace, the hand following them), then shown on 5.5 s of
held-out signals: the inputs (top), the readout at 10 ms resolution (middle) and its 100 ms
average against the true difference (bottom). Beside the offline fit (the ridge weights applied to
the recorded liquid states) the figure shows what the Brian2 readout units themselves output when
the held-out signals are played again through the network with the fitted weights installed (a
``StateMonitor`` of their ``out``, low-passed by their 20 ms membrane, so it lags the offline fit).

Metrics (:func:`analysis.metrics.reaching.distance_metrics`): NRMSE of the 10 ms and 100 ms outputs
on the held-out 5.5 s, per axis, offline and of the Brian2 readout units (``nrmse_brian2_10ms_*``,
``nrmse_brian2_100ms_*``); RMSE in cm; RMSE of the Brian2 readout near the target (distance
< 10 cm), which sets how precisely the arm can stop on a point.
"""

from __future__ import annotations

from analysis.experiments.reaching import SIZES, distance_readout
from analysis.metrics.reaching import distance_errors, distance_metrics
from analysis.plots.reaching import plot_distance_readout
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "simulate", "summarize", "plot", "run"]

PAPER = {"claim": "the LSM can learn to calculate with high accuracy the distance (§5.4)"}


def simulate(ctx) -> dict:
    return distance_readout(ctx.seed, SIZES.pick(ctx.quick))


def summarize(result) -> dict:
    return distance_metrics(result)


def plot(result, metrics=None):
    return plot_distance_readout(distance_errors(result),
                                 summarize(result) if metrics is None else metrics)


@reproduction("fig15", "Hand/object distance LSM: readout of target - hand", order=15,
              headline=("nrmse_10ms_dx", "nrmse_10ms_dy", "nrmse_100ms_dx", "nrmse_100ms_dy"))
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
