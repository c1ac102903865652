"""Fig. 13: the observation model — perceived vs true demonstrated trajectory at three noise levels.

The demonstrator (same arm, facing the agent, base at ``ObservationFrame.demonstrator_offset``)
makes reaches; the agent sees its hand in the allocentric frame with Gaussian noise σ (m) and a
two-sigmoid-layer network, trained on such noisy views of the demonstrator's reaches, maps them
into the agent's egocentric frame. The figure shows a held-out curved demonstration, per σ.
Metrics: RMSE (m) of the perceived curve and of held-out reaches, per σ.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from analysis.plots.state import plot_trajectory_pair
from circuits.state_estimation import (ObservationModel, ObservationModelConfig, curved_reach,
                                       reach_movements)
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

NOISE_LEVELS = (0.001, 0.005, 0.01)
SETTINGS = {"noise_levels": Setting(float, "observation noise σ of each panel, m", low=0.0,
                                    high=0.2, many=True)}


def _rmse(a, b) -> float:
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=-1))))


@reproduction("fig13", "Observation model: perceived vs demonstrated trajectory, 3 noise levels",
              order=13, settings=SETTINGS,
              headline=("rmse_heldout_m_sigma_*", ("error_grows_with_noise", "==", True)))
def run(ctx) -> Outcome:
    n_train, n_test = (60, 20) if ctx.quick else (200, 50)
    train = reach_movements(n_train, ctx.rng("fig13", "train"))
    test = reach_movements(n_test, ctx.rng("fig13", "test"))
    demo = curved_reach()
    levels = ctx.setting("noise_levels", NOISE_LEVELS)
    fig, axes = plt.subplots(1, len(levels), figsize=(14, 4.8), layout="constrained",
                             sharex=True, sharey=True)
    metrics, arrays = {}, {"demonstrated_xy": demo.xy[0]}
    for ax, sigma in zip(np.atleast_1d(axes), levels):
        config = ObservationModelConfig(noise_sd=sigma)
        model = ObservationModel(config, rng=ctx.rng("fig13", "model", sigma)).fit(train.flat_xy())
        perceived = model.observe(demo.xy[0])
        err_demo = _rmse(perceived, demo.xy[0])
        err_test = _rmse(model.observe(test.flat_xy()), test.flat_xy())
        metrics[f"rmse_demo_m_sigma_{sigma:g}"] = err_demo
        metrics[f"rmse_heldout_m_sigma_{sigma:g}"] = err_test
        arrays[f"perceived_xy_sigma_{sigma:g}"] = perceived
        plot_trajectory_pair(demo.xy[0], perceived, ax=ax)
        ax.set_title(f"σ = {sigma:g} m: RMSE {1000 * err_demo:.1f} mm")
    errs = [metrics[f"rmse_heldout_m_sigma_{s:g}"] for s in levels]
    metrics["error_grows_with_noise"] = bool(np.all(np.diff(errs) > 0))
    paper = {"noise_levels_m": list(NOISE_LEVELS),
             "claim": "the perception of a demonstrated trajectory depends on the noise"}
    cfg = ObservationModelConfig()
    params = {"demonstrator_offset_m": cfg.frame.demonstrator_offset,
              "rotation_rad": cfg.frame.rotation, "hidden": cfg.hidden,
              "max_iter": cfg.max_iter, "n_train_movements": n_train,
              "n_test_movements": n_test, "noise_levels_m": list(levels)}
    return Outcome(figure=fig, metrics=metrics, paper=paper, params=params, arrays=arrays)
