"""Metrics of the higher-order control experiment (Fig 17; docs/higher_order.md)."""

from __future__ import annotations

import numpy as np

from spiking_obs.substrate.readouts import block_average, nrmse

__all__ = ["attractor_metrics", "planner_metrics", "dorsal_metrics", "demonstration_metrics",
           "r_squared", "liquid_rate_metrics", "block_nrmse"]


def _pooled_nrmse(truth, pred) -> float:
    return float(nrmse(np.asarray(truth).reshape(-1), np.asarray(pred).reshape(-1)))


def block_nrmse(desired, produced, samples_per_block: int = 10) -> float:
    """NRMSE of a produced force against the desired one as Fig 17 measures its readout: both
    averaged per 100 ms block (``samples_per_block`` control periods of 10 ms; a partial last
    block dropped), pooled over the blocks (and over leading axes, e.g. several starts). Units
    cancel (N or normalised force alike)."""
    d = block_average(np.asarray(desired, float), samples_per_block, axis=-1, drop_partial=True)
    p = block_average(np.asarray(produced, float), samples_per_block, axis=-1, drop_partial=True)
    return _pooled_nrmse(d, p)


def r_squared(truth, estimate) -> float:
    """Coefficient of determination ``1 − SSE / SST`` of ``estimate`` against ``truth`` (1 for a
    perfect estimate, 0 for the truth's mean, below 0 for worse than the mean)."""
    y, e = np.asarray(truth, float).reshape(-1), np.asarray(estimate, float).reshape(-1)
    sst = float(np.sum((y - y.mean()) ** 2))
    return float(1.0 - np.sum((y - e) ** 2) / sst) if sst > 0 else float("nan")


def attractor_metrics(desired, forced, free) -> dict:
    """Teacher-forced and free-running NRMSE of the readout per 100 ms block against the desired
    force (pooled over the held-out starts, and per start with its worst), and the fraction of
    its first block the readout (and the desired force) keeps by the last."""
    by_start = [_pooled_nrmse(d, f) for d, f in zip(desired, free)]
    return {
        "readout_nrmse": _pooled_nrmse(desired, forced),
        "readout_nrmse_by_start": [_pooled_nrmse(d, f) for d, f in zip(desired, forced)],
        "free_running_nrmse": _pooled_nrmse(desired, free),
        "free_running_nrmse_by_start": by_start,
        "free_running_nrmse_worst": float(max(by_start)),
        "final_fraction": float(np.mean(free[:, -1] / free[:, 0])),
        "desired_final_fraction": float(np.mean(desired[:, -1] / desired[:, 0])),
    }


def planner_metrics(truth, estimates: dict, prefix: str = "planner") -> dict:
    """Mean absolute error and R² (:func:`r_squared`) of the planner's held-out ``(F0, k)``
    estimates, per ``tag`` of ``estimates`` (``""``, ``"_shuffled"``), named
    ``f"{prefix}_f0_r2{tag}"`` etc."""
    m = {}
    for tag, est in estimates.items():
        err = np.abs(est - truth).mean(0)
        m[f"{prefix}_f0_error_N{tag}"] = float(err[0])
        m[f"{prefix}_decay_error_per_s{tag}"] = float(err[1])
        m[f"{prefix}_f0_r2{tag}"] = r_squared(truth[:, 0], est[:, 0])
        m[f"{prefix}_decay_r2{tag}"] = r_squared(truth[:, 1], est[:, 1])
    return m


def liquid_rate_metrics(rates: dict) -> dict:
    """``liquid_rate_hz``: the mean rate (Hz) of each liquid of the experiment (``{name: Hz}``)
    and the fraction of its neurons that fired (``liquid_active_fraction``); ``rates`` maps a
    liquid's name to ``(rate, active fraction)``."""
    return {"liquid_rate_hz": {k: float(v[0]) for k, v in rates.items()},
            "liquid_active_fraction": {k: float(v[1]) for k, v in rates.items()}}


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
