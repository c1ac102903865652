"""The state-estimation figures (12-14) and the ventral stream run in quick mode and write their
three files, with metrics that say what the paper says."""

import json

import pytest

from spiking_obs.reproduce import run_reproduction


@pytest.mark.parametrize("fig_id", ["fig12", "fig13", "fig14", "visual"])
def test_reproduction_writes_three_files(fig_id, tmp_path):
    paths = run_reproduction(fig_id, tmp_path, quick=True, target="numpy")
    for kind in ("png", "json", "npz"):
        assert paths[kind].exists() and paths[kind].stat().st_size > 0
    record = json.loads(paths["json"].read_text())
    m = record["metrics"]
    if fig_id == "fig12":
        assert m["rmse_m"] < 0.05
    elif fig_id == "fig13":
        errs = [m[f"rmse_heldout_m_sigma_{s}"] for s in ("0.001", "0.005", "0.01")]
        assert errs == sorted(errs)
    elif fig_id == "fig14":
        # larger maps quantise finer; more noise never helps agreement
        assert m["quantization_error_m_144"] < m["quantization_error_m_25"]
        assert m["label_agreement_25_sigma_0.05"] < m["label_agreement_25_sigma_0.001"]
    else:
        assert m["accuracy"] > 2 * m["chance"]
