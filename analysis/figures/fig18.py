"""Fig 18: the observed state of the hand during covert observational learning (paper §5.7).

Experiment (:func:`analysis.experiments.observation.run_set`, shared with Fig 19): per seed, the
agent watches each of ``n_demos`` demonstrations (curved reaches made with known higher-order
parameters) over ``n_trials`` covert trials of 1500 ms with its real arm frozen, at perception
noise σ = 0.05 m and an 81-label map, and learns ``(F0, decay, direction)`` through the planning
liquid (trained first on the agent's own covert rehearsals); protocol and the SSE in
docs/observation.md.

Figure: demonstrated (red circles) vs perceived (blue squares) path of the first demonstration;
its SOM labels over time (perceived, covert at the last trial, covert at the first trial); the
learned vs demonstrated higher-order force per 100 ms block; the SSE per trial of every run.

Settings: :data:`analysis.experiments.observation.SETTINGS` (recorded in the json).
"""

from __future__ import annotations

import os

import numpy as np

from analysis.experiments.observation import (SETTINGS, demonstration_metrics, experiment_sizes,
                                             object_metrics, run_set, setting_options)
from analysis.plots.observation import plot_force_blocks, plot_labels, plot_paths, plot_sse
from circuits.observation import ObservationConfig
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "SETTINGS", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 18", "trials_to_converge": 40, "sse_first": 9.0, "sse_last": 0.2,
         "sse_ratio": 45.0, "noise_sd": 0.05, "n_labels": 81}




def simulate(seed: int, quick: bool, **options) -> list:
    """``results[s][i]`` for seeds ``seed…`` and demonstrations ``i`` (σ = 0.05, 81 labels);
    ``options``: :func:`analysis.experiments.observation.run_set`'s ``demonstrator`` and
    ``internal_model``."""
    return run_set(seed, experiment_sizes(quick), **options)


def summarize(results) -> dict:
    """Mean (and sd, per-demo lists) over seeds and demonstrations of the Fig 18 metrics."""
    config = ObservationConfig()
    flat = [r for runs in results for r in runs]
    per = [demonstration_metrics(r, 9, config.samples_per_block) for r in flat]
    sse = np.array([r.sse for r in flat])
    out = {}
    for k in ("perceived_deviation_cm", "label_agreement", "sse_first", "sse_last",
              "trials_to_converge", "sse_floor", "sse_floor_true_hand"):
        v = np.array([m[k] for m in per], dtype=float)
        out[k] = float(v.mean())
        out[f"{k}_sd"] = float(v.std(ddof=1)) if len(v) > 1 else 0.0
        out[f"{k}_per_demo"] = v.tolist()
    out["trials_to_converge_max"] = int(max(m["trials_to_converge"] for m in per))
    out["sse_per_trial"] = sse.mean(axis=0).tolist()
    out["sse_ratio"] = float(sse[:, 0].mean() / sse[:, -1].mean())
    # the ratio the perceived labels allow at best (the demonstrated parameters' own SSE), and
    # the one a perfect perceiver would allow (the true hand's labels)
    out["sse_ratio_floor"] = float(sse[:, 0].mean() / out["sse_floor"])
    out["sse_ratio_true_hand"] = float(sse[:, 0].mean() / out["sse_floor_true_hand"])
    out["arm_max_displacement_m"] = float(max(m["arm_max_displacement_m"] for m in per))
    out["direction_correct_fraction"] = float(np.mean(
        [m["direction_learned"] == m["direction_demonstrated"] for m in per]))
    out["f0_error_N"] = float(np.mean([abs(m["f0_learned"] - m["f0_demonstrated"]) for m in per]))
    out["decay_error_per_s"] = float(np.mean([abs(m["decay_learned"] - m["decay_demonstrated"])
                                              for m in per]))
    out["n_rehearsals"] = int(max(r.n_rehearsals for r in flat))
    out["n_runs"] = len(flat)
    out.update(object_metrics(results))
    return out


def plot(results):
    """The four panels (first seed, first demonstration; SSE of every run)."""
    import matplotlib.pyplot as plt

    config = ObservationConfig()
    r = results[0][0]
    t = config.time
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    plot_paths(r.demonstrated, [("perceived", r.perceived, "s-")], ax=axes[0, 0])
    axes[0, 0].set_title("Demonstrated vs perceived hand")
    plot_labels(t, r.perceived_labels, r.covert_labels[-1], r.covert_labels[0], ax=axes[0, 1])
    axes[0, 1].set_title("SOM labels during observation")
    n = config.samples_per_block
    block_t = t[::n]
    plot_force_blocks(r.demonstrated_force.magnitude(block_t),
                      r.learned_force.magnitude(block_t), ax=axes[1, 1])
    axes[1, 1].set_title(f"Higher-order force: demonstrated {r.demonstrated_force.direction}, "
                         f"learned {r.learned_force.direction}")
    flat = [x for runs in results for x in runs]
    floor = [demonstration_metrics(x, 9, n)["sse_floor"] for x in flat]
    plot_sse([x.sse for x in flat], ax=axes[1, 0],
             floor=None if None in floor else float(np.mean(floor)))
    axes[1, 0].set_title("SSE per observation trial")
    fig.tight_layout()
    return fig


@reproduction("fig18", "Observational learning: perceived and covert state during observation",
              order=18, settings=SETTINGS,
              headline=(("trials_to_converge", "<="), ("sse_ratio", ">="), "sse_floor",
                        "sse_ratio_floor", "sse_ratio_true_hand", "label_agreement",
                        ("arm_max_displacement_m", "==", 0.0)))
def run(ctx):
    options = setting_options(ctx)
    results = simulate(ctx.seed, ctx.quick, **options)
    metrics = {**summarize(results), **options}
    sizes = experiment_sizes(ctx.quick)
    arrays = {
        "arm_state_observation": np.array([[r.arm_states for r in runs] for runs in results]),
        "sse_per_trial": np.array([[r.sse for r in runs] for runs in results]),
        "time_s": ObservationConfig().time,
        "perceived_labels_0": results[0][0].perceived_labels,
        "covert_labels_0": results[0][0].covert_labels,
        "params_0": results[0][0].params,
    }
    return Outcome(figure=plot(results), metrics=metrics, paper=PAPER,
                   params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                           "n_trials": sizes.n_trials, "n_rehearsals": sizes.n_rehearsals,
                           "learner": ObservationConfig().learner,
                           **options,
                           "noise_sd": 0.05, "n_labels": 81,
                           "target": ctx.target,
                           "arm_state_observation_axes":
                               "seed, demo, trial, period, (q1, q2, dq1, dq2)"},
                   arrays=arrays)


if __name__ == "__main__":
    from spiking_obs.runner.reproduce import run_reproduction

    print(run_reproduction("fig18", os.environ.get("OUT", "results"), quick=True))
