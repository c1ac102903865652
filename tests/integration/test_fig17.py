"""fig17: the metrics contract on known arrays (default suite) and the quick reproduction (long)."""

import json

import numpy as np
import pytest

from analysis.experiments.higher_order import OBJECT_TARGETS, START
from analysis.figures import fig17
from spiking_obs.motor.force import HigherOrderForce, demonstrate
from spiking_obs.motor.primitives import fit_primitives

CONTRACT = ("readout_nrmse", "free_running_nrmse", "final_fraction",
            "planner_f0_error_N", "planner_decay_error_per_s",
            "planner_f0_error_N_shuffled", "planner_decay_error_per_s_shuffled",
            "dorsal_nrmse", "dorsal_nrmse_raw_grid", "dorsal_nrmse_shuffled",
            "free_running_nrmse_by_start", "free_running_nrmse_worst", "planner_f0_r2",
            "planner_decay_r2", "planner_f0_r2_shuffled", "planner_decay_r2_shuffled",
            "dorsal_error_N", "dorsal_error_N_raw_grid", "dorsal_error_N_shuffled",
            "dorsal_error_N_grid_trains", "liquid_rate_hz")

#: The planner's readouts beside the paper's MLP: the state sequence, and the two controls
#: without the liquid (the SOM label sequence itself, the SOM input trains), each with its
#: shuffled control; ``simulate`` reports them when it has the labels (docs/higher_order.md §5).
PLANNER_CONTROLS = tuple(f"planner_{kind}_{p}_r2{tag}" for kind in ("sequence", "labels", "input")
                         for p in ("f0", "decay") for tag in ("", "_shuffled"))


def _fake_result():
    """Arrays of the shape analysis.experiments.higher_order.simulate returns, with known
    errors."""
    rng = np.random.default_rng(0)
    desired = np.array([0.8 * np.exp(-0.4 * np.arange(10)), 0.5 * np.exp(-0.3 * np.arange(10))])
    prims = fit_primitives(rng=rng, n_samples=400, n_test=50)
    demos = [demonstrate(prims, START, OBJECT_TARGETS[1],
                         HigherOrderForce(8.0, 3.0, d)) for d in ("up", "left")]
    truth2 = np.array([[8.0, 3.0], [12.0, 2.0]])
    vec = np.array([[0.0, 8.0], [-8.0, 0.0]])
    return dict(
        desired=desired, forced=desired + 0.01, free=desired * 0.5,
        free_drive=desired.repeat(10, 1),
        test_forces=np.array([[16.0, 4.0], [10.0, 3.0]]),
        raster_i=np.array([0, 130]), raster_t=np.array([0.1, 0.2]), attractor_start=0,
        attractor_size=125,
        planner_truth=truth2, planner_estimate=truth2 + [1.0, -0.5],
        planner_estimate_shuffled=truth2 + [3.0, 1.0],
        dorsal_truth=vec, dorsal_estimate=vec + [1.0, 0.0], dorsal_estimate_raw_grid=vec * 0.5,
        dorsal_estimate_grid_trains=vec + [0.0, 2.0],
        dorsal_estimate_shuffled=np.zeros((2, 2)), demos=demos,
        liquid_rates=np.array([[20.0, 0.9], [15.0, 0.8], [30.0, 1.0]]),
        straight={-1: demonstrate(prims, START, OBJECT_TARGETS[1], HigherOrderForce(0.0, 1.0, "up"))})


def test_summarize_contract_and_values():
    r = _fake_result()
    m = fig17.summarize(r)
    assert set(CONTRACT) <= set(m)
    json.dumps(m)
    assert m["readout_nrmse"] == pytest.approx(0.01 / np.std(r["desired"]))
    assert m["final_fraction"] == pytest.approx(np.mean(r["desired"][:, -1] / r["desired"][:, 0]))
    assert m["planner_f0_error_N"] == pytest.approx(1.0)
    assert m["planner_decay_error_per_s_shuffled"] == pytest.approx(1.0)
    assert m["dorsal_error_N"] == pytest.approx(1.0)
    assert m["dorsal_error_N_shuffled"] == pytest.approx(8.0)
    assert m["dorsal_error_N_grid_trains"] == pytest.approx(2.0)
    # per start: the second start's free run is half its desired force
    half = 0.5 * r["desired"][1]
    assert m["free_running_nrmse_by_start"][1] == pytest.approx(
        np.sqrt(np.mean(half ** 2)) / np.std(r["desired"][1]))
    assert m["free_running_nrmse_worst"] == max(m["free_running_nrmse_by_start"])
    # R²: 1 − SSE/SST over the two estimates (F0 off by 1 N, spread ±2 N)
    assert m["planner_f0_r2"] == pytest.approx(1 - 2 * 1.0 / 8.0)
    assert m["planner_decay_r2_shuffled"] == pytest.approx(1 - 2 * 1.0 / 0.5)
    assert m["liquid_rate_hz"] == {"attractor": 20.0, "planner": 15.0, "dorsal": 30.0}
    fig = fig17.plot(r)
    assert len(fig.axes) >= 7


