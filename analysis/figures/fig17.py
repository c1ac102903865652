"""Fig 17: the higher-order control circuit — attractor readout descending to zero (paper §5.6).

Experiment: :func:`analysis.experiments.higher_order.simulate` (one seed, one ``Network``):
the attractor liquid's readout trained by teacher forcing and probed free running on held-out
start values; the planning liquid's and the dorsal stream's readouts trained on demonstrations
and scored on held-out ones against shuffled (and raw-grid) controls. Protocol in
docs/higher_order.md.

Runs on either engine (``--engine runtime|standalone``, :mod:`spiking_obs.engine`): on the
standalone one each of the two networks (the circuit, the dorsal stream) is built once and every
trial is one ``device.run`` of it, the watched demonstrations played from ``TimedArray`` s
(:mod:`analysis.experiments.higher_order_standalone`, :mod:`circuits.higher_order_loop`).

Figure: the input to the attractor and its readout vs the desired force per 100 ms block, every
held-out start, the demonstrations, the planner's and the dorsal stream's estimates, a raster.
"""

from __future__ import annotations

import numpy as np

from analysis.experiments.higher_order import (FIG17_CIRCUIT, RATE_LIQUIDS, SIZES,
                                               simulate as simulate_higher_order)
from analysis.metrics.higher_order import (attractor_metrics, demonstration_metrics,
                                           dorsal_metrics, liquid_rate_metrics, planner_metrics)
from analysis.plots.higher_order import plot_higher_order
from spiking_obs.motor.force import DIRECTIONS
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "simulate", "summarize", "plot", "run"]

PAPER = {
    "figure": "Fig 17",
    "claim": "the trained readout produces a stable response despite the varying liquid dynamics;"
             " the attractor dynamics make its output descend to zero after the first steps",
}


def simulate(ctx) -> dict:
    """One seed's arrays (:func:`analysis.experiments.higher_order.simulate`)."""
    return simulate_higher_order(int(ctx.seed), SIZES.pick(ctx.quick), FIG17_CIRCUIT,
                                 engine=ctx.engine)


def summarize(result: dict) -> dict:
    """The fig17.json metrics of one seed's arrays."""
    return {
        **attractor_metrics(result["desired"], result["forced"], result["free"]),
        **planner_metrics(result["planner_truth"],
                          {tag: result[f"planner_estimate{tag}"] for tag in ("", "_shuffled")}),
        **{k: v for kind in ("_sequence", "_labels", "_input")
           if f"planner{kind}_estimate" in result
           for k, v in planner_metrics(result["planner_truth"],
                                       {tag: result[f"planner{kind}_estimate{tag}"]
                                        for tag in ("", "_shuffled")},
                                       prefix=f"planner{kind}").items()},
        **dorsal_metrics(result["dorsal_truth"],
                         {tag: result[f"dorsal_estimate{tag}"]
                          for tag in ("", "_raw_grid", "_grid_trains", "_shuffled")
                          if f"dorsal_estimate{tag}" in result}),
        **demonstration_metrics(result["demos"], result["straight"]),
        **liquid_rate_metrics(dict(zip(RATE_LIQUIDS, result["liquid_rates"]))),
    }


def plot(result: dict):
    """The Fig 17 panels (:func:`analysis.plots.higher_order.plot_higher_order`)."""
    return plot_higher_order(result, summarize(result), straight=list(result["straight"].values()))


@reproduction("fig17", "Higher-order control: the attractor readout descends to zero", order=17,
              headline=(("readout_nrmse", "<=", 0.3), ("free_running_nrmse_worst", "<=", 0.35),
                        ("planner_f0_r2", ">=", 0.7), ("planner_decay_r2", ">=", 0.5),
                        "planner_f0_r2_shuffled", "planner_decay_r2_shuffled",
                        "planner_sequence_f0_r2", "planner_sequence_decay_r2",
                        "planner_input_f0_r2", "planner_input_decay_r2", "planner_labels_f0_r2",
                        "planner_labels_decay_r2", "dorsal_error_N",
                        "dorsal_error_N_raw_grid", "dorsal_error_N_grid_trains",
                        "dorsal_error_N_shuffled", "liquid_rate_hz.attractor",
                        "liquid_rate_hz.planner", "liquid_rate_hz.dorsal"),
              engines=("runtime", "standalone"))
def run(ctx) -> Outcome:
    """Reproduce Fig 17 (paper size, or ``ctx.quick``) for ``ctx.seed`` on ``ctx.engine``."""
    sizes, config = SIZES.pick(ctx.quick), FIG17_CIRCUIT
    result = simulate(ctx)
    demos = result["demos"]
    params = {"seed": int(ctx.seed), **vars(sizes),
              "direction": config.direction, "force_scale_N": config.force_scale,
              "loop_gain": config.loop_gain,
              "decay_range_per_s": list(config.decay_range), "som_labels": config.som_side ** 2,
              "liquid_neurons": config.attractor.size}
    arrays = {k: v for k, v in result.items() if isinstance(v, np.ndarray)}
    for k, d in enumerate(demos):
        arrays[f"demo{k}_hand"] = d.hand
    arrays["demo_params"] = np.array([[d.force.f0, d.force.decay, DIRECTIONS.index(
        d.force.direction), d.object_label] for d in demos])
    return Outcome(figure=plot(result), metrics=summarize(result), paper=PAPER, params=params,
                   arrays=arrays)
