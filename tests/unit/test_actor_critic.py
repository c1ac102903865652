"""The Brian2 actor-critic against an independent NumPy evaluation of the same rules.

A toy feature group whose values the test writes every control period; blocks of irregular
length (a block that ends early), rewards and episode ends chosen by the test. Every Brian2
quantity is recorded after the actor-critic's code of each period and recomputed in NumPy from
the recorded features and exploration draws: TD(0) (eq 10), the block values, the actors'
decisions and eligibility (eq 11 as interpreted), the learned weights.
"""

import numpy as np
import pytest
from brian2 import Clock, Network, NetworkOperation, NeuronGroup, StateMonitor, ms

from spiking_obs.learning.actor_critic import (ActorCriticConfig, build_actor_critic, matrix_to_synapses,
                                      synapses_to_matrix)
from spiking_obs.errors import ConfigError

BLOCKS = [3, 7, 1, 5, 10, 4, 2, 6]           # control periods per block (the first ends at 3)
LAST = {2, 5, 7}                              # blocks that end an episode


def _sigmoid(z):
    return 1.0 / (1.0 + np.exp(-np.clip(z, -60, 60)))


def run_toy(averaged: bool, absorbing: bool, reevaluate: bool, rectified: bool = False):
    cfg = ActorCriticConfig(n_critics=2, n_actors=3, gamma=(0.9, 0.5), critic_learning_rate=0.3,
                            actor_learning_rate=0.7, threshold=0.1, temperature=0.4,
                            trace_decay=0.5, averaged=averaged, actor_critic=1,
                            rectified_critic=rectified)
    clock = Clock(dt=10 * ms, name="toy_clock")
    feats = NeuronGroup(3, "x : 1", name="toy_features")
    ac = build_actor_critic(feats, "x", cfg, clock=clock, prefix="toy", absorbing=absorbing)
    rng = np.random.default_rng(4)
    w0c, w0a = rng.normal(0, 0.5, (3, 2)), rng.normal(0, 0.5, (3, 3))
    ac.set_weights(critic=w0c, actor=w0a)
    n = sum(BLOCKS)
    X = rng.uniform(0, 1, (n + 1, 3))
    ends = np.cumsum(BLOCKS)                   # the period index (1-based) at which each ends
    rewards = rng.uniform(-1, 1, (len(BLOCKS), 2))
    state = {"k": 0}

    def logic():
        k = state["k"]
        state["k"] += 1
        if k == 0:
            ac.begin_episode(learn=True, explore=True, reevaluate=reevaluate)
        feats.x = X[k]
        hit = np.flatnonzero(ends == k)
        if hit.size:
            b = int(hit[0])
            ac.end_block(rewards[b], last=b in LAST)

    op = NetworkOperation(logic, clock=clock, when="start", name="toy_logic")
    rec = dict(clock=clock, when="groups", order=30)
    mc = StateMonitor(ac.critic, ["delta", "value", "ended", "periods"], record=True,
                      name="toy_critic_mon", **rec)
    ma = StateMonitor(ac.actor, ["draw", "output", "probability"], record=True,
                      name="toy_actor_mon", **rec)
    net = Network(feats, op, mc, ma, *ac.objects)
    net.run((n + 1) * 10 * ms, namespace={})
    return dict(cfg=cfg, ac=ac, X=X, rewards=rewards, w0c=w0c, w0a=w0a, mc=mc, ma=ma,
                averaged=averaged, absorbing=absorbing, reevaluate=reevaluate)


