"""Fig. 15: the hand/object distance LSM after training (paper §5.4, docs/model.md §7).

A 200-neuron liquid (:mod:`circuits.distance`) receives the hand and target positions as analog
currents; a ridge readout of its state (10 ms samples) learns ``target - hand`` per axis. The readout
is trained on reach-like signals (targets jumping across the workspace, the hand following them),
then shown on 5.5 s of held-out signals: the inputs (top), the readout at 10 ms resolution
(middle) and its 100 ms average against the true difference (bottom). Beside the offline fit
(the ridge weights applied to the recorded liquid states) the figure shows what the Brian2
readout units themselves output when the held-out signals are played again through the network
with the fitted weights installed (a ``StateMonitor`` of their ``out``, low-passed by their
20 ms membrane, so it lags the offline fit).

Metrics: NRMSE of the 10 ms and 100 ms outputs on the held-out 5.5 s, per axis, offline and of the
Brian2 readout units (``nrmse_brian2_10ms_*``, ``nrmse_brian2_100ms_*``); RMSE in cm; RMSE of the
Brian2 readout near the target (distance < 10 cm), which sets how precisely the arm can stop on a
point.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from brian2 import ms

from analysis.experiments.reaching import HELD_OUT_S, ReachingExperiment
from circuits.distance import DistanceConfig
from circuits.reaching import ReachingConfig
from spiking_obs.substrate.readouts import block_average, nrmse
from spiking_obs.runner.reproduce import Outcome, reproduction



@reproduction("fig15", "Hand/object distance LSM: readout of target - hand", order=15,
              headline=("nrmse_10ms_dx", "nrmse_10ms_dy", "nrmse_100ms_dx", "nrmse_100ms_dy"))
def run(ctx):
    train_s = 8.0 if ctx.quick else 40.0
    # the equal-weight fit (the LSM's subtraction as the paper measures it); the reaching
    # circuit weights the near-target samples instead (DistanceConfig.near_weight)
    config = ReachingConfig(distance=DistanceConfig(near_weight=None), distance_training=train_s)
    session = ReachingExperiment(config, seed=ctx.seed)
    data = session.train_distance()
    n = data["n_train"]
    hand, target = data["hand"][n:], data["target"][n:]
    pred = data["prediction"][n:]
    # sample k of the state has seen the positions written at sample k - 1
    truth = (target - hand)[:-1]
    pred = pred[1:]
    t = (np.arange(len(truth)) * 10 + 10) * ms
    err10 = np.atleast_1d(nrmse(truth, pred))
    err100 = np.atleast_1d(nrmse(block_average(truth, drop_partial=True), block_average(pred, drop_partial=True)))
    rmse_cm = 100 * np.sqrt(np.mean((truth - pred) ** 2, axis=0))
    online = session.replay_distance(hand, target)[1:]    # what the Brian2 readout units output
    err10_b = np.atleast_1d(nrmse(truth, online))
    err100_b = np.atleast_1d(nrmse(block_average(truth, drop_partial=True), block_average(online, drop_partial=True)))
    near = np.hypot(*truth.T) < 0.1
    near_cm = 100 * np.sqrt(np.mean((truth - online)[near] ** 2, axis=0)) if near.any() \
        else np.full(2, np.nan)

    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    ts = np.asarray(t / ms)
    for j, axis in enumerate("xy"):
        ax = axes[0, j]
        ax.plot(ts, hand[1:, j], label=f"hand {axis}")
        ax.plot(ts, target[1:, j], label=f"target {axis}")
        ax.set_ylabel(f"{axis} position (m)")
        ax.legend(fontsize="small")
        ax.set_title(f"inputs ({axis})")
        ax = axes[1, j]
        ax.plot(ts, pred[:, j], color="0.5", linewidth=0.8, label="offline fit (10 ms)")
        ax.plot(ts, online[:, j], color="C1", linewidth=0.8, label="Brian2 readout unit")
        ax.plot(ts, truth[:, j], "k--", linewidth=1, label="target - hand")
        ax.set_ylabel(f"d{axis} (m)")
        ax.legend(fontsize="small")
        ax.set_title(f"readout, 10 ms: NRMSE {err10[j]:.2f} (Brian2 unit {err10_b[j]:.2f})")
        ax = axes[2, j]
        tb = block_average(ts, drop_partial=True)
        ax.plot(tb, block_average(pred[:, j], drop_partial=True), "o-", color="C0", markersize=3,
                label="readout (100 ms average)")
        ax.plot(tb, block_average(truth[:, j], drop_partial=True), "ks--", markersize=3, label="target - hand")
        ax.set_ylabel(f"d{axis} (m)")
        ax.set_xlabel("Time (ms)")
        ax.legend(fontsize="small")
        ax.set_title(f"100 ms average: NRMSE {err100[j]:.2f}")
    fig.tight_layout()
    metrics = {
        "nrmse_10ms_dx": float(err10[0]), "nrmse_10ms_dy": float(err10[1]),
        "nrmse_100ms_dx": float(err100[0]), "nrmse_100ms_dy": float(err100[1]),
        "nrmse_brian2_10ms_dx": float(err10_b[0]), "nrmse_brian2_10ms_dy": float(err10_b[1]),
        "nrmse_brian2_100ms_dx": float(err100_b[0]), "nrmse_brian2_100ms_dy": float(err100_b[1]),
        "rmse_10ms_cm": rmse_cm.tolist(),
        "online_rmse_near_target_cm": np.asarray(near_cm).tolist(),
        "training_s": train_s, "held_out_s": HELD_OUT_S,
        "neurons": session.distance.n_neurons,
    }
    return Outcome(
        figure=fig, metrics=metrics,
        paper={"claim": "the LSM can learn to calculate with high accuracy the distance (§5.4)"},
        params={"liquid_shape": list(session.config.distance.liquid.shape),
                "input_gain": session.config.distance.input_gain,
                "input_fraction": session.config.distance.input_fraction,
                "ridge_alpha": session.config.distance.ridge_alpha},
        arrays={"t_ms": ts, "hand": hand[1:], "target": target[1:], "truth": truth,
                "readout_10ms": pred, "readout_brian2": online})
