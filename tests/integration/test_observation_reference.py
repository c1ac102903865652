"""Observational learning at quick size on the cheap reference pipeline (the reference
controller demonstrates, executes and rehearses): perception noise costs accuracy, the LM
reference learner learns, its true-parameters reference is the internal model rehearsing them,
and fig20 writes its contract. Split from test_observation.py (the learned-policy pipeline) so
that the two slow modules run on different workers; the noise test and Fig 20 share runs here
(Fig 20 on three of its conditions; all of them in the ``long`` variant)."""

import json

import numpy as np
import pytest

from analysis.experiments.observation import SIZES, agent_parts, agent_state_estimation, run_set
from analysis.metrics.observation import demonstration_metrics, executed_deviation_cm
from circuits.observation import ObservationConfig, motor_torque
from spiking_obs.runner.reproduce import run_reproduction

QUICK = SIZES.quick

pytestmark = [pytest.mark.cython, pytest.mark.timeout(1800)]


#: The cheap pipeline (the reference controller demonstrates, executes and rehearses, and the
#: planning liquid reads the analytic force instead of the attractor's readout): the tests of
#: the noise, of the LM learner and of Fig 20's contract run on it. The attractor's readout as
#: the planner's input is tested on the default pipeline (test_observation.py); here it would
#: double the cost of every covert trial of the seven Fig 20 conditions, and these tests are of
#: the perception noise. Executions still apply the attractor's force.
REFERENCE = {"demonstrator": "reference", "internal_model": "reference",
             "planner_input": "analytic"}


def noise_gaps(seeds) -> dict:
    """The executed deviation at σ = 0.3 m minus that at σ = 0.01 m, per seed (cm), of the
    execution (the attractor's force) and of its analytic-force reference (perception alone)."""
    runs = {(seed, sd): run_set(seed, QUICK, noise_sd=sd, **REFERENCE)[0][0]
            for seed in seeds for sd in (0.01, 0.3)}
    dev = {(k, attr): executed_deviation_cm(getattr(r, attr), r.demonstrated)
           for k, r in runs.items() for attr in ("executed", "executed_analytic")}
    return {attr: np.array([dev[(s, 0.3), attr] - dev[(s, 0.01), attr] for s in seeds])
            for attr in ("executed", "executed_analytic")} | {"dev": dev}


def test_more_perception_noise_gives_a_larger_deviation():
    """Seed 0: the runs Fig 20's contract test reuses (same module), so it costs nothing extra;
    seeds 0–2 in the ``long`` variant."""
    gaps = noise_gaps((0,))
    # measured seed 0 (the reference pipeline, a weak force): with the attractor's force
    # 8.06 → 9.33 cm (gap 1.28: the attractor's own error, 8.06 against 4.57 cm at σ = 0.01,
    # hides part of the perception's); with the analytic force 4.57 → 9.04 cm (gap 4.5; at
    # σ = 0.3 m the perceived start alone is ~7 cm off per axis)
    assert np.all(gaps["executed"] > 0.5), gaps
    assert np.all(gaps["executed_analytic"] > 2.0), gaps


@pytest.mark.long
def test_more_perception_noise_gives_a_larger_deviation_over_seeds():
    # measured seeds 0, 1, 2 (session 7): gaps 1.28, 12.4, 20.1 cm with the attractor's force,
    # 4.47, 13.4, 19.6 cm with the analytic force (seed 0, a weak force, is the low one)
    gaps = noise_gaps((0, 1, 2))
    assert np.all(gaps["executed"] > 0.5) and np.all(gaps["executed_analytic"] > 2.0), gaps


@pytest.fixture(scope="module")
def lm_run():
    """The quick run of the LM learner on the reference pipeline (seed 0, σ = 0.05 m)."""
    import brian2

    brian2.prefs.codegen.target = "cython"
    return run_set(0, QUICK, config=ObservationConfig(learner="lm"), **REFERENCE)[0][0]


def test_lm_reference_learner_still_learns(lm_run):
    r = lm_run
    # measured seed 0 (the reference demonstrator's weak force, 9.1 N, 6.2 /s, up; a 3.0 cm
    # bend): SSE 3.8 (straight), 8.9 (the probe's 20 N), 7.3, 6.4, 5.2, 3.8; learned 10.8 N,
    # 3.9 /s but `right`; executed 5.35, prior only 10.05, straight 2.96 cm
    assert r.sse[-1] < 0.5 * r.sse[1], r.sse
    assert r.plant_unchanged
    dev = [executed_deviation_cm(p, r.demonstrated) for p in (r.executed, r.prior_only,
                                                              r.baseline)]
    assert dev[0] < 0.7 * dev[1], (dev, r.learned_force, r.demonstrated_force)