def numpy_reference(d):
    """The same rules written out on plain arrays, period by period."""
    cfg, X = d["cfg"], d["X"]
    gam = np.array(cfg.gammas)
    wc, wa = d["w0c"].copy(), d["w0a"].copy()
    draws = np.asarray(d["ma"].draw).T
    first, enabled = True, False
    prev_p, x_prev = np.zeros(2), None
    trace = eb = np.zeros((3, 3))
    nd, block, acc = 0, 0, []
    deltas, outputs, lengths = [], np.zeros((len(X), 3)), []
    out = np.zeros(3)
    ends = set(np.cumsum(BLOCKS))
    for k in range(1, len(X)):                  # period 0 only began the episode
        x = X[k]
        acc.append(x)
        if k in ends:
            last = block in LAST
            xb = np.mean(acc, axis=0) if d["averaged"] else x
            p = wc.T @ xb
            if d["cfg"].rectified_critic:      # a firing rate: never below 0
                p = np.maximum(p, 0.0)
            delta = d["rewards"][block] + gam * p * (0 if (d["absorbing"] and last) else 1) \
                - (0 if first else prev_p)
            deltas.append(delta)
            lengths.append(len(acc))
            ua = wa.T @ xb                      # the decision uses the weights before learning
            trace = cfg.trace_decay * trace + eb / max(nd, 1)
            if not first:
                wc = wc + cfg.critic_learning_rate * np.outer(x_prev, delta)
                wa = wa + cfg.actor_learning_rate * delta[cfg.actor_critic] * trace
            if last:
                trace = np.zeros((3, 3))
            eb, nd = np.zeros((3, 3)), 0
            x_prev, prev_p, first, enabled = xb, p, last, not last
            acc, block = [], block + 1
            if enabled:
                pi = _sigmoid((ua - cfg.threshold) / cfg.temperature)
                out = (draws[k] < pi).astype(float)
                eb, nd = eb + np.outer(xb, out - pi), 1
            else:
                out = np.zeros(3)
        elif enabled and d["reevaluate"]:
            pi = _sigmoid((wa.T @ x - cfg.threshold) / cfg.temperature)
            out = (draws[k] < pi).astype(float)
            eb, nd = eb + np.outer(x, out - pi), nd + 1
        outputs[k] = out
    return dict(wc=wc, wa=wa, deltas=np.array(deltas), outputs=outputs, lengths=lengths)


@pytest.mark.parametrize("averaged, absorbing, reevaluate, rectified", [
    (True, False, False, False),      # as the reward pathway uses it
    (False, True, True, True),        # as the reaching circuit uses it
    (False, True, True, False),       # the reaching circuit with a linear critic
])
def test_brian2_actor_critic_equals_numpy_reference(averaged, absorbing, reevaluate, rectified):
    d = run_toy(averaged, absorbing, reevaluate, rectified)
    ref = numpy_reference(d)
    mc, ma = d["mc"], d["ma"]
    values = np.asarray(mc.value).T[np.asarray(mc.ended[0]) > 0.5]
    # the toy's random weights and features give negative predictions; rectified, they read 0
    assert np.any(values < 0) != rectified
    assert np.any(values == 0) == rectified
    ended = np.asarray(mc.ended[0]) > 0.5
    # blocks end when the trial logic says so, and have the length it gave them (one ends early)
    np.testing.assert_array_equal(np.asarray(mc.periods[0])[ended], BLOCKS)
    assert ref["lengths"] == BLOCKS
    np.testing.assert_allclose(np.asarray(mc.delta).T[ended], ref["deltas"], atol=1e-10)
    np.testing.assert_array_equal(np.asarray(ma.output).T[1:], ref["outputs"][1:])
    np.testing.assert_allclose(d["ac"].critic_matrix, ref["wc"], atol=1e-10)
    np.testing.assert_allclose(d["ac"].actor_matrix, ref["wa"], atol=1e-10)
    assert not np.allclose(ref["wa"], d["w0a"])            # the actors did learn
    if reevaluate:   # outputs changed within blocks, not only at their ends
        changes = np.any(np.diff(np.asarray(ma.output).T, axis=0) != 0, axis=1)
        assert np.any(changes & ~ended[1:])


def test_matrix_synapse_round_trip_and_bad_config():
    clock = Clock(dt=10 * ms, name="rt_clock")
    feats = NeuronGroup(4, "x : 1", name="rt_features")
    ac = build_actor_critic(feats, "x", ActorCriticConfig(n_critics=1, n_actors=2), clock=clock,
                            prefix="rt")
    m = np.arange(8.0).reshape(4, 2)
    matrix_to_synapses(ac.actor_weights, m)
    np.testing.assert_array_equal(synapses_to_matrix(ac.actor_weights, (4, 2)), m)
    np.testing.assert_array_equal(ac.actor_matrix, m)
    with pytest.raises(ConfigError, match="gamma"):
        ActorCriticConfig(n_critics=2, gamma=(0.9,))
    with pytest.raises(ConfigError, match="temperature"):
        ActorCriticConfig(temperature=0.0)
    with pytest.raises(ConfigError, match="no variable 'y'"):
        build_actor_critic(feats, "y", ActorCriticConfig(), clock=clock, prefix="bad")


