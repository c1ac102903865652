"""Fig. 16: online reaching with the trained motor-control component (paper §5.5).

Experiment (:func:`simulate`, one seed): the reaching network of :mod:`circuits.reaching` (the
distance LSM, four binary actors and a critic on its rectified readout units, the arm coupled every
control period), run by :class:`analysis.experiments.reaching.ReachingExperiment`: distance readout
first, then the actors on the eight-point square, backwards in four blocks with a binary block
reward. The trained agent then follows, with exploration and learning off:

a. two complex trajectories: random points across the workspace, and a circular motion on a cone
   (a circle whose radius shrinks as it turns); target points red and numbered, the hand blue;
b. the template (a straight line of eight points), one random trajectory made from it (2, 3 or 4
   points displaced), and the error over the random test set (100 trajectories; ``--quick``: 4).

``--quick`` uses a 100-neuron liquid and trains a reduced task to convergence (:func:`quick_blocks`:
one target reached from its four sides, each side twice) instead of the square.

Metrics (:func:`summarize`): the paper's error of a trajectory is the mean distance from each of its
points to the hand's path, divided by the 2 m reach, in %
(:func:`spiking_obs.motor.trajectories.trajectory_error`; the paper reports 2 %). ``error_mean_pct`` and
its median / percentiles leave out the start point, where the arm is placed (it would count 0);
``error_mean_with_start_pct`` is the paper's form. Because a hand that wanders widely passes near
many points, stricter numbers are reported too: ``polyline_deviation_cm_mean`` (mean distance of
every hand sample to the trajectory's polyline), ``path_length_ratio_median`` (hand path length
over the trajectory's) and ``points_reached_fraction`` (points reached within
``follow_tolerance`` before ``follow_timeout``). docs/reaching.md records measured values.
"""

from __future__ import annotations

import time

import numpy as np

from analysis.experiments.reaching import ReachingExperiment
from analysis.plots.reaching import plot_error_histogram, plot_trajectory, plot_training_curve
from circuits.distance import DistanceConfig
from circuits.reaching import ReachingConfig
from spiking_obs.substrate.liquid import LiquidConfig
from spiking_obs.substrate.equations import DynamicSynapseConfig
from spiking_obs.runner.progress import progress
from spiking_obs.runner.reproduce import Outcome, reproduction
from spiking_obs.runtime import rng_for
from spiking_obs.motor.trajectories import (TrainingBlock, Workspace, circular_trajectory, line_template,
                                      point_to_path_distances, random_points_trajectory,
                                      random_test_trajectories, trajectory_error)

__all__ = ["COMPLEX_WORKSPACE", "quick_config", "quick_blocks", "simulate", "summarize", "plot",
           "run"]

#: Random points stay in the region the distance readout was trained on.
COMPLEX_WORKSPACE = Workspace(r_min=0.7, r_max=1.6, y_min=0.6)
#: ``--quick`` trains single movements to one target from its four sides, each side twice (so the
#: later blocks must not undo the earlier ones), instead of the eight-point square.
QUICK_TARGET = (0.1, 1.15)
QUICK_STARTS = ((-0.25, 1.15), (0.4, 1.2), (0.1, 1.45), (0.05, 0.9))


def quick_config() -> ReachingConfig:
    """Reduced sizes for ``--quick``: a 100-neuron liquid, 6 s of distance training, at most
    150 training trials of the reduced task :func:`quick_blocks`; a point counts as reached
    within 3 cm (the small readout's bias near a target is 2–4 cm). The readout is fitted with
    equal sample weights (``near_weight=None``): with 600 samples the near-target weighting
    leaves the hand short of most points (docs/reaching.md)."""
    distance = DistanceConfig(liquid=LiquidConfig(shape=(5, 5, 4),
                                                  synapses=DynamicSynapseConfig(weight_scale=0.25)),
                              near_weight=None)
    return ReachingConfig(distance=distance, distance_training=6.0, max_trials=150,
                          follow_tolerance=0.03)