def test_the_true_parameters_reference_is_the_internal_model_rehearsing_them(lm_run):
    """The reference labels of the reference pipeline against a NumPy re-simulation of the
    internal model written here (forward model on the mean rates → map label → reaching +
    demonstrated force → arm step, from the perceived start posture to the perceived object);
    the grid of the chosen direction. (The policy pipeline's reference: the end-to-end test of
    test_observation.py.)"""
    r, config = lm_run, ObservationConfig()
    prims, forward = agent_parts(0, QUICK.n_reaches)
    models = agent_state_estimation(0, 0.05, 81, QUICK.n_reaches, prims.arm, forward)
    y, labels = r.percept.start_state.copy(), []
    for k in range(config.n_steps):
        hand = models.forward.predict(y[None, :2], noise=False)[0]
        labels.append(int(models.som.label(hand[None])[0]))
        tau = motor_torque(prims, y[:2], hand, r.percept.target, r.demonstrated_force,
                           k * config.period, config.reach)
        y = prims.arm.step(y, tau, config.period)
    np.testing.assert_array_equal(r.reference_labels, labels)
    m = demonstration_metrics(r, 9)
    assert r.sse_grid.shape == QUICK.grid and np.all(r.sse_grid >= 0)
    assert m["sse_grid_min"] == float(r.sse_grid.min())


#: Fig 20's conditions in the default suite: the noise test's two (σ = 0.01, 0.3 m) and the
#: 81-label map, which is Figs 18/19's condition (σ = 0.05 m), whose controls fig20.json reports:
#: one run more than the noise test's. Every condition of Fig 20 --quick: the ``long`` variant.
CONDITIONS = {"noise_levels": (0.01, 0.3), "map_sizes": (81,)}


def _fig20_contract(m: dict, noises, maps) -> None:
    for key in ("prior_only_deviation_cm", "f0_error_n", "sse_grid_min", "converged_fraction",
                "prior_only_deviation_cm_by_noise", "converged_fraction_by_map",
                "attractor_force_nrmse", "executed_deviation_cm_analytic"):
        assert key in m
    assert set(m["executed_deviation_cm_by_noise"]) == {str(s) for s in noises}
    assert set(m["executed_deviation_cm_by_map"]) == {str(n) for n in maps}
    assert m["noise_levels"] == list(noises) and m["map_sizes"] == list(maps)
    # the controls are the σ = 0.05 m, 81-label run's: the map condition of 81 labels
    assert m["prior_only_deviation_cm"] == m["prior_only_deviation_cm_by_map"]["81"]
    by_noise = m["executed_deviation_cm_by_noise"]
    assert by_noise["0.3"] > by_noise["0.01"]   # the same runs as the noise test's seed 0


def test_fig20_quick_writes_its_contract(tmp_path):
    run_reproduction("fig20", tmp_path, seed=0, quick=True, target="cython",
                     settings={**REFERENCE, **CONDITIONS})
    m = json.loads((tmp_path / "fig20.json").read_text())["metrics"]
    _fig20_contract(m, CONDITIONS["noise_levels"], CONDITIONS["map_sizes"])
    assert m["noise_monotone"] is True


@pytest.mark.long
def test_fig20_quick_with_every_condition_writes_its_contract(tmp_path):
    from analysis.figures.fig20 import MAP_SIZES, NOISES

    run_reproduction("fig20", tmp_path, seed=0, quick=True, target="cython", settings=REFERENCE)
    m = json.loads((tmp_path / "fig20.json").read_text())["metrics"]
    _fig20_contract(m, NOISES, MAP_SIZES)


@pytest.mark.parametrize("name, value, what", [
    ("noise_levels", (0.3, 0.01), "strictly increasing"),
    ("noise_levels", (0.01, 0.01), "strictly increasing"),
    ("map_sizes", (25, 80), "perfect squares"),
    ("map_sizes", (144, 81), "strictly increasing")])
def test_fig20_conditions_are_checked_before_anything_runs(tmp_path, name, value, what):
    from spiking_obs.errors import ConfigError

    with pytest.raises(ConfigError, match=what) as err:
        run_reproduction("fig20", tmp_path, seed=0, quick=True, target="numpy",
                         settings={name: value})
    assert name in str(err.value) and not any(tmp_path.iterdir())