def _set_features(feats, xs, k: int) -> None:
    """Period ``k``'s features (none before the first, ``k = -1``)."""
    if k >= 0:
        feats.x = xs[k]


def test_mutual_inhibition_decides_on_drive_minus_opponent():
    """Greedy outputs with opponents equal [u_k − β u_opp(k) > 0] evaluated in NumPy, for random
    weights and features; without inhibition both members of a pair can be on together."""
    rng = np.random.default_rng(3)
    clock = Clock(dt=10 * ms, name="mi_clock")
    feats = NeuronGroup(3, "x : 1", clock=clock, name="mi_features")
    cfg = ActorCriticConfig(n_actors=4, opponents=(1, 0, 3, -1), inhibition=0.7)
    ac = build_actor_critic(feats, "x", cfg, clock=clock, prefix="mi")
    w = rng.normal(size=(3, 4))
    ac.set_weights(actor=w)
    xs = rng.uniform(0, 1, (20, 3))
    seen = []
    # one run of 20 control periods (a run() per period costs a code generation each): each
    # period's features are set before the actors evaluate them, their outputs read after
    step = iter(range(-1, 20))
    set_x = NetworkOperation(lambda: _set_features(feats, xs, next(step)), clock=clock,
                             when="start", name="mi_set_features")
    read = NetworkOperation(lambda: seen.append(np.array(ac.actor.output[:])), clock=clock,
                            when="end", name="mi_read_outputs")
    net = Network(feats, *ac.objects, set_x, read, name="mi_network")
    ac.begin_episode(learn=False, explore=False, reevaluate=True)
    ac.end_block(0.0)
    net.run(21 * 10 * ms)
    opp = np.array([1, 0, 3, -1])
    for x, out in zip(xs, seen[1:]):
        u = x @ w
        expected = (u - 0.7 * np.where(opp >= 0, u[opp], 0.0)) > 0
        np.testing.assert_array_equal(out, expected.astype(float))
    assert len(seen) == 21
    with pytest.raises(ConfigError, match="opponents"):
        ActorCriticConfig(n_actors=2, opponents=(1, 2))
    with pytest.raises(ConfigError, match="inhibition"):
        ActorCriticConfig(inhibition=-1.0)


@pytest.mark.parametrize("rectified", [False, True])
def test_a_failure_is_rewarding_only_to_a_critic_that_predicts_below_zero(rectified):
    """The seed-2 stall of the reaching training (docs/reaching.md): an episode that ends without
    reward in a terminal state (absorbing) has ``δ = 0 − P_{t−1}``. With constant features and
    critic weights summing to −0.6, a linear critic predicts −0.6, so the failure is 0.6 better
    than predicted and the actor that was on is reinforced by ``η δ x (A − π)``; the rectified
    critic predicts 0, so nothing is learned from the failure."""
    clock = Clock(dt=10 * ms, name="fail_clock")
    feats = NeuronGroup(2, "x : 1", clock=clock, name="fail_features")
    feats.x = 1.0
    cfg = ActorCriticConfig(n_critics=1, n_actors=1, gamma=0.9, actor_learning_rate=1.0,
                            critic_learning_rate=0.0, threshold=-1.0, temperature=0.5,
                            averaged=False, rectified_critic=rectified)
    ac = build_actor_critic(feats, "x", cfg, clock=clock, prefix="fail", absorbing=True)
    ac.set_weights(critic=[[-0.8], [0.2]], actor=[[0.0], [0.0]])
    net = Network(feats, *ac.objects, name="fail_network")
    ac.begin_episode(learn=True, explore=True)
    ac.end_block(0.0)                      # the episode's first decision
    net.run(10 * ms)
    on, pi = ac.actor.output[0], ac.actor.probability[0]
    assert pi == pytest.approx(1 / (1 + np.exp(-2.0)))     # σ((0 − (−1)) / 0.5)
    ac.end_block(0.0, last=True)           # the episode fails: terminal, no reward
    net.run(10 * ms)
    p = 0.0 if rectified else -0.6
    assert ac.critic.delta[0] == pytest.approx(0.0 - p)
    np.testing.assert_allclose(ac.actor_matrix[:, 0], (0.0 - p) * 1.0 * (on - pi), atol=1e-12)
