"""Observational learning at quick size through the planning liquid: the arm stays still, the
SSE falls, the executed path beats the straight reach, perception noise costs accuracy, the
planner's readout beats a shuffled control; fig18/fig19/fig20 write their contract (Cython
target: the planning liquid's copies are 4000 neurons; the cache makes later runs cheap)."""

import json

import numpy as np
import pytest

from analysis.experiments.observation import (SIZES, agent_parts, agent_state_estimation,
                                              demonstration_set, rehearsal_sets, run_set)
from analysis.metrics.observation import (demonstration_metrics, executed_deviation_cm,
                                          sse_per_trial)
from circuits.higher_order import fit_planner_sequence_readout
from circuits.observation import ObservationConfig, motor_torque
from spiking_obs.errors import ConfigError
from spiking_obs.runner.reproduce import run_reproduction

QUICK = SIZES.quick


pytestmark = pytest.mark.cython


@pytest.fixture(scope="module")
def quick_run():
    """The quick run of fig18/fig19 (seed 0, one demonstration, 4 trials), shared with them."""
    import brian2

    brian2.prefs.codegen.target = "cython"
    return run_set(0, QUICK)[0][0]


def test_observation_never_moves_the_real_arm(quick_run):
    r = quick_run
    start = demonstration_set(agent_parts(0, QUICK.n_reaches)[0], 1, 0)[0].states[0]
    # every recorded state of every observation trial is the start state, bit for bit
    assert r.arm_states.shape == (QUICK.n_trials, ObservationConfig().n_steps, 4)
    assert np.array_equal(r.arm_states, np.broadcast_to(start, r.arm_states.shape))
    assert demonstration_metrics(r, 9)["arm_max_displacement_m"] == 0.0
    # ... nor did any of the planner's training rehearsals
    assert r.n_rehearsals >= QUICK.n_rehearsals
    assert np.array_equal(r.rehearsal_arm_hand,
                          np.broadcast_to(r.rehearsal_arm_hand[0], r.rehearsal_arm_hand.shape))
    # ... while the internal arm did rehearse a reach (its hand estimate crossed the workspace)
    travel = np.linalg.norm(r.covert_hand[-1, -1] - r.covert_hand[-1, 0])
    assert travel > 0.5 * np.linalg.norm(r.demonstrated[-1] - r.demonstrated[0])


def test_sse_falls_over_a_quick_run(quick_run):
    r = quick_run
    # measured seeds 0–2: last / first 0.14, 0.13, 0.15 (seed 0: 17.0 → 2.3)
    assert r.sse[-1] < 0.4 * r.sse[0]
    assert r.learned_force.direction == r.demonstrated_force.direction
    # the learner's SSE is the metric's, recomputed from the labels
    assert sse_per_trial(r.covert_labels[-1], r.perceived_labels, 9) == pytest.approx(r.sse[-1])


def test_the_dorsal_stream_gives_the_direction(quick_run):
    """The dorsal readout, trained on the agent's own covert movements of trial 1, sees the
    demonstrated direction in the perceived demonstration (the probes are only its fallback)."""
    r = quick_run
    # measured quick agents, 8 demonstrations each: seeds 0, 2 8/8, seed 1 7/8 (one ambiguous,
    # 3.2 N < 5 N), none wrong; seed 0 here: (−0.2, 9.0) N, the true 20.2 N up
    assert r.direction_source == "dorsal"
    assert r.direction_dorsal == r.demonstrated_force.direction == r.direction_probes
    assert r.dorsal_estimate @ r.demonstrated_force.unit_vector > 5.0


def test_the_ventral_stream_names_the_object(quick_run):
    # the class the higher-order pathway received is the ventral stream's reading of a new
    # image of the demonstration's object (measured seeds 0–4, 40 new images each: 195 / 200
    # right; seed 0's first object read right in every run, seed 2's read as a cross here)
    assert quick_run.object_label_seen == quick_run.object_label


def test_execution_after_observation_beats_the_straight_reach(quick_run):
    executed = executed_deviation_cm(quick_run.executed, quick_run.demonstrated)
    baseline = executed_deviation_cm(quick_run.baseline, quick_run.demonstrated)
    # measured seeds 0–2: 2.33 / 11.09, 1.51 / 10.46, 1.29 / 11.95 cm
    assert executed < 0.5 * baseline


def test_more_perception_noise_gives_a_larger_deviation():
    seeds = (0, 1)     # two seeds keep the default suite within its budget; seed 2 in the note
    dev = {(seed, sd): executed_deviation_cm(r.executed, r.demonstrated)
           for seed in seeds for sd in (0.01, 0.3)
           for r in [run_set(seed, QUICK, noise_sd=sd)[0][0]]}
    gaps = np.array([dev[s, 0.3] - dev[s, 0.01] for s in seeds])
    # measured (cm): 0.58 → 8.65, 1.86 → 14.34 (gaps 8.1, 12.5); seed 2: 1.41 → 15.85 (14.4);
    # with 5 trials seed 0's gap was 5.9. Seed 0 at σ = 0.3 m: the dorsal stream still sees
    # `up` where the probes pick `right`, so its path is bent the right way
    assert np.all(gaps > 4.0)
    assert gaps.mean() > 8.0


