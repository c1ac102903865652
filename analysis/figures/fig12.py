"""Fig. 12: the forward model — actual vs predicted hand positions of held-out movements.

Joint angles of the agent's own reaches (:func:`circuits.state_estimation.reach_movements`) are
encoded as eq-12 population codes (10 neurons per joint, noisy rates) and a two-sigmoid-layer
network trained for 100 iterations maps them to the hand's (x, y). Experiment:
:func:`analysis.experiments.state_estimation.forward_model`. Metrics: RMSE (m) over every 10-ms
sample of held-out reaches and over their end points.
"""

from __future__ import annotations

from analysis.experiments.state_estimation import SIZES, forward_model
from analysis.metrics.state_estimation import forward_model_metrics
from analysis.plots.state import plot_forward_model
from circuits.state_estimation import ForwardModelConfig
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

PAPER = {"claim": "the forward model predicted the end point accurately on each trial "
                  "(Fig. 12, no number given)"}
SETTINGS = {"hidden": Setting(int, "sizes of the sigmoid hidden layers", low=1, high=1000,
                              many=True),
            "max_iter": Setting(int, "training epochs of the forward model", low=1, high=10000)}


def simulate(ctx) -> dict:
    config = ForwardModelConfig(hidden=ctx.setting("hidden", ForwardModelConfig.hidden),
                                max_iter=ctx.setting("max_iter", ForwardModelConfig.max_iter))
    return forward_model(SIZES.pick(ctx.quick), ctx.rng, config)


def summarize(result) -> dict:
    return forward_model_metrics(result)


def plot(result, metrics=None):
    return plot_forward_model(result, summarize(result) if metrics is None else metrics)


@reproduction("fig12", "Forward model: actual vs predicted hand end points (SI -> SPL)", order=12,
              headline=("rmse_m", "rmse_endpoints_m"), settings=SETTINGS)
def run(ctx) -> Outcome:
    result = simulate(ctx)
    metrics = summarize(result)
    config, train, test = result["config"], result["train"], result["test"]
    params = {"hidden": config.hidden, "max_iter": config.max_iter, "activation": "logistic",
              "n_per_dim": config.code.n_per_dim, "dev_Hz": config.code.dev,
              "noise_sd_Hz": config.code.noise_sd, "joint_range_rad": config.code.joint_range,
              "movement_dt_s": train.dt}
    arrays = {"test_q": test.q, "test_xy": test.xy, "predicted_xy": result["predicted"]}
    return Outcome(figure=plot(result, metrics), metrics=metrics, paper=PAPER, params=params,
                   arrays=arrays)
