"""Figures 5 and 10 reproduce at quick size and record the primitive metrics."""

import json

import numpy as np
import pytest

from spiking_obs.reproduce import run_reproduction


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
    assert 0 < m["max_abs_torque_discrete_Nm"] < 1.0
    assert arrays["torque"].shape[0] == 18 and arrays["torque"].shape[-1] == 2
    mags = np.linalg.norm(arrays["torque"], axis=-1)
    assert mags.max() == pytest.approx(
        max(m["max_abs_torque_discrete_Nm"], m["max_abs_torque_rotational_Nm"]))


def test_fig10_records_fit_and_movement_errors(tmp_path):
    record, arrays = _outputs(tmp_path, "fig10")
    m = record["metrics"]
    names = {"up", "down", "left", "right"}
    for key in ("angular_error_deg", "angular_error_deg_5x5", "movement_direction_error_deg"):
        assert set(m[key]) == names
    assert set(record["paper"]["angular_error_deg"]) == names
    for name in names:
        assert m["angular_error_deg"][name] < 12.0
        assert m["angular_error_deg_5x5"][name] < m["angular_error_deg"][name]
        assert m["movement_direction_error_deg"][name] < 40.0
    # the hand rose under "up" in the snapshots
    hands = arrays["hands"]
    assert hands[-1, 1] - hands[0, 1] > 0.3
    assert arrays["alpha"].shape == (4, 18) and arrays["alpha_5x5"].shape == (4, 50)
