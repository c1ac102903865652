"""Fig 20: the executed trajectory under perception noise, and the effect of the map size.

For perception noise σ = 0.01, 0.05, 0.1, 0.3 m (81 labels) and map sizes 25, 81, 144 (σ = 0.05),
the agent observes and executes the same demonstrations (:func:`run_set`, fewer demonstrations
and trials per condition than Figs 18/19: ``SIZES.pick(quick, sweep=True)``), executing on the agent
with its attractor's readout live as Fig 19 does, one agent and Network for every condition
(``attractor_force_nrmse`` and
``executed_deviation_cm_analytic`` of the σ = 0.05, 81-label condition). Figure: the
executed paths of the first demonstration per noise level, and the executed deviation against σ
and against the map size.

Engines (``--engine runtime|standalone``): on the standalone engine the trained policy's
reaches (demonstrations, covert rehearsals, the (F0, decay) grid) run as one C++
program (:class:`analysis.experiments.demonstrations.StandalonePolicy`), and so do the executions
on the agent (:class:`analysis.experiments.agent_standalone.StandaloneAgentRig`); the policy's
training and the planner, dorsal and attractor banks stay on the runtime engine
(docs/performance.md §8).

Settings: :data:`analysis.experiments.observation.SETTINGS` (recorded in the json).
"""

from __future__ import annotations

from analysis.experiments.observation import (ENGINE_NOTE, ENGINES, SETTINGS, SIZES, run_set,
                                              setting_options)
from analysis.metrics.observation import condition_summary
from analysis.plots.observation import plot_conditions
from circuits.observation import ObservationConfig
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "SETTINGS", "NOISES", "MAP_SIZES", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 20", "noise_sd": [0.01, 0.05, 0.1, 0.3],
         "claim": "larger noise compromises the agent's ability to keep track of the movement"}
NOISES = (0.01, 0.05, 0.1, 0.3)
MAP_SIZES = (25, 81, 144)


def simulate(ctx) -> dict:
    """``{("noise", σ): results, ("map", n): results}`` for every condition."""
    sizes = SIZES.pick(ctx.quick, sweep=True)
    options = {**setting_options(ctx), "engine": ctx.engine}
    out = {("noise", s): run_set(ctx.seed, sizes, noise_sd=s, **options) for s in NOISES}
    out.update({("map", n): run_set(ctx.seed, sizes, n_labels=n, **options) for n in MAP_SIZES})
    return out


def summarize(conditions) -> dict:
    """The executed deviation per condition, the baseline's, and whether it grows with σ."""
    return condition_summary(conditions, NOISES, MAP_SIZES)


def plot(conditions):
    """Executed paths per noise level; the executed deviation against σ and the map size."""
    return plot_conditions(conditions, summarize(conditions), NOISES, MAP_SIZES)


@reproduction("fig20", "Observational learning under perception noise and map size", order=20,
              settings=SETTINGS, engines=ENGINES, engine_note=ENGINE_NOTE,
              headline=tuple(f"executed_deviation_cm_by_noise.{s}" for s in NOISES)
              + tuple(f"executed_deviation_cm_by_map.{n}" for n in MAP_SIZES)
              + (("noise_monotone", "==", True), "prior_only_deviation_cm",
                 "executed_to_prior_only", "converged_fraction", "attractor_force_nrmse",
                 "executed_deviation_cm_analytic"))
def run(ctx):
    options = setting_options(ctx)
    conditions = simulate(ctx)
    sizes = SIZES.pick(ctx.quick, sweep=True)
    arrays = {"time_s": ObservationConfig().time,
              "demonstrated_0": conditions[("noise", NOISES[0])][0][0].demonstrated}
    for (kind, v), res in conditions.items():
        arrays[f"executed_0_{kind}_{v}"] = res[0][0].executed
    return Outcome(figure=plot(conditions), metrics={**summarize(conditions), **options},
                   paper=PAPER, params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                                        "n_trials": sizes.n_trials, "target": ctx.target,
                                        "attractor_training": vars(sizes.attractor),
                                        **options},
                   arrays=arrays)
