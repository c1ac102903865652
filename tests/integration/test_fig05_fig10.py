"""Figures 5 and 10 reproduce at quick size and record the primitive metrics."""

import json

import numpy as np
import pytest

from spiking_obs.runner.reproduce import run_reproduction


def _outputs(tmp_path, fig):
    paths = run_reproduction(fig, tmp_path, seed=0, quick=True, target="numpy")
    assert {p.name for p in paths.values()} == {f"{fig}.png", f"{fig}.json", f"{fig}.npz"}
    for p in paths.values():
        assert p.stat().st_size > 0
    return json.loads(paths["json"].read_text()), np.load(paths["npz"])


def test_fig05_writes_the_18_basis_fields(tmp_path):
    record, arrays = _outputs(tmp_path, "fig05")
    m = record["metrics"]
    assert (m["n_fields"], m["n_discrete"], m["n_rotational"]) == (18, 9, 9)
    assert m["discrete_convergent_fraction"] == 1.0
    assert m["rotational_max_radial_component"] < 1e-9
    # a discrete field peaks at |K Δ| e^(-ΔᵀWΔ) with Δ_j = 1/sqrt(2 W_jj) on each joint's axis:
    # with W = diag(0.168, 0.227), 0.672/sqrt(0.336) e^-0.5 = 0.70 and 0.908/sqrt(0.454) e^-0.5
    # = 0.82 N·m; the diagonal mixes both, so the maximum lies within [0.82, 0.70 + 0.82]
    assert 0.8 < m["max_abs_torque_discrete_Nm"] < 1.6
    assert arrays["torque"].shape[0] == 18 and arrays["torque"].shape[-1] == 2
    mags = np.linalg.norm(arrays["torque"], axis=-1)
    assert mags.max() == pytest.approx(
        max(m["max_abs_torque_discrete_Nm"], m["max_abs_torque_rotational_Nm"]))


def test_fig10_records_fit_and_movement_errors(tmp_path):
    record, arrays = _outputs(tmp_path, "fig10")
    m = record["metrics"]
    names = {"up", "down", "left", "right"}
    for key in ("angular_error_deg", "angular_error_deg_5x5", "movement_direction_error_deg",
                "error_deg_default_before", "error_deg_cv", "hand_direction_error_deg_before",
                "hand_direction_error_deg_cv", "hand_direction_error_deg_endpoint_viscosity"):
        assert set(m[key]) == names, key
    assert set(record["paper"]["angular_error_deg"]) == names
    assert m["search_best_is_default"]
    for name in names:
        # quick size, seeds 0-4: 0.49-0.74 deg (cross-validated 0.55-0.75; literal basis 6.1-7.6)
        assert m["angular_error_deg"][name] < 1.0
        assert abs(m["error_deg_cv"][name] - m["angular_error_deg"][name]) < 0.3
        assert m["error_deg_default_before"][name] > 4 * m["angular_error_deg"][name]
        assert m["angular_error_deg_5x5"][name] < m["angular_error_deg"][name]
        # the hand: 17-30 deg off on the default arm, 10-18 deg with the end-point damper
        assert m["movement_direction_error_deg"][name] < 40.0
        assert (m["hand_direction_error_deg_endpoint_viscosity"][name]
                < m["hand_direction_error_deg_cv"][name])
    # the hand rose under "up" in the snapshots
    hands = arrays["hands"]
    assert hands[-1, 1] - hands[0, 1] > 0.3
    assert arrays["alpha"].shape == (4, 18) and arrays["alpha_5x5"].shape == (4, 50)
    assert arrays["search_mean_deg"].min() == pytest.approx(
        np.mean(list(m["error_deg_cv"].values())))
