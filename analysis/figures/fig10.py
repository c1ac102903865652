"""Fig. 10: the "up" primitive as fitted by least squares (eq 8), and the arm moving under it.

Experiment (:func:`simulate_fig10`): the cross-validated search of the basis' interpretations
(:func:`spiking_obs.motor.primitives.search_basis`: field width, equilibrium grid, fit domain), the fit of
the default basis (the search's choice) beside the basis read literally (equilibria on the whole
torus, ``W`` = :data:`~spiking_obs.motor.primitives.WIDTH_LITERAL`, the defaults before the search), a
denser 5×5 grid and the literal joint-space domain; then the hand driven by one primitive at a time
from rest, on the default arm and on an arm with end-point viscosity.

Figure: top, the end-point force field over the workspace (left) and the torque field over joint
space (right; grey dots: the held-out configurations; the box: where the equilibria lie); bottom,
three snapshots of the arm driven by "up" alone.

Metrics: the fit error per primitive (mean angle between the fitted end-point force and the
primitive's direction on held-out workspace points; paper §5.1), for the defaults
(``angular_error_deg``), the cross-validated estimate of the search's best candidate
(``error_deg_cv``) and the literal basis (``error_deg_default_before``); the direction error of the
hand's actual movement under one primitive (``hand_direction_error_deg_cv`` for the defaults,
``..._before`` for the literal basis).
"""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

from analysis.plots.fields import (joint_grid, plot_arm_snapshots, plot_force_field, plot_joint_box,
                             plot_torque_field)
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import (TORUS, WIDTH_LITERAL, BasisFields, SamplingDomain, drive_arm,
                                    fit_primitives, movement_direction_errors, search_basis)
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "START_HAND", "ENDPOINT_DAMPING", "experiment_sizes", "simulate_fig10",
           "summarize", "plot_fig10", "run"]

PAPER = {"angular_error_deg": {"up": 2.0, "down": 5.0, "left": 7.0, "right": 2.0}}
START_HAND = (0.8, 0.4)
"""Where the hand starts in the snapshots (m), low in the workspace so "up" has room."""
ENDPOINT_DAMPING = 6.0
"""End-point viscosity (N·s/m) of the second arm the hand-direction error is measured on."""
SNAPSHOT_ACTIVATION = 3.0
"""Activation of "up" in the snapshots (~3 N)."""
MOVE_DURATION = 0.3
"""Seconds of driving from rest for the hand-direction error."""


def experiment_sizes(quick: bool) -> dict:
    """Fit / held-out points, search points and movement starts of the full and quick runs."""
    if quick:
        return dict(n_fit=600, n_test=600, n_search=1200, n_starts=8, snapshot_s=1.2)
    return dict(n_fit=4000, n_test=4000, n_search=3000, n_starts=60, snapshot_s=1.2)


def _mean(errors: dict) -> dict:
    return {k: float(np.mean(v)) for k, v in errors.items()}


def simulate_fig10(ctx_rng, sizes: dict) -> dict:
    """Run the search, the fits and the movements.

    Parameters
    ----------
    ctx_rng : callable
        ``ctx_rng(*key) -> numpy.random.Generator`` (the experiment's :meth:`rng`).
    sizes : dict
        From :func:`experiment_sizes`.
    """
    arm = TwoLinkArm()
    domain = SamplingDomain()
    n_fit, n_test = sizes["n_fit"], sizes["n_test"]
    search = search_basis(arm, rng=ctx_rng("search"), n_samples=sizes["n_search"])

    def fit(basis, dom=domain, key="fit"):
        return fit_primitives(arm, basis, dom, n_samples=n_fit, n_test=n_test,
                              rng=ctx_rng(key, basis.grid))

    prims = fit(BasisFields())
    before = fit(BasisFields(box=TORUS, width=WIDTH_LITERAL), key="before")
    dense = fit(BasisFields(grid=5))
    joint = fit(BasisFields(box=TORUS, width=WIDTH_LITERAL), SamplingDomain(kind="joint"),
                key="joint")
    starts = domain.sample(arm, sizes["n_starts"], ctx_rng("starts"))
    viscous = TwoLinkArm(endpoint_damping=ENDPOINT_DAMPING)
    moves = {name: movement_direction_errors(p, starts, duration=MOVE_DURATION)
             for name, p in (("cv", prims), ("before", before),
                             ("viscous", dataclasses.replace(prims, arm=viscous)))}

    q0 = arm.inverse_kinematics(START_HAND)
    t, ys = drive_arm(prims, np.r_[q0, 0.0, 0.0], [SNAPSHOT_ACTIVATION, 0, 0, 0],
                      duration=sizes["snapshot_s"])
    elbows, hands = arm.joint_positions(ys[:, :2])
    return dict(arm=arm, domain=domain, search=search, prims=prims, before=before, dense=dense,
                joint=joint, starts=starts, moves=moves, t=t, states=ys, elbows=elbows,
                hands=hands)


