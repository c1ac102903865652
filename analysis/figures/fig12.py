"""Fig. 12: the forward model — actual vs predicted hand positions of held-out movements.

Joint angles of the agent's own reaches (:func:`circuits.state_estimation.reach_movements`) are
encoded as eq-12 population codes (10 neurons per joint, noisy rates) and a two-sigmoid-layer
network trained for 100 iterations maps them to the hand's (x, y). Metrics: RMSE (m) over every
10-ms sample of held-out reaches and over their end points.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from analysis.plots.state import plot_positions
from circuits.state_estimation import ForwardModel, ForwardModelConfig, reach_movements
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

SETTINGS = {"hidden": Setting(int, "sizes of the sigmoid hidden layers", low=1, high=1000,
                              many=True),
            "max_iter": Setting(int, "training epochs of the forward model", low=1, high=10000)}


def _rmse(a, b) -> float:
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=-1))))


@reproduction("fig12", "Forward model: actual vs predicted hand end points (SI -> SPL)", order=12,
              headline=("rmse_m", "rmse_endpoints_m"), settings=SETTINGS)
def run(ctx) -> Outcome:
    n_train, n_test = (60, 20) if ctx.quick else (200, 50)
    config = ForwardModelConfig(hidden=ctx.setting("hidden", ForwardModelConfig.hidden),
                                max_iter=ctx.setting("max_iter", ForwardModelConfig.max_iter))
    train = reach_movements(n_train, ctx.rng("fig12", "train"))
    test = reach_movements(n_test, ctx.rng("fig12", "test"))
    model = ForwardModel(config, rng=ctx.rng("fig12", "model")).fit(train.flat_q())
    predicted = model.predict(test.q)                      # (n_test, n_steps, 2)
    rmse_all = _rmse(predicted, test.xy)
    rmse_end = _rmse(predicted[:, -1], test.xy[:, -1])

    fig, axes = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
    plot_positions(test.xy[:, -1], predicted[:, -1], ax=axes[0])
    axes[0].set_title(f"end points of {n_test} held-out reaches (RMSE {100 * rmse_end:.1f} cm)")
    every = 10
    plot_positions(test.xy[:, ::every], predicted[:, ::every], ax=axes[1], ms=4)
    axes[1].set_title(f"every {every * 10} ms along the reaches (RMSE {100 * rmse_all:.1f} cm)")
    metrics = {"rmse_m": rmse_all, "rmse_endpoints_m": rmse_end,
               "n_train_movements": n_train, "n_test_movements": n_test,
               "n_train_samples": int(train.flat_q().shape[0])}
    paper = {"claim": "the forward model predicted the end point accurately on each trial "
                      "(Fig. 12, no number given)"}
    params = {"hidden": config.hidden, "max_iter": config.max_iter, "activation": "logistic",
              "n_per_dim": config.code.n_per_dim, "dev_Hz": config.code.dev,
              "noise_sd_Hz": config.code.noise_sd, "joint_range_rad": config.code.joint_range,
              "movement_dt_s": train.dt}
    arrays = {"test_q": test.q, "test_xy": test.xy, "predicted_xy": predicted}
    return Outcome(figure=fig, metrics=metrics, paper=paper, params=params, arrays=arrays)
