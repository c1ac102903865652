"""The one agent with its trained parts (issue 24 §3; docs/model.md §0).

:func:`circuits.agent.build_agent` builds every pathway into one set of named Brian2 objects; its
reaching circuit and attractor come out untrained. Here the experiment layer loads what the
experiments trained, each from the store that keeps it for the process (trained once, then
loaded, never retrained):

* the **reaching policy**, trained as Fig 16 trains it
  (:func:`analysis.experiments.demonstrations.trained_policy`, store kind ``"reaching.policy"``):
  the distance readout, the actor and the critic weights, and the movement rules it was
  trained with (:meth:`circuits.agent.Agent.load_policy`);
* the **attractor readout** of Figs 17–20
  (:func:`analysis.experiments.attractor.trained_attractor`, kind ``"observation.attractor"``):
  the agent's higher-order circuit is then the attractor's circuit
  (:func:`~analysis.experiments.attractor.attractor_circuit_config` of the observation config,
  drawn from the rig's key :data:`analysis.experiments.higher_order.CIRCUIT_KEY`), so its
  readout transfers (:meth:`circuits.agent.Agent.load_attractor`).

Why here and not in :mod:`circuits.agent`: the agent's methods copy values between two built
circuits and check that they are the same circuit (a circuit-level operation, no Network); which
trained artefact belongs to which agent (the training protocol, the sizes, the store and its
keys) is the experiments' (the house rule: circuits describe and build, experiments own the
Network, the protocol and the caches).

The returned agent has no Network: its caller builds one of ``agent.objects`` and runs it.
"""

from __future__ import annotations

import dataclasses

from analysis.experiments.attractor import (ATTRACTOR_SIZES, AttractorSizes, TrainedAttractor,
                                            attractor_circuit_config, trained_attractor)
from analysis.experiments.demonstrations import LearnedPolicy, trained_policy
from analysis.experiments.higher_order import CIRCUIT_KEY
from analysis.experiments.reaching import quick_config
from circuits.agent import Agent, AgentConfig, build_agent
from circuits.observation import ObservationConfig
from circuits.reaching import ReachingConfig
from spiking_obs.config import check_choice, check_instance, check_int
from spiking_obs.errors import ConfigError

__all__ = ["trained_agent_config", "trained_agent", "load_policy", "load_attractor"]


def trained_agent_config(quick: bool, observation: ObservationConfig | None = None
                         ) -> AgentConfig:
    """The config of an agent that carries the trained parts: the pathways of
    :meth:`AgentConfig.quick` (``quick``) or :class:`AgentConfig`'s defaults, with the reaching
    circuit Fig 16 trains at that size (:func:`~analysis.experiments.reaching.quick_config`'s
    or the paper's :class:`~circuits.reaching.ReachingConfig`) and the higher-order circuit of
    the attractor trained for ``observation`` (default ``ObservationConfig()``, Figs 18–20's:
    Fig 17's 5 × 5 × 5 liquids at either size, ``force_scale`` 40 N, decays 1.5–7.5 /s; the
    agent's own default is 20 N, 1.5–6 /s, and its quick one 3 × 3 × 3 liquids)."""
    observation = ObservationConfig() if observation is None else observation
    check_instance("trained_agent_config", "observation", observation, ObservationConfig)
    base = AgentConfig.quick() if quick else AgentConfig()
    reaching = quick_config().circuit if quick else ReachingConfig()
    return dataclasses.replace(base, reaching=reaching,
                               higher_order=attractor_circuit_config(observation))


def load_policy(agent: Agent, policy: LearnedPolicy) -> None:
    """Load a trained :class:`~analysis.experiments.demonstrations.LearnedPolicy` (same seed and
    reaching config) into ``agent``: its trained network state (stored as
    ``"learned_policy"``) is restored first, then its circuit's trained values and its movement
    rules are copied (:meth:`circuits.agent.Agent.load_policy`)."""
    if not isinstance(policy, LearnedPolicy):
        raise ConfigError(f"load_policy.policy: expected a trained LearnedPolicy "
                          f"(trained_policy(seed, quick)), got {policy!r}")
    exp = policy.experiment
    exp.network.restore("learned_policy")
    agent.load_policy(exp.circuit, seed=policy.seed, rules=exp.training.rules)


def load_attractor(agent: Agent, attractor: TrainedAttractor) -> None:
    """Load a :class:`~analysis.experiments.attractor.TrainedAttractor`'s readout (same seed,
    circuit and structure key) into ``agent`` (:meth:`circuits.agent.Agent.load_attractor`)."""
    if not isinstance(attractor, TrainedAttractor):
        raise ConfigError(f"load_attractor.attractor: expected a TrainedAttractor "
                          f"(trained_attractor(seed, config, sizes)), got {attractor!r}")
    attractor.rig.net.restore("trained")
    agent.load_attractor(attractor.rig.circuit, seed=attractor.seed)


def trained_agent(seed: int, quick: bool, *, observation: ObservationConfig | None = None,
                  attractor_sizes=None, policy: bool = True, attractor: bool = True,
                  prefix: str = "agent") -> Agent:
    """Agent ``seed`` built by :func:`~circuits.agent.build_agent` with
    :func:`trained_agent_config` and the trained parts loaded from the store (trained there
    first if this process has not trained them yet).

    Parameters
    ----------
    seed : int
    quick : bool
        Fig 16's ``--quick`` policy and the quick pathways (else the paper's).
    observation : ObservationConfig, optional
        The observation config the attractor is trained for (default Figs 18–20's).
    attractor_sizes : analysis.experiments.attractor.AttractorSizes, optional
        Its training grid (default :data:`~analysis.experiments.attractor.ATTRACTOR_SIZES` of
        the size).
    policy, attractor : bool
        Load the policy, the attractor readout (``False``: leave that part untrained, a control).
    prefix : str
        The agent's object-name prefix.
    """
    seed = check_int("trained_agent", "seed", seed, minimum=0)
    check_choice("trained_agent", "quick", quick, (True, False))
    observation = ObservationConfig() if observation is None else observation
    config = trained_agent_config(quick, observation)
    sizes = attractor_sizes or (ATTRACTOR_SIZES.quick if quick else ATTRACTOR_SIZES.paper)
    check_instance("trained_agent", "attractor_sizes", sizes, AttractorSizes)
    # trained before the agent is built (both seed Brian2 while they train)
    trained_pol = trained_policy(seed, quick) if policy else None
    trained_att = trained_attractor(seed, observation, sizes) if attractor else None
    agent = build_agent(config, rng=seed, prefix=prefix,
                        structure_keys={"higher_order": CIRCUIT_KEY})
    if trained_pol is not None:
        load_policy(agent, trained_pol)
    if trained_att is not None:
        load_attractor(agent, trained_att)
    return agent
