"""Metrics of the reaching experiments: the distance readout (Fig 15), online reaching (Fig 16).

Fig 16: the paper's error of a trajectory is the mean distance from each of its points to the
hand's path, divided by the 2 m reach, in %
(:func:`spiking_obs.motor.trajectories.trajectory_error`; the paper reports 2 %). ``error_mean_pct`` and its median / percentiles leave out the start point,
where the arm is placed (it would count 0); ``error_mean_with_start_pct`` is the paper's form.
Because a hand that wanders widely passes near many points, stricter numbers are reported too:
``polyline_deviation_cm_mean`` (mean distance of every hand sample to the trajectory's polyline),
``path_length_ratio_median`` (hand path length over the trajectory's) and
``points_reached_fraction`` (points reached within ``follow_tolerance`` before ``follow_timeout``).
"""

from __future__ import annotations

import numpy as np
from brian2 import ms

from analysis.experiments.reaching import HELD_OUT_S
from spiking_obs.motor.trajectories import point_to_path_distances, trajectory_error
from spiking_obs.substrate.readouts import block_average, nrmse

__all__ = ["distance_errors", "distance_metrics", "trajectory_metrics", "reaching_metrics"]


def distance_errors(res: dict) -> dict:
    """Fig 15's held-out signals aligned with the outputs: ``truth`` (target − hand), the offline
    fit ``pred`` and the Brian2 units' ``online`` output (sample k of the state has seen the
    positions written at sample k − 1); ``t_ms`` the sample times."""
    n = res["n_train"]
    hand, target = res["hand"][n:], res["target"][n:]
    truth = (target - hand)[:-1]
    return {"hand": hand, "target": target, "truth": truth, "pred": res["prediction"][n:][1:],
            "online": res["online"][1:],
            "t_ms": np.asarray((np.arange(len(truth)) * 10 + 10) * ms / ms)}


def distance_metrics(res: dict) -> dict:
    """Fig 15: NRMSE of the 10 ms and 100 ms outputs per axis, offline and of the Brian2 readout
    units; RMSE in cm; the Brian2 readout's RMSE near the target (distance < 10 cm)."""
    e = distance_errors(res)
    truth, pred, online = e["truth"], e["pred"], e["online"]
    err10 = np.atleast_1d(nrmse(truth, pred))
    err100 = np.atleast_1d(nrmse(block_average(truth, drop_partial=True),
                                        block_average(pred, drop_partial=True)))
    rmse_cm = 100 * np.sqrt(np.mean((truth - pred) ** 2, axis=0))
    err10_b = np.atleast_1d(nrmse(truth, online))
    err100_b = np.atleast_1d(nrmse(block_average(truth, drop_partial=True),
                                          block_average(online, drop_partial=True)))
    near = np.hypot(*truth.T) < 0.1
    near_cm = 100 * np.sqrt(np.mean((truth - online)[near] ** 2, axis=0)) if near.any() \
        else np.full(2, np.nan)
    session = res["experiment"]
    return {
        "nrmse_10ms_dx": float(err10[0]), "nrmse_10ms_dy": float(err10[1]),
        "nrmse_100ms_dx": float(err100[0]), "nrmse_100ms_dy": float(err100[1]),
        "nrmse_brian2_10ms_dx": float(err10_b[0]), "nrmse_brian2_10ms_dy": float(err10_b[1]),
        "nrmse_brian2_100ms_dx": float(err100_b[0]), "nrmse_brian2_100ms_dy": float(err100_b[1]),
        "rmse_10ms_cm": rmse_cm.tolist(),
        "online_rmse_near_target_cm": np.asarray(near_cm).tolist(),
        "training_s": session.training.distance_training,
        "held_out_s": HELD_OUT_S,
        "neurons": int(np.shape(res["states"])[1]),
    }


def _length(path) -> float:
    """Length (m) of a polyline."""
    return float(np.hypot(*np.diff(np.asarray(path, dtype=float), axis=0).T).sum())


def trajectory_metrics(run_: dict) -> dict:
    """The metrics of one followed trajectory (start point left out of the error)."""
    pts, hand = run_["points"], run_["hand"]
    dev = point_to_path_distances(hand, pts)
    return {"error_pct": trajectory_error(pts[1:], hand),
            "error_with_start_pct": trajectory_error(pts, hand),
            "deviation_cm": 100 * float(dev.mean()),
            "deviation_samples_cm": 100 * dev,
            "path_ratio": _length(hand) / _length(pts),
            "timeouts": int(run_["timeouts"]), "points": len(pts) - 1}


def reaching_metrics(result: dict) -> dict:
    """Fig 16's metrics of :func:`analysis.experiments.reaching.train_and_follow`'s result."""
    per = [trajectory_metrics(r) for r in result["tests"]]
    errors = np.array([p["error_pct"] for p in per])
    report = result["report"]
    complex_ = [trajectory_metrics(r) for r in result["complex"]]
    return {
        "error_mean_pct": float(errors.mean()),
        "error_median_pct": float(np.median(errors)),
        "error_p95_pct": float(np.percentile(errors, 95)),
        "error_worst_pct": float(errors.max()),
        "error_mean_with_start_pct": float(np.mean([p["error_with_start_pct"] for p in per])),
        "worst_trajectory": int(np.argmax(errors)),
        "n_trajectories": len(per),
        "complex_errors_pct": [m["error_pct"] for m in complex_],
        "complex_deviation_cm": [m["deviation_cm"] for m in complex_],
        "complex_path_ratio": [m["path_ratio"] for m in complex_],
        "training_trials": report.trials,
        "training_trials_per_block": report.trials_per_block,
        "training_converged": report.converged,
        "training_simulated_s": report.simulated_s,
        "points_timed_out": int(sum(p["timeouts"] for p in per)),
        "points_reached_fraction": 1.0 - sum(p["timeouts"] for p in per)
        / sum(p["points"] for p in per),
        "path_length_ratio_median": float(np.median([p["path_ratio"] for p in per])),
        "polyline_deviation_cm_mean": float(np.concatenate(
            [p["deviation_samples_cm"] for p in per]).mean()),
        "policy_sign_agreement": result["policy"]["sign_agreement"],
        "follow_simulated_s": result["follow_simulated_s"],
    }


def reaching_timing(result: dict) -> dict:
    """Wall-clock measurements of the same result (``fig16.json``'s ``timing`` block, kept out
    of ``metrics`` so that metrics compare exactly between runs)."""
    wall = result["follow_wall_s"]
    return {"follow_wall_s": wall, "wall_time_s": result["wall_s"],
            "real_time_factor": result["follow_simulated_s"] / wall if wall > 0 else None}
