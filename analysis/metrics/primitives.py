"""Metrics of the motor-primitive experiments (Figs 5 and 10)."""

from __future__ import annotations

import numpy as np

from spiking_obs.motor.primitives import BasisFields, wrap_angle

__all__ = ["basis_field_metrics", "primitive_metrics"]


def basis_field_metrics(res: dict) -> dict:
    """Fig 5: the fields are what their kind says, measured on the drawn grid (a discrete field
    points towards its equilibrium, a rotational one has no radial component)."""
    basis, q, tau = res["basis"], res["q"], res["torque"]
    mags = np.linalg.norm(tau, axis=-1)
    d = np.moveaxis(wrap_angle(q[..., None, :] - basis.equilibria), -2, 0)
    radial = np.einsum("fabi,fabi->fab", tau, d)
    off_eq = np.linalg.norm(d, axis=-1) > 1e-9
    disc = np.array([k == "discrete" for k in basis.kinds])
    return {
        "n_fields": basis.n_fields,
        "n_discrete": int(disc.sum()),
        "n_rotational": int((~disc).sum()),
        "max_abs_torque_discrete_Nm": float(mags[disc].max()),
        "max_abs_torque_rotational_Nm": float(mags[~disc].max()),
        "discrete_convergent_fraction": float(np.mean(radial[disc][off_eq[disc]] < 0)),
        "rotational_max_radial_component": float(np.max(np.abs(radial[~disc]))),
    }


def _mean(errors: dict) -> dict:
    return {k: float(np.mean(v)) for k, v in errors.items()}


def _is_default(search) -> bool:
    """Did the search pick the documented defaults (box within 10 mrad, same width, no margin)?"""
    chosen, default = search.basis(), BasisFields()
    return bool(np.allclose(chosen.box, default.box, atol=0.01)
                and np.allclose(chosen.width, default.width)
                and search.best_row["margin_m"] == 0.0)


def primitive_metrics(res: dict) -> dict:
    """Fig 10: the fit error per primitive (mean angle between the fitted end-point force and the
    primitive's direction on held-out workspace points; paper §5.1) for the defaults
    (``angular_error_deg``), the search's cross-validated best (``error_deg_cv``) and the literal
    basis (``error_deg_default_before``); the direction error of the hand's movement under one
    primitive (``hand_direction_error_deg_*``)."""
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
