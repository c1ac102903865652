"""A trained reaching policy saved to one file and read back: weights, config and seed."""

import json

import numpy as np
import pytest

from spiking_obs.errors import ConfigError
from spiking_obs.runner.trained import config_from_json, config_to_json, load_trained, save_trained


def test_a_reaching_policy_round_trips(tmp_path):
    from circuits.distance import DistanceConfig
    from circuits.reaching import build_reaching_circuit, load_reaching_policy, ReachingConfig
    from circuits.reaching import save_reaching_policy
    from spiking_obs.substrate.liquid import LiquidConfig

    config = ReachingConfig(distance=DistanceConfig(liquid=LiquidConfig(shape=(3, 3, 3))),
                            gain=7.0)
    circuit = build_reaching_circuit(config, seed=3)
    rng = np.random.default_rng(0)
    n = circuit.distance.n_neurons
    circuit.distance.set_weights(rng.normal(size=(n, 2)), rng.normal(size=2))
    circuit.actor_critic.set_weights(actor=rng.normal(size=circuit.actor_critic.actor_matrix.shape),
                                     critic=rng.normal(size=(5, 1)))
    path = save_reaching_policy(tmp_path / "policy.npz", circuit, seed=3, trials=7)

    again = load_reaching_policy(path)
    assert again.config == config
    np.testing.assert_array_equal(again.actor_critic.actor_matrix, circuit.actor_critic.actor_matrix)
    np.testing.assert_array_equal(again.actor_critic.critic_matrix,
                                  circuit.actor_critic.critic_matrix)
    for a, b in zip(again.distance.weights(), circuit.distance.weights()):
        np.testing.assert_array_equal(a, b)
    saved = load_trained(path, kind="reaching-policy")
    assert saved.seed == 3 and saved.provenance["code_version"].startswith("sha256:")
    with pytest.raises(ConfigError, match="holds a 'reaching-policy', expected 'agent'"):
        load_trained(path, kind="agent")


def test_configs_with_quantities_and_tuples_round_trip():
    from brian2 import ms, nA
    from spiking_obs.substrate.liquid import LiquidConfig

    config = LiquidConfig(shape=(4, 3, 2), i_background=(13.0 * nA, 14.0 * nA))
    data = json.loads(json.dumps(config_to_json(config)))
    assert config_from_json(data) == config
    assert config_from_json(config_to_json((1 * ms, [2, 3]))) == (1 * ms, [2, 3])


def test_files_that_are_not_trained_circuits_are_refused(tmp_path):
    np.savez(tmp_path / "plain.npz", w=np.ones(3))
    with pytest.raises(ConfigError, match="has no __meta__ entry"):
        load_trained(tmp_path / "plain.npz")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="cannot read"):
        load_trained(tmp_path / "bad.npz")
    bad = {"__dataclass__": "os:PathLike"}        # only this project's classes are rebuilt
    with pytest.raises(ConfigError, match="not one of this project's packages"):
        config_from_json(bad)
    with pytest.raises(ConfigError, match="weights must be finite"):
        save_trained(tmp_path / "x.npz", kind="k", config=None, seed=0, arrays={"w": [np.nan]})
    with pytest.raises(ConfigError, match="seed"):
        save_trained(tmp_path / "x.npz", kind="k", config=None, seed=-1, arrays={})
