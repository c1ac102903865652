"""Demonstrations on the learned reaching policy (``demonstrator="learned"``, the default): with no
force the demonstrator is the trained policy's own reach, period by period; a force bends the reach
its way; the observation experiment runs on it end to end, execution and baseline on the policy,
covert rehearsals on the agent's internal copy of it (Cython: the quick policy of Fig 16 trains in
~12 s, twice; the quick observation run is the one test_observation.py shares)."""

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

pytestmark = [pytest.mark.cython, pytest.mark.timeout(1800)]   # the shared quick run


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


def test_the_demonstration_set_covers_the_learners_range(policy):
    """Seed 0's 8 demonstrations (the default draws, the default demonstrator) against the same
    reach without force: every direction; F0 and decay over the learner's whole range, at least
    a third outside the middle third of each; small bends (under 2 cm) among them; a bend
    points along the force's primitive."""
    config = ObservationConfig()
    demos = demonstration_set(agent_parts(0, QUICK.n_reaches)[0], 8,
                              rng_for(0, "demonstrations"), policy=policy)
    assert {d.force.direction for d in demos} == {"up", "down", "left", "right"}
    for values, (lo, hi) in (([d.force.f0 for d in demos], config.planner_f0_range),
                             ([d.force.decay for d in demos], config.planner_decay_range)):
        v = np.asarray(values)
        assert np.all((v >= lo) & (v <= hi))
        w = (hi - lo) / 3
        assert np.mean((v < lo + w) | (v > hi - w)) >= 1 / 3
    bends = []
    for d in demos:
        straight = demonstrate_learned(policy, d.start, d.target,
                                       HigherOrderForce(0.0, 3.0, d.force.direction))
        offset = d.hand - straight.hand
        bend = np.linalg.norm(offset, axis=1).mean()
        bends.append(bend)
        if bend >= 0.02:
            assert (offset @ d.force.unit_vector).mean() > 0.5 * bend, (d.force, bend)
    assert min(bends) < 0.02 and max(bends) > 0.05, bends


def test_observation_runs_on_the_learned_policy_end_to_end(policy):
    """Demonstrations and execution on the trained policy, the covert rehearsals on the agent's
    internal copy of it (the default), from the perceived start to the perceived object."""
    r = run_set(0, QUICK, demonstrator="learned", internal_model="policy")[0][0]
    prims = agent_parts(0, QUICK.n_reaches)[0]
    demo = demonstration_set(prims, 1, rng_for(0, "demonstrations"), demonstrator="learned",
                               policy=policy)[0]
    T = r.demonstrated.shape[0]
    # the demonstration watched is the learned policy's, the draws are the reference's
    np.testing.assert_array_equal(r.demonstrated, demo.hand[:T])
    assert r.demonstrated_force == demonstration_set(
        prims, 1, rng_for(0, "demonstrations"), demonstrator="reference")[0].force
    # the executing plant (the policy's arm) did not move during observation, bit for bit:
    # the covert rehearsals ran on a plant of their own
    internal = trained_policy(0, True, role="internal")
    assert internal is not policy and internal.experiment.bridge is not policy.experiment.bridge
    assert r.plant_unchanged and demonstration_metrics(r, 9)["arm_max_displacement_m"] == 0.0
    # the covert rehearsal of the demonstrated force is the internal copy's reach (its "covert"
    # spike draws) from the perceived start to the perceived object, labelled here from the
    # forward model and the map of the same agent
    start = policy.experiment.circuit.arm.forward_kinematics(r.percept.start_state[:2])
    target = r.percept.target
    _, states, _ = internal.reach(start, target, demo.force, T,
                                  key=("covert", *reach_key(start, target, demo.force)))
    models = agent_state_estimation(0, 0.05, 81, QUICK.n_reaches, prims.arm,
                                    agent_parts(0, QUICK.n_reaches)[1])
    labels = models.som.label(models.forward.predict(states[:T, :2], noise=False))
    np.testing.assert_array_equal(r.reference_labels, labels)
    # the execution, the prior and the baseline are the executing policy's reaches with the
    # attractor's force of the learned parameters, of the prior and none; the analytic
    # reference the reach with the learned analytic force (recomputed here from the same stored
    # network state)
    assert r.executed_force.analytic == r.learned_force
    assert r.prior_only_force.analytic == r.prior_force
    for path, force in ((r.executed, r.executed_force), (r.prior_only, r.prior_only_force),
                        (r.baseline, HigherOrderForce(0.0, ObservationConfig().decay_init,
                                                      r.learned_force.direction)),
                        (r.executed_analytic, r.learned_force)):
        np.testing.assert_array_equal(
            path, demonstrate_learned(policy, start, target, force).hand[:T])
    assert r.learned_force.direction == r.demonstrated_force.direction
    m = demonstration_metrics(r, 9)
    assert m["sse_true_parameters_true_hand"] < 1.0


def test_readouts_learned_from_covert_rehearsals_are_kept_per_internal_model(policy):
    """An agent that rehearses on the policy must not reuse the readouts it learned from
    reference rehearsals of the same reach in the same process (nor the other way round)."""
    prims, forward = agent_parts(0, QUICK.n_reaches)
    kw = dict(n_reaches=QUICK.n_reaches, prims=prims, forward=forward)
    reference = ObservationExperiment(0, **kw)
    on_policy = ObservationExperiment(0, internal_policy=policy, **kw)
    assert reference._readout_key != on_policy._readout_key
