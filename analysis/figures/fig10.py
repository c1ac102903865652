"""Fig. 10: the "up" primitive as fitted by least squares (eq 8), and the arm moving under it.

Experiment: :func:`analysis.experiments.primitives.fit_and_drive`. Figure: top, the end-point force
field over the workspace (left) and the torque field over joint space (right; grey dots: the
held-out configurations; the box: where the equilibria lie); bottom, three snapshots of the arm
driven by "up" alone. Metrics: :func:`analysis.metrics.primitives.primitive_metrics`.
"""

from __future__ import annotations

import numpy as np

from analysis.experiments.primitives import (ENDPOINT_DAMPING, MOVE_DURATION, SIZES,
                                             SNAPSHOT_ACTIVATION, START_HAND, fit_and_drive)
from analysis.metrics.primitives import primitive_metrics
from analysis.plots.fields import plot_up_primitive
from spiking_obs.motor.primitives import TORUS, WIDTH_LITERAL
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {"angular_error_deg": {"up": 2.0, "down": 5.0, "left": 7.0, "right": 2.0}}


def simulate(ctx) -> dict:
    return fit_and_drive(SIZES.pick(ctx.quick), ctx.rng)


def summarize(result) -> dict:
    return primitive_metrics(result)


def plot(result, metrics=None):
    return plot_up_primitive(result, summarize(result) if metrics is None else metrics,
                             SNAPSHOT_ACTIVATION, ENDPOINT_DAMPING)


@reproduction("fig10", "The 'up' primitive: force field, torque field and arm movement", order=10,
              headline=[(f"angular_error_deg.{d}", "<=") for d in ("up", "down", "left", "right")])
def run(ctx) -> Outcome:
    """Reproduce Fig 10 (paper size, or ``ctx.quick``)."""
    result = simulate(ctx)
    metrics = summarize(result)
    prims, domain, ws = result["prims"], result["domain"], result["domain"].workspace
    params = {
        **result["sizes"].fit_sizes(), "movement_duration_s": MOVE_DURATION,
        "movement_activation": 1.0, "snapshot_activation": SNAPSHOT_ACTIVATION,
        "snapshot_start_hand_m": START_HAND,
        "domain": {"kind": domain.kind, "r_min": ws.r_min, "r_max": ws.r_max, "y_min": ws.y_min,
                   "elbow_up": domain.elbow_up, "min_abs_sin_q2": domain.min_abs_sin_q2},
        "width": prims.basis.width, "box": prims.basis.box, "width_before": WIDTH_LITERAL,
        "box_before": TORUS, "damping": float(result["arm"].damping[0, 0]),
        "endpoint_damping_N_s_per_m": ENDPOINT_DAMPING,
    }
    rows, moves = result["search"].rows, result["moves"]
    arrays = {
        "alpha": prims.alpha, "alpha_5x5": result["dense"].alpha,
        "alpha_before": result["before"].alpha, "directions": prims.directions,
        **result["drawn"], "test_q": prims.test_q,
        **{k: result[k] for k in ("t", "states", "elbows", "hands", "starts")},
        **{f"search_{k}": np.array([r[k] for r in rows])
           for k in ("layout", "width_scale", "margin_m", "mean_deg")},
        **{f"movement_error_{k}": v for k, v in moves["cv"].items()},
        **{f"movement_error_before_{k}": v for k, v in moves["before"].items()},
    }
    return Outcome(figure=plot(result, metrics), metrics=metrics, paper=PAPER, params=params,
                   arrays=arrays)
