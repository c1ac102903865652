"""Metrics of the observational-learning experiment (Figs 18–20; docs/observation.md).

Pure functions of recorded arrays, so anyone can recompute the figures' metrics from their npz
files.

Label space
-----------
The symbolic map (:class:`circuits.state_estimation.SymbolicMap`) is a ``side × side`` grid of
nodes; label ``l`` is node ``(row, col) = divmod(l, side)``. The SSE is measured in this grid:
the distance between two labels is the Euclidean distance between their nodes in **node
spacings** (the map's "units"). Why the grid and not metres: the agent compares covert and
perceived *labels* — it has no metric position of the demonstrator's hand beyond them — and the
map is topographic, so neighbouring nodes hold neighbouring hand positions and the grid distance
grows with the spatial distance.
"""

from __future__ import annotations

import numpy as np

from analysis.metrics.higher_order import block_nrmse
from circuits.higher_order import fit_planner_sequence_readout
from circuits.state_estimation import label_agreement
from spiking_obs.config import check_int, check_number
from spiking_obs.errors import ConfigError

__all__ = ["learning_summary", "execution_summary", "condition_summary",
           "demonstration_metrics", "object_metrics", "direction_metrics", "label_grid",
           "sse_per_trial", "trials_to_converge", "convergence_bound", "baseline_rule_fraction",
           "CONTROLS", "SETTLED", "GRID_BEST", "control_metrics", "label_agreement",
           "path_distance_cm", "executed_deviation_cm", "perceived_deviation_cm",
           "max_displacement_m", "attractor_metrics", "attractor_force_nrmse", "READOUT",
           "readout_cv_r2"]


def label_grid(labels, side: int) -> np.ndarray:
    """Grid coordinates ``(row, col)`` (node spacings, float, shape ``(..., 2)``) of labels.

    Raises
    ------
    ConfigError
        A label outside ``range(side²)`` or a non-integer label.
    """
    side = check_int("label_grid", "side", side, minimum=1)
    lab = np.asarray(labels)
    if lab.size and (not np.issubdtype(lab.dtype, np.integer)
                     or lab.min() < 0 or lab.max() >= side * side):
        raise ConfigError(f"label_grid: labels must be integers in [0, {side * side}), got "
                          f"{lab.dtype} values in [{lab.min()}, {lab.max()}]")
    row, col = np.divmod(lab, side)
    return np.stack([row, col], axis=-1).astype(float)


def sse_per_trial(covert, perceived, side: int, samples_per_block: int = 10) -> np.ndarray:
    """Sum of squared label deviations of each trial (node spacings²).

    ``SSE = Σ_b (1/n) Σ_{t ∈ block b} ‖g(c_t) − g(p_t)‖²``: over the trial's 100 ms blocks ``b``
    (``n = samples_per_block`` control periods of 10 ms each), the block's mean squared grid
    distance between the covert label ``c_t`` and the perceived label ``p_t`` (:func:`label_grid`),
    summed over blocks. A 1500 ms trial has 15 blocks; one label off by one node over a whole
    block adds 1.

    Parameters
    ----------
    covert, perceived : array_like of int, shape (..., T)
        Labels at every control period; the last axis is time, ``T`` a multiple of
        ``samples_per_block``; leading axes (trials) are kept.
    side : int
        The map's side (9 for 81 labels).
    samples_per_block : int
        Control periods per block (10: 100 ms blocks of 10 ms periods).

    Returns
    -------
    ndarray, shape (...)
    """
    c, p = np.asarray(covert), np.asarray(perceived)
    if c.shape != p.shape or c.ndim == 0:
        raise ConfigError(f"sse_per_trial: covert and perceived must have the same shape (..., T), "
                          f"got {c.shape} and {p.shape}")
    n = check_int("sse_per_trial", "samples_per_block", samples_per_block, minimum=1)
    if c.shape[-1] % n or c.shape[-1] == 0:
        raise ConfigError(f"sse_per_trial: the time axis ({c.shape[-1]} samples) must be a "
                          f"non-zero multiple of samples_per_block={n}")
    d2 = np.sum((label_grid(c, side) - label_grid(p, side)) ** 2, axis=-1)
    blocks = d2.reshape(d2.shape[:-1] + (-1, n)).mean(axis=-1)
    return blocks.sum(axis=-1)