@pytest.mark.long
def test_fig17_quick_reproduction(tmp_path):
    from spiking_obs.runner.reproduce import run_reproduction

    run_reproduction("fig17", tmp_path, seed=0, quick=True)
    m = json.loads((tmp_path / "fig17.json").read_text())
    metrics = m.get("metrics", m)
    # quick, seeds 0-2 (docs/higher_order.md §5): readout 0.04-0.09, worst free-running start
    # 0.26-0.32, attractor / planner 26-31 / 23-26 Hz; at Fig 17's loop gain 0.9 (issue #24 §4),
    # quick seed 0, runtime: readout 0.07, worst start 0.26, planner F0 / decay R² 0.24 / 0.46,
    # dorsal whole-path readout 6.3 N against shuffled 10.1 N
    assert metrics["readout_nrmse"] < 0.2
    assert metrics["free_running_nrmse_worst"] < 0.5
    assert max(metrics["liquid_rate_hz"][k] for k in ("attractor", "planner")) < 60.0
    assert metrics["dorsal_error_N"] < metrics["dorsal_error_N_shuffled"]
    # the planner (issue #24 §4), quick seeds 0-2: F0 R² 0.23, 0.64, 0.27 and decay 0.48, 0.42,
    # 0.31 (runtime; standalone 0.49, 0.67, 0.33 and 0.60, 0.29, 0.43); shuffled at most -0.12
    # and -0.22 on either engine: a readout of shuffled targets fails
    assert metrics["planner_f0_r2"] > 0.1 and metrics["planner_decay_r2"] > 0.15
    assert (tmp_path / "fig17.png").exists() and (tmp_path / "fig17.npz").exists()


@pytest.mark.long
def test_fig17_paper_size_attractor_and_rates(tmp_path):
    """Paper size, seed 0 (docs/higher_order.md §5): readout 0.13, worst free-running start 0.42
    at loop gain 1; at Fig 17's gain 0.9 (issue #24 §4) standalone seeds 0-4 0.23-0.32 (seed 0
    0.25; runtime seed 4 0.25, planner F0 R² 0.71), attractor / planner 24 / 21 Hz; the planner's MLP
    (issue #24 §4) F0 R² 0.75 and decay 0.88 (runtime; standalone seeds 0-4 at least 0.73 and
    0.77), shuffled -0.15 and -0.40 (at most 0.05 over seeds 0-4: a shuffled readout fails)."""
    from spiking_obs.runner.reproduce import run_reproduction

    run_reproduction("fig17", tmp_path, seed=0, quick=False)
    metrics = json.loads((tmp_path / "fig17.json").read_text())["metrics"]
    assert metrics["readout_nrmse"] < 0.25
    assert metrics["free_running_nrmse_worst"] < 0.4
    assert max(metrics["liquid_rate_hz"][k] for k in ("attractor", "planner")) < 60.0
    assert metrics["planner_sequence_decay_r2"] > metrics["planner_sequence_decay_r2_shuffled"]
    assert metrics["planner_f0_r2"] > 0.6 and metrics["planner_decay_r2"] > 0.6
    assert max(metrics["planner_f0_r2_shuffled"], metrics["planner_decay_r2_shuffled"]) < 0.2
    # the dorsal whole-path readout, cross-validated (issue #24 §4; standalone seeds 0-4:
    # 4.05-4.95 N against shuffled 12.2-14.8 N, ratio 0.30-0.40)
    assert metrics["dorsal_error_N"] < 0.55 * metrics["dorsal_error_N_shuffled"]
