"""The closed reaching loop: inputs, liquid, readouts, actors and the arm in one Brian2 network.

Short runs with a small (100-neuron) distance liquid. The mechanics (one network, validation, TD
learning inside the runs, the motor path with actor weights set by the test) on the numpy target;
a policy *learned* here from the binary reward (a reduced task: one target, four starts) on the
Cython target. The paper-size task is exercised in ``tests/long/test_reaching_long.py``.
"""

import numpy as np
import pytest
from brian2 import NeuronGroup, StateMonitor, Synapses, defaultclock, ms, prefs

from circuits.distance import DistanceConfig
from analysis.experiments.reaching import ReachingExperiment, ReachingTraining
from circuits.reaching import CONTROL_PERIOD, MovementRules, ReachingConfig
from spiking_obs.errors import ConfigError, UnreachableTargetError
from spiking_obs.substrate.liquid import LiquidConfig
from spiking_obs.substrate.equations import DynamicSynapseConfig
from spiking_obs.motor.trajectories import TrainingBlock

SMALL = DistanceConfig(liquid=LiquidConfig(shape=(5, 5, 4),
                                           synapses=DynamicSynapseConfig(weight_scale=0.25)),
                       near_weight=None)     # 6 s of training: too few samples to weight


@pytest.fixture(scope="module")
def session():
    prefs.codegen.target = "numpy"      # module fixtures run before conftest's per-test reset
    defaultclock.dt = 0.1 * ms
    s = ReachingExperiment(ReachingTraining(circuit=ReachingConfig(distance=SMALL),
                                            distance_training=6.0), seed=1)
    s.train_distance()
    return s


def test_everything_is_one_network(session):
    names = {o.name for o in session.network.objects}
    assert {"distance_neurons", "distance_dynamic", "distance_readout",
            "distance_readout_weights", "reaching_critic", "reaching_actor",
            "reaching_critic_weights", "reaching_actor_weights", "reaching_dopamine",
            "reaching_arm"} <= names
    per_step = [o.name for o in session.network.objects
                if isinstance(o, (NeuronGroup, Synapses)) and o.clock.name == "defaultclock"]
    assert len(per_step) <= 4, per_step          # merged: few objects every step
    control = [o for o in session.network.objects if o.name.startswith("reaching")]
    assert {o.clock.name for o in control} == {"reaching_control_clock"}
    assert session.circuit.clock.dt == CONTROL_PERIOD
    assert session.distance.fitted


def test_unreachable_target_is_rejected(session):
    with pytest.raises(UnreachableTargetError, match="outside the reachable annulus"):
        session.follow([(0.0, 1.2), (2.5, 0.3)])
    with pytest.raises(UnreachableTargetError, match="workspace"):
        session.follow([(0.0, 1.2), (0.0, 0.1)])       # reachable, but where no primitive fits
    with pytest.raises(ConfigError, match="gain"):
        ReachingConfig(gain=-1.0)
    with pytest.raises(ConfigError, match="reevaluate"):
        ReachingConfig(reevaluate="sometimes")
    with pytest.raises(ConfigError, match="block: must be a whole multiple of the control"):
        ReachingConfig(block=105 * ms)
    with pytest.raises(ConfigError, match="settle: must be a whole multiple"):
        ReachingConfig(settle=15 * ms)
    with pytest.raises(ConfigError, match=r"ReachingTraining.max_trials: must be >= 1"):
        ReachingTraining(max_trials=0)
    with pytest.raises(ConfigError, match=r"MovementRules.follow_tolerance: must lie in"):
        MovementRules(follow_tolerance=0.0)
    with pytest.raises(ConfigError, match=r"ReachingTraining.circuit: expected a ReachingConfig"):
        ReachingTraining(circuit=SMALL)


