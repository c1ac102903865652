"""Bad input to the learned-policy demonstrator: one ConfigError naming the parameter, the value
and what is accepted (nothing is trained or run)."""

import pytest

from analysis.experiments.demonstrations import demonstrate_learned
from analysis.experiments.observation import Sizes, demonstration_set, run_set
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import HigherOrderForce
from spiking_obs.runner.reproduce import run_reproduction


def test_an_unknown_demonstrator_is_named_with_what_is_accepted():
    sizes = Sizes(n_seeds=1, n_demos=1, n_trials=1)
    with pytest.raises(ConfigError, match=r"run_set.demonstrator: expected one of "
                                          r"\['learned', 'reference'\], got 'lerned'"):
        run_set(0, sizes, demonstrator="lerned")
    with pytest.raises(ConfigError, match=r"demonstration_set.demonstrator: .*got 'agent'"):
        demonstration_set(None, 1, 0, demonstrator="agent")


def test_the_figures_setting_refuses_an_unknown_demonstrator(tmp_path):
    with pytest.raises(ConfigError, match=r"setting demonstrator: expected str in "
                                          r"\['reference', 'learned'\], got 'robot'"):
        run_reproduction("fig19", str(tmp_path), quick=True, settings={"demonstrator": "robot"})


def test_learned_demonstrations_need_the_trained_policy():
    with pytest.raises(ConfigError, match=r"demonstration_set.policy: demonstrator='learned' "
                                          r"needs the trained reaching policy .*got None"):
        demonstration_set(None, 1, 0, demonstrator="learned")
    with pytest.raises(ConfigError, match=r"demonstrate_learned.policy: expected a "
                                          r"LearnedPolicy"):
        demonstrate_learned("policy", (0, 1), (0.2, 1.0), HigherOrderForce(1.0, 1.0, "up"))


def test_a_demonstration_outside_the_workspace_is_refused_before_it_runs():
    from brian2 import ms

    from circuits.distance import DistanceConfig
    from circuits.reaching import DemonstratingController, ReachingConfig, build_reaching_circuit
    from spiking_obs.errors import UnreachableTargetError
    from spiking_obs.substrate.liquid import LiquidConfig

    circuit = build_reaching_circuit(ReachingConfig(
        distance=DistanceConfig(liquid=LiquidConfig(shape=(2, 2, 2))), settle=0 * ms), seed=0)
    ctl = DemonstratingController(circuit)
    # point 1 of (start, target): the target
    with pytest.raises(UnreachableTargetError, match=r"point 1 at \(0.000, 3.000\) m is 3.000 m "
                                                     r"from the shoulder"):
        ctl.demonstrate((0.0, 1.0), (0.0, 3.0), HigherOrderForce(1.0, 1.0, "up"))
    with pytest.raises(ConfigError, match=r"DemonstratingController.force: expected a "
                                          r"HigherOrderForce, a ForceProfile or None"):
        ctl.demonstrate((0.0, 1.0), (0.2, 1.1), 5.0)


def test_an_unknown_internal_model_and_the_lm_learner_on_the_policy_are_refused(tmp_path):
    from analysis.experiments.observation import ObservationExperiment
    from circuits.observation import ObservationConfig

    sizes = Sizes(n_seeds=1, n_demos=1, n_trials=1)
    with pytest.raises(ConfigError, match=r"run_set.internal_model: expected one of "
                                          r"\['agent', 'policy', 'reference'\], got 'mirror'"):
        run_set(0, sizes, internal_model="mirror")
    with pytest.raises(ConfigError, match=r"setting internal_model: expected str in "
                                          r"\['reference', 'policy', 'agent'\], got 'copy'"):
        run_reproduction("fig18", str(tmp_path), quick=True, settings={"internal_model": "copy"})
    with pytest.raises(ConfigError, match=r"ObservationExperiment.internal_policy: "
                                          r"internal_model='policy' needs .*got 'p'"):
        ObservationExperiment(0, internal_policy="p", config=ObservationConfig(learner="lm"))
    # rehearsing on the agent's covert mode needs the agent (the learned demonstrator's)
    with pytest.raises(ConfigError, match=r"run_set.internal_model: 'agent' rehearses on the "
                                          r"agent .*got demonstrator='reference'"):
        run_set(0, sizes, internal_model="agent", demonstrator="reference")
    with pytest.raises(ConfigError, match=r"ObservationExperiment.covert_agent: rehearsing on "
                                          r"the agent needs an agent.*agent=None"):
        ObservationExperiment(0, covert_agent=True)
    with pytest.raises(ConfigError, match=r"ObservationExperiment.covert_agent: expected one "
                                          r"of \['False', 'True'\], got 'yes'"):
        ObservationExperiment(0, covert_agent="yes")


def test_bad_input_to_the_standalone_policy_is_refused_before_anything_is_built():
    """An unknown engine, a StandalonePolicy of something not trained, a force the standalone
    loop cannot apply: one ConfigError each (nothing is trained, built or run)."""
    from types import SimpleNamespace

    from analysis.experiments.demonstrations import StandalonePolicy, trained_policy
    from circuits.reaching_loop import ReachingLoop

    sizes = Sizes(n_seeds=1, n_demos=1, n_trials=1)
    with pytest.raises(ConfigError, match=r"engine: expected one of \['runtime', 'standalone'\]"
                                          r", got 'gpu'"):
        trained_policy(0, True, engine="gpu")
    with pytest.raises(ConfigError, match=r"engine: .*got 'gpu'"):
        run_set(0, sizes, engine="gpu")
    with pytest.raises(ConfigError, match=r"StandalonePolicy.policy: expected a trained "
                                          r"LearnedPolicy .*got 'policy'"):
        StandalonePolicy("policy")
    loop = ReachingLoop(None, SimpleNamespace(), {}, [], None, None, None, slots=4)
    with pytest.raises(ConfigError, match=r"ReachingLoop.force_args.force: expected a "
                                          r"HigherOrderForce, a ForceProfile or None, got 5.0"):
        loop.force_args(5.0)
