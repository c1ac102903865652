"""The learning figures at their quick size, as CI runs them: fig11 (critic), fig15 (distance).

The paper-size runs are in tests/long/. Here the reduced runs must still show the effect each
figure is about, not just write files.
"""

import json

import numpy as np
import pytest

from spiking_obs.runner.export import read_spikes, validate_nwb
from spiking_obs.runner.reproduce import run_reproduction


def _run(id, tmp_path):
    """The quick run, exported to NWB (the file must be valid: the run pays only the export)."""
    paths = run_reproduction(id, tmp_path, seed=0, quick=True, target="numpy", export=("nwb",))
    assert {p.name for p in paths.values()} == {f"{id}.{e}" for e in ("png", "json", "npz", "nwb")}
    assert validate_nwb(paths["nwb"]) == []
    assert read_spikes(paths["nwb"])                 # the pathway's liquids, from the engine
    record = json.loads(paths["json"].read_text())
    assert record["quick"] is True and record["provenance"]["codegen_target"] == "numpy"
    return record, np.load(paths["npz"])


@pytest.mark.timeout(300)
def test_fig11_quick_shows_transfer_and_omission_dip(tmp_path):
    record, arrays = _run("fig11", tmp_path)
    m = record["metrics"]
    last_key = str(max(int(k) for k in m["critic_output_per_block"]))
    last = m["critic_output_per_block"][last_key]["mean"]
    reward_block = record["params"]["reward_block"]
    # after training it responds one block earlier, above half the reward (the first trial's
    # output, r + P with P = 0, is 1 at the reward block by construction: not tested)
    assert last[reward_block - 2] > 0.5
    assert m["trial_block3_exceeds_half_reward"]["n_reached"] >= 1
    # the burst at the reward shrinks; omitting the reward gives a dip
    d = m["delta_at_reward_per_trial"]["mean"]
    assert d[-1] < 0.6 * d[0]
    assert m["omission_delta_at_reward"]["mean"] < -0.2
    assert len(arrays.files) > 0


@pytest.mark.timeout(300)
def test_fig15_quick_readout_tracks_the_difference(tmp_path):
    record, _ = _run("fig15", tmp_path)
    m = record["metrics"]
    for axis in ("dx", "dy"):
        # 100 ms block averages track the true difference much better than chance (NRMSE 1)
        assert m[f"nrmse_100ms_{axis}"] < 0.5
        assert m[f"nrmse_100ms_{axis}"] <= m[f"nrmse_10ms_{axis}"] + 1e-9


@pytest.mark.cython
@pytest.mark.timeout(600)
def test_fig16_quick_trained_arm_follows_trajectories(tmp_path):
    """fig16 --quick trains the reduced task to convergence and follows random trajectories
    (Cython: ~70 s warm; numpy takes ~220 s)."""
    paths = run_reproduction("fig16", tmp_path, seed=0, quick=True, target="cython")
    record = json.loads(paths["json"].read_text())
    m = record["metrics"]
    # wall-clock numbers are timings, not metrics: metrics compare exactly between runs
    timing = {"wall_time_s", "real_time_factor", "follow_wall_s"}
    assert timing <= set(record["timing"]) and not timing & set(m)
    assert m["training_converged"] is True
    assert m["policy_sign_agreement"] >= 0.75
    # the paper's error metric (start point left out), and the numbers that keep it honest;
    # measured at this seed (rectified critic, greedy pass check): 1.30 %, 46 % reached (13 of
    # 28: the small readout's bias near the target), path ratio 1.46, 2.9 cm; seeds 1-4:
    # 0.61-1.12 %, 82-100 %, 1.25-1.40, 2.4-3.8 cm (docs/reaching.md)
    assert m["error_mean_pct"] < 1.5
    assert m["points_reached_fraction"] > 0.35
    assert m["path_length_ratio_median"] < 1.6
    assert m["polyline_deviation_cm_mean"] < 3.3
    # every test trajectory's points and hand path are stored, so the metrics can be recomputed
    from analysis.metrics.reaching import trajectory_metrics

    arrays = np.load(paths["npz"])
    runs = [{"points": arrays[f"test{i}_points"], "hand": arrays[f"test{i}_hand"], "timeouts": 0}
            for i in range(m["n_trajectories"])]
    ratios = [trajectory_metrics(r)["path_ratio"] for r in runs]
    assert np.median(ratios) == pytest.approx(m["path_length_ratio_median"])
