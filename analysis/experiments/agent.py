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

:func:`trained_agent` returns an agent without a Network. :func:`agent_rig` gives the agent the
figures execute on (Figs 19/20): the trained agent of one seed and size with its ``Network``
(:class:`AgentRig`), built once per process under the store kind ``"agent.rig"`` and reused by
every condition, figure and test of that process; :meth:`AgentRig.reach` runs one fixed-length
execution from one stored network state, seeded from the reach's key.
"""

from __future__ import annotations

import dataclasses

import brian2
import numpy as np
from brian2 import Network, second

from analysis.experiments.attractor import (ATTRACTOR_SIZES, AttractorSizes, TrainedAttractor,
                                            attractor_circuit_config, trained_attractor)
from analysis.experiments.demonstrations import LearnedPolicy, reach_key, trained_policy
from analysis.experiments.higher_order import CIRCUIT_KEY
from analysis.experiments.reaching import quick_config, reach_record
from analysis.experiments.store import STORE
from circuits.agent import FORCE_SOURCES, Agent, AgentConfig, build_agent
from circuits.observation import ObservationConfig
from circuits.reaching import ReachingConfig
from spiking_obs.config import check_choice, check_instance, check_int
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import AttractorForce, HigherOrderForce
from spiking_obs.engine import coupling, register
from spiking_obs.runtime import check_engine, frozen_gc, rng_for

__all__ = ["trained_agent_config", "trained_agent", "load_policy", "load_attractor", "AgentRig",
           "agent_rig", "AgentReach", "CovertReach", "checked_reach"]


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


def checked_reach(who: str, agent: Agent, start, target, force, n_periods, force_source: str,
                  key) -> tuple:
    """An execution's arguments checked as either engine's rig checks them (``who`` names the
    caller in the errors): ``(n_periods, start, target, drive, seed)``, the drive ``force``
    clipped into what the attractor codes (``force_source="attractor"``, else ``force``), the
    seed of the reach's draws keyed by the agent's seed, ``key`` and the reach."""
    n = check_int(who, "n_periods", n_periods, minimum=1)
    check_choice(who, "force_source", force_source, FORCE_SOURCES)
    if force is not None and not isinstance(force, HigherOrderForce):
        raise ConfigError(f"{who}.force: expected a HigherOrderForce or None, got {force!r}")
    start, target = agent.controller.check_points([start, target], who)
    seed = int(rng_for(agent.seed, "agent-execution", *key,
                       *reach_key(start, target, force)).integers(2**31))
    drive = force
    if force is not None and force_source == "attractor":
        drive = HigherOrderForce(*agent.higher_order.config.coded(force.f0, force.decay),
                                 force.direction)
    return n, start, target, drive, seed


@dataclasses.dataclass(frozen=True)
class AgentReach:
    """One fixed-length execution on the agent (:meth:`AgentRig.reach`), arrays in SI units.

    Attributes
    ----------
    time : ndarray (n + 1,)
        Seconds from movement onset, one row per control period.
    states : ndarray (n + 1, 4)
        The executing arm's state (rad, rad/s) at those periods (row 0: at rest at the start).
    hand : ndarray (n + 1, 2)
        Its hand (m).
    force : AttractorForce or None
        The attractor's readout force the torque applied in each of the ``n`` periods from
        onset (N), with the parameters it was driven with; ``None`` without a force or with the
        analytic source.
    """

    time: np.ndarray
    states: np.ndarray
    hand: np.ndarray
    force: AttractorForce | None


@dataclasses.dataclass(frozen=True)
class CovertReach:
    """One covert rehearsal on the agent (:meth:`AgentRig.observe`): the internal copy's reach,
    arrays in SI units.

    Attributes
    ----------
    time, states, hand
        As :class:`AgentReach`'s, of the internal copy (its state and its hand by kinematics).
    labels : ndarray (n,) of int
        The covert labels: the map's label of the forward model's estimate of the copy's hand at
        each of the ``n`` periods from onset (:meth:`circuits.observation.InternalArmModel.
        label_now`).
    plant : ndarray (2, 4)
        The executing plant's state before and after the rehearsal (equal, bit for bit: covert
        mode never moves it).
    """

    time: np.ndarray
    states: np.ndarray
    hand: np.ndarray
    labels: np.ndarray
    plant: np.ndarray


class AgentRig:
    """The trained agent and the ``Network`` that runs it (the experiment owns it): every
    execution of Figs 19/20 is :meth:`reach` here.

    On construction the Network of ``agent.objects`` (with a monitor of the higher-order
    readout's ``out`` every control period, ``force_monitor``) is built and its state stored
    (:attr:`STATE`); every :meth:`reach` restores it and seeds Brian2 from the seed and the
    reach's key, so an execution does not depend on what ran before it (as
    :meth:`analysis.experiments.demonstrations.LearnedPolicy.reach`). The runtime engine's; the
    standalone engine's is :class:`analysis.experiments.agent_standalone.StandaloneAgentRig`
    (``agent_rig(..., engine="standalone")``).

    Parameters
    ----------
    agent : circuits.agent.Agent
        Built by :func:`trained_agent` (its seed is the rig's).
    record_attractor : bool
        Also record the spikes of the agent's attractor liquid (its 125 neurons only, a
        ``SpikeMonitor`` of the merged liquid's ``Subgroup``, named
        ``f"{prefix}_attractor_spikes"``): :attr:`attractor_spikes` holds the last
        :meth:`reach`'s (the stored state's monitor is empty), for rasters (the notebooks).
        Default ``False``: no monitor (the figures record none).
    """

    #: The name of the stored network state every reach starts from.
    STATE = "agent_rig"

    def __init__(self, agent: Agent, *, record_attractor: bool = False):
        if not isinstance(agent, Agent) or agent.seed is None:
            raise ConfigError(f"AgentRig.agent: expected an Agent built by build_agent(rng=seed) "
                              f"(trained_agent(seed, quick)), got {agent!r}")
        check_choice("AgentRig", "record_attractor", record_attractor, (True, False))
        self.agent = agent
        self.force_monitor = agent.state_monitor(f"{agent.prefix}_higher_order_unit", "out",
                                                 record=0, dt=agent.reaching.clock.dt)
        #: the attractor liquid's spikes in the last reach (``None`` unless ``record_attractor``)
        self.attractor_spikes = agent.spike_monitor("attractor") if record_attractor else None
        self.network = Network(agent.objects, name=f"{agent.prefix}_network")
        self.network.store(self.STATE)

    @property
    def seed(self) -> int:
        return self.agent.seed

    @property
    def plant(self):
        """The executing plant: the agent's one arm bridge (``reaching_arm``)."""
        return self.agent.bridge

    def store_key(self) -> tuple:
        """What the rig depends on: the agent's seed, config and structure keys."""
        return (self.agent.seed, self.agent.config, tuple(sorted(self.agent.structure_keys
                                                                 .items())))

    def reach(self, start, target, force: HigherOrderForce | None, n_periods: int,
              object_label: int | None = None, *, key=(),
              force_source: str = "attractor") -> AgentReach:
        """One execution from rest at ``start`` to ``target`` (m): ``agent.execute(start,
        [target], force=force, object_label=object_label, fixed_length=True)`` and a run of
        ``settle + n_periods + 1`` control periods whatever the hand does (the target shown
        throughout), sampled as :meth:`~analysis.experiments.demonstrations.LearnedPolicy.reach`
        samples a demonstration: row ``k`` at ``k`` control periods after movement onset.

        ``force``: its ``(F0, decay)`` drive the agent's attractor, free running from onset,
        and the Brian2 readout's force pushes along its direction, live (``None``: no
        higher-order torque); a value outside what the attractor's spike trains code is
        clipped into it (:meth:`circuits.higher_order.HigherOrderConfig.coded`, as
        :meth:`analysis.experiments.attractor.TrainedAttractor.inputs` clips it; the recorded
        force keeps the unclipped parameters as its ``analytic``). ``force_source``
        (:data:`circuits.agent.FORCE_SOURCES`): ``"analytic"`` applies ``F0·exp(−decay t)`` instead (the metrics' reference only).
        ``key``: after the seed, the key of Brian2's seed (default: the reach's own,
        :func:`~analysis.experiments.demonstrations.reach_key`, so the same reach draws the
        same spikes in every figure and condition; the analytic reference draws as the
        attractor's execution of the same parameters).
        """
        agent = self.agent
        n, start, target, drive, seed = checked_reach("AgentRig.reach", agent, start, target,
                                                      force, n_periods, force_source, key)
        onset, dt = self._run(lambda: agent.execute(
            start, [target], force=drive, object_label=object_label, fixed_length=True,
            force_source=force_source), n, seed)
        bridge = agent.bridge
        states = np.vstack([bridge.history()["y"][onset:], bridge.state])
        time_s, states, hand = reach_record("AgentRig.reach", agent.reaching.arm, states, n, dt)
        applied = agent.controller.applied_force
        recorded = None
        if force is not None and force_source == "attractor":
            if len(applied) != n:
                raise ConfigError(f"AgentRig.reach: the attractor force was applied in "
                                  f"{len(applied)} periods, expected {n}")
            recorded = AttractorForce(applied, force.f0, force.decay, force.direction, dt)
        return AgentReach(time_s, states, hand, recorded)


    def _run(self, begin, n: int, seed: int) -> tuple[int, float]:
        """From the stored state (:attr:`STATE`), Brian2 seeded with ``seed``: ``begin()`` starts
        the movement, then ``settle + n + 1`` control periods run. Returns the onset period and
        the control period (s)."""
        agent, net = self.agent, self.network
        net.restore(self.STATE)
        brian2.seed(seed)
        begin()
        onset = agent.controller.onset_period()
        dt = agent.config.reaching.control_period_s
        try:
            with frozen_gc():
                net.run((onset + n + 1) * dt * second, namespace={})
        finally:
            agent.finish()
        return onset, dt

    def observe(self, start, target, force: HigherOrderForce | None, n_periods: int,
                object_label: int | None = None, *, key=()) -> CovertReach:
        """One covert rehearsal in the agent's covert mode (:meth:`circuits.agent.Agent.observe`):
        the executing arm (:attr:`plant`) stays where it is, checked by the controller every
        control period (a :class:`~spiking_obs.errors.PlantError` if it moved) and compared
        here before and after; the internal copy starts at rest at ``start`` and the same motor
        command, with ``force``'s attractor force live as in :meth:`reach`, drives it to
        ``target`` for ``settle + n_periods + 1`` control periods. The arguments, checks and
        draws are :meth:`reach`'s (the same ``key`` draws the same spikes: the copy then moves
        as the execution would). Returns a :class:`CovertReach`."""
        agent = self.agent
        n, start, target, drive, seed = checked_reach("AgentRig.observe", agent, start, target,
                                                      force, n_periods, "attractor", key)
        before = np.array(self.plant.state, dtype=float, copy=True)
        onset, dt = self._run(lambda: agent.observe(
            start, [target], force=drive, object_label=object_label, fixed_length=True), n, seed)
        # the copy's state at the start of each period from onset (the controller labels it
        # then, before the period's torque steps it)
        states = agent.internal.path()[onset:]
        time_s, states, hand = reach_record("AgentRig.observe", agent.reaching.arm, states, n, dt)
        labels = agent.covert_labels()[onset:onset + n].copy()
        plant = np.stack([before, np.array(self.plant.state, dtype=float, copy=True)])
        return CovertReach(time_s, states, hand, labels, plant)