def test_learning_runs_inside_the_loop(session):
    ac = session.circuit.actor_critic
    before = np.concatenate([ac.actor_matrix, ac.critic_matrix], axis=1)
    block = TrainingBlock(index=1, start=np.array([0.0, 1.3]), targets=np.array([[0.0, 1.1]]))
    sim0 = session.simulated_s
    for _ in range(2):
        session.run_trial(block)
    assert session.simulated_s - sim0 > 0.2
    after = np.concatenate([ac.actor_matrix, ac.critic_matrix], axis=1)
    assert not np.allclose(after, before)            # TD updates happened during the runs
    path = np.array(session.controller.movement.path)
    assert len(path) > 10 and np.ptp(path, axis=0).max() > 1e-3   # the arm moved
    # the bridge drove the arm: its history holds the torques it applied
    hist = session.bridge.history()
    assert np.abs(hist["tau"]).max() > 0


def test_brian2_actors_and_critic_equal_numpy_on_recorded_features(session):
    """In training trials (exploring, learning), the actors' outputs are the rule
    ``A = [ξ < σ(Wᵀ f / T)]`` evaluated in NumPy on the recorded features, draws and weights, and
    the critic's δ at every block end is TD(0) on the recorded features and rewards."""
    ac, clock = session.circuit.actor_critic, session.circuit.clock
    rec = dict(record=True, clock=clock, when="groups", order=30)
    mons = [StateMonitor(session.distance.readout, "feature", name="t_feat", **rec),
            StateMonitor(ac.actor, ["draw", "output", "enabled"], name="t_act", **rec),
            StateMonitor(ac.critic, ["delta", "ended", "reward", "learning", "last"],
                         name="t_crit", **rec),
            StateMonitor(ac.actor_weights, "w", name="t_wa", **rec),
            StateMonitor(ac.critic_weights, "w", name="t_wc", **rec)]
    for m in mons:
        session.network.add(m)
    wc0 = ac.critic_matrix[:, 0]
    try:
        block = TrainingBlock(index=1, start=np.array([0.3, 1.2]), targets=np.array([[0.1, 1.1]]))
        for _ in range(2):
            session.run_trial(block)
    finally:
        for m in mons:
            session.network.remove(m)
    feat, act, crit, mwa, mwc = mons
    f = np.asarray(feat.feature).T                              # (periods, 5)
    ia, ja = np.asarray(ac.actor_weights.i[:]), np.asarray(ac.actor_weights.j[:])
    wa = np.zeros((len(f), 5, 4))
    wa[:, ia, ja] = np.asarray(mwa.w).T
    T = session.config.temperature
    u = np.einsum("ki,kij->kj", f[1:], wa[:-1])                 # the weights before each period
    pi = 1 / (1 + np.exp(-np.clip(u / T, -60, 60)))
    expected = (np.asarray(act.draw).T[1:] < pi) * np.asarray(act.enabled).T[1:]
    np.testing.assert_array_equal(np.asarray(act.output).T[1:], expected)
    assert 0 < expected.mean() < 1
    # the critic: TD(0) on the block-end features (the state each block ended in)
    ended = np.flatnonzero(np.asarray(crit.ended[0]) > 0.5)
    ic = np.asarray(ac.critic_weights.i[:])
    gamma, eta = session.config.gamma, session.config.critic_learning_rate
    w, prev_x, prev_p, first = wc0.copy(), None, 0.0, True
    for k in ended:
        x = f[k]
        p = max(0.0, w @ x) if session.config.rectified_critic else w @ x   # a rate
        last = crit.last[0][k] > 0.5
        delta = crit.reward[0][k] + gamma * p * (not last) - (0.0 if first else prev_p)
        assert crit.delta[0][k] == pytest.approx(delta, abs=1e-9)
        if not first:
            w = w + eta * delta * prev_x
        prev_x, prev_p, first = x, p, bool(last)
    np.testing.assert_allclose(np.asarray(mwc.w)[:, -1][np.argsort(ic)], w, atol=1e-9)
    assert len(ended) >= 4


