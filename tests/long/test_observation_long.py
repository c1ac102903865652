"""Paper-size observational learning (Figs 18/19: 8 demonstrations by the trained policy over
the learner's whole range × 40 covert trials after 128 rehearsals each, σ = 0.05 m, 81 labels),
against the controls that do not learn: issue 21's targets (docs/observation.md "Controls and
convergence"). Marked ``long``. At paper size these targets are not met yet (seeds 0–4, sessions
13 and 14: docs/observation.md "Measured"), so the paper-size run of this file fails, as it
should. ``SPIKING_OBS_LONG_QUICK=1`` runs the same checks at the quick size with the quick
bounds, measured on seeds 0–4 (session 14, the planner stepping until its readouts agree):
executed / prior 0.70, 0.70, 0.53, 0.78, 0.72; F0 error / prior's 0.57, 0.24, 0.32, 0.12, 0.75;
decay error / prior's 0.77, 0.78, 0.76, 0.38, 0.77; `sse_last` / grid minimum 1.43, 1.14, 0.97,
1.02, 0.99 (seed 0, which this file runs, does not converge); the baseline rule is met on seed 2
only (the quick demonstrations bend the straight reach by a few cm), so neither the rule nor the
convergence is checked at that size.
"""

import os

import pytest

from analysis.figures import fig18, fig19
from analysis.experiments.observation import SIZES, run_set

pytestmark = [pytest.mark.long, pytest.mark.cython, pytest.mark.timeout(7200)]

QUICK = os.environ.get("SPIKING_OBS_LONG_QUICK", "0") == "1"

#: (executed / prior only, F0 error / prior's, decay error / prior's, converged fraction,
#: sse_last / grid minimum): issue 21's targets at paper size, the measured bounds at quick size.
BOUNDS = (0.9, 0.7, 0.9, 0.0, 1.5) if QUICK else (0.6, 0.5, 0.7, 0.9, 1.2)


@pytest.fixture(scope="module")
def results():
    import brian2

    brian2.prefs.codegen.target = "cython"
    return run_set(0, SIZES.pick(QUICK))


def test_observation_beats_the_prior_and_never_moves_the_plant(results):
    m = fig18.summarize(results)
    _, f0, decay, converged, ratio = BOUNDS
    assert m["arm_max_displacement_m"] == 0.0 and m["plant_unchanged"]
    assert m["f0_error_n"] <= f0 * m["prior_f0_error_n"]
    assert m["decay_error_per_s"] <= decay * m["prior_decay_error_per_s"]
    # convergence that can fail: within max(10 %, 0.1) of the grid's minimum by the last trial
    assert m["converged_fraction"] >= converged
    assert m["sse_last_to_grid_min"] <= ratio


def test_execution_beats_the_prior_and_the_straight_reach(results):
    m = fig19.summarize(results)
    assert m["executed_deviation_cm"] <= BOUNDS[0] * m["prior_only_deviation_cm"]
    if not QUICK:
        assert m["baseline_rule_fraction"] == 1.0
