"""Fig 19: the trajectory executed after observational learning (paper §5.7).

The same runs as Fig 18 (:func:`analysis.experiments.observation.run_set`): after observation, one
1500 ms execution trial from the perceived start to the perceived object with the learned
higher-order force; the controls are the same reach with the learner's initial parameters (the
prior, along the chosen direction) and without a higher-order force (the straight reach of the
executing plant). By default the executing plant is the agent of :mod:`circuits.agent` with the
trained policy and attractor loaded (:func:`analysis.experiments.agent.agent_rig`), and the
executed higher-order force (learned and prior) is its attractor liquid's Brian2 readout, run
free from movement onset for those parameters and pushing the arm live (with
``demonstrator="reference"``: recorded in a run of its own, then replayed);
``executed_deviation_cm_analytic`` is the same execution with the analytic force
``F0 exp(−decay t)`` (a reference), ``attractor_force_nrmse`` the readout's force as applied
against that analytic force (per 100 ms block, as Fig 17).

Figure: per demonstration (first seed), the demonstrated path (red circles), the executed path
(blue squares), the prior-only path (dashed), the baseline (the same reach with the force
off) and the execution with the analytic force (dotted); under each, the attractor's force
against the analytic and the demonstrated ones. The attractor codes a start force within
``[0, force_scale]`` and a decay within its training range
(:meth:`circuits.higher_order.HigherOrderConfig.coded`): for a learned value outside them its
readout follows the force of the clipped parameters, not the dashed analytic curve.

Engines (``--engine runtime|standalone``): on the standalone engine the trained policy's
reaches (demonstrations, covert rehearsals, the (F0, decay) grid, executions) run as one C++
program (:class:`analysis.experiments.demonstrations.StandalonePolicy`; the executions on the
agent's own build, :class:`analysis.experiments.agent_standalone.StandaloneAgentRig`); its
training and the planner, dorsal and attractor banks stay on the runtime engine
(docs/performance.md §8).

Settings: :data:`analysis.experiments.observation.SETTINGS` (recorded in the json).
"""

from __future__ import annotations

from analysis.experiments.observation import (ENGINE_NOTE, ENGINES, SETTINGS, SIZES, run_set,
                                              setting_options)
from analysis.metrics.observation import execution_summary
from analysis.plots.observation import plot_executions
from circuits.observation import ObservationConfig
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "SETTINGS", "simulate", "summarize", "plot", "run"]

PAPER = {"figure": "Fig 19", "claim": "the executed trajectory reproduces the demonstrated one",
         "target": "executed_deviation_cm <= baseline_deviation_cm / 2 on every demonstration"}


def simulate(ctx) -> list:
    """The Fig 18 runs (shared within the process)."""
    return run_set(ctx.seed, SIZES.pick(ctx.quick), **setting_options(ctx),
                   engine=ctx.engine)


def summarize(results) -> dict:
    """``executed_deviation_cm`` and ``baseline_deviation_cm`` per demonstration and mean; the
    attractor's force against the analytic one; where the direction came from."""
    return execution_summary(results)


def plot(results):
    """The first seed's runs: demonstrated, executed and baseline paths."""
    return plot_executions(results[0])


@reproduction("fig19", "Observational learning: the executed trajectory", order=19,
              settings=SETTINGS, engines=ENGINES, engine_note=ENGINE_NOTE,
              shares="observation",
              headline=("executed_deviation_cm", "prior_only_deviation_cm",
                        "baseline_deviation_cm", "executed_to_prior_only",
                        "baseline_rule_fraction", "attractor_force_nrmse",
                        "executed_deviation_cm_analytic", "executed_to_analytic"))
def run(ctx):
    options = setting_options(ctx)
    results = simulate(ctx)
    arrays = {"time_s": ObservationConfig().time}
    for i, r in enumerate(results[0]):
        arrays[f"demonstrated_{i}"] = r.demonstrated
        arrays[f"executed_{i}"] = r.executed
        arrays[f"baseline_{i}"] = r.baseline
        arrays[f"prior_only_{i}"] = r.prior_only
        if r.executed_force is not None:
            arrays[f"executed_analytic_{i}"] = r.executed_analytic
            arrays[f"attractor_force_{i}"] = r.executed_force.magnitudes
    sizes = SIZES.pick(ctx.quick)
    return Outcome(figure=plot(results), metrics={**summarize(results), **options}, paper=PAPER,
                   params={"n_seeds": sizes.n_seeds, "n_demos": sizes.n_demos,
                           "n_trials": sizes.n_trials, "noise_sd": 0.05, "n_labels": 81,
                           "attractor_training": vars(sizes.attractor),
                           **options, "arrays_seed": ctx.seed, "target": ctx.target},
                   arrays=arrays)
