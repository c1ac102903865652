"""Metrics of the reward-pathway experiment (Fig 11): means and spreads (s.d.) over seeds."""

from __future__ import annotations

import numpy as np

__all__ = ["critic_metrics"]


def _first_trial_above(values: np.ndarray, level: float):
    above = np.nonzero(values > level)[0]
    return int(above[0]) + 1 if above.size else None


def critic_metrics(results: list[dict], snapshots, reward_block: int, reward: float = 1.0) -> dict:
    """The critic's output per block at the snapshots, δ at the reward block per trial, the first
    trial at which the two blocks before the reward exceed half the reward, the omission dip,
    the prediction before the reward, the readouts' worst R², each critic's probe prediction."""
    b = reward_block - 1
    out = {}
    snap = {}
    for nt in snapshots:
        vals = np.array([r["output"][nt - 1] for r in results])
        snap[str(nt)] = {"mean": vals.mean(0), "sd": vals.std(0)}
    out["critic_output_per_block"] = snap
    d_rew = np.array([r["delta"][:, b] for r in results])
    out["delta_at_reward_per_trial"] = {"mean": d_rew.mean(0), "sd": d_rew.std(0)}
    for blk in (reward_block - 1, reward_block - 2):
        if blk < 1:
            continue
        trials = [_first_trial_above(r["output"][:, blk - 1], 0.5 * reward) for r in results]
        ok = [x for x in trials if x is not None]
        out[f"trial_block{blk}_exceeds_half_reward"] = {
            "per_seed": trials, "mean": float(np.mean(ok)) if ok else None,
            "sd": float(np.std(ok)) if ok else None, "n_reached": len(ok)}
    dip = np.array([r["omit_delta"][b] for r in results])
    kept = np.array([r["probe_delta"][b] for r in results])
    out["omission_delta_at_reward"] = {"mean": float(dip.mean()), "sd": float(dip.std())}
    out["probe_delta_at_reward"] = {"mean": float(kept.mean()), "sd": float(kept.std())}
    pre = np.array([r["probe_prediction"][:b].max() for r in results])
    out["probe_prediction_before_reward_max"] = {"mean": float(pre.mean()),
                                                 "sd": float(pre.std())}
    out["readout_r2_min"] = float(min(r["readout_r2"].min() for r in results))
    # P1–P3 differ in their discount: after training, each one's probe prediction per block
    per = np.array([r["probe_prediction_per_critic"] for r in results])
    out["probe_prediction_per_critic"] = {"mean": per.mean(0), "sd": per.std(0)}
    return out