def convergence_bound(floor: float, relative: float = 0.1, absolute: float = 0.1) -> float:
    """The SSE a converged learner stays under: ``floor`` plus ``relative`` of it or
    ``absolute`` node spacings², whichever is larger (docs/observation.md)."""
    floor = check_number("convergence_bound", "floor", floor, low=0.0)
    return floor + max(check_number("convergence_bound", "relative", relative, low=0.0) * floor,
                       check_number("convergence_bound", "absolute", absolute, low=0.0))


def trials_to_converge(sse, floor: float, relative: float = 0.1,
                       absolute: float = 0.1) -> int | None:
    """First trial (1-based) after which the SSE stays within :func:`convergence_bound` of
    ``floor`` (``sse_grid_min``: the lowest covert SSE on a grid of the parameters); ``None``
    when the last trial is not within it (the learner did not converge in the trials run).

    The result is the smallest ``k`` with ``s_j ≤ floor + max(relative · floor, absolute)``
    for every ``j ≥ k``. An SSE below the floor counts as within it (the grid is finite).
    """
    s = np.asarray(sse, dtype=float).reshape(-1)
    if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ConfigError(f"trials_to_converge: expected a non-empty sequence of finite SSEs >= 0, "
                          f"got {s.tolist()}")
    # SSEs are sums of block means (tenths of node spacings²): compare past rounding
    outside = np.flatnonzero(s > convergence_bound(floor, relative, absolute) + 1e-9)
    if outside.size and outside[-1] == s.size - 1:
        return None
    return int(outside[-1] + 2) if outside.size else 1


