"""Paper-size reaching: the learned policy (square, four blocks, binary reward) follows targets.

Marked ``long`` (deselected by default; run with ``pytest -m long``): ~3–5 min on the Cython target.
"""

import numpy as np
import pytest

from analysis.experiments.reaching import ReachingExperiment
from circuits.reaching import ReachingConfig
from spiking_obs.motor.trajectories import random_test_trajectories, trajectory_error

pytestmark = [pytest.mark.long, pytest.mark.cython]


def test_trained_policy_reaches_fixed_target_and_follows_trajectories():
    session = ReachingExperiment(ReachingConfig(), seed=0)
    session.train_distance()
    report = session.train_policy()
    print("trials", report.trials, report.trials_per_block, "converged", report.converged)
    assert report.converged
    assert session.circuit.policy_agreement() >= 0.75
    target = np.array([0.1, 1.15])
    for start in [(-0.25, 1.15), (0.4, 1.2), (0.1, 1.45), (0.05, 0.9)]:
        run = session.follow([target], start=start)
        assert np.hypot(*(run["hand"] - target).T).min() < 0.05
    trajs = random_test_trajectories(5, np.random.default_rng(1))
    errors = [trajectory_error(t, session.follow(t)["hand"]) for t in trajs]
    print("errors %", np.round(errors, 2))
    assert np.mean(errors) < 3.0
