"""Fig 18: the observed state of the hand during covert observational learning (paper §5.7).

Experiment (:func:`analysis.experiments.observation.run_set`, shared with Fig 19): per seed, the
agent watches each of ``n_demos`` demonstrations (curved reaches made with known higher-order
parameters) over ``n_trials`` covert trials of 1500 ms with its real arm frozen, at perception
noise σ = 0.05 m and an 81-label map, and learns ``(F0, decay, direction)`` through the planning
liquid (trained first on the agent's own covert rehearsals); protocol and the SSE in
docs/observation.md.

Figure: demonstrated (red circles) vs perceived (blue squares) path of the first demonstration;
its SOM labels over time (perceived, covert at the last trial, covert at the first trial); the
planning readout's output per trial beside the desired (demonstrated) F0 and decay; the SSE per
trial of every run against the grid's minimum.

Engines (``--engine runtime|standalone``): on the standalone engine the trained policy's
reaches (demonstrations, covert rehearsals, the (F0, decay) grid, executions) run as one C++
program (:class:`analysis.experiments.demonstrations.StandalonePolicy`; the executions on the
agent's own build, :class:`analysis.experiments.agent_standalone.StandaloneAgentRig`); its
training and the planner, dorsal and attractor banks stay on the runtime engine
(docs/performance.md §8).

Settings: :data:`analysis.experiments.observation.SETTINGS` (recorded in the json).
"""

from __future__ import annotations

import numpy as np

from analysis.experiments.observation import (ENGINE_NOTE, ENGINES, SETTINGS, SIZES, run_set,
                                              setting_options)
from analysis.metrics.observation import learning_summary
from analysis.plots.observation import plot_observation
from circuits.observation import ObservationConfig
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "SETTINGS", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 18", "trials_to_converge": 40, "sse_first": 9.0, "sse_last": 0.2,
         "sse_ratio": 45.0, "noise_sd": 0.05, "n_labels": 81}


def simulate(ctx) -> list:
    """``results[s][i]`` for seeds ``s`` and demonstrations ``i`` (σ = 0.05, 81 labels; shared
    with Fig 19 within a process)."""
    return run_set(ctx.seed, SIZES.pick(ctx.quick), **setting_options(ctx),
                   engine=ctx.engine)


def summarize(results) -> dict:
    """Mean (and sd, per-demo lists) over seeds and demonstrations of the Fig 18 metrics."""
    return learning_summary(results, 9, ObservationConfig().samples_per_block)


def plot(results):
    """The four panels (first seed, first demonstration; SSE of every run)."""
    config = ObservationConfig()
    return plot_observation(results, config.time, config.samples_per_block,
                            floor=summarize(results)["sse_grid_min"])


@reproduction("fig18", "Observational learning: perceived and covert state during observation",
              order=18, settings=SETTINGS, engines=ENGINES, engine_note=ENGINE_NOTE,
              shares="observation",
              headline=("converged_fraction", "trials_to_converge", ("sse_ratio", ">="),
                        "sse_grid_min", "sse_true_parameters", "sse_last_to_grid_min",
                        "f0_error_n", "prior_f0_error_n", "decay_error_per_s",
                        "prior_decay_error_per_s", "label_agreement",
                        ("arm_max_displacement_m", "==", 0.0)))
def run(ctx):
    options = setting_options(ctx)
    results = simulate(ctx)
    sizes = SIZES.pick(ctx.quick)
    arrays = {
        "arm_state_observation": np.array([[r.arm_states for r in runs] for runs in results]),
        "sse_per_trial": np.array([[r.sse for r in runs] for runs in results]),
        "time_s": ObservationConfig().time,
        "perceived_labels_0": results[0][0].perceived_labels,
        "covert_labels_0": results[0][0].covert_labels,
        "params_0": results[0][0].params,
        "readout_perceived_0": results[0][0].readout_perceived,
        "readout_covert_0": results[0][0].readout_covert,
        "sse_grid_0": results[0][0].sse_grid,
    }
    return Outcome(figure=plot(results), metrics={**summarize(results), **options}, paper=PAPER,
                   params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                           "n_trials": sizes.n_trials, "n_rehearsals": sizes.n_rehearsals,
                           "learner": ObservationConfig().learner, **options,
                           "noise_sd": 0.05, "n_labels": 81, "target": ctx.target,
                           "arm_state_observation_axes":
                               "seed, demo, trial, period, (q1, q2, dq1, dq2)"},
                   arrays=arrays)
