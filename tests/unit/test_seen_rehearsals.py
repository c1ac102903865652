"""The planner's view of the agent's own rehearsals (``PlannerLearnerConfig.seen_rehearsals``):
views drawn from a generator of their own, the reference rehearsal made ahead, and copies fed
one perceived sequence each (numpy target; the last test runs the feed in a three-step Network)."""

import numpy as np
import pytest
from brian2 import Network, defaultclock

from circuits.observation import (PERCEIVED, CovertPlanner, InternalArmModel, ObservationConfig,
                                  train_state_estimation)
from circuits.state_estimation import ObservationModel, ObservationModelConfig
from spiking_obs.motor.force import HigherOrderForce
from spiking_obs.motor.primitives import fit_primitives
from spiking_obs.runtime import rng_for


@pytest.fixture(scope="module")
def parts():
    prims = fit_primitives(rng=rng_for(0, "test-seen", "primitives"), n_samples=300, n_test=50)
    models = train_state_estimation(rng_for(0, "test-seen"), n_labels=25, n_reaches=20,
                                    arm=prims.arm)
    return prims, models


def test_a_view_with_its_own_generator_leaves_the_models_draws_alone():
    xy = np.array([[0.3, 1.0], [-0.2, 0.9]])
    a = ObservationModel(ObservationModelConfig(noise_sd=0.05), rng=3)
    b = ObservationModel(ObservationModelConfig(noise_sd=0.05), rng=3)
    first = a.perceive(xy)
    b.perceive(xy, rng=np.random.default_rng(9))           # a view of its own
    np.testing.assert_array_equal(b.perceive(xy), first)    # b's own stream did not move
    # the same generator gives the same view; its noise has the model's σ
    many = np.tile(xy[:1], (4000, 1))
    v1 = a.perceive(many, rng=np.random.default_rng(1))
    v2 = a.perceive(many, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(v1, v2)
    assert np.std(v1 - a.config.frame.to_allocentric(many), axis=0) == pytest.approx(
        [0.05, 0.05], rel=0.05)


def test_the_reference_rehearsal_made_ahead_is_the_one_made_period_by_period(parts):
    prims, models = parts
    config = ObservationConfig()
    force = HigherOrderForce(20.0, 3.0, "up")
    start_xy, target = np.array([-0.5, 1.1]), np.array([0.5, 1.1])
    start = np.r_[prims.arm.inverse_kinematics(start_xy, elbow_up=True), 0.0, 0.0]
    live = InternalArmModel(prims, models, config, name="test_seen_live", driven=True)
    live.start(start, target, [force])
    hands = []
    for _ in range(config.n_steps):
        hands.append(prims.arm.forward_kinematics(live.state[:2]))
        live._tick(None)
    ahead = InternalArmModel(prims, models, config, name="test_seen_ahead", driven=True)
    ahead.rehearse = ahead.reference_rehearsal
    ahead.start(start, target, [force])
    planned = ahead.planned_hands()
    assert planned.shape == (1, config.n_steps, 2)
    np.testing.assert_allclose(planned[0], np.array(hands), atol=1e-9)
    for _ in range(config.n_steps):
        ahead._tick(None)
    np.testing.assert_array_equal(ahead.labels(), live.labels())
    # the rehearsal bends the path: it is not the start posture repeated
    assert np.linalg.norm(planned[0, -1] - planned[0, 0]) > 0.5


class _Bank:
    n_copies = 3

    def __init__(self):
        self.fed = []

    def set_som_labels(self, labels):
        self.fed.append(np.asarray(labels).copy())

    def states(self):
        return np.zeros((self.n_copies, 1))


class _Internal:
    def current_labels(self):
        return np.array([7])


def test_copies_read_a_perceived_sequence_each():
    config = ObservationConfig()
    bank = _Bank()
    feed = CovertPlanner(bank, _Internal(), config, "test_seen_feed", clock=None)
    table = np.arange(config.n_steps * 3).reshape(config.n_steps, 3)
    feed.start([PERCEIVED, PERCEIVED, 0], table)
    net = Network(feed.operation, name="test_seen_net")
    net.run(3 * defaultclock.dt, namespace={})          # three periods of the feed's clock
    np.testing.assert_array_equal(np.array(bank.fed), [[0, 1, 7], [3, 4, 7], [6, 7, 7]])


def test_seen_rehearsals_is_a_flag_and_off_by_default():
    from circuits.observation import PlannerLearnerConfig
    from spiking_obs.errors import ConfigError

    assert PlannerLearnerConfig().seen_rehearsals is False
    assert PlannerLearnerConfig(seen_rehearsals=True).seen_rehearsals is True
    with pytest.raises(ConfigError, match="seen_rehearsals"):
        PlannerLearnerConfig(seen_rehearsals="yes")
