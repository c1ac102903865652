"""TD critic (eq 10) and actor (eq 11, interpreted) rules of spiking_obs.learning.reference, on plain arrays.

Expectations are independent of the code under test: hand-computed updates, the analytic
discounted return of a deterministic chain, and a bandit whose correct answer is known.
"""

import numpy as np
import pytest

from spiking_obs.errors import ConfigError
from spiking_obs.learning.reference import (TDCritic, actor_eligibility, actor_probabilities,
                                  actor_update, critic_update, sample_actions, td_error)


def test_td_error_by_hand():
    # δ = r + γ P − P_prev, element by element for two critics
    delta = td_error([1.0, 0.0], [0.5, 2.0], [0.25, 1.0], gamma=0.8)
    np.testing.assert_allclose(delta, [1.0 + 0.4 - 0.25, 1.6 - 1.0])


def test_critic_update_is_outer_product_of_previous_features_and_delta():
    w = np.zeros((3, 2))
    critic_update(w, [1.0, 0.0, 2.0], [0.5, -1.0], learning_rate=0.1)
    np.testing.assert_allclose(w, [[0.05, -0.1], [0.0, 0.0], [0.1, -0.2]])


@pytest.mark.parametrize("call, field", [
    (lambda: td_error(0.0, [0.0], [0.0], gamma=1.5), "gamma"),
    (lambda: td_error(0.0, [0.0], [0.0], gamma=-0.1), "gamma"),
    (lambda: critic_update(np.zeros((1, 1)), [1.0], [1.0], learning_rate=-0.1), "learning_rate"),
    (lambda: actor_update(np.zeros((1, 1)), [[1.0]], 1.0, learning_rate=-1.0), "learning_rate"),
    (lambda: critic_update(np.zeros((2, 1)), [1.0], [1.0], learning_rate=0.1), "weights"),
    (lambda: td_error(np.nan, [0.0], [0.0], gamma=0.5), "reward"),
    (lambda: TDCritic(gamma=2.0, learning_rate=0.1), "gamma"),
    (lambda: actor_probabilities([0.0], 0.0, temperature=0.0), "temperature"),
])
def test_bad_arguments_raise_naming_the_field(call, field):
    with pytest.raises(ConfigError, match=field):
        call()


def chain_features(n_blocks):
    """Complete serial compound: one feature per block of the trial (a tapped delay line)."""
    return np.eye(n_blocks)


def train_chain(n_trials, gamma, eta, n_blocks=6, reward_block=4, omit_last=False):
    """Train TDCritic on the deterministic chain; return per-trial predictions and δ."""
    critic = TDCritic(gamma=gamma, learning_rate=eta)
    w = np.zeros((n_blocks, 1))
    features = chain_features(n_blocks)
    preds, deltas = [], []
    for trial in range(n_trials):
        critic.begin_episode()
        rewards = np.zeros(n_blocks)
        if not (omit_last and trial == n_trials - 1):
            rewards[reward_block - 1] = 1.0
        p_trial, d_trial = [], []
        for b in range(n_blocks):
            p_trial.append(float(w[:, 0] @ features[b]))
            d_trial.append(float(critic.step(w, features[b], rewards[b])[0]))
        preds.append(p_trial)
        deltas.append(d_trial)
    return np.array(preds), np.array(deltas)


def test_chain_prediction_converges_to_discounted_return():
    gamma, reward_block, n_blocks = 0.8, 4, 6
    preds, deltas = train_chain(400, gamma, 0.3, n_blocks, reward_block)
    # eq 9: P_t = r_{t+1} + γ r_{t+2} + ... with one reward of 1 at block 4 (1-based)
    expected = np.array([gamma ** (reward_block - 2 - b) if b < reward_block - 1 else 0.0
                         for b in range(n_blocks)])
    np.testing.assert_allclose(preds[-1], expected, atol=1e-3)
    # the reward is fully predicted: no dopamine burst at it any more
    assert abs(deltas[-1][reward_block - 1]) < 1e-3
    # the only remaining response is at the first block (the unpredicted cue): γ P_1
    assert deltas[-1][0] == pytest.approx(gamma * expected[0], abs=1e-3)


