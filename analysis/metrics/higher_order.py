"""Metrics of the higher-order control experiment (Fig 17; docs/higher_order.md)."""

from __future__ import annotations

import numpy as np

from spiking_obs.substrate.readouts import nrmse

__all__ = ["attractor_metrics", "planner_metrics", "dorsal_metrics", "demonstration_metrics"]


def _pooled_nrmse(truth, pred) -> float:
    return float(nrmse(np.asarray(truth).reshape(-1), np.asarray(pred).reshape(-1)))


def attractor_metrics(desired, forced, free) -> dict:
    """Teacher-forced and free-running NRMSE of the readout per 100 ms block against the desired
    force, and the fraction of its first block the readout (and the desired force) keeps by the
    last."""
    return {
        "readout_nrmse": _pooled_nrmse(desired, forced),
        "free_running_nrmse": _pooled_nrmse(desired, free),
        "final_fraction": float(np.mean(free[:, -1] / free[:, 0])),
        "desired_final_fraction": float(np.mean(desired[:, -1] / desired[:, 0])),
    }


def planner_metrics(truth, estimates: dict) -> dict:
    """Mean absolute error of the planner's held-out ``(F0, k)`` estimates, per ``tag`` of
    ``estimates`` (``""``, ``"_shuffled"``)."""
    m = {}
    for tag, est in estimates.items():
        err = np.abs(est - truth).mean(0)
        m[f"planner_f0_error_N{tag}"] = float(err[0])
        m[f"planner_decay_error_per_s{tag}"] = float(err[1])
    return m


def dorsal_metrics(truth, estimates: dict) -> dict:
    """NRMSE and mean vector error (N) of the dorsal start-force estimates, per ``tag``."""
    m = {}
    for tag, p in estimates.items():
        m[f"dorsal_nrmse{tag}"] = _pooled_nrmse(truth, p)
        m[f"dorsal_error_N{tag}"] = float(np.linalg.norm(p - truth, axis=1).mean())
    return m


def demonstration_metrics(demos, straight: dict) -> dict:
    """How far the demonstrations end from their targets and bend from the straight reach to the
    same object (cm), and how far the straight reaches end from theirs."""
    return {
        "demo_final_error_cm_max": float(100 * max(d.final_error for d in demos)),
        "demo_deviation_cm": [float(100 * d.deviation) for d in demos],
        "demo_vs_straight_cm": [
            float(100 * np.mean(np.linalg.norm(d.hand - straight[d.object_label].hand, axis=1)))
            for d in demos],
        "straight_final_error_cm": float(100 * max(s.final_error for s in straight.values())),
    }