def _is_default(search) -> bool:
    """Did the search pick the documented defaults (box within 10 mrad, same width, no margin)?"""
    chosen, default = search.basis(), BasisFields()
    return bool(np.allclose(chosen.box, default.box, atol=0.01)
                and np.allclose(chosen.width, default.width)
                and search.best_row["margin_m"] == 0.0)


def summarize(res: dict) -> dict:
    """The metrics of one :func:`simulate_fig10` result."""
    prims, search = res["prims"], res["search"]
    err = prims.angular_error_deg()
    dense = res["dense"].angular_error_deg()
    best = search.best_row
    move = res["moves"]
    return {
        "angular_error_deg": err,
        "angular_error_deg_mean": float(np.mean(list(err.values()))),
        "angular_error_deg_5x5": dense,
        "angular_error_deg_5x5_mean": float(np.mean(list(dense.values()))),
        "angular_error_deg_joint_domain": res["joint"].angular_error_deg(),
        "error_deg_default_before": res["before"].angular_error_deg(),
        "error_deg_cv": best["error_deg"],
        "error_deg_cv_sd": best["error_deg_sd"],
        "search_best": {k: best[k] for k in ("layout", "width_scale", "margin_m")},
        "search_best_is_default": _is_default(search),
        "movement_direction_error_deg": _mean(move["cv"]),
        "movement_direction_error_deg_max": {k: float(np.max(v)) for k, v in move["cv"].items()},
        "hand_direction_error_deg_cv": _mean(move["cv"]),
        "hand_direction_error_deg_before": _mean(move["before"]),
        "hand_direction_error_deg_endpoint_viscosity": _mean(move["viscous"]),
        "snapshot_hand_displacement_m": (res["hands"][-1] - res["hands"][0]).tolist(),
        "n_fields": prims.basis.n_fields,
        "n_fields_dense": res["dense"].basis.n_fields,
    }


def _workspace_grid(domain, spacing):
    ws = domain.workspace
    xs = np.arange(-ws.r_max, ws.r_max + 1e-9, spacing)
    ys = np.arange(ws.y_min, ws.r_max + 1e-9, spacing)
    xy = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    return xy[ws.contains(xy)]