def quick_blocks() -> list[TrainingBlock]:
    """The reduced training task of ``--quick`` (eight one-movement blocks)."""
    target = np.array([QUICK_TARGET], dtype=float)
    blocks = [TrainingBlock(index=i + 1, start=np.array(s, dtype=float), targets=target)
              for i, s in enumerate(QUICK_STARTS)]
    return blocks + blocks


def _length(path) -> float:
    """Length (m) of a polyline."""
    return float(np.hypot(*np.diff(np.asarray(path, dtype=float), axis=0).T).sum())


def _complex_trajectories(rng, quick: bool):
    n_random = 4 if quick else 10
    while True:  # random points, kept where the readout was trained (|x| <= 1 m)
        pts = random_points_trajectory(n_random, rng, workspace=COMPLEX_WORKSPACE)
        if np.all(np.abs(pts[:, 0]) <= 1.0):
            break
    circle = circular_trajectory((0.0, 1.15), 0.35, 5 if quick else 17, turns=1.0,
                                 end_radius=0.15)
    return pts, circle


def simulate(seed: int, quick: bool = False, config: ReachingConfig | None = None) -> dict:
    """Train and test one agent; return the raw arrays (every path, every trajectory).

    ``config`` defaults to :func:`quick_config` or ``ReachingConfig()``.

    Returns
    -------
    dict
        ``tests`` (list of follow results: ``points``, ``hand``, ``timeouts``, ...),
        ``complex`` (two follow results), ``report`` (TrainingReport), ``distance`` (the
        distance-training dict), ``experiment`` (the ReachingExperiment), ``follow_simulated_s``,
        ``follow_wall_s``, ``wall_s``.
    """
    start = time.perf_counter()
    if config is None:
        config = quick_config() if quick else ReachingConfig()
    exp = ReachingExperiment(config, seed=seed)
    distance = exp.train_distance()
    with progress(total=config.max_trials, desc=f"fig16 training (seed {seed})",
                  unit="trial") as bar:
        report = exp.train_policy(quick_blocks() if quick else None,
                                  progress=lambda s: bar.advance(simulated_s=s))
    rng = rng_for(seed, "fig16", "trajectories")
    tests = random_test_trajectories(4 if quick else 100, rng)
    complex_pts = _complex_trajectories(rng, quick)
    sim0, wall0 = exp.simulated_s, exp.wall_s
    with progress(total=len(tests) + 2, desc=f"fig16 following (seed {seed})",
                  unit="trajectory") as bar:
        complex_runs = []
        for pts in complex_pts:
            s0 = exp.simulated_s
            complex_runs.append(exp.follow(pts))
            bar.advance(simulated_s=exp.simulated_s - s0)
        runs = []
        for tr in tests:
            s0 = exp.simulated_s
            runs.append(exp.follow(tr))
            bar.advance(simulated_s=exp.simulated_s - s0)
    return {"tests": runs, "complex": complex_runs, "report": report, "distance": distance,
            "experiment": exp, "follow_simulated_s": exp.simulated_s - sim0,
            "follow_wall_s": exp.wall_s - wall0, "wall_s": time.perf_counter() - start}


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


def summarize(result: dict) -> dict:
    """Metrics of :func:`simulate`'s result (``fig16.json``)."""
    per = [trajectory_metrics(r) for r in result["tests"]]
    errors = np.array([p["error_pct"] for p in per])
    exp, report = result["experiment"], result["report"]
    return {
        "error_mean_pct": float(errors.mean()),
        "error_median_pct": float(np.median(errors)),
        "error_p95_pct": float(np.percentile(errors, 95)),
        "error_worst_pct": float(errors.max()),
        "error_mean_with_start_pct": float(np.mean([p["error_with_start_pct"] for p in per])),
        "worst_trajectory": int(np.argmax(errors)),
        "n_trajectories": len(per),
        "complex_errors_pct": [trajectory_metrics(r)["error_pct"] for r in result["complex"]],
        "complex_deviation_cm": [trajectory_metrics(r)["deviation_cm"]
                                 for r in result["complex"]],
        "complex_path_ratio": [trajectory_metrics(r)["path_ratio"] for r in result["complex"]],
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
        "policy_sign_agreement": exp.circuit.policy_agreement(),
        "follow_simulated_s": result["follow_simulated_s"],
    }


