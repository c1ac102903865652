"""The trained agent's execution on the standalone engine: one ``cpp_standalone`` build, one
``device.run(run_args=...)`` per reach (issue 22).

:class:`StandaloneAgentRig` is :class:`~analysis.experiments.agent.AgentRig` on the other
engine: the agent is built again by :func:`circuits.agent.build_agent` from the runtime rig's
seed, config and structure keys (the same structure: one model), coupled by
:mod:`circuits.agent_loop` (the arm as Brian2 equations, the attractor's inputs and start as
run inputs, its readout force in the torque's Brian2 code), compiled once; every reach carries
the trained values (the distance readout, the actor and critic weights, the attractor readout)
and the reach's inputs (start, target, the force's coded ``(F0, decay)``, its direction, the
object label, the seed of the run's ``rand()``) in ``run_args``. :meth:`StandaloneAgentRig.reach`
has :meth:`AgentRig.reach`'s arguments and returns an :class:`~analysis.experiments.agent.
AgentReach`; :meth:`StandaloneAgentRig.observe` is the covert rehearsal of
:meth:`AgentRig.observe` on the same build (the build's arm is then the internal copy).

Differences by design, measured in tests/integration/test_agent_standalone.py and
docs/performance.md §8: the spike draws come from another generator (the run's ``rand()``, seeded
from the reach's key as the runtime rig seeds Brian2); the runtime bridge reads a period's
torque at the period's end (the attractor's ``out`` 10 ms on), this loop at its start (the
plant integrates the torque over the period); the proprioceptive and the planner's SOM codes
are not driven (they do not reach the arm in an execution). Both start every reach from the
built state (the runtime rig restores it).
"""

from __future__ import annotations

import brian2
import numpy as np
from brian2 import Network, second

from analysis.experiments.agent import AgentReach, AgentRig, CovertReach, checked_reach
from analysis.experiments.demonstrations import _Plant
from analysis.experiments.reaching import reach_record
from analysis.experiments.store import key_of
from circuits.agent import build_agent
from circuits.agent_loop import ATTRACTOR_INPUTS, build_agent_loop
from circuits.reaching import start_state
from spiking_obs.config import check_instance
from spiking_obs.engine import Closing, StandaloneBuild, register
from spiking_obs.errors import ConfigError, EngineError
from spiking_obs.motor.force import AttractorForce, HigherOrderForce

__all__ = ["StandaloneAgentRig", "standalone_rig", "LONGEST_REACH_S"]

#: Simulated seconds a run of the build lasts at most (each reach stops at its own length):
#: ``settle`` plus Figs 19/20's 150 periods is 1.7 s; the TimedArrays' length is in the code,
#: so one value serves every reach.
LONGEST_REACH_S = 4.0


