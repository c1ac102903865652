"""Fig 11 at the paper's size (3 seeds × 30 successful trials); marked long."""

import json

import pytest

from spiking_obs.runner.reproduce import run_reproduction


@pytest.mark.long
@pytest.mark.timeout(1800)
def test_fig11_paper_size(tmp_path):
    paths = run_reproduction("fig11", tmp_path, seed=0, quick=False, target="numpy")
    m = json.loads(paths["json"].read_text())["metrics"]
    snap = m["critic_output_per_block"]
    b3 = [snap[nt]["mean"][2] for nt in ("1", "10", "20", "30")]
    b2 = [snap[nt]["mean"][1] for nt in ("1", "10", "20", "30")]
    # first successful trial: the reward block only; then block 3 grows, then block 2
    assert snap["1"]["mean"][3] == pytest.approx(1.0, abs=0.05)
    assert b3[0] == pytest.approx(0.0, abs=1e-6) and b3[1] < b3[2] < b3[3]
    assert b2[1] < b2[2] < b2[3] and b2[3] < b3[3]
    t3 = m["trial_block3_exceeds_half_reward"]
    assert t3["n_reached"] == 3 and 5 <= t3["mean"] <= 25
    # the burst at the reward shrinks; omitting the predicted reward gives a dip
    d = m["delta_at_reward_per_trial"]["mean"]
    assert d[0] == pytest.approx(1.0, abs=0.05) and d[-1] < 0.5
    assert m["omission_delta_at_reward"]["mean"] < -0.3
    assert m["probe_prediction_before_reward_max"]["mean"] > 0.5
