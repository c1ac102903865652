"""Paper-size observational learning through the planning liquid (Figs 18/19: 8 demonstrations ×
20 covert trials after 128 rehearsals each, seed 0, σ = 0.05 m, 81 labels). Marked ``long``:
~5 minutes with Cython on 2 shared cores.

Bounds sit near what was measured on seeds 0–4 (docs/observation.md), with margin: SSE 27.5 → 4.0
(6.8×) on seed 0, settled by trial 9 at the latest (14 over seeds 0–4; falling steps), every
direction found, the ventral stream's classes, executed deviation 2.2 cm against 15.1 cm for the
baseline, at most 0.26 of it on every demonstration (0.31 over seeds 0–4).
"""

import numpy as np
import pytest

from analysis.figures import fig18, fig19
from analysis.experiments.observation import SIZES, run_set

pytestmark = [pytest.mark.long, pytest.mark.cython]


@pytest.fixture(scope="module")
def results():
    import brian2

    brian2.prefs.codegen.target = "cython"
    return run_set(0, SIZES.paper)


def test_observation_converges_and_never_moves_the_arm(results):
    m = fig18.summarize(results)
    assert m["arm_max_displacement_m"] == 0.0
    assert m["trials_to_converge_max"] <= 14
    assert m["sse_ratio"] >= 4.0
    # the learner reaches the floor of the perception (the demonstrated parameters' own SSE;
    # measured seeds 0–4: sse_last / sse_floor 1.03, 1.11, 0.95, 0.85, 1.17), which a perfect
    # perceiver would have 33–46× below the straight reach's
    assert m["sse_last"] <= 1.4 * m["sse_floor"]
    assert m["sse_ratio_true_hand"] >= 25.0
    assert m["direction_correct_fraction"] == 1.0
    # the ventral stream's class (measured: 8 / 8 on seed 0, 195 / 200 new images on seeds 0–4)
    assert m["object_label_agreement"] >= 0.75


def test_execution_within_half_the_baseline_on_every_demonstration(results):
    m = fig19.summarize(results)
    assert m["within_half_baseline_fraction"] >= 0.9
    assert m["ratio_executed_to_baseline_max"] < 0.4
    assert m["executed_deviation_cm"] < 0.25 * m["baseline_deviation_cm"]
    assert np.isfinite(m["executed_deviation_cm_sd"])
    # the direction from the dorsal stream (measured seed 0: 8 / 8; quick agents: 30 of 32
    # decided, all right), the probes only where it was ambiguous
    assert m["direction_from_dorsal_fraction"] >= 0.75
    assert m["direction_dorsal_correct_fraction"] >= 0.9
