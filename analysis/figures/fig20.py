"""Fig 20: the executed trajectory under perception noise, and the effect of the map size.

For perception noise σ = 0.01, 0.05, 0.1, 0.3 m (81 labels) and map sizes 25, 81, 144 (σ = 0.05),
the agent observes and executes the same demonstrations (:func:`run_set`, fewer demonstrations
and trials per condition than Figs 18/19: ``experiment_sizes(quick, sweep=True)``). Figure: the
executed paths of the first demonstration per noise level, and the executed deviation against σ
and against the map size.

Settings: :data:`analysis.experiments.observation.SETTINGS` (recorded in the json).
"""

from __future__ import annotations

import os

import numpy as np

from analysis.experiments.observation import (SETTINGS, experiment_sizes, run_set,
                                             setting_options)
from analysis.metrics.observation import executed_deviation_cm
from analysis.plots.observation import plot_paths
from circuits.observation import ObservationConfig
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "SETTINGS", "NOISES", "MAP_SIZES", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 20", "noise_sd": [0.01, 0.05, 0.1, 0.3],
         "claim": "larger noise compromises the agent's ability to keep track of the movement"}
NOISES = (0.01, 0.05, 0.1, 0.3)
MAP_SIZES = (25, 81, 144)




def simulate(seed: int, quick: bool, **options) -> dict:
    """``{("noise", σ): results, ("map", n): results}`` for every condition (``options``:
    :func:`analysis.experiments.observation.run_set`'s ``demonstrator`` and ``internal_model``)."""
    sizes = experiment_sizes(quick, sweep=True)
    out = {("noise", s): run_set(seed, sizes, noise_sd=s, **options)
           for s in NOISES}
    out.update({("map", n): run_set(seed, sizes, n_labels=n, **options)
                for n in MAP_SIZES})
    return out


def _deviations(results, path: str = "executed"):
    return np.array([[executed_deviation_cm(getattr(r, path), r.demonstrated) for r in runs]
                     for runs in results])


def summarize(conditions) -> dict:
    by_noise = {s: _deviations(conditions[("noise", s)]) for s in NOISES}
    by_map = {n: _deviations(conditions[("map", n)]) for n in MAP_SIZES}
    base = _deviations(conditions[("noise", NOISES[0])], "baseline")
    return {
        "executed_deviation_cm_by_noise": {str(s): float(v.mean()) for s, v in by_noise.items()},
        "executed_deviation_cm_by_noise_sd": {str(s): float(v.std()) for s, v in by_noise.items()},
        "executed_deviation_cm_by_map": {str(n): float(v.mean()) for n, v in by_map.items()},
        "executed_deviation_cm_by_map_sd": {str(n): float(v.std()) for n, v in by_map.items()},
        "baseline_deviation_cm": float(base.mean()),
        "noise_monotone": bool(np.all(np.diff([by_noise[s].mean() for s in NOISES]) > 0)),
    }


def plot(conditions):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    for ax, s in zip([axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]], NOISES):
        r = conditions[("noise", s)][0][0]
        plot_paths(r.demonstrated, [("executed", r.executed, "s-"),
                                    ("perceived", r.perceived, ":")], ax=ax)
        ax.set_title(f"noise {s}: {executed_deviation_cm(r.executed, r.demonstrated):.1f} cm")
    summary = summarize(conditions)
    ax = axes[0, 2]
    ax.errorbar(NOISES, list(summary["executed_deviation_cm_by_noise"].values()),
                yerr=list(summary["executed_deviation_cm_by_noise_sd"].values()), marker="o")
    ax.axhline(summary["baseline_deviation_cm"], color="0.6", ls="--", label="force off")
    ax.set_xscale("log")
    ax.set_xlabel("perception noise σ (m)")
    ax.set_ylabel("executed deviation (cm)")
    ax.legend(fontsize=7)
    ax = axes[1, 2]
    ax.errorbar(MAP_SIZES, list(summary["executed_deviation_cm_by_map"].values()),
                yerr=list(summary["executed_deviation_cm_by_map_sd"].values()), marker="s")
    ax.set_xlabel("map size (labels)")
    ax.set_ylabel("executed deviation (cm)")
    fig.tight_layout()
    return fig


@reproduction("fig20", "Observational learning under perception noise and map size", order=20,
              settings=SETTINGS,
              headline=tuple(f"executed_deviation_cm_by_noise.{s}" for s in NOISES)
              + tuple(f"executed_deviation_cm_by_map.{n}" for n in MAP_SIZES))
def run(ctx):
    options = setting_options(ctx)
    conditions = simulate(ctx.seed, ctx.quick, **options)
    sizes = experiment_sizes(ctx.quick, sweep=True)
    arrays = {"time_s": ObservationConfig().time,
              "demonstrated_0": conditions[("noise", NOISES[0])][0][0].demonstrated}
    for (kind, v), res in conditions.items():
        arrays[f"executed_0_{kind}_{v}"] = res[0][0].executed
    return Outcome(figure=plot(conditions),
                   metrics={**summarize(conditions), **options}, paper=PAPER,
                   params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                           "n_trials": sizes.n_trials, "target": ctx.target,
                           **options},
                   arrays=arrays)


if __name__ == "__main__":
    from spiking_obs.runner.reproduce import run_reproduction

    print(run_reproduction("fig20", os.environ.get("OUT", "results"), quick=True))