def test_planner_readout_beats_a_shuffled_control(quick_run):
    """The planning liquid's readout, fitted on the agent's own rehearsals, estimates the start
    force and impulse of held-out rehearsals better than a readout fitted on shuffled targets."""
    features, targets = rehearsal_sets()[0]
    n_fit = 2 * len(targets) // 3
    err = {}
    for tag, y in (("fit", targets[:n_fit]),
                   ("shuffled", targets[:n_fit][np.random.default_rng(0).permutation(n_fit)])):
        readout = fit_planner_sequence_readout(features[:n_fit], y)
        err[tag] = np.abs(readout.predict(features[n_fit:]) - targets[n_fit:]).mean(axis=0)
    # measured (seed 0, 64 fitted, 32 held out; F0 / 40 N, J / 26.7 N·s): 0.107, 0.098 against
    # 0.253, 0.162 shuffled (ratios 0.42, 0.60)
    assert np.all(err["fit"] < 0.75 * err["shuffled"]), err


def test_lm_reference_learner_still_learns():
    r = run_set(0, QUICK, config=ObservationConfig(learner="lm"))[0][0]
    # measured seeds 0–2 (4 trials): SSE last / first 0.12, 0.12, 0.20; executed / baseline
    # 0.15, 0.22, 0.18
    assert r.sse[-1] < 0.5 * r.sse[0]
    assert executed_deviation_cm(r.executed, r.demonstrated) < 0.5 * executed_deviation_cm(
        r.baseline, r.demonstrated)


def test_fig18_fig19_quick_write_their_contract(quick_run, tmp_path):
    for fig in ("fig18", "fig19"):
        run_reproduction(fig, tmp_path, seed=0, quick=True, target="cython")
    m18 = json.loads((tmp_path / "fig18.json").read_text())["metrics"]
    for key in ("perceived_deviation_cm", "label_agreement", "sse_per_trial", "sse_first",
                "sse_last", "trials_to_converge", "arm_max_displacement_m"):
        assert key in m18
    assert m18["arm_max_displacement_m"] == 0.0
    assert m18["object_label_agreement"] == 1.0
    with np.load(tmp_path / "fig18.npz") as z:
        assert z["arm_state_observation"].shape == (1, 1, QUICK.n_trials, 150, 4)
        np.testing.assert_allclose(z["sse_per_trial"][0, 0], quick_run.sse)
    m19 = json.loads((tmp_path / "fig19.json").read_text())["metrics"]
    assert m19["executed_deviation_cm"] < m19["baseline_deviation_cm"]
    assert m19["direction_source_per_seed_demo"] == [["dorsal"]]
    assert m19["direction_dorsal_correct_fraction"] == 1.0
    with np.load(tmp_path / "fig19.npz") as z:
        assert z["time_s"].shape == (150,)
        assert executed_deviation_cm(z["executed_0"], z["demonstrated_0"]) == pytest.approx(
            m19["executed_deviation_cm"])


def test_fig20_quick_writes_its_contract(tmp_path):
    run_reproduction("fig20", tmp_path, seed=0, quick=True, target="cython")
    m = json.loads((tmp_path / "fig20.json").read_text())["metrics"]
    assert set(m["executed_deviation_cm_by_noise"]) == {"0.01", "0.05", "0.1", "0.3"}
    assert set(m["executed_deviation_cm_by_map"]) == {"25", "81", "144"}
    by_noise = m["executed_deviation_cm_by_noise"]
    assert by_noise["0.3"] > by_noise["0.01"]   # the same runs as the noise test's seed 0


@pytest.mark.parametrize("field, value", [("trial_duration", 0.0), ("samples_per_block", 7),
                                          ("f0_bounds", (5.0, 1.0)), ("smoothing", 0),
                                          ("learner", "gradient"), ("planner_window", 2.0),
                                          ("planner_copies", 1), ("direction_source", "gaze"),
                                          ("dorsal_watchers", 0), ("dorsal_from_sample", 80),
                                          ("planner_anneal", 0.0), ("planner_min_step", -0.1)])
def test_bad_config_names_the_parameter(field, value):
    with pytest.raises(ConfigError, match=field):
        ObservationConfig(**{field: value})


def test_the_floor_reference_is_the_internal_model_rehearsing_the_demonstrated_force(quick_run):
    """The reference labels against a NumPy re-simulation of the internal model written here
    (forward model on the mean rates → map label → reaching + demonstrated force → arm step),
    and the floor below the straight reach's SSE."""
    r, config = quick_run, ObservationConfig()
    prims, forward = agent_parts(0, QUICK.n_reaches)
    models = agent_state_estimation(0, 0.05, 81, QUICK.n_reaches, prims.arm, forward)
    demo = demonstration_set(prims, 1, 0)[0]
    y, labels = demo.states[0].copy(), []
    for k in range(config.n_steps):
        hand = models.forward.predict(y[None, :2], noise=False)[0]
        labels.append(int(models.som.label(hand[None])[0]))
        tau = motor_torque(prims, y[:2], hand, demo.target, demo.force, k * config.period,
                           config.reach)
        y = prims.arm.step(y, tau, config.period)
    np.testing.assert_array_equal(r.reference_labels, labels)
    m = demonstration_metrics(r, 9)
    # measured quick seeds 0–2: floor 2.7, 6.1, 3.5 against the straight reach's 17.0, 39.2,
    # 25.0; with the true hand's labels 0.4, 0.7, 0.3 (perception is most of the floor)
    assert m["sse_floor"] < 0.4 * m["sse_first"]
    assert m["sse_floor_true_hand"] < 0.5 * m["sse_floor"]
