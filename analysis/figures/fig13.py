"""Fig. 13: the observation model — perceived vs true demonstrated trajectory at three noise levels.

The demonstrator (same arm, facing the agent, base at ``ObservationFrame.demonstrator_offset``)
makes reaches; the agent sees its hand in the allocentric frame with Gaussian noise σ (m) and a
two-sigmoid-layer network, trained on such noisy views of the demonstrator's reaches, maps them
into the agent's egocentric frame
(:func:`analysis.experiments.state_estimation.observation_models`). The figure shows a held-out curved demonstration, per σ.
Metrics: RMSE (m) of the perceived curve and of held-out reaches, per σ.
"""

from __future__ import annotations

from analysis.experiments.state_estimation import SIZES, observation_models
from analysis.metrics.state_estimation import observation_metrics
from analysis.plots.state import plot_observation_models
from circuits.state_estimation import ObservationModelConfig
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

NOISE_LEVELS = (0.001, 0.005, 0.01)
PAPER = {"noise_levels_m": list(NOISE_LEVELS),
         "claim": "the perception of a demonstrated trajectory depends on the noise"}
SETTINGS = {"noise_levels": Setting(float, "observation noise σ of each panel, m", low=0.0,
                                    high=0.2, many=True)}


def simulate(ctx) -> dict:
    return observation_models(SIZES.pick(ctx.quick), ctx.rng,
                              ctx.setting("noise_levels", NOISE_LEVELS))


def summarize(result) -> dict:
    return observation_metrics(result)


def plot(result, metrics=None):
    return plot_observation_models(result, summarize(result) if metrics is None else metrics)


@reproduction("fig13", "Observation model: perceived vs demonstrated trajectory, 3 noise levels",
              order=13, settings=SETTINGS,
              headline=("rmse_heldout_m_sigma_*", ("error_grows_with_noise", "==", True)))
def run(ctx) -> Outcome:
    result = simulate(ctx)
    metrics = summarize(result)
    cfg, sizes = ObservationModelConfig(), result["sizes"]
    params = {"demonstrator_offset_m": cfg.frame.demonstrator_offset,
              "rotation_rad": cfg.frame.rotation, "hidden": cfg.hidden,
              "max_iter": cfg.max_iter, "n_train_movements": sizes.n_train,
              "n_test_movements": sizes.n_test, "noise_levels_m": list(result["levels"])}
    arrays = {"demonstrated_xy": result["demonstrated"],
              **{f"perceived_xy_sigma_{s:g}": p for s, p in result["perceived"].items()}}
    return Outcome(figure=plot(result, metrics), metrics=metrics, paper=PAPER, params=params,
                   arrays=arrays)