def timing(result: dict) -> dict:
    """Wall-clock measurements of :func:`simulate`'s result (``fig16.json``'s ``timing``)."""
    wall = result["follow_wall_s"]
    return {"follow_wall_s": wall, "wall_time_s": result["wall_s"],
            "real_time_factor": result["follow_simulated_s"] / wall if wall > 0 else None}


def _title(name: str, m: dict) -> str:
    return (f"{name}: error {m['error_pct']:.2f} %\n"
            f"deviation {m['deviation_cm']:.1f} cm, path ratio {m['path_ratio']:.2f}")


def plot(result: dict, metrics: dict):
    """The Fig 16 figure from :func:`simulate`'s result and :func:`summarize`'s metrics."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 9))
    for ax, r, name in zip(axes[0, :2], result["complex"], ("Trajectory 1 (random points)",
                                                          "Trajectory 2 (cone)")):
        plot_trajectory(r["points"], r["hand"], ax=ax)
        ax.set_title(_title(name, trajectory_metrics(r)), fontsize="medium")
    report = result["report"]
    plot_training_curve(report.successes, report.block_of_trial, ax=axes[0, 2])
    axes[0, 2].set_title(f"Training: {report.trials} trials"
                         f"{'' if report.converged else ' (not converged)'}")
    plot_trajectory(line_template(), ax=axes[1, 0])
    axes[1, 0].set_title("Template")
    first = result["tests"][0]
    plot_trajectory(first["points"], first["hand"], ax=axes[1, 1])
    axes[1, 1].set_title(_title("A random trajectory", trajectory_metrics(first)),
                         fontsize="medium")
    errors = np.array([trajectory_metrics(r)["error_pct"] for r in result["tests"]])
    plot_error_histogram(errors, ax=axes[1, 2])
    axes[1, 2].set_title(f"{metrics['n_trajectories']} random trajectories: deviation "
                         f"{metrics['polyline_deviation_cm_mean']:.1f} cm,\npath ratio "
                         f"{metrics['path_length_ratio_median']:.2f}, "
                         f"{100 * metrics['points_reached_fraction']:.0f} % reached",
                         fontsize="medium")
    fig.tight_layout()
    return fig


@reproduction("fig16", "Online reaching: complex trajectories and 100 random test trajectories",
              order=16, headline=(("error_mean_pct", "<="), "points_reached_fraction",
                                  "path_length_ratio_median", "polyline_deviation_cm_mean"))
def run(ctx) -> Outcome:
    """Reproduce Fig 16 (paper size, or ``ctx.quick``)."""
    result = simulate(ctx.seed, ctx.quick)
    metrics = summarize(result)
    fig = plot(result, metrics)
    exp, config = result["experiment"], result["experiment"].config
    arrays = {"errors": np.array([trajectory_metrics(r)["error_pct"] for r in result["tests"]]),
              "actor_weights": exp.circuit.actor_weights,
              "critic_weights": exp.circuit.critic_weights,
              "successes": np.asarray(result["report"].successes, dtype=float),
              "distance_prediction": result["distance"]["prediction"]}
    for k, r in enumerate(result["complex"]):
        arrays[f"complex{k + 1}_points"] = r["points"]
        arrays[f"complex{k + 1}_hand"] = r["hand"]
    for k, r in enumerate(result["tests"]):
        arrays[f"test{k}_points"] = r["points"]
        arrays[f"test{k}_hand"] = r["hand"]
    return Outcome(
        figure=fig, metrics=metrics,
        paper={"error_mean_pct": 2.0, "n_trajectories": 100},
        params={"gain_N_per_m": config.gain, "endpoint_damping_N_s_per_m": config.endpoint_damping,
                "train_tolerance_m": config.train_tolerance,
                "follow_tolerance_m": config.follow_tolerance,
                "follow_timeout_s": config.follow_timeout,
                "distance_training_s": config.distance_training,
                "liquid_shape": list(config.distance.liquid.shape), "target": ctx.target},
        arrays=arrays, timing=timing(result))
