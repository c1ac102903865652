"""Paper-size observational learning (Figs 18/19: 8 demonstrations by the trained policy over
the learner's whole range × 40 covert trials after 128 rehearsals each, σ = 0.05 m, 81 labels),
against the controls that do not learn (issue 21's targets, docs/observation.md "Controls and
convergence"). Marked ``long``. ``SPIKING_OBS_LONG_QUICK=1`` runs the same checks at the quick
size, with the quick bounds (what was measured over seeds 0–4 at quick size).
"""

import os

import pytest

from analysis.figures import fig18, fig19
from analysis.experiments.observation import SIZES, run_set

pytestmark = [pytest.mark.long, pytest.mark.cython]

QUICK = os.environ.get("SPIKING_OBS_LONG_QUICK", "0") == "1"


@pytest.fixture(scope="module")
def results():
    import brian2

    brian2.prefs.codegen.target = "cython"
    return run_set(0, SIZES.pick(QUICK))


def test_observation_beats_the_prior_and_never_moves_the_plant(results):
    m = fig18.summarize(results)
    assert m["arm_max_displacement_m"] == 0.0 and m["plant_unchanged"]
    # issue 21's targets: F0 error ≤ 0.5 × the prior's, decay error ≤ 0.7 × the prior's
    assert m["f0_error_n"] <= 0.5 * m["prior_f0_error_n"]
    assert m["decay_error_per_s"] <= 0.7 * m["prior_decay_error_per_s"]
    # convergence that can fail: within max(10 %, 0.1) of the grid's minimum by the last trial
    assert m["converged_fraction"] >= 0.9
    assert m["sse_last_to_grid_min"] <= 1.2


def test_execution_beats_the_prior_and_the_straight_reach(results):
    m = fig19.summarize(results)
    assert m["executed_deviation_cm"] <= 0.6 * m["prior_only_deviation_cm"]
    assert m["baseline_rule_fraction"] == 1.0
