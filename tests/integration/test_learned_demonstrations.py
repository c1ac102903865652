"""Demonstrations on the learned reaching policy (``demonstrator="learned"``, the default): with no
force the demonstrator is the trained policy's own reach, period by period; a force bends the reach
its way; readouts are kept per internal model (Cython: the quick policy of Fig 16 trains in ~12 s).
The observation experiment's end-to-end run on the policy is in test_observation.py, on the quick
run that module shares."""

import numpy as np
import pytest

from analysis.experiments.demonstrations import (DURATION_PERIODS, demonstrate_learned,
                                                 reach_key, trained_policy)
from analysis.experiments.observation import (DEMONSTRATION_REACHES, SIZES,
                                              ObservationExperiment, agent_parts,
                                              demonstration_set)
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
    for values, (lo, hi) in (([d.force.f0 for d in demos], config.planner.f0_range),
                             ([d.force.decay for d in demos], config.planner.decay_range)):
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


def test_readouts_learned_from_covert_rehearsals_are_kept_per_internal_model(policy):
    """An agent that rehearses on the policy must not reuse the readouts it learned from
    reference rehearsals of the same reach in the same process (nor the other way round)."""
    prims, forward = agent_parts(0, QUICK.n_reaches)
    kw = dict(n_reaches=QUICK.n_reaches, prims=prims, forward=forward)
    reference = ObservationExperiment(0, **kw)
    on_policy = ObservationExperiment(0, internal_policy=policy, **kw)
    assert reference._readout_key != on_policy._readout_key


def test_a_reach_asked_again_is_recalled_and_is_the_reach_run_again(policy, monkeypatch):
    """LearnedPolicy.reach remembers its reaches: the same arguments give the first run's record
    without running the network (copies: writing into one leaves the memory whole); asked with
    ``recall=False``, or forgotten, the reach runs again and gives that record bit for bit;
    other arguments, or a recording session (its spikes must be recorded), run."""
    from spiking_obs import recording

    net = policy.experiment.network
    runs = []
    run = net.run
    monkeypatch.setattr(net, "run", lambda *a, **k: (runs.append(1), run(*a, **k))[1])
    start, target, force = (-0.2, 1.0), (0.3, 1.3), HigherOrderForce(11.0, 4.0, "down")
    first = policy.reach(start, target, force, 60, key=("memo",))
    again = policy.reach(start, target, force, 60, key=("memo",))
    assert len(runs) == 1
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a, b)
        b[...] = np.nan
    fresh = policy.reach(start, target, force, 60, key=("memo",), recall=False)
    assert len(runs) == 2
    for a, b in zip(first, fresh):
        np.testing.assert_array_equal(a, b)
    policy.reach(start, target, force, 60, key=("memo", 2))
    with recording.session():
        policy.reach(start, target, force, 60, key=("memo",))
    assert len(runs) == 4
    policy.forget()
    policy.reach(start, target, force, 60, key=("memo",))
    assert len(runs) == 5


def test_the_internal_copy_is_a_replica_that_reaches_as_the_policy_does(policy):
    """The internal role's policy (the covert rehearsals' plant) holds the trained state in a
    network and arm of its own: the same reach, bit for bit, as the executing policy's for the
    same key, and reaching with it leaves the executing policy's arm where it was. (Checked once
    against a second full training of seed 0: the same reach, bit for bit.)"""
    internal = trained_policy(0, True, role="internal")
    assert internal.experiment.network is not policy.experiment.network
    assert internal.experiment.circuit.arm is not policy.experiment.circuit.arm
    force = HigherOrderForce(14.0, 3.0, "up")
    start, target = (-0.3, 1.0), (0.3, 1.2)
    before = np.array(policy.experiment.bridge.state, copy=True)
    _, covert, _ = internal.reach(start, target, force, key=("replica",))
    np.testing.assert_array_equal(policy.experiment.bridge.state, before)
    _, own, _ = policy.reach(start, target, force, key=("replica",))
    np.testing.assert_array_equal(covert, own)
    # ... and that state is the trained one: without a force the replica's hand ends 4.8 cm
    # from a target 63 cm away (measured; an instance of the same structure without the
    # trained state, its readout zero, does not move: 63 cm)
    _, _, hand = internal.reach(start, target, None, key=("replica",))
    assert np.linalg.norm(hand[-1] - target) < 0.1 < np.linalg.norm(hand[0] - target)


