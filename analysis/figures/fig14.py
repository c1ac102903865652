"""Fig. 14: the symbolic component — self-organising maps of 25, 81 and 144 labels.

Each map (MiniSom) is trained on the forward model's estimates of the hand along the agent's own
reaches; the figure shows the labels' positions (red circles) over the training positions (black
crosses). Metrics: quantisation error (m) of each map on held-out reaches, and the fraction of
10-ms steps at which executing a held-out movement (forward model) and observing the demonstrator
make the same movement (observation model at noise σ) give the same label, per map size and σ.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from analysis.plots.state import plot_som_labels
from circuits.state_estimation import (ForwardModel, ObservationModel, ObservationModelConfig,
                                       SymbolicMap, SymbolicMapConfig, label_agreement,
                                       reach_movements)
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

MAP_SIZES = (25, 81, 144)
NOISE_LEVELS = (0.001, 0.005, 0.01, 0.05)
SETTINGS = {"map_sizes": Setting(int, "labels of each map", low=1, high=2500, many=True,
                                 check=lambda n: math.isqrt(n) ** 2 == n, must="perfect squares"),
            "noise_levels": Setting(float, "observation noise σ, m", low=0.0, high=0.2,
                                    many=True)}


@reproduction("fig14", "Symbolic component: SOMs of 25, 81, 144 labels; execution/observation "
              "label agreement", order=14, settings=SETTINGS,
              headline=("quantization_error_m_*", "label_agreement_*_sigma_0.01"))
def run(ctx) -> Outcome:
    n_train, n_test = (60, 20) if ctx.quick else (200, 50)
    n_iter = 5000 if ctx.quick else 20000
    train = reach_movements(n_train, ctx.rng("fig14", "train"))
    test = reach_movements(n_test, ctx.rng("fig14", "test"))
    forward = ForwardModel(rng=ctx.rng("fig14", "forward")).fit(train.flat_q())
    fm_train = forward.predict(train.flat_q())
    executed = forward.predict(test.flat_q())
    sizes, levels = ctx.setting("map_sizes", MAP_SIZES), ctx.setting("noise_levels", NOISE_LEVELS)
    observed = {}
    for sigma in levels:
        om = ObservationModel(ObservationModelConfig(noise_sd=sigma),
                              rng=ctx.rng("fig14", "observation", sigma)).fit(train.flat_xy())
        observed[sigma] = om.observe(test.flat_xy())

    fig, axes = plt.subplots(1, len(sizes), figsize=(15, 5), layout="constrained",
                             sharex=True, sharey=True)
    metrics, arrays = {}, {"training_xy": fm_train}
    for ax, n_labels in zip(np.atleast_1d(axes), sizes):
        som = SymbolicMap(SymbolicMapConfig(n_labels=n_labels, n_iterations=n_iter),
                          rng=ctx.rng("fig14", "som", n_labels)).fit(fm_train)
        qe = som.quantization_error(executed)
        metrics[f"quantization_error_m_{n_labels}"] = qe
        exec_labels = som.label(executed)
        for sigma in levels:
            agree = label_agreement(exec_labels, som.label(observed[sigma]))
            metrics[f"label_agreement_{n_labels}_sigma_{sigma:g}"] = agree
        arrays[f"prototypes_{n_labels}"] = som.prototypes
        plot_som_labels(som.prototypes, fm_train[::5], ax=ax)
        ax.set_title(f"{n_labels} labels: quantisation error {100 * qe:.1f} cm")
    paper = {"map_sizes": list(MAP_SIZES),
             "claim": "a 144-label map represents the output space more accurately; maps are "
                      "judged by producing the same labels in execution and observation"}
    params = {"noise_levels_m": list(levels), "map_sizes": list(sizes), "som_iterations": n_iter,
              "n_train_movements": n_train, "n_test_movements": n_test,
              "som_library": "MiniSom"}
    return Outcome(figure=fig, metrics=metrics, paper=paper, params=params, arrays=arrays)
