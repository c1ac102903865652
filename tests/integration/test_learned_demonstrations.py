"""Demonstrations on the learned reaching policy (``demonstrator="learned"``): with no force the
demonstrator is the trained policy's own reach, period by period; a force bends the reach its way;
the observation experiment runs on it end to end, its covert rehearsals, execution and baseline on
the same policy (Cython: the quick policy of Fig 16 trains in ~12 s, the quick observation run
~60 s more)."""

import numpy as np
import pytest

from analysis.experiments.demonstrations import (DURATION_PERIODS, demonstrate_learned,
                                                 reach_key, trained_policy)
from analysis.experiments.observation import (DEMONSTRATION_REACHES, SIZES,
                                              ObservationExperiment, agent_parts,
                                              agent_state_estimation, demonstration_set, run_set)
from analysis.metrics.observation import demonstration_metrics, executed_deviation_cm
from circuits.observation import ObservationConfig
from spiking_obs.motor.force import HigherOrderForce
from spiking_obs.runtime import rng_for

QUICK = SIZES.quick

pytestmark = pytest.mark.cython


@pytest.fixture(scope="module")
def policy():
    """Seed 0's quick-trained reaching policy (Fig 16 --quick), shared by the module."""
    import brian2

    brian2.prefs.codegen.target = "cython"
    return trained_policy(0, True)


@pytest.mark.parametrize("reach", range(len(DEMONSTRATION_REACHES)))
def test_without_force_the_demonstration_is_the_policy_following_the_target(policy, reach):
    start, target, dirs = DEMONSTRATION_REACHES[reach]
    demo = demonstrate_learned(policy, start, target, HigherOrderForce(0.0, 3.0, dirs[0]))
    T = DURATION_PERIODS
    assert demo.states.shape == (T + 1, 4) and demo.hand.shape == (T + 1, 2)
    assert demo.time == pytest.approx(0.01 * np.arange(T + 1))
    # row 0 is movement onset: the arm still at rest at the start
    assert demo.hand[0] == pytest.approx(start, abs=1e-9)
    assert np.all(demo.states[0, 2:] == 0.0)
    # follow() from the same network state and seed, whose run ends at the target: the same path
    # over every period it ran (its first `settle` periods are before onset)
    key = reach_key(start, target, HigherOrderForce(0.0, 3.0, dirs[0]))
    followed = policy.follow(target, start, key=key)["hand"][policy.controller.onset_period():]
    n = min(len(followed), T + 1)
    assert n > 50      # it ran for at least half a second after onset
    np.testing.assert_allclose(demo.hand[:n], followed[:n], rtol=0, atol=1e-12)


def test_a_force_bends_the_reach_its_way(policy):
    """Each of seed 0's 8 demonstrations (the default draws) against the same reach without
    force: the mean displacement points along the force's primitive."""
    demos = demonstration_set(agent_parts(0, QUICK.n_reaches)[0], 8,
                                rng_for(0, "demonstrations"), demonstrator="learned",
                                policy=policy)
    for d in demos:
        straight = demonstrate_learned(policy, d.start, d.target,
                                       HigherOrderForce(0.0, 3.0, d.force.direction))
        offset = d.hand - straight.hand
        bend = np.linalg.norm(offset, axis=1).mean()
        along = (offset @ d.force.unit_vector).mean()
        # measured seeds 0–2 (24 demonstrations, F0 16–30 N): bend 3.3–29 cm, the part along
        # the force 0.35–0.95 of it (seed 0: 0.64–0.93)
        assert bend > 0.02, (d.force, bend)
        assert along > 0.5 * bend, (d.force, along, bend)


def test_observation_runs_on_the_learned_policy_end_to_end(policy):
    """Demonstrations, covert rehearsals and execution all on the trained policy."""
    r = run_set(0, QUICK, demonstrator="learned", internal_model="policy")[0][0]
    prims = agent_parts(0, QUICK.n_reaches)[0]
    demo = demonstration_set(prims, 1, rng_for(0, "demonstrations"), demonstrator="learned",
                               policy=policy)[0]
    T = r.demonstrated.shape[0]
    # the demonstration watched is the learned policy's, the draws are the reference's
    np.testing.assert_array_equal(r.demonstrated, demo.hand[:T])
    assert r.demonstrated_force == demonstration_set(
        prims, 1, rng_for(0, "demonstrations"))[0].force
    assert demonstration_metrics(r, 9)["arm_max_displacement_m"] == 0.0
    # the covert rehearsal of the demonstrated force is the policy's own reach (its "covert"
    # spike draws), labelled here from the forward model and the map of the same agent
    _, states, _ = policy.reach(demo.start, demo.target, demo.force, T,
                                key=("covert", *reach_key(demo.start, demo.target, demo.force)))
    models = agent_state_estimation(0, 0.05, 81, QUICK.n_reaches, prims.arm,
                                    agent_parts(0, QUICK.n_reaches)[1])
    labels = models.som.label(models.forward.predict(states[:T, :2], noise=False))
    np.testing.assert_array_equal(r.reference_labels, labels)
    # the execution and the baseline are the learned policy's reaches with the learned force
    # and with none (recomputed here from the same stored network state)
    for path, force in ((r.executed, r.learned_force),
                        (r.baseline, HigherOrderForce(0.0, ObservationConfig().decay_init,
                                                      r.learned_force.direction))):
        np.testing.assert_array_equal(
            path, demonstrate_learned(policy, demo.start, demo.target, force).hand[:T])
    # measured quick seeds 0–2: executed / baseline 1.26 / 5.87, 1.23 / 4.80, 1.57 / 7.44 cm
    # (with the covert rehearsals on the reference controller instead: 8.0 / 5.9, 1.9 / 4.8,
    # 6.4 / 7.4 cm, docs/learned_demonstrations.md)
    assert r.learned_force.direction == r.demonstrated_force.direction
    m = demonstration_metrics(r, 9)
    assert m["executed_deviation_cm"] < 0.5 * m["baseline_deviation_cm"]
    assert m["sse_floor_true_hand"] < 1.0


def test_readouts_learned_from_covert_rehearsals_are_kept_per_internal_model(policy):
    """An agent that rehearses on the policy must not reuse the readouts it learned from
    reference rehearsals of the same reach in the same process (nor the other way round)."""
    prims, forward = agent_parts(0, QUICK.n_reaches)
    kw = dict(n_reaches=QUICK.n_reaches, prims=prims, forward=forward)
    reference = ObservationExperiment(0, **kw)
    on_policy = ObservationExperiment(0, internal_policy=policy, **kw)
    assert reference._readout_key != on_policy._readout_key
