"""Fig. 14: the symbolic component — self-organising maps of 25, 81 and 144 labels.

Each map (MiniSom) is trained on the forward model's estimates of the hand along the agent's own
reaches (:func:`analysis.experiments.state_estimation.symbolic_maps`); the figure shows the labels'
positions (red circles) over the training positions (black crosses). Metrics: quantisation error
(m) of each map on held-out reaches, and the fraction of 10-ms steps at which executing a held-out
movement (forward model) and observing the demonstrator make the same movement (observation model
at noise σ) give the same label, per map size and σ.
"""

from __future__ import annotations

import math

from analysis.experiments.state_estimation import SIZES, symbolic_maps
from analysis.metrics.state_estimation import symbolic_map_metrics
from analysis.plots.state import plot_symbolic_maps
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

MAP_SIZES = (25, 81, 144)
NOISE_LEVELS = (0.001, 0.005, 0.01, 0.05)
PAPER = {"map_sizes": list(MAP_SIZES),
         "claim": "a 144-label map represents the output space more accurately; maps are "
                  "judged by producing the same labels in execution and observation"}
SETTINGS = {"map_sizes": Setting(int, "labels of each map", low=1, high=2500, many=True,
                                 check=lambda n: math.isqrt(n) ** 2 == n, must="perfect squares"),
            "noise_levels": Setting(float, "observation noise σ, m", low=0.0, high=0.2,
                                    many=True)}


def simulate(ctx) -> dict:
    return symbolic_maps(SIZES.pick(ctx.quick), ctx.rng, ctx.setting("map_sizes", MAP_SIZES),
                         ctx.setting("noise_levels", NOISE_LEVELS))


def summarize(result) -> dict:
    return symbolic_map_metrics(result)


def plot(result, metrics=None):
    return plot_symbolic_maps(result, summarize(result) if metrics is None else metrics)


@reproduction("fig14", "Symbolic component: SOMs of 25, 81, 144 labels; execution/observation "
              "label agreement", order=14, settings=SETTINGS,
              headline=("quantization_error_m_*", "label_agreement_*_sigma_0.01"))
def run(ctx) -> Outcome:
    result = simulate(ctx)
    metrics = summarize(result)
    sizes = result["sizes"]
    params = {"noise_levels_m": list(result["levels"]), "map_sizes": list(result["maps"]),
              "som_iterations": sizes.som_iterations, "n_train_movements": sizes.n_train,
              "n_test_movements": sizes.n_test, "som_library": "MiniSom"}
    arrays = {"training_xy": result["training_xy"],
              **{f"prototypes_{n}": som.prototypes for n, som in result["maps"].items()}}
    return Outcome(figure=plot(result, metrics), metrics=metrics, paper=PAPER, params=params,
                   arrays=arrays)