def test_a_trained_policy_on_disk_is_loaded_not_trained_again(policy, tmp_path, monkeypatch):
    """A later process finds the trained policy in the disk store (``Store.persistent``, keyed
    by the seed, the configs and the code's digest) and loads it instead of training: with
    training made to fail, ``trained_policy`` still returns a policy, and it reaches as the
    trained one does, bit for bit."""
    import analysis.experiments.demonstrations as demo
    from analysis.experiments.reaching import ReachingExperiment, quick_blocks, quick_config
    from analysis.experiments.store import Store

    key = (0, quick_config(), quick_blocks())        # trained_policy's key of the quick policy
    Store(tmp_path).persistent("reaching.policy", key, lambda: policy, demo.LearnedPolicy.save,
                               None)                 # what the first process wrote
    assert len(list((tmp_path / "reaching.policy").iterdir())) == 1

    def no_training(*args, **kwds):
        raise AssertionError("trained again")

    monkeypatch.setattr(ReachingExperiment, "train_policy", no_training)
    monkeypatch.setattr(demo, "STORE", Store(tmp_path))   # a later process: memory empty
    loaded = trained_policy(0, True)
    assert loaded is not policy and loaded.report == policy.report
    force = HigherOrderForce(14.0, 3.0, "up")
    start, target = (-0.3, 1.0), (0.3, 1.2)
    _, own, _ = policy.reach(start, target, force, key=("disk",))
    _, again, _ = loaded.reach(start, target, force, key=("disk",))
    np.testing.assert_array_equal(again, own)


def test_the_policy_on_the_standalone_engine(policy):
    """trained_policy(..., engine="standalone"): the trained weights and the trained liquid's
    state in a standalone build (LearnedPolicy.on_standalone). A reach there is the runtime
    engine's reach from the same carried state (a runtime instance of the same structure holding
    the trained weights and the carried variables, at t = 0) to 1e-6 m; against the trained
    runtime policy itself (which also keeps its spikes in flight and its clock) it differs by
    centimetres, measured 2.6–6.4 cm at most over 1.5 s with a similar final error
    (docs/learned_demonstrations.md); without the carried state the standalone reach is 8.6 cm
    off. The build releases Brian2's device (the runtime policy reaches while it is open), the
    internal role is a second handle whose reaches leave the executing handle's arm where it
    was, and the next standalone build closes it."""
    import brian2

    from analysis.experiments.demonstrations import LearnedPolicy, _trained_state
    from analysis.experiments.reaching import ReachingExperiment
    from spiking_obs.engine import StandaloneBuild
    from spiking_obs.errors import EngineError

    force = HigherOrderForce(8.0, 4.0, "up")
    start, target = (-0.3, 1.0), (0.3, 1.2)
    src = policy.experiment
    same = ReachingExperiment(src.training, seed=policy.seed)
    same._install_readout(*src.distance.weights())
    same.circuit.actor_critic.set_weights(actor=src.circuit.actor_critic.actor_matrix)
    for (name, var), values in _trained_state(policy).items():
        same.network[name].variables[var].set_value(values)
    _, ref, ref_hand = LearnedPolicy(same).reach(start, target, force, key=("standalone",))
    del same
    executing = trained_policy(0, True, engine="standalone")
    internal = trained_policy(0, True, role="internal", engine="standalone")
    assert trained_policy(0, True, engine="standalone") is executing
    assert internal is not executing and internal.experiment is executing.experiment
    _, states, hand = executing.reach(start, target, force, key=("standalone",))
    _, own, own_hand = policy.reach(start, target, force, key=("standalone",))
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"
    arm = np.array(executing.plant.state, copy=True)
    _, _, straight = internal.reach(start, target, None, key=("standalone",))
    np.testing.assert_array_equal(executing.plant.state, arm)
    with StandaloneBuild("test-refusal"):
        assert not executing.open
    with pytest.raises(EngineError, match="closed"):
        internal.reach(start, target, None)
    assert states.shape == (DURATION_PERIODS + 1, 4)
    assert np.max(np.abs(states - ref)) <= 1e-6
    gap = np.max(np.hypot(*(hand - own_hand).T))
    assert 0 < gap < 0.1
    for path in (hand, own_hand):
        assert np.linalg.norm(path[-1] - target) < 0.1 < np.linalg.norm(path[0] - target)
    assert np.max(np.hypot(*(hand - straight).T)) > 0.02                # the force bends it