def test_first_trial_delta_is_the_reward():
    _, deltas = train_chain(1, 0.9, 0.1)
    np.testing.assert_allclose(deltas[0], [0, 0, 0, 1, 0, 0])


def test_response_moves_earlier_with_training():
    gamma = 0.9
    preds, deltas = train_chain(120, gamma, 0.05)
    half = 0.5
    first_b3 = int(np.argmax(preds[:, 2] > half))          # block 3 (1-based) predicts r at 4
    first_b2 = int(np.argmax(preds[:, 1] > half * gamma))  # block 2 predicts γ r
    assert preds[:, 2].max() > half and preds[:, 1].max() > half * gamma
    assert 0 < first_b3 < first_b2
    # the latest block with a positive burst of δ moves from the reward block to earlier blocks
    peak_block = np.argmax(deltas, axis=1)
    assert peak_block[0] == 3
    assert peak_block[-1] < 3
    assert np.all(np.diff(peak_block[::10]) <= 0)


def test_omitted_reward_gives_a_dip():
    preds, deltas = train_chain(300, 0.9, 0.2, omit_last=True)
    # δ at the reward block = 0 + γ P_4 − P_3 = −1 when the reward is predicted and omitted
    assert deltas[-1][3] == pytest.approx(-1.0, abs=0.02)
    assert deltas[-2][3] == pytest.approx(0.0, abs=0.02)


def test_learning_flag_freezes_weights():
    critic = TDCritic(gamma=0.9, learning_rate=0.5)
    w = np.ones((2, 1))
    critic.step(w, [1.0, 0.0], 0.0, learn=False)
    critic.step(w, [0.0, 1.0], 1.0, learn=False)
    np.testing.assert_array_equal(w, 1.0)


def test_actor_probabilities_and_sampling():
    p = actor_probabilities([-10.0, 0.5, 10.0], threshold=0.5, temperature=0.5)
    assert p[0] < 1e-6 and p[1] == pytest.approx(0.5) and p[2] > 1 - 1e-6
    rng = np.random.default_rng(3)
    samples = np.array([sample_actions([0.2, 0.8], rng) for _ in range(4000)])
    assert set(np.unique(samples)) <= {0.0, 1.0}
    np.testing.assert_allclose(samples.mean(axis=0), [0.2, 0.8], atol=0.03)


def test_actor_eligibility_by_hand():
    e = actor_eligibility([2.0, 0.0], [1.0, 0.0], [0.25, 0.5])
    np.testing.assert_allclose(e, [[1.5, -1.0], [0.0, 0.0]])


def test_actor_learns_the_correct_primitive_for_each_event():
    """Contextual bandit: event k on → reward 1 only if exactly primitive correct[k] is active."""
    n_events, n_actors, correct = 3, 4, [2, 0, 3]
    rng = np.random.default_rng(11)
    critic = TDCritic(gamma=0.9, learning_rate=0.3)
    w_critic = np.zeros((n_events, 1))
    w_actor = np.zeros((n_events, n_actors))
    successes = []
    for _ in range(250):
        k = rng.integers(n_events)
        x = np.eye(n_events)[k]
        p = actor_probabilities(w_actor.T @ x, threshold=0.5, temperature=0.3)
        a = sample_actions(p, rng)
        r = float(np.array_equal(a, np.eye(n_actors)[correct[k]]))
        critic.begin_episode()
        critic.step(w_critic, x, 0.0)                        # block 1: the event, action chosen
        delta = critic.step(w_critic, np.zeros(n_events), r)  # block 2: the outcome
        actor_update(w_actor, actor_eligibility(x, a, p), delta, learning_rate=1.0)
        successes.append(r)
    assert np.mean(successes[:30]) < 0.4
    assert np.mean(successes[-50:]) > 0.8
    # the greedy policy: for every event only the correct actor has drive above threshold
    np.testing.assert_array_equal(w_actor.argmax(axis=1), correct)
    assert np.all((w_actor > 0.5).sum(axis=1) == 1)

