"""Fig. 16: online reaching with the trained motor-control component (paper §5.5).

Experiment (one seed): :func:`analysis.experiments.reaching.train_and_follow` trains the reaching
circuit (distance readout, then the actors on the eight-point square; ``--quick``: a 100-neuron
liquid and one target from four sides) and follows, exploration and learning off:

a. two complex trajectories: random points across the workspace, and a circular motion on a cone
   (a circle whose radius shrinks as it turns); target points red and numbered, the hand blue;
b. the template (a straight line of eight points), one random trajectory made from it (2, 3 or 4
   points displaced), and the error over the random test set (100 trajectories; ``--quick``: 4).

Runs on either engine (``--engine runtime|standalone``, :mod:`spiking_obs.engine`; the
provenance records which).

Metrics: :mod:`analysis.metrics.reaching` (the paper's error, 2 % in the paper, and stricter
numbers). docs/reaching.md records measured values.
"""

from __future__ import annotations

import numpy as np

from analysis.experiments.reaching import SIZES, train_and_follow
from analysis.metrics.reaching import reaching_metrics, reaching_timing, trajectory_metrics
from analysis.plots.reaching import plot_reaching
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {"error_mean_pct": 2.0, "n_trajectories": 100}


def simulate(ctx) -> dict:
    return train_and_follow(ctx.seed, SIZES.pick(ctx.quick), engine=ctx.engine)


def summarize(result) -> dict:
    return reaching_metrics(result)


def plot(result, metrics=None):
    return plot_reaching(result, summarize(result) if metrics is None else metrics)


@reproduction("fig16", "Online reaching: complex trajectories and 100 random test trajectories",
              order=16, headline=(("error_mean_pct", "<="), "points_reached_fraction",
                                  "path_length_ratio_median", "polyline_deviation_cm_mean"),
              engines=("runtime", "standalone"))
def run(ctx) -> Outcome:
    """Reproduce Fig 16 (paper size, or ``ctx.quick``) on ``ctx.engine``."""
    result = simulate(ctx)
    metrics = summarize(result)
    exp = result["experiment"]
    config, training = exp.config, exp.training
    arrays = {"errors": np.array([trajectory_metrics(r)["error_pct"] for r in result["tests"]]),
              "actor_weights": result["policy"]["actor_weights"],
              "critic_weights": result["policy"]["critic_weights"],
              "successes": np.asarray(result["report"].successes, dtype=float),
              "distance_prediction": result["distance"]["prediction"]}
    for k, r in enumerate(result["complex"]):
        arrays[f"complex{k + 1}_points"] = r["points"]
        arrays[f"complex{k + 1}_hand"] = r["hand"]
    for k, r in enumerate(result["tests"]):
        arrays[f"test{k}_points"] = r["points"]
        arrays[f"test{k}_hand"] = r["hand"]
    return Outcome(
        figure=plot(result, metrics), metrics=metrics, paper=PAPER,
        params={"gain_N_per_m": config.gain, "endpoint_damping_N_s_per_m": config.endpoint_damping,
                "train_tolerance_m": training.rules.train_tolerance,
                "follow_tolerance_m": training.rules.follow_tolerance,
                "follow_timeout_s": training.rules.follow_timeout,
                "distance_training_s": training.distance_training,
                "liquid_shape": list(config.distance.liquid.shape), "target": ctx.target},
        arrays=arrays, timing=reaching_timing(result))