def test_mechanics_hand_set_gating_reaches_a_fixed_target(session):
    """Mechanics only (the weights are set by the test, not learned): with the gating an actor
    should learn (each actor on for its own direction), the readout's
    scaling and the primitives bring the hand to the target from four sides."""
    saved = session.circuit.actor_weights
    ideal = np.zeros((4, 4))
    for feature, actor in ((0, 3), (1, 2), (2, 0), (3, 1)):   # +dx→right, -dx→left, +dy→up, -dy→down
        ideal[feature, actor] = 2.0
        ideal[feature ^ 1, actor] = -2.0
    session.circuit.set_actor_weights(ideal)
    target = np.array([0.1, 1.15])
    last_blocks = []
    try:
        for start in [(-0.25, 1.15), (0.4, 1.2), (0.1, 1.45), (0.05, 0.9)]:
            run = session.follow([target], start=start)
            final = np.hypot(*(run["hand"][-1] - target))
            closest = np.hypot(*(run["hand"] - target).T).min()
            print(start, "final", final, "closest", closest)
            assert closest < 0.12            # a 100-neuron readout trained 6 s: its bias
            # every block ends after a full block or early, when the target is reached; the
            # block clock restarts then, so the blocks' lengths add up to the trial's periods
            lengths = np.array(run["block_lengths"])
            cfg = session.config
            assert np.all((lengths >= 1) & (lengths <= cfg.periods_per_block))
            assert lengths.sum() == len(run["hand"]) - cfg.settle_periods - 1
            last_blocks.append(lengths[-1])
        # reaching the target ends the last block early (not on the 100 ms clock)
        assert min(last_blocks) < session.config.periods_per_block
    finally:
        session.circuit.set_actor_weights(saved)


STARTS = [(-0.25, 1.15), (0.4, 1.2), (0.1, 1.45), (0.05, 0.9)]
#: measured (seed 1, Cython): 1.09, 1.11, 1.13, 1.08 from the four starts (34 trials) with the
#: rectified critic and the greedy pass check; 1.07, 1.06, 1.16, 1.21 before them (gain 150 N/m,
#: D 15 N·s/m; 1.10, 1.33, 1.06, 1.40 with gain 60, D 6)
PATH_RATIO_BOUND = 1.4
TARGET = np.array([0.1, 1.15])


@pytest.mark.cython
def test_learned_policy_reaches_a_fixed_target_from_several_starts():
    """A policy learned in the test from the binary block reward (nothing sets the gating) brings
    the hand to a fixed target from four sides along a nearly straight path, and it stays there."""
    session = ReachingExperiment(ReachingTraining(circuit=ReachingConfig(distance=SMALL),
                                                  distance_training=6.0, max_trials=120), seed=1)
    session.train_distance()
    blocks = [TrainingBlock(index=i + 1, start=np.array(start), targets=TARGET[None, :])
              for i, start in enumerate(STARTS)]
    report = session.train_policy(blocks + blocks)   # each side twice: later blocks must not
    print("trials", report.trials, report.trials_per_block)   # undo what earlier ones taught
    assert report.converged
    assert session.circuit.policy_agreement() >= 0.75
    closest, ratios = [], []
    for start in STARTS:
        run = session.follow([TARGET], start=start)
        dist = np.hypot(*(run["hand"] - TARGET).T)
        k = int(np.argmin(dist))
        path = np.hypot(*np.diff(run["hand"][:k + 1], axis=0).T).sum()
        ratios.append(path / (dist[0] - dist[k]))    # path length over the distance covered
        print(start, "closest", dist.min(), "final", dist[-1], "path ratio", ratios[-1])
        assert dist.min() < 0.1                  # from 0.25-0.4 m away (a 100-neuron readout)
        assert dist[-1] < dist.min() + 0.03      # it stays there instead of looping away
        closest.append(dist.min())
    assert np.median(closest) < 0.05
    assert max(ratios) < PATH_RATIO_BOUND