def plot_fig10(res: dict, metrics: dict, quick: bool):
    """The figure, and the drawn force and torque fields (for the arrays)."""
    arm, prims = res["arm"], res["prims"]
    fig = plt.figure(figsize=(12, 9), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.15, 1], hspace=0.05)
    ax_f, ax_t = top.subplots(1, 2)
    xy = _workspace_grid(res["domain"], 0.15 if quick else 0.12)
    force = prims.force_field("up", arm.inverse_kinematics(xy))
    plot_force_field(xy, force, ax=ax_f, color="tab:blue", scale=18, width=0.004)
    ax_f.plot(0, 0, "ks")
    before = metrics["error_deg_default_before"]["up"]
    err = metrics["angular_error_deg"]["up"]
    ax_f.set_title(f"'up' end-point force field: mean error {err:.1f}° (literal basis {before:.1f}°)")
    qg = joint_grid(17 if quick else 25)
    tau = prims.torque_field("up", qg)
    ax_t.plot(prims.test_q[:, 1], prims.test_q[:, 0], ".", color="0.8", ms=2, zorder=0)
    plot_torque_field(qg, tau, ax=ax_t, normalise=True, colour_by_magnitude=True, cmap="viridis",
                      scale=30, width=0.004)
    plot_joint_box(prims.basis.box, ax=ax_t, color="tab:red", lw=1)
    c = prims.basis.centres
    ax_t.plot(c[:, 1], c[:, 0], "o", color="tab:red", ms=4)
    ax_t.set_xlim(-np.pi, np.pi)
    ax_t.set_ylim(-np.pi, np.pi)
    ax_t.set_title("'up' torque field (direction; colour |τ| in N·m; red: equilibria)")
    top.colorbar(ax_t.collections[-1], ax=ax_t, label="|τ| (N·m)", shrink=0.8)

    t, elbows, hands = res["t"], res["elbows"], res["hands"]
    snaps = bottom.subplots(1, 3, sharex=True, sharey=True)
    for ax, k in zip(snaps, np.linspace(0, len(t) - 1, 4).astype(int)[1:]):
        shown = np.linspace(0, k, 4).astype(int)
        plot_arm_snapshots(elbows[shown], hands[shown], ax=ax, path=False)
        ax.plot(hands[: k + 1, 0], hands[: k + 1, 1], color="tab:red", lw=1, ls="--")
        ax.set_title(f"t = {t[k]:.2f} s")
        ax.set_xlim(-0.6, 2.0)
        ax.set_ylim(-0.3, 2.0)
    hd = metrics["hand_direction_error_deg_cv"]["up"]
    hv = metrics["hand_direction_error_deg_endpoint_viscosity"]["up"]
    bottom.suptitle(f"arm driven by 'up' alone (activation {SNAPSHOT_ACTIVATION:g}); mean "
                    f"hand-direction error {hd:.1f}° over {len(res['starts'])} starts "
                    f"({hv:.1f}° with end-point viscosity {ENDPOINT_DAMPING:g} N·s/m)")
    return fig, {"force_xy": xy, "force_up": force, "torque_q": qg, "torque_up": tau}


@reproduction("fig10", "The 'up' primitive: force field, torque field and arm movement", order=10,
              headline=[(f"angular_error_deg.{d}", "<=") for d in ("up", "down", "left", "right")])
def run(ctx) -> Outcome:
    """Reproduce Fig 10 (paper size, or ``ctx.quick``)."""
    sizes = experiment_sizes(ctx.quick)
    res = simulate_fig10(ctx.rng, sizes)
    metrics = summarize(res)
    fig, drawn = plot_fig10(res, metrics, ctx.quick)
    prims, domain = res["prims"], res["domain"]
    params = {
        **sizes, "movement_duration_s": MOVE_DURATION, "movement_activation": 1.0,
        "snapshot_activation": SNAPSHOT_ACTIVATION, "snapshot_start_hand_m": START_HAND,
        "domain": {"kind": domain.kind, "r_min": domain.workspace.r_min,
                   "r_max": domain.workspace.r_max, "y_min": domain.workspace.y_min,
                   "elbow_up": domain.elbow_up, "min_abs_sin_q2": domain.min_abs_sin_q2},
        "width": prims.basis.width, "box": prims.basis.box, "width_before": WIDTH_LITERAL,
        "box_before": TORUS, "damping": float(res["arm"].damping[0, 0]),
        "endpoint_damping_N_s_per_m": ENDPOINT_DAMPING,
    }
    rows = res["search"].rows
    arrays = {
        "alpha": prims.alpha, "alpha_5x5": res["dense"].alpha, "alpha_before": res["before"].alpha,
        "directions": prims.directions, **drawn, "test_q": prims.test_q, "t": res["t"],
        "states": res["states"], "elbows": res["elbows"], "hands": res["hands"],
        "starts": res["starts"],
        "search_layout": np.array([r["layout"] for r in rows]),
        "search_width_scale": np.array([r["width_scale"] for r in rows]),
        "search_margin_m": np.array([r["margin_m"] for r in rows]),
        "search_mean_deg": np.array([r["mean_deg"] for r in rows]),
        **{f"movement_error_{k}": v for k, v in res["moves"]["cv"].items()},
        **{f"movement_error_before_{k}": v for k, v in res["moves"]["before"].items()},
    }
    return Outcome(figure=fig, metrics=metrics, paper=PAPER, params=params, arrays=arrays)
