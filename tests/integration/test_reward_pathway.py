"""The reward pathway in Brian2: the in-simulation critic against an independent NumPy TD(0),
the transfer of the response to earlier blocks, the actor on a small task, configs and names."""

import brian2
import numpy as np
import pytest
from brian2 import Network, StateMonitor, defaultclock, ms

from circuits.reward import (RewardConfig, Trial, TrialConfig, build_reward_pathway)
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import ColumnConfig

SMALL_COLUMN = ColumnConfig(n_layers=3, width=5)


def small_config(**kwds):
    base = dict(n_events=3, n_critics=2, column=SMALL_COLUMN, critic_learning_rate=0.2,
                gamma=(0.9, 0.6))
    base.update(kwds)
    return RewardConfig(**base)


def reference_td0(features, rewards, gamma, eta, n_critics):
    """Plain TD(0), written from eq 10 alone: v += η (r_t + γ v·x_t − v·x_{t−1}) x_{t−1}.

    ``gamma`` one per critic. 
    ``features`` (n_trials, n_blocks, n_features), ``rewards`` (n_trials, n_blocks). Each trial
    starts afresh: the prediction before block 1 is 0 and block 1 changes nothing.
    """
    w = np.zeros((features.shape[2], n_critics))
    deltas = np.zeros(rewards.shape + (n_critics,))
    preds = np.zeros_like(deltas)
    for trial in range(features.shape[0]):
        x_prev, p_prev = None, np.zeros(n_critics)
        for b in range(features.shape[1]):
            x = features[trial, b]
            p = x @ w
            delta = rewards[trial, b] + np.asarray(gamma) * p - p_prev
            if x_prev is not None:
                w = w + eta * np.outer(x_prev, delta)
            deltas[trial, b] = delta
            preds[trial, b] = p
            x_prev, p_prev = x, p
    return w, deltas, preds


@pytest.fixture(scope="module")
def trained():
    """One short training run shared by the tests below (numpy target, fixed seed)."""
    brian2.prefs.codegen.target = "numpy"
    defaultclock.dt = 0.1 * ms
    brian2.seed(7)
    config = small_config()
    trial = TrialConfig(n_blocks=5)
    pathway = build_reward_pathway(config, rng=3)
    # the readout units' output as Brian2 computes it, every step, at the operation's slot
    rates = StateMonitor(pathway.readout, "rate_in", record=True, when="start", order=-1,
                         name="test_reward_rates")
    net = Network(pathway.objects, rates)
    n_trials = 12
    duration = pathway.queue([trial.trial() for _ in range(n_trials)])
    net.run(duration, namespace={})
    return dict(pathway=pathway, rates=rates, config=config, trial=trial, n_trials=n_trials,
                net=net)