def path_distance_cm(path, reference) -> float:
    """Mean distance (cm) between two hand paths sampled at the same times ((T, 2) m each)."""
    a, b = np.asarray(path, dtype=float), np.asarray(reference, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2 or a.shape[0] == 0:
        raise ConfigError(f"path_distance_cm: expected two (T, 2) paths in metres on one time "
                          f"base, got shapes {a.shape} and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ConfigError("path_distance_cm: paths must be finite")
    return float(100.0 * np.linalg.norm(a - b, axis=1).mean())


def executed_deviation_cm(executed, demonstrated) -> float:
    """``executed_deviation_cm``: mean distance (cm) of the executed from the demonstrated hand
    positions at the same times (:func:`path_distance_cm`)."""
    return path_distance_cm(executed, demonstrated)


def perceived_deviation_cm(perceived, demonstrated) -> float:
    """``perceived_deviation_cm``: mean distance (cm) of the agent's egocentric estimate of the
    demonstrator's hand from the demonstrated positions at the same times."""
    return path_distance_cm(perceived, demonstrated)


def max_displacement_m(hand) -> float:
    """``arm_max_displacement_m``: the largest distance (m) of the hand from its first recorded
    position; exactly 0 for an arm that did not move.

    ``hand`` has shape (..., T, 2), in metres (several trials may be stacked; all are compared
    with the very first position).
    """
    h = np.asarray(hand, dtype=float)
    if h.ndim < 2 or h.shape[-1] != 2 or h.shape[-2] == 0 or not np.all(np.isfinite(h)):
        raise ConfigError(f"max_displacement_m: expected finite hand positions of shape "
                          f"(..., T, 2) m, got {h.shape}")
    flat = h.reshape(-1, 2)
    return float(np.max(np.linalg.norm(flat - flat[0], axis=1)))


def demonstration_metrics(result, side: int,
                          samples_per_block: int = 10) -> dict:
    """The per-demonstration metrics of Figs 18/19 (names as in the figures' json)."""
    sse = np.asarray(result.sse, dtype=float)
    final_covert = result.covert_labels[-1]
    return {
        "perceived_deviation_cm": perceived_deviation_cm(result.perceived, result.demonstrated),
        "label_agreement": label_agreement(final_covert, result.perceived_labels),
        "sse_first": float(sse[0]),
        "sse_last": float(sse[-1]),
        "sse_ratio": float(sse[0] / sse[-1]) if sse[-1] > 0 else float("inf"),
        "arm_max_displacement_m": plant_displacement_m(result),
        "executed_deviation_cm": executed_deviation_cm(result.executed, result.demonstrated),
        "baseline_deviation_cm": executed_deviation_cm(result.baseline, result.demonstrated),
        "f0_demonstrated": result.demonstrated_force.f0,
        "decay_demonstrated": result.demonstrated_force.decay,
        "direction_demonstrated": result.demonstrated_force.direction,
        "f0_learned": result.learned_force.f0,
        "decay_learned": result.learned_force.decay,
        "direction_learned": result.learned_force.direction,
        "direction_source": result.direction_source,
        "direction_probes": result.direction_probes,
        "direction_dorsal": result.direction_dorsal,
        "object_label_true": int(result.object_label),
        "object_label_seen": (None if result.object_label_seen is None
                              else int(result.object_label_seen)),
        "dorsal_force_estimate_N": (None if result.dorsal_estimate is None
                                    else [float(v) for v in result.dorsal_estimate]),
        "sse_check": float(sse_per_trial(final_covert, result.perceived_labels, side,
                                         samples_per_block)),
        **_control_values(result, side, samples_per_block),
    }


#: The controls and the convergence of every demonstration (issue 21; docs/observation.md): in
#: fig18.json, fig19.json and fig20.json, per demonstration and mean.
CONTROLS = ("prior_only_deviation_cm", "f0_error_n", "decay_error_per_s", "prior_f0_error_n",
            "prior_decay_error_per_s", "sse_true_parameters", "sse_grid_min",
            "trials_to_converge")

#: The planner's settled parameters (after its last step) beside those it executes
#: (``PlannerLearnerConfig.executes``): their errors and their execution's deviation; ``None``
#: for a learner without them (``learner="lm"``).
SETTLED = ("settled_f0_error_n", "settled_decay_error_per_s", "settled_executed_deviation_cm")

#: What the covert SSE itself can tell (an analysis ceiling, not a learner): over the grid
#: points a converged learner could hold (SSE within :func:`convergence_bound` of the grid's
#: minimum; the SSE is a sum of block means, so many points tie), the mean parameter errors
#: (``grid_best_*``) and their share of the grid (``grid_best_fraction``); and the errors of the
#: grid point nearest the demonstrated parameters (``grid_nearest_*``: what the grid's spacing
#: alone costs). ``None`` without a grid.
GRID_BEST = ("grid_best_f0_error_n", "grid_best_decay_error_per_s", "grid_best_fraction",
             "grid_nearest_f0_error_n", "grid_nearest_decay_error_per_s")


#: What the planner's readout can tell from the agent's own rehearsals (an analysis ceiling on
#: the learner's side, beside :data:`GRID_BEST` on the labels' side): the cross-validated R² of
#: its ridge readout on the training rehearsals, per target (the start force ``F0`` and the
#: impulse ``F0 / decay``, as the readout is asked for them), and the same with the targets
#: shuffled (a readout that tells nothing scores ≤ 0); ``readout_cv_r2_labels_*``: the same of a
#: ridge readout of the rehearsals' covert label sequences themselves over the planner's
#: window (no liquid: what the liquid could at best pass on); ``readout_cv_r2_input_*``: of
#: their Poisson input trains to the liquid (the labels as the liquid receives them, before
#: it). ``None`` for a learner without the readout (``learner="lm"``). :func:`readout_cv_r2`.
READOUT = tuple(f"readout_cv_r2{kind}_{target}{tag}" for kind in ("", "_labels", "_input")
                for tag in ("", "_shuffled") for target in ("f0", "impulse"))


def readout_cv_r2(features, targets, alpha: float, rng, n_folds: int = 4,
                  name: str = "readout_cv_r2") -> dict:
    """The cross-validated R² of a ridge readout (the planner's sequence readout,
    :func:`circuits.higher_order.fit_planner_sequence_readout`, penalty ``alpha``) of the
    rehearsals it was trained on: each rehearsal predicted by a readout fitted on the other
    folds (``n_folds`` contiguous folds, default 4: the rehearsals' parameters are independent
    draws, so their order carries nothing). ``features`` ``(n, n_features)``, ``targets``
    ``(n, 2)`` (normalised ``F0``, impulse); ``rng`` shuffles the targets for the control.
    Returns ``{name}_f0``, ``{name}_impulse`` and their ``_shuffled`` (:data:`READOUT`); a
    target of zero variance has R² ``None``."""
    x, y = np.asarray(features, float), np.asarray(targets, float)
    n_folds = check_int("readout_cv_r2", "n_folds", n_folds, minimum=2)
    if x.ndim != 2 or y.shape != (len(x), 2) or len(x) < n_folds:
        raise ConfigError(f"readout_cv_r2: expected features (n, n_features) and targets (n, 2) "
                          f"with n >= n_folds = {n_folds}, got {x.shape} and {y.shape}")
    folds = np.array_split(np.arange(len(x)), n_folds)

    def r2(t):
        pred = np.empty_like(t)
        for fold in folds:
            train = np.setdiff1d(np.arange(len(x)), fold)
            pred[fold] = fit_planner_sequence_readout(x[train], t[train], alpha).predict(x[fold])
        total = np.sum((t - t.mean(axis=0)) ** 2, axis=0)
        return [None if v == 0 else float(1.0 - e / v)
                for e, v in zip(np.sum((t - pred) ** 2, axis=0), total)]

    out = {}
    for tag, t in (("", y), ("_shuffled", y[rng.permutation(len(y))])):
        out.update(zip((f"{name}_f0{tag}", f"{name}_impulse{tag}"), r2(t)))
    return out


def plant_displacement_m(result) -> float:
    """``arm_max_displacement_m``: the largest distance (m) of the executing plant's hand, read
    from its state before and after every covert run of the observation phase, from the first
    (:func:`max_displacement_m`); exactly 0 for a plant that did not move."""
    return max_displacement_m(result.plant_hand)


def _control_values(result, side: int, samples_per_block: int) -> dict:
    """The controls of one demonstration: the prior executed, the parameter errors of the
    learned and of the prior parameters, the SSE of the true parameters and the lowest SSE of
    the grid, and the trials to converge to it (``None`` where the result lacks a reference)."""
    true, learned, prior = result.demonstrated_force, result.learned_force, result.prior_force
    out = {
        "prior_only_deviation_cm": executed_deviation_cm(result.prior_only, result.demonstrated),
        "f0_error_n": abs(learned.f0 - true.f0),
        "decay_error_per_s": abs(learned.decay - true.decay),
        "prior_f0_error_n": abs(prior.f0 - true.f0),
        "prior_decay_error_per_s": abs(prior.decay - true.decay),
        "sse_true_parameters": None, "sse_true_parameters_true_hand": None,
        "sse_grid_min": None, "trials_to_converge": None,
        "settled_f0_error_n": None, "settled_decay_error_per_s": None,
        "settled_executed_deviation_cm": None,
    } | dict.fromkeys(GRID_BEST) | dict.fromkeys(READOUT) | (result.readout_cv_r2 or {})
    settled = result.settled_force
    if settled is not None:
        path = result.executed_settled
        out["settled_f0_error_n"] = abs(settled.f0 - true.f0)
        out["settled_decay_error_per_s"] = abs(settled.decay - true.decay)
        out["settled_executed_deviation_cm"] = executed_deviation_cm(
            result.executed if path is None else path, result.demonstrated)
    if result.reference_labels is not None:
        ref = result.reference_labels
        out["sse_true_parameters"] = float(sse_per_trial(ref, result.perceived_labels, side,
                                                         samples_per_block))
        out["sse_true_parameters_true_hand"] = float(sse_per_trial(
            ref, result.true_hand_labels, side, samples_per_block))
    if result.sse_grid is not None:
        floor = float(np.min(result.sse_grid))
        out["sse_grid_min"] = floor
        out["trials_to_converge"] = trials_to_converge(result.sse, floor)
        if result.grid_f0 is not None and result.grid_decay is not None:
            out.update(_grid_errors(result.sse_grid, result.grid_f0, result.grid_decay, true))
    return out


def _grid_errors(sse_grid, grid_f0, grid_decay, true) -> dict:
    """:data:`GRID_BEST` of one demonstration: the mean errors of the grid points within
    :func:`convergence_bound` of the grid's lowest SSE and the errors of the point nearest the
    demonstrated parameters ``true``, per parameter."""
    f0, decay = np.asarray(grid_f0, float), np.asarray(grid_decay, float)
    sse = np.asarray(sse_grid, float)
    i, j = np.nonzero(sse <= convergence_bound(float(sse.min())) + 1e-9)
    return {"grid_best_f0_error_n": float(np.mean(np.abs(f0[i] - true.f0))),
            "grid_best_decay_error_per_s": float(np.mean(np.abs(decay[j] - true.decay))),
            "grid_best_fraction": float(i.size / sse.size),
            "grid_nearest_f0_error_n": float(np.min(np.abs(f0 - true.f0))),
            "grid_nearest_decay_error_per_s": float(np.min(np.abs(decay - true.decay)))}


def _mean_sd(values) -> tuple[float | None, float | None]:
    v = np.array([x for x in values if x is not None], dtype=float)
    if not v.size:
        return None, None
    return float(v.mean()), (float(v.std(ddof=1)) if v.size > 1 else 0.0)


def control_metrics(results, samples_per_block: int = 10) -> dict:
    """The controls (:data:`CONTROLS`, :data:`SETTLED`, :data:`GRID_BEST`, :data:`READOUT`) over
    ``results[s][i]``: per name the mean, ``_sd`` and ``_per_seed_demo``;
    ``converged_fraction`` (demonstrations whose
    ``trials_to_converge`` is not ``None``), ``sse_last_to_grid_min`` (mean of the
    per-demonstration ratios, and its maximum), ``executed_to_prior_only`` (mean executed / mean
    prior-only deviation) and the parameter errors relative to the prior's
    (``f0_error_to_prior``, ``settled_f0_error_to_prior``, ``grid_best_f0_error_to_prior`` and
    the decay's: ratios of the means); the parameters themselves per seed and demonstration
    (:func:`_parameters`)."""
    per = [[_control_values(r, r.side, samples_per_block) | {
        "executed_deviation_cm": executed_deviation_cm(r.executed, r.demonstrated),
        "sse_last": float(r.sse[-1])} for r in runs] for runs in results]
    flat = [m for runs in per for m in runs]
    out = {}
    for k in CONTROLS + SETTLED + GRID_BEST + READOUT + ("sse_true_parameters_true_hand",):
        out[k], out[f"{k}_sd"] = _mean_sd(m[k] for m in flat)
        out[f"{k}_per_seed_demo"] = [[m[k] for m in runs] for runs in per]
    out["converged_fraction"] = float(np.mean([m["trials_to_converge"] is not None
                                               for m in flat]))
    ratios = [m["sse_last"] / m["sse_grid_min"] for m in flat
              if m["sse_grid_min"] is not None and m["sse_grid_min"] > 0]
    out["sse_last_to_grid_min"] = float(np.mean(ratios)) if ratios else None
    out["sse_last_to_grid_min_max"] = float(np.max(ratios)) if ratios else None
    ex = np.mean([m["executed_deviation_cm"] for m in flat])
    out["executed_to_prior_only"] = float(ex / out["prior_only_deviation_cm"])
    out.update(_parameters(results))
    settled = out["settled_executed_deviation_cm"]
    out["settled_executed_to_prior_only"] = (None if settled is None else
                                             float(settled / out["prior_only_deviation_cm"]))
    for name, err, prior in (("f0", "f0_error_n", "prior_f0_error_n"),
                             ("decay", "decay_error_per_s", "prior_decay_error_per_s"),
                             ("settled_f0", "settled_f0_error_n", "prior_f0_error_n"),
                             ("settled_decay", "settled_decay_error_per_s",
                              "prior_decay_error_per_s"),
                             ("grid_best_f0", "grid_best_f0_error_n", "prior_f0_error_n"),
                             ("grid_best_decay", "grid_best_decay_error_per_s",
                              "prior_decay_error_per_s")):
        out[f"{name}_error_to_prior"] = (float(out[err] / out[prior])
                                         if out[err] is not None and out[prior] else None)
    return out


def _parameters(results) -> dict:
    """Per seed and demonstration, the demonstrated, learned (executed), settled and prior
    ``(F0, decay)``: ``f0_<who>_per_seed_demo`` (N), ``decay_<who>_per_seed_demo`` (1/s);
    ``None`` where a result lacks them (no settled parameters with ``learner="lm"``)."""
    out = {}
    for who in ("demonstrated", "learned", "settled", "prior"):
        forces = [[getattr(r, f"{who}_force") for r in runs] for runs in results]
        for name in ("f0", "decay"):
            out[f"{name}_{who}_per_seed_demo"] = [
                [None if f is None else float(getattr(f, name)) for f in runs] for runs in forces]
    return out


def attractor_force_nrmse(result, samples_per_block: int = 10) -> float | None:
    """``attractor_force_nrmse`` of one demonstration: the attractor's readout force that its
    execution applied (``result.executed_force``, N per control period) against the analytic
    force of the learned parameters at the same times, ``F0 exp(−decay t)``
    (:func:`analysis.metrics.higher_order.block_nrmse`: per 100 ms block, as Fig 17);
    ``None`` for a result executed without the attractor."""
    f = result.executed_force
    if f is None:
        return None
    t = f.dt * np.arange(len(f.magnitudes))
    return block_nrmse(result.learned_force.magnitude(t), f.magnitudes, samples_per_block)


def attractor_metrics(results) -> dict:
    """The attractor force of execution over ``results[s][i]`` (fig19.json, fig20.json):
    ``attractor_force_nrmse`` (:func:`attractor_force_nrmse`), ``executed_deviation_cm_analytic``
    (the same execution with the analytic force: the reference), each as the mean, ``_sd`` and
    ``_per_seed_demo``, and ``executed_to_analytic`` (mean executed deviation with the
    attractor's force over the mean with the analytic force). ``None`` where the runs were
    executed without the attractor."""
    per = [[{"attractor_force_nrmse": attractor_force_nrmse(r),
             "executed_deviation_cm_analytic": (
                 None if r.executed_analytic is None
                 else executed_deviation_cm(r.executed_analytic, r.demonstrated)),
             "executed_deviation_cm": executed_deviation_cm(r.executed, r.demonstrated)}
            for r in runs] for runs in results]
    flat = [m for runs in per for m in runs]
    out = {}
    for k in ("attractor_force_nrmse", "executed_deviation_cm_analytic"):
        out[k], out[f"{k}_sd"] = _mean_sd(m[k] for m in flat)
        out[f"{k}_per_seed_demo"] = [[m[k] for m in runs] for runs in per]
    ana = out["executed_deviation_cm_analytic"]
    out["executed_to_analytic"] = (
        None if not ana else float(np.mean([m["executed_deviation_cm"] for m in flat]) / ana))
    return out


def object_metrics(results) -> dict:
    """The ventral stream's recognition of the demonstrations' objects over
    ``results[seed][demo]``: ``object_label_agreement`` (the fraction whose seen class is the
    true one) and the classes per seed and demonstration."""
    flat = [r for runs in results for r in runs]
    seen = [r.object_label if r.object_label_seen is None else r.object_label_seen for r in flat]
    return {
        "object_label_agreement": float(np.mean([k == r.object_label
                                                 for k, r in zip(seen, flat)])),
        "object_label_true_per_seed_demo": [[int(r.object_label) for r in runs]
                                            for runs in results],
        "object_label_seen_per_seed_demo": [[None if r.object_label_seen is None
                                             else int(r.object_label_seen) for r in runs]
                                            for runs in results],
    }


def direction_metrics(results) -> dict:
    """Where the direction came from and how often each source was right, over
    ``results[seed][demo]`` (fig19.json): per seed and demonstration the demonstrated direction,
    the dorsal stream's (``None``: ambiguous or not used), the probes' and the one taken
    (``direction_source``); fractions over all demonstrations (the dorsal one's over those it
    decided)."""
    flat = [r for runs in results for r in runs]
    truth = [r.demonstrated_force.direction for r in flat]
    dorsal = [r.direction_dorsal for r in flat]
    decided = [(d, t) for d, t in zip(dorsal, truth) if d is not None]
    per = (lambda f: [[f(r) for r in runs] for runs in results])
    return {
        "direction_demonstrated_per_seed_demo": per(lambda r: r.demonstrated_force.direction),
        "direction_source_per_seed_demo": per(lambda r: r.direction_source),
        "direction_dorsal_per_seed_demo": per(lambda r: r.direction_dorsal),
        "direction_probes_per_seed_demo": per(lambda r: r.direction_probes),
        "direction_from_dorsal_fraction": float(np.mean(
            [r.direction_source == "dorsal" for r in flat])),
        "direction_dorsal_correct_fraction": (float(np.mean([d == t for d, t in decided]))
                                              if decided else None),
        "direction_probes_correct_fraction": float(np.mean(
            [r.direction_probes == t for r, t in zip(flat, truth)])),
        "direction_correct_fraction": float(np.mean(
            [r.learned_force.direction == t for r, t in zip(flat, truth)])),
    }


def learning_summary(results, side: int = 9, samples_per_block: int = 10) -> dict:
    """Mean (and sd, per-demo lists) over seeds and demonstrations ``results[s][i]`` of the
    observation metrics (fig18.json), for a map of ``side`` x ``side`` labels, with the controls
    (:func:`control_metrics`)."""
    flat = [r for runs in results for r in runs]
    per = [demonstration_metrics(r, side, samples_per_block) for r in flat]
    sse = np.array([r.sse for r in flat])
    out = {}
    for k in ("perceived_deviation_cm", "label_agreement", "sse_first", "sse_last"):
        v = np.array([m[k] for m in per], dtype=float)
        out[k] = float(v.mean())
        out[f"{k}_sd"] = float(v.std(ddof=1)) if len(v) > 1 else 0.0
        out[f"{k}_per_demo"] = v.tolist()
    out.update(control_metrics(results, samples_per_block))
    converged = [m["trials_to_converge"] for m in per if m["trials_to_converge"] is not None]
    out["trials_to_converge_max"] = int(max(converged)) if converged else None
    out["sse_per_trial"] = sse.mean(axis=0).tolist()
    out["sse_ratio"] = float(sse[:, 0].mean() / sse[:, -1].mean())
    # the fall the demonstrated parameters' own SSE would give, and a perfect perceiver's
    out["sse_ratio_true_parameters"] = float(sse[:, 0].mean() / out["sse_true_parameters"])
    out["sse_ratio_true_hand"] = float(sse[:, 0].mean() / out["sse_true_parameters_true_hand"])
    out["arm_max_displacement_m"] = float(max(m["arm_max_displacement_m"] for m in per))
    out["plant_unchanged"] = bool(all(r.plant_unchanged for r in flat))
    out["direction_correct_fraction"] = float(np.mean(
        [m["direction_learned"] == m["direction_demonstrated"] for m in per]))
    out["n_rehearsals"] = int(max(r.n_rehearsals for r in flat))
    out["n_runs"] = len(flat)
    out.update(object_metrics(results))
    return out


def execution_summary(results) -> dict:
    """``executed_deviation_cm`` and ``baseline_deviation_cm`` per demonstration and mean; where
    the direction came from (:func:`direction_metrics`)."""
    ex = np.array([[executed_deviation_cm(r.executed, r.demonstrated) for r in runs]
                   for runs in results])
    base = np.array([[executed_deviation_cm(r.baseline, r.demonstrated) for r in runs]
                     for runs in results])
    sd = (lambda v: float(v.std(ddof=1)) if v.size > 1 else 0.0)
    return {
        "executed_deviation_cm": float(ex.mean()),
        "executed_deviation_cm_sd": sd(ex),
        "baseline_deviation_cm": float(base.mean()),
        "baseline_deviation_cm_sd": sd(base),
        "executed_deviation_cm_per_demo": ex.mean(axis=0).tolist(),
        "baseline_deviation_cm_per_demo": base.mean(axis=0).tolist(),
        "executed_deviation_cm_per_seed_demo": ex.tolist(),
        "baseline_deviation_cm_per_seed_demo": base.tolist(),
        "ratio_executed_to_baseline_max": float((ex / base).max()),
        "within_half_baseline_fraction": float(np.mean(ex <= 0.5 * base)),
        "baseline_rule_fraction": baseline_rule_fraction(ex, base),
        **control_metrics(results),
        **attractor_metrics(results),
        **direction_metrics(results),
        **object_metrics(results),
    }


def baseline_rule_fraction(executed, baseline, bend_cm: float = 2.0) -> float:
    """The fraction of demonstrations that meet the baseline rule (issue 21): executed ≤ ½
    baseline where the baseline (straight) deviation is ≥ ``bend_cm``, executed ≤ baseline
    where it is under (a small bend leaves little to halve)."""
    ex, base = np.asarray(executed, float), np.asarray(baseline, float)
    ok = np.where(base >= bend_cm, ex <= 0.5 * base, ex <= base)
    return float(np.mean(ok))


def _deviations(results, path: str = "executed"):
    return np.array([[executed_deviation_cm(getattr(r, path), r.demonstrated) for r in runs]
                     for runs in results])


def condition_summary(conditions, noises, map_sizes, reference) -> dict:
    """The executed deviation (cm) per perception noise ``("noise", s)`` and map size
    ``("map", n)`` condition of ``conditions``, the baseline's, and whether it grows with s;
    the controls (:func:`control_metrics`) and the attractor's force (:func:`attractor_metrics`)
    of the ``reference`` results (Fig 20: σ = 0.05, 81 labels, Figs 18/19's condition), and the
    prior-only deviation and converged fraction per condition."""
    controls = {key: control_metrics(res) for key, res in conditions.items()}
    by_noise = {s: _deviations(conditions[("noise", s)]) for s in noises}
    by_map = {n: _deviations(conditions[("map", n)]) for n in map_sizes}
    base = _deviations(conditions[("noise", noises[0])], "baseline")
    return {
        "executed_deviation_cm_by_noise": {str(s): float(v.mean()) for s, v in by_noise.items()},
        "executed_deviation_cm_by_noise_sd": {str(s): float(v.std()) for s, v in by_noise.items()},
        "executed_deviation_cm_by_map": {str(n): float(v.mean()) for n, v in by_map.items()},
        "executed_deviation_cm_by_map_sd": {str(n): float(v.std()) for n, v in by_map.items()},
        "baseline_deviation_cm": float(base.mean()),
        "noise_monotone": bool(np.all(np.diff([by_noise[s].mean() for s in noises]) > 0)),
        **{f"{k}_by_{kind}": {str(v): controls[(kind, v)][k] for v in values}
           for k in ("prior_only_deviation_cm", "converged_fraction", "f0_error_n",
                     "decay_error_per_s")
           for kind, values in (("noise", noises), ("map", map_sizes))},
        **control_metrics(reference),
        **attractor_metrics(reference),
    }
