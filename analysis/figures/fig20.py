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

Settings: :data:`analysis.experiments.observation.SETTINGS`, and the conditions
``noise_levels`` (σ, m, increasing; default :data:`NOISES`) and ``map_sizes`` (labels, perfect
squares, increasing; default :data:`MAP_SIZES`), all recorded in the json. The controls of the
json (``prior_only_deviation_cm``, ``f0_error_n``, the attractor's force…) are those of
:data:`REFERENCE` (σ = 0.05 m, 81 labels: Figs 18/19's condition), run whatever the conditions
(from the store when a condition is that run).
"""

from __future__ import annotations

import math

from analysis.experiments.observation import (ENGINE_NOTE, ENGINES, SETTINGS, SIZES, run_set,
                                              setting_options)
from analysis.metrics.observation import condition_summary
from analysis.plots.observation import plot_conditions
from circuits.observation import ObservationConfig
from spiking_obs.errors import ConfigError
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runner.settings import Setting

__all__ = ["PAPER", "SETTINGS", "FIG20_SETTINGS", "NOISES", "MAP_SIZES", "REFERENCE",
           "conditions_of", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 20", "noise_sd": [0.01, 0.05, 0.1, 0.3],
         "claim": "larger noise compromises the agent's ability to keep track of the movement"}
NOISES = (0.01, 0.05, 0.1, 0.3)
MAP_SIZES = (25, 81, 144)
#: The condition whose controls fig20.json reports: Figs 18/19's (σ = 0.05 m, 81 labels).
REFERENCE = (0.05, 81)

#: Figs 18–20's settings and the conditions of Fig 20 (``--set noise_levels=0.01,0.3``).
FIG20_SETTINGS = {
    **SETTINGS,
    "noise_levels": Setting(float, "perception noise σ of each noise condition (81 labels), m, "
                            "increasing", many=True, low=0.0, high=1.0),
    "map_sizes": Setting(int, "labels of the map of each map-size condition (σ = 0.05 m), "
                         "increasing", many=True, low=4, high=400,
                         check=lambda n: math.isqrt(int(n)) ** 2 == int(n),
                         must="perfect squares"),
}


def conditions_of(ctx) -> tuple[tuple[float, ...], tuple[int, ...]]:
    """The noise levels and map sizes of ``ctx`` (defaults :data:`NOISES`, :data:`MAP_SIZES`),
    each strictly increasing (the deviation is read against them)."""
    noises = tuple(ctx.setting("noise_levels", NOISES))
    maps = tuple(ctx.setting("map_sizes", MAP_SIZES))
    for name, values in (("noise_levels", noises), ("map_sizes", maps)):
        if any(b <= a for a, b in zip(values, values[1:])):
            raise ConfigError(f"setting {name}: expected strictly increasing values, got "
                              f"{list(values)}")
    return noises, maps


def simulate(ctx) -> tuple[dict, list]:
    """``({("noise", σ): results, ("map", n): results}, the results of`` :data:`REFERENCE```)``
    for the conditions of :func:`conditions_of`."""
    noises, maps = conditions_of(ctx)
    sizes = SIZES.pick(ctx.quick, sweep=True)
    options = {**setting_options(ctx), "engine": ctx.engine}
    out = {("noise", s): run_set(ctx.seed, sizes, noise_sd=s, **options) for s in noises}
    out.update({("map", n): run_set(ctx.seed, sizes, n_labels=n, **options) for n in maps})
    reference = run_set(ctx.seed, sizes, noise_sd=REFERENCE[0], n_labels=REFERENCE[1],
                        **options)
    return out, reference


def summarize(conditions, reference, noises=NOISES, map_sizes=MAP_SIZES) -> dict:
    """The executed deviation per condition, the baseline's, whether it grows with σ, and the
    controls of ``reference``."""
    return condition_summary(conditions, noises, map_sizes, reference)


def plot(conditions, summary: dict, noises=NOISES, map_sizes=MAP_SIZES):
    """Executed paths per noise level; the executed deviation against σ and the map size."""
    return plot_conditions(conditions, summary, noises, map_sizes)


@reproduction("fig20", "Observational learning under perception noise and map size", order=20,
              settings=FIG20_SETTINGS, engines=ENGINES, engine_note=ENGINE_NOTE,
              headline=tuple(f"executed_deviation_cm_by_noise.{s}" for s in NOISES)
              + tuple(f"executed_deviation_cm_by_map.{n}" for n in MAP_SIZES)
              + (("noise_monotone", "==", True), "prior_only_deviation_cm",
                 "executed_to_prior_only", "converged_fraction", "attractor_force_nrmse",
                 "executed_deviation_cm_analytic"))
def run(ctx):
    options = setting_options(ctx)
    noises, maps = conditions_of(ctx)
    chosen = {"noise_levels": list(noises), "map_sizes": list(maps)}
    conditions, reference = simulate(ctx)
    sizes = SIZES.pick(ctx.quick, sweep=True)
    arrays = {"time_s": ObservationConfig().time,
              "demonstrated_0": conditions[("noise", noises[0])][0][0].demonstrated}
    for (kind, v), res in conditions.items():
        arrays[f"executed_0_{kind}_{v}"] = res[0][0].executed
    summary = summarize(conditions, reference, noises, maps)
    return Outcome(figure=plot(conditions, summary, noises, maps),
                   metrics={**summary, **options, **chosen},
                   paper=PAPER, params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                                        "n_trials": sizes.n_trials, "target": ctx.target,
                                        "attractor_training": vars(sizes.attractor),
                                        **options, **chosen},
                   arrays=arrays)
