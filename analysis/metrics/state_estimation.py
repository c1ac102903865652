"""Metrics of the state-estimation experiments (Figs 12–14): RMSE (m), quantisation, agreement."""

from __future__ import annotations

import numpy as np

from circuits.state_estimation import label_agreement

__all__ = ["rmse", "forward_model_metrics", "observation_metrics", "symbolic_map_metrics"]


def rmse(a, b) -> float:
    """Root mean squared distance (m) between two arrays of positions ``(..., 2)``."""
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=-1))))


def forward_model_metrics(res: dict) -> dict:
    """Fig 12: RMSE over every held-out sample and over the end points."""
    test, predicted = res["test"], res["predicted"]
    return {"rmse_m": rmse(predicted, test.xy), "rmse_endpoints_m": rmse(predicted[:, -1],
                                                                         test.xy[:, -1]),
            "n_train_movements": res["sizes"].n_train, "n_test_movements": res["sizes"].n_test,
            "n_train_samples": int(res["train"].flat_q().shape[0])}


def observation_metrics(res: dict) -> dict:
    """Fig 13: RMSE of the perceived demonstration and of held-out reaches per σ; does the
    held-out error grow with σ?"""
    out, truth = {}, res["test"].flat_xy()
    for sigma in res["levels"]:
        out[f"rmse_demo_m_sigma_{sigma:g}"] = rmse(res["perceived"][sigma], res["demonstrated"])
        out[f"rmse_heldout_m_sigma_{sigma:g}"] = rmse(res["heldout"][sigma], truth)
    errs = [out[f"rmse_heldout_m_sigma_{s:g}"] for s in res["levels"]]
    out["error_grows_with_noise"] = bool(np.all(np.diff(errs) > 0))
    return out


def symbolic_map_metrics(res: dict) -> dict:
    """Fig 14: each map's quantisation error (m) on held-out reaches and its execution /
    observation label agreement per σ."""
    out = {}
    for n_labels, som in res["maps"].items():
        out[f"quantization_error_m_{n_labels}"] = som.quantization_error(res["executed"])
        exec_labels = som.label(res["executed"])
        for sigma in res["levels"]:
            out[f"label_agreement_{n_labels}_sigma_{sigma:g}"] = label_agreement(
                exec_labels, som.label(res["observed"][sigma]))
    return out