class StandaloneAgentRig(Closing):
    """A trained :class:`~analysis.experiments.agent.AgentRig` on the standalone engine (see
    the module docstring). The build is on a ``cpp_standalone`` device of its own and releases
    Brian2's device once compiled (:meth:`spiking_obs.engine.StandaloneBuild.release`): runtime
    Networks and other standalone builds (the trained policy's, for the demonstrations and the
    covert rehearsals) run beside it; :meth:`close` ends it (:attr:`open`; :meth:`reach` then
    refuses).

    Parameters
    ----------
    rig : AgentRig
        The runtime rig whose agent it builds again and whose trained values it carries.
    directory : str, optional
        The build's project directory (default: a slot of
        :func:`spiking_obs.engine.standalone_directory` under ``agent-<neurons>``).

    Attributes
    ----------
    build : spiking_obs.engine.StandaloneBuild
        ``timings``: the build's seconds, the last run's.
    loop : circuits.agent_loop.AgentLoop
    plant
        The executing arm (``arm``) and its state (``state``: where the last reach ended), as
        the runtime rig's bridge holds them.
    simulated_s, wall_s : float
        Simulated and wall seconds of every reach so far (``device.run`` included).
    """

    engine = "standalone"

    def __init__(self, rig: AgentRig, directory: str | None = None):
        source = check_instance("StandaloneAgentRig", "rig", rig, AgentRig).agent
        self.seed, self.source_key = rig.seed, rig.store_key()
        rig.network.restore(rig.STATE)          # the state every runtime reach starts from
        ho = source.higher_order
        self._rest = {name: getattr(ho, f"{name}_input").rates().copy()
                      for name in ATTRACTOR_INPUTS}
        trained = _trained_values(source)
        neurons = sum(len(o) for o in rig.network.objects if isinstance(o, brian2.NeuronGroup))
        self.build = StandaloneBuild(f"agent-{neurons}", directory=directory, own_device=True)
        try:
            self._build(source, trained)
        except BaseException:
            self.build.close()
            raise
        self.build.release(on_close=self._forget)

    def _build(self, source, trained: dict) -> None:
        agent = build_agent(source.config, rng=source.seed, prefix=source.prefix,
                            structure_keys=source.structure_keys)
        period = agent.config.reaching.control_period_s
        slots = int(np.ceil(LONGEST_REACH_S / period)) + 2
        self.loop = build_agent_loop(agent, slots=slots, rules=source.controller.rules,
                                     prefix=source.prefix)
        self.agent = agent
        self.network = Network(*self.loop.objects, name=f"{source.prefix}_standalone_network")
        ac = agent.reaching.actor_critic
        ac.begin_episode(learn=False, explore=False)       # every run starts from this state
        reeval = agent.config.reaching.reevaluate in ("always", "online")
        self._carried = {ac.critic.learn: 0.0, ac.actor.learn: 0.0, ac.actor.explore: 0.0,
                         ac.actor.reevaluate: float(reeval)}
        self._carried.update(_carried_args(agent, trained))
        self.simulated_s = self.wall_s = 0.0
        self.plant = _Plant(agent.reaching.arm, source.bridge.state)
        self.build.build(self.network, (slots - 1) * period * second)

    def _forget(self) -> None:
        """Let go of the build's Brian2 objects once it closes."""
        self.network = self.loop = self.agent = None
        self._carried = {}

    @property
    def open(self) -> bool:
        """Whether its build still runs (until :meth:`close`, or another rig's build through
        :func:`standalone_rig`; builds on Brian2's own standalone device do not close it)."""
        return self.build.built

    def store_key(self) -> tuple:
        """The runtime rig's key (:meth:`AgentRig.store_key`) and the engine."""
        return (*self.source_key, "standalone")

    def close(self) -> None:
        """Give the build (and Brian2's device) back; :meth:`reach` refuses from then on."""
        self.build.close()

    def reach(self, start, target, force: HigherOrderForce | None, n_periods: int,
              object_label: int | None = None, *, key=(),
              force_source: str = "attractor") -> AgentReach:
        """:meth:`AgentRig.reach <analysis.experiments.agent.AgentRig.reach>` on the standalone
        engine (the same arguments, checks, clipping of ``force`` into what the attractor codes
        and return); one run of the build. ``key``: after the seed, the key of the run's seed
        (the runtime rig's Brian2 seed of the same reach; Brian2's runtime generator is seeded
        with it too, so that runtime Networks beside it draw on from the same state)."""
        out = self._run("StandaloneAgentRig.reach", start, target, force, n_periods,
                        object_label, key, force_source)
        self.plant.state = out.states[-1].copy()
        return out

    def observe(self, start, target, force: HigherOrderForce | None, n_periods: int,
                object_label: int | None = None, *, key=()) -> CovertReach:
        """:meth:`AgentRig.observe <analysis.experiments.agent.AgentRig.observe>` on the
        standalone engine (the same arguments, checks, draws and return): covert mode is a run
        of the same build whose one Brian2 arm is the internal copy (the encoders read it, the
        motor command drives it), while the executing plant (:attr:`plant`) is not in the
        build: its state is held here and compared before and after. The covert labels are
        those the runtime controller gives period by period (the agent's own forward model
        and map, :meth:`circuits.observation.InternalArmModel.label_states`), applied to the
        copy's recorded states after the run: in covert mode they reach only the planner's
        SOM code, which this coupling does not drive (module docstring)."""
        before = np.array(self.plant.state, dtype=float, copy=True)
        out = self._run("StandaloneAgentRig.observe", start, target, force, n_periods,
                        object_label, key, "attractor")
        labels = self.agent.internal.label_states(out.states[:-1])
        plant = np.stack([before, np.array(self.plant.state, dtype=float, copy=True)])
        return CovertReach(out.time, out.states, out.hand, labels, plant)

    def _run(self, who: str, start, target, force, n_periods, object_label, key,
             force_source: str) -> AgentReach:
        """One run of the build (:meth:`reach`, :meth:`observe`): the reach from rest at
        ``start``; :attr:`plant` is not touched."""
        if not self.open:
            raise EngineError(f"{who}: the build was closed (another standalone build opened "
                              f"since); build the rig again")
        agent, loop = self.agent, self.loop
        n, start, target, drive, seed = checked_reach(who, agent, start, target, force,
                                                      n_periods, force_source, key)
        onset = agent.config.reaching.settle_periods
        if onset + n + 1 > loop.inputs.n_samples:
            raise ConfigError(f"{who}.n_periods: at most {loop.inputs.n_samples - onset - 1} "
                              f"control periods (the build's {LONGEST_REACH_S} s), got {n}")
        brian2.seed(seed)
        live = drive if force_source == "attractor" else None
        args = self._reach_args(start, target, force, live, object_label, onset, n, seed)
        self.wall_s += self.build.run({**self._carried, **args})
        dt = agent.config.reaching.control_period_s
        self.simulated_s += (onset + n + 1) * dt
        time_s, states, hand = reach_record(who, agent.reaching.arm,
                                            loop.reaching.arm_states()[onset:], n, dt)
        recorded = None
        if live is not None:
            recorded = AttractorForce(loop.applied_force(onset, n), force.f0, force.decay,
                                      force.direction, dt)
        return AgentReach(time_s, states, hand, recorded)

    def _reach_args(self, start, target, force, live, object_label, onset: int, n: int,
                    seed: int) -> dict:
        """``run_args`` of one reach: the follow trial of ``settle + n + 1`` periods, the
        analytic force (``force`` when ``live`` is None) and the attractor's part."""
        reaching = self.loop.reaching
        args = reaching.trial_args("follow", start_state=start_state(self.agent.reaching, start),
                                   targets=target[None], seed=seed,
                                   d0=float(np.hypot(*(target - start))))
        args[reaching.group.max_ticks] = float(onset + n + 1)
        args.update(reaching.force_args(force if live is None else None))
        args.update(self.loop.execution_args(live, object_label, rest=self._rest,
                                             onset_period=onset, seed=seed))
        return args