def agent_rig(seed: int, quick: bool, *, observation: ObservationConfig | None = None,
              attractor_sizes: AttractorSizes | None = None, engine: str | None = None,
              record_attractor: bool = False):
    """The :class:`AgentRig` of :func:`trained_agent` ``(seed, quick, observation=...,
    attractor_sizes=...)``: one per process and key (store kind ``"agent.rig"``), so every
    condition of Fig 20, Figs 18/19 and the tests execute on one agent and one Network (Brian2
    runs an object in one Network only). ``engine`` (:mod:`spiking_obs.engine`, default
    ``"runtime"``): ``"standalone"`` gives that rig's agent built again on the standalone engine
    (the seam's ``"agent"`` coupling, :class:`~analysis.experiments.agent_standalone.
    StandaloneAgentRig`), kept while its build is open (a later standalone build closes it;
    then it is built again). ``record_attractor``: the runtime rig records its attractor
    liquid's spikes (:class:`AgentRig`; part of the key: a rig with the monitor is another
    agent and Network, with the same trained parts)."""
    engine = check_engine(engine)
    if engine != "runtime":
        import analysis.experiments.agent_standalone  # noqa: F401  (registers "standalone")
    return coupling("agent", engine)(_runtime_rig(seed, quick, observation, attractor_sizes,
                                                  record_attractor))


@register("agent", "runtime")
def _same_rig(rig: AgentRig) -> AgentRig:
    """The seam's ``"agent"`` coupling on the runtime engine: the trained runtime rig itself
    (each engine's factory takes the trained runtime rig)."""
    return rig


def _runtime_rig(seed, quick, observation, attractor_sizes, record_attractor=False) -> AgentRig:
    """The store's runtime :class:`AgentRig` (:func:`agent_rig`)."""
    seed = check_int("agent_rig", "seed", seed, minimum=0)
    check_choice("agent_rig", "quick", quick, (True, False))
    observation = ObservationConfig() if observation is None else observation
    check_instance("agent_rig", "observation", observation, ObservationConfig)
    sizes = attractor_sizes or (ATTRACTOR_SIZES.quick if quick else ATTRACTOR_SIZES.paper)
    check_instance("agent_rig", "attractor_sizes", sizes, AttractorSizes)
    check_choice("agent_rig", "record_attractor", record_attractor, (True, False))
    key = (seed, bool(quick), observation, sizes) + ((True,) if record_attractor else ())
    return STORE.get("agent.rig", key, lambda: AgentRig(
        trained_agent(seed, quick, observation=observation, attractor_sizes=sizes),
        record_attractor=record_attractor))