def test_critic_matches_numpy_td0_reference(trained):
    pathway, config, trial = trained["pathway"], trained["config"], trained["trial"]
    # block features from the recorded readouts: the critic samples the readout once per 10 ms
    # control period, in the step's groups slot (what the monitor at "start" shows one step later);
    # a queue started from idle begins its first block after the first control period
    rate = (np.asarray(trained["rates"].rate_in).T             # (n_steps, n_events)
            + np.asarray(pathway.readout.rate_bias[:]))
    steps_per_sample = int(round(float(config.sample_interval / defaultclock.dt)))
    steps_per_block = steps_per_sample * config.samples_per_block
    n_blocks_total = trained["n_trials"] * trial.n_blocks
    idx = (np.arange(n_blocks_total)[:, None] * steps_per_block
           + np.arange(1, config.samples_per_block + 1)[None, :] * steps_per_sample + 1)
    features = rate[idx].mean(axis=1).reshape(trained["n_trials"], trial.n_blocks, -1)
    rewards = np.zeros((trained["n_trials"], trial.n_blocks))
    rewards[:, trial.reward_block - 1] = trial.reward

    w_ref, d_ref, p_ref = reference_td0(features, rewards, config.gamma, config.critic_learning_rate,
                                 config.n_critics)
    history = pathway.history
    np.testing.assert_allclose(history["features"], features, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(pathway.critic_weights, w_ref, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(history["delta"], d_ref, rtol=1e-6, atol=1e-9)
    # the prediction is Brian2's own summed synaptic drive averaged over the block
    np.testing.assert_allclose(history["prediction"], p_ref, rtol=1e-6, atol=1e-9)
    # the monitored Brian2 variable holds the last block's δ
    np.testing.assert_allclose(np.asarray(pathway.critic.delta[:]), d_ref[-1, -1], atol=1e-9)
    assert np.all(pathway.critic_weights > -1e-9) and pathway.critic_weights.max() > 0.1


def test_response_moves_to_earlier_blocks(trained):
    h = trained["pathway"].history
    out = h["output"][:, :, 0]                                 # critic P1, r + P
    delta = h["delta"][:, :, 0]
    reward_block = trained["trial"].reward_block
    # first trial: the reward only
    np.testing.assert_allclose(out[0, : reward_block - 1], 0.0, atol=1e-9)
    assert out[0, reward_block - 1] == pytest.approx(1.0)
    # block 3 gains a prediction before block 2 does, and both grow with training
    assert out[-1, 2] > out[-1, 1] > out[-1, 0] >= 0.0
    assert out[-1, 2] > out[5, 2] > out[0, 2]
    level = 0.5 * out[-1, 2]
    first_b3 = np.argmax(out[:, 2] > level)
    first_b2 = np.argmax(out[:, 1] > level) if out[:, 1].max() > level else len(out)
    assert 0 < first_b3 < first_b2
    # the dopamine burst at the reward shrinks as the reward becomes predicted (12 trials:
    # measured 0.63, 0.44, 0.52 of the first trial's for (Brian2 seed, rng) (7, 3), (8, 4), (9, 5))
    assert delta[-1, reward_block - 1] < 0.75 * delta[0, reward_block - 1]


def test_omitted_reward_gives_a_dip(trained):
    pathway, trial = trained["pathway"], trained["trial"]
    net = trained["net"]
    trained["rates"].active = False
    w_before = pathway.critic_weights
    pathway.clear_history()
    duration = pathway.queue([trial.trial(rewarded=False, learn=False)])
    net.run(duration, namespace={})
    d = pathway.history["delta"][0, trial.reward_block - 1, 0]
    assert d < -0.3
    np.testing.assert_array_equal(pathway.critic_weights, w_before)   # probe: frozen


def test_actor_learns_the_correct_primitive_for_each_event():
    brian2.seed(2)      # exploration draws are Brian2's rand(); seeds 1, 2: first success at 8–16
    correct = {0: 2, 1: 0}                                     # event 0 → left, event 1 → up
    config = RewardConfig(n_events=2, n_critics=1, column=SMALL_COLUMN,
                          block_duration=40 * ms, critic_learning_rate=0.5,
                          actor_learning_rate=4.0, actor_threshold=0.3, actor_temperature=0.2)
    pathway = build_reward_pathway(config, rng=5)
    net = Network(pathway.objects)
    rng = np.random.default_rng(0)
    trials, targets = [], []
    for _ in range(80):
        k = int(rng.integers(2))
        events = np.zeros((2, 2), dtype=bool)
        events[0, k] = True
        target = np.eye(config.n_actors)[correct[k]]

        def reward(block, actions, target=target):
            return float(block == 1 and np.array_equal(actions, target))

        trials.append(Trial(events=events, reward=reward, event_duration=25 * ms))
        targets.append(target)
    net.run(pathway.queue(trials), namespace={})
    h = pathway.history
    success = h["reward"][:, 1, 0]
    assert success[-25:].mean() > success[:10].mean() + 0.4     # measured 0.84 vs 0.0–0.1
    # greedy policy: the actor drive per event is above threshold only for the correct primitive
    w = pathway.actor_weights
    x = h["features"][:, 0, :]                                 # block-1 features per trial
    for k, a in correct.items():
        ev = np.array([t.events[0, k] for t in trials])
        drive = x[ev].mean(axis=0) @ w
        assert np.argmax(drive) == a
        assert np.sum(drive > config.actor_threshold) == 1


@pytest.mark.parametrize("kwds, field", [
    (dict(gamma=1.5), "gamma"),
    (dict(gamma=-0.1), "gamma"),
    (dict(critic_learning_rate=-0.01), "critic_learning_rate"),
    (dict(actor_learning_rate=-1.0), "actor_learning_rate"),
    (dict(event_rate=1 * brian2.Hz), "event_rate"),
    (dict(block_duration=100 * ms, sample_interval=30 * ms), "sample_interval"),
    (dict(block_duration=100), "block_duration"),
    (dict(actor_temperature=0.0), "actor_temperature"),
    (dict(n_events=0), "n_events"),
])
def test_bad_reward_config_raises_naming_the_field(kwds, field):
    with pytest.raises(ConfigError, match=f"RewardConfig.{field}"):
        RewardConfig(**kwds)


@pytest.mark.parametrize("kwds, field", [
    (dict(n_blocks=6, reward_block=7), "reward_block"),
    (dict(n_blocks=6, reward_block=0), "reward_block"),
    (dict(n_blocks=4, event_blocks=(1, 2, 5)), "event_blocks"),
    (dict(event_duration=0 * ms), "event_duration"),
])
def test_bad_trial_config_raises_naming_the_field(kwds, field):
    with pytest.raises(ConfigError, match=f"TrialConfig.{field}"):
        TrialConfig(**kwds)


def test_builder_names_objects_and_never_runs():
    pathway = build_reward_pathway(small_config(), rng=1)
    names = sorted(o.name for o in pathway.objects)
    assert names == sorted(["reward_neurons", "reward_inputs", "reward_static", "reward_input",
                            "reward_readout", "reward_readout_synapses", "reward_critic",
                            "reward_critic_weights", "reward_actor", "reward_actor_weights",
                            "reward_dopamine", "reward_learning"])
    # one control clock for the trial logic and the whole actor-critic
    assert {o.clock.name for o in pathway.actor_critic.objects} == {"reward_control_clock"}
    assert pathway.operation.clock is pathway.clock
    assert len(pathway.critic) == 2 and len(pathway.actor) == 4
    again = build_reward_pathway(small_config(), rng=1)
    assert sorted(o.name for o in again.objects) == names
    with pytest.raises(ConfigError, match="Trial.events"):
        pathway.queue([Trial(events=np.zeros((4, 1), dtype=bool), reward=np.zeros(4))])