_OPEN: dict = {}     # the open StandaloneAgentRig of this process: {digest of its key: rig}


@register("agent", "standalone")
def standalone_rig(rig: AgentRig) -> StandaloneAgentRig:
    """The seam's ``"agent"`` coupling on the standalone engine: the open
    :class:`StandaloneAgentRig` of the trained runtime ``rig`` (built the first time; one open
    at a time: another rig's closes the one before, which gives back its project slot)."""
    key = key_of(*rig.store_key())
    if key not in _OPEN or not _OPEN[key].open:
        for other in _OPEN.values():
            other.close()
        _OPEN.clear()
        _OPEN[key] = StandaloneAgentRig(rig)
    return _OPEN[key]


def _trained_values(agent) -> dict:
    """A runtime agent's trained values, as plain arrays (read before the standalone device
    is active)."""
    ac = agent.reaching.actor_critic
    return {"distance": agent.reaching.distance.weights(), "actor": ac.actor_matrix.copy(),
            "critic": ac.critic_matrix.copy(),
            "attractor": agent.higher_order.installed_readout()}


def _carried_args(agent, trained: dict) -> dict:
    """``run_args`` that install ``trained`` (:func:`_trained_values`) into ``agent``'s build."""
    distance, ac, ho = agent.reaching.distance, agent.reaching.actor_critic, agent.higher_order
    w_ro, out_bias = distance.readout_values(*trained["distance"])
    args = {distance.readout_synapses.w_ro: w_ro, distance.readout.out_bias: out_bias}
    for syn, matrix in ((ac.actor_weights, trained["actor"]),
                        (ac.critic_weights, trained["critic"])):
        args[syn.w] = np.asarray(matrix, float)[np.asarray(syn.i[:]), np.asarray(syn.j[:])]
    w, bias = trained["attractor"]
    args[ho.readout_synapses.w_ro] = np.asarray(w, float)
    args[ho.unit.out_bias] = np.array([float(bias)])
    return args
