"""Fig 19: the trajectory executed after observational learning (paper §5.7).

The same runs as Fig 18 (:func:`analysis.experiments.observation.run_set`): after observation, one
1500 ms execution trial with the real arm, the forward model for state estimation and the learned
higher-order force; the baseline is the same reach with the force off (straight reach).

Figure: per demonstration (first seed), the demonstrated path (red circles), the executed path
(blue squares) and the baseline (the same reach with the force off).

Settings: :data:`analysis.experiments.observation.SETTINGS` (recorded in the json).
"""

from __future__ import annotations

import os

import numpy as np

from analysis.experiments.observation import (SETTINGS, direction_metrics, experiment_sizes,
                                             object_metrics, run_set, setting_options)
from analysis.metrics.observation import executed_deviation_cm
from analysis.plots.observation import plot_paths
from circuits.observation import ObservationConfig
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "SETTINGS", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 19", "claim": "the executed trajectory reproduces the demonstrated one",
         "target": "executed_deviation_cm <= baseline_deviation_cm / 2 on every demonstration"}




def simulate(seed: int, quick: bool, **options) -> list:
    """The Fig 18 runs (cached within the process)."""
    return run_set(seed, experiment_sizes(quick), **options)


def summarize(results) -> dict:
    """``executed_deviation_cm`` and ``baseline_deviation_cm`` per demonstration and mean; where
    the direction came from (:func:`analysis.experiments.observation.direction_metrics`)."""
    ex = np.array([[executed_deviation_cm(r.executed, r.demonstrated) for r in runs]
                   for runs in results])
    base = np.array([[executed_deviation_cm(r.baseline, r.demonstrated) for r in runs]
                     for runs in results])
    sd = (lambda v: float(v.std(ddof=1)) if v.size > 1 else 0.0)
    return {
        "executed_deviation_cm": float(ex.mean()),
        "executed_deviation_cm_sd": sd(ex),
        "baseline_deviation_cm": float(base.mean()),
        "baseline_deviation_cm_sd": sd(base),
        "executed_deviation_cm_per_demo": ex.mean(axis=0).tolist(),
        "baseline_deviation_cm_per_demo": base.mean(axis=0).tolist(),
        "executed_deviation_cm_per_seed_demo": ex.tolist(),
        "baseline_deviation_cm_per_seed_demo": base.tolist(),
        "ratio_executed_to_baseline_max": float((ex / base).max()),
        "within_half_baseline_fraction": float(np.mean(ex <= 0.5 * base)),
        **direction_metrics(results),
        **object_metrics(results),
    }


def plot(results):
    import matplotlib.pyplot as plt

    runs = results[0]
    cols = min(4, len(runs))
    rows = int(np.ceil(len(runs) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.4 * rows), squeeze=False)
    for ax, r in zip(axes.flat, runs):
        plot_paths(r.demonstrated, [("executed", r.executed, "s-"),
                                    ("baseline (force off)", r.baseline, "-")], ax=ax)
        f = r.demonstrated_force
        ax.set_title(f"{f.direction} F0={f.f0:.0f} N k={f.decay:.1f}/s: "
                     f"{executed_deviation_cm(r.executed, r.demonstrated):.1f} vs "
                     f"{executed_deviation_cm(r.baseline, r.demonstrated):.1f} cm", fontsize=8)
    for ax in list(axes.flat)[len(runs):]:
        ax.axis("off")
    fig.tight_layout()
    return fig


@reproduction("fig19", "Observational learning: the executed trajectory", order=19,
              settings=SETTINGS,
              headline=("executed_deviation_cm", "baseline_deviation_cm"))
def run(ctx):
    options = setting_options(ctx)
    results = simulate(ctx.seed, ctx.quick, **options)
    arrays = {"time_s": ObservationConfig().time}
    for i, r in enumerate(results[0]):
        arrays[f"demonstrated_{i}"] = r.demonstrated
        arrays[f"executed_{i}"] = r.executed
        arrays[f"baseline_{i}"] = r.baseline
    sizes = experiment_sizes(ctx.quick)
    return Outcome(figure=plot(results),
                   metrics={**summarize(results), **options}, paper=PAPER,
                   params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                           "n_trials": sizes.n_trials, "noise_sd": 0.05, "n_labels": 81,
                           **options,
                           "arrays_seed": ctx.seed, "target": ctx.target},
                   arrays=arrays)


if __name__ == "__main__":
    from spiking_obs.runner.reproduce import run_reproduction

    print(run_reproduction("fig19", os.environ.get("OUT", "results"), quick=True))
