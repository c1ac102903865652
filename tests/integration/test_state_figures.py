"""The state-estimation figures (12-14) and the ventral stream run in quick mode and write their
three files, with metrics that say what the paper says."""

import json

import numpy as np
import pytest

from spiking_obs.runner.export import read_spikes, validate_nwb
from spiking_obs.runner.reproduce import run_reproduction


@pytest.mark.parametrize("fig_id", ["fig12", "fig13", "fig14", "visual"])
def test_reproduction_writes_three_files(fig_id, tmp_path):
    paths = run_reproduction(fig_id, tmp_path, quick=True, target="numpy", export=("nwb",))
    for kind in ("png", "json", "npz"):
        assert paths[kind].exists() and paths[kind].stat().st_size > 0
    if fig_id == "visual":   # the one spiking figure here: its liquid, in a valid NWB file
        assert validate_nwb(paths["nwb"]) == [] and read_spikes(paths["nwb"])
    else:                    # no spiking network, nothing to export
        assert "nwb" not in paths
    record = json.loads(paths["json"].read_text())
    m = record["metrics"]
    if fig_id == "fig12":
        assert m["rmse_m"] < 0.05
    elif fig_id == "fig13":
        # One noisy view per sample cannot be denoised: the error is at least the noise's own
        # sqrt(2)·σ (2-D), plus the network's approximation error (~1 cm at quick size, seed 0).
        # Below σ = 0.005 m the approximation error dominates, so only the largest σ must give the
        # largest error (independent seeds per σ: training noise differs between models).
        sigmas = (0.001, 0.005, 0.01)
        errs = [m[f"rmse_heldout_m_sigma_{s:g}"] for s in sigmas]
        for sigma, err in zip(sigmas, errs):
            assert 0.9 * np.sqrt(2) * sigma < err < np.sqrt(2) * sigma + 0.02
        assert errs[-1] == max(errs)
    elif fig_id == "fig14":
        # larger maps quantise finer; more noise never helps agreement
        assert m["quantization_error_m_144"] < m["quantization_error_m_25"]
        assert m["label_agreement_25_sigma_0.05"] < m["label_agreement_25_sigma_0.001"]
    else:
        # while shown: 0.90-0.975 over 8 networks at this size (test_visual); here 12 test images
        assert m["accuracy"] >= 0.8
        assert m["accuracy_liquid_after_offset"] > m["accuracy_raw_after_offset"]
