"""The agent: all five pathways as named Brian2 objects for one ``Network``, one arm bridge.

docs/model.md §0 (the architecture), §2–§8 (the pathways). :func:`build_agent` builds

* **motor control** with the reaching actors and the **reward/critic** (:mod:`circuits.reaching`:
  the distance LSM, the actors and the critic ``P`` with its dopamine-like ``δ``);
* **higher-order control** (:mod:`circuits.higher_order`: the attractor and planning liquids);
  the attractor's force ``force_scale · clip(out, 0, 1.5)`` (N), computed by Brian2, adds its
  primitive's field to the reaching torque (eq 8: linear sum);
* **state estimation** (:mod:`circuits.state_estimation`): the joint angles as a spiking
  population code (``proprioception``), and the forward model and SOM that turn the arm's
  posture into a hand estimate and a label (the label drives the planner's SOM code);
* **visual**: the ventral stream (:mod:`circuits.visual`, object → class) and the dorsal stream
  (:mod:`circuits.dorsal`, the demonstrator's hand → force).

Everything is coupled to the arm through the reaching controller's one
:class:`~spiking_obs.motor.coupling.ArmBridge` (``reaching_arm``, on ``reaching_control_clock``, 10 ms).

Modes (:meth:`Agent.execute`, :meth:`Agent.observe`)
----------------------------------------------------
**Execution**: the arm moves under the reaching torque, plus, in a movement started with a
``force``, the higher-order torque (the attractor free-running for the force's (F0, decay)
from movement onset, along its direction; :class:`AgentController`).
**Covert observation**: the bridge is frozen and *checked* every control period (a
:class:`~spiking_obs.errors.PlantError` if the real arm's state changed at all); the same motor
command drives an internal copy of the arm instead (the observation pathway's
:class:`~circuits.observation.InternalArmModel`, one copy, ``driven``): the distance LSM sees
the copy's hand, the proprioceptive code its joint angles, and the forward model and SOM turn
its posture into the covert labels (:meth:`Agent.covert_labels`).

Ports (Brian2 objects; fixed names, so a second build compiles nothing new)
---------------------------------------------------------------------------
``{prefix}_neurons``, ``{prefix}_inputs``, ``{prefix}_dynamic``, ``{prefix}_input``
    the one merged substrate (:class:`~spiking_obs.substrate.liquid.MergedSubstrateBuilder`, in
    :attr:`Agent.substrate`): every pathway's liquid neurons in one ``NeuronGroup``, every Poisson
    row (the pathways' inputs and the proprioceptive code) in one input group, all dynamic and
    all input synapses in one ``Synapses`` each. Each pathway's liquids and inputs are drawn as
    its builder alone draws them (same generator); its part is
    ``agent.substrate.part(name)`` (``"distance"``, ``f"{prefix}_higher_order"``,
    ``f"{prefix}_dorsal"``, ``f"{prefix}_ventral"``, ``f"{prefix}_proprioception"``).
``reaching_*``, ``distance_readout*``
    the reaching circuit's (:mod:`circuits.reaching`; its names are fixed there, not prefixed).
``{prefix}_higher_order_*``
    the higher-order circuit's readout unit and synapses (``_unit``, ``_readout_weights``,
    ``_analog``).
``{prefix}_ventral_presenter``
    the ventral stream's image presenter (on the control clock).

:meth:`Agent.group` finds any of them by name (the groups' and the pathways' sub-liquids:
``"distance_liquid"``, ``"attractor"``, ``"planner"``, ``"dorsal"``, ``"ventral"``,
``"proprioception"``), for rasters; :meth:`Agent.spike_monitor` and :meth:`Agent.state_monitor`
make fixed-name monitors of them.

Trained parts (:meth:`Agent.load_policy`, :meth:`Agent.load_attractor`)
----------------------------------------------------------------------
:func:`build_agent` builds every pathway untrained. A reaching circuit trained elsewhere (Fig 16)
and an attractor readout (Figs 17–20) are copied in by value, after a check that they are the
same circuit (seed, config, structure: :mod:`circuits.transfer`); which trained artefact belongs
to which agent is the experiments' (:func:`analysis.experiments.agent.trained_agent`).

Interpretation: the reward pathway of :mod:`circuits.reward` (event columns, fig11) is the
paper's account of how the critic learns from events; in the agent the critic is the reaching
actor-critic's, on the distance features, so the event columns are not built here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from brian2 import SpikeMonitor, StateMonitor, Subgroup, second

from spiking_obs.errors import ConfigError, PlantError
from spiking_obs.motor.force import DIRECTIONS, HigherOrderForce
from spiking_obs.substrate.liquid import LiquidConfig, MergedSubstrateBuilder
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.runtime import build_code, rng_for

from .distance import DistanceConfig
from .dorsal import DorsalConfig, build_dorsal_stream, declare_dorsal_stream
from .higher_order import (DRIVE_CLIP, HigherOrderCircuit, HigherOrderConfig,
                           build_higher_order_circuit, declare_higher_order_circuit)
from .observation import InternalArmModel, ObservationConfig, train_state_estimation
from .reaching import (DemonstratingController, MovementRules, ReachingCircuit, ReachingConfig,
                       build_reaching_circuit, declare_reaching_circuit)
from .state_estimation import JointCodeConfig, ProprioceptionCode, add_proprioception
from .transfer import (check_same_config, check_same_structure, higher_order_structure,
                       reaching_structure)
from .visual import VentralNetworkConfig, build_ventral_stream, declare_ventral_stream

__all__ = ["AgentConfig", "Agent", "AgentController", "build_agent", "STRUCTURE_PATHWAYS",
           "FORCE_SOURCES"]

#: Where the higher-order torque of a movement started with a force comes from
#: (:meth:`AgentController.begin` ``force_source``): the attractor's Brian2 readout, free running
#: from movement onset (``"attractor"``, the model), or the analytic ``F0·exp(−decay t)`` of the
#: force from onset (``"analytic"``, a named stand-in, used only for the reference metric
#: ``executed_deviation_cm_analytic`` of Figs 19/20: the same execution with the teacher force).
FORCE_SOURCES = ("attractor", "analytic")

#: The pathways whose structure generator ``build_agent(structure_keys=)`` may key otherwise
#: than its default ``rng_for(seed, prefix, pathway)`` (the reaching circuit is always drawn
#: as ``build_reaching_circuit(seed=seed)`` draws it).
STRUCTURE_PATHWAYS = ("state_estimation", "higher_order", "dorsal", "proprioception", "ventral")


@dataclass(frozen=True)
class AgentConfig:
    """The agent's pathways.

    Attributes
    ----------
    reaching, higher_order, dorsal, ventral
        The pathways' own configs (their defaults: the paper's sizes).
    n_reaches : int
        Reaches that train the state-estimation models (60, as
        :func:`circuits.observation.train_state_estimation`).
    n_labels : int
        SOM labels (81: the higher-order circuit's 9 × 9 map).
    """

    reaching: ReachingConfig = field(default_factory=ReachingConfig)
    higher_order: HigherOrderConfig = field(default_factory=HigherOrderConfig)
    dorsal: DorsalConfig = field(default_factory=DorsalConfig)
    ventral: VentralNetworkConfig = field(default_factory=VentralNetworkConfig)
    n_reaches: int = 60
    n_labels: int = 81

    def __post_init__(self):
        for name, cls in (("reaching", ReachingConfig), ("higher_order", HigherOrderConfig),
                          ("dorsal", DorsalConfig), ("ventral", VentralNetworkConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"AgentConfig.{name}: expected a {cls.__name__}, got "
                                  f"{getattr(self, name)!r}")
        for name in ("n_reaches", "n_labels"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise ConfigError(f"AgentConfig.{name}: expected a positive int, got {value!r}")
        side = round(self.n_labels ** 0.5)
        if side * side != self.n_labels or side != self.higher_order.som_side:
            raise ConfigError(f"AgentConfig.n_labels: must be higher_order.som_side² = "
                              f"{self.higher_order.som_side ** 2}, got {self.n_labels!r}")

    @classmethod
    def quick(cls) -> AgentConfig:
        """Small liquids (3 × 3 × 3; the distance LSM 4 × 4 × 4) and few reaches, for tests."""
        small = LiquidConfig(shape=(3, 3, 3))
        dist = DistanceConfig()
        return cls(reaching=ReachingConfig(distance=DistanceConfig(
                       liquid=LiquidConfig(shape=(4, 4, 4), synapses=dist.liquid.synapses))),
                   higher_order=HigherOrderConfig(attractor=small, planner=small),
                   dorsal=DorsalConfig(liquid=LiquidConfig(
                       shape=(3, 3, 3), synapses=DorsalConfig().liquid.synapses)),
                   ventral=VentralNetworkConfig(liquid=small), n_reaches=10)


class AgentController(DemonstratingController):
    """The reaching controller with the higher-order torque, state estimation and covert mode.

    Every control period it also writes the posture into the proprioceptive code and the SOM
    label of the forward model's estimate into the planner; in covert mode the posture, hand and
    torque are the internal copy's (:class:`~circuits.observation.InternalArmModel`, driven) and
    the real arm is checked still.

    The higher-order torque acts only in a movement started with a ``force``
    (:meth:`begin`): from movement onset (the end of ``settle``, when the actors first act, as
    :class:`~circuits.reaching.DemonstratingController` adds its force) the attractor runs free
    for the force's ``(F0, decay)`` and its readout force pushes along the force's direction.
    Without one the attractor is not engaged and adds nothing: a trained attractor's readout is
    not zero at rest (2.5 N on average, up to 4.6 N, in a plain 1 m reach of seed 0's quick
    agent, which then stopped 5.6 cm short of its target instead of 2.5 cm).

    A ``fixed_length`` movement (:meth:`begin`) keeps its target shown when the hand reaches it
    or times out on it, as :class:`~circuits.reaching.DemonstratingController`'s demonstrations
    do, so a run of any length records the whole reach (Figs 19/20's executions, compared with
    demonstrations of the same length). :attr:`applied_force` holds the attractor force (N) the
    torque applied in each control period from onset.
    """

    def __init__(self, circuit, higher_order, proprioception: ProprioceptionCode,
                 internal: InternalArmModel, on_done=None):
        super().__init__(circuit, on_done=on_done)
        self.higher_order = higher_order
        self.proprioception = proprioception
        self.internal = internal
        self.covert = False
        self._frozen_state: np.ndarray | None = None
        self._ho_out = higher_order.unit.variables["out"]
        self._ho_index = DIRECTIONS.index(higher_order.config.direction)
        self.force_on = False                # the higher-order torque acts (from onset)
        self._pending: tuple | None = None   # (force, object label) to start at onset
        self._applied: list[float] = []      # the attractor force applied per period (N)

    def begin(self, mode: str, start=None, targets=None, *, covert: bool = False,
              force: HigherOrderForce | None = None, object_label: int | None = None,
              fixed_length: bool = False, force_source: str = "attractor") -> None:
        """Start a trial (:meth:`ReachingController.begin`); ``covert``: the real arm stays
        where it is and the internal copy starts at ``start``; ``force``: the attractor runs
        free for its ``(F0, decay)`` from movement onset, told the object class
        ``object_label``, and its force pushes along ``force.direction`` (``None``: no
        higher-order torque); ``fixed_length``: the last target stays shown when reached (the
        run, not the hand, ends the movement; default ``False``); ``force_source``
        (:data:`FORCE_SOURCES`, default ``"attractor"``): ``"analytic"`` applies the force's
        own ``F0·exp(−decay t)`` from onset instead of the attractor's readout (the reference
        of the metrics only; the attractor is then not engaged)."""
        if force is not None and not isinstance(force, HigherOrderForce):
            raise ConfigError(f"AgentController.begin.force: expected a HigherOrderForce or "
                              f"None, got {force!r}")
        if force_source not in FORCE_SOURCES:
            raise ConfigError(f"AgentController.begin.force_source: expected one of "
                              f"{FORCE_SOURCES}, got {force_source!r}")
        if fixed_length not in (True, False):
            raise ConfigError(f"AgentController.begin.fixed_length: expected True or False, "
                              f"got {fixed_length!r}")
        if force is not None and force_source == "attractor":
            # F0 and decay inside what the attractor codes, checked now
            self.higher_order.start_rates(force.f0, force.decay)
            self.higher_order.object_rates(object_label)
        real = self.bridge.state.copy()
        super().begin(mode, start, targets)
        self.force_on = False
        self._applied = []
        analytic = force_source == "analytic" and mode != "distance"
        self._pending = (None if force is None or mode == "distance" or analytic
                         else (force, object_label))
        # the analytic stand-in: DemonstratingController's force, applied from onset
        self.force = force if analytic else None
        self.fixed_length = bool(fixed_length) and mode != "distance"
        self.covert = bool(covert) and mode != "distance"
        if self.covert:
            self.bridge.frozen = True
            self.bridge.reset(real)
            self._frozen_state = real.copy()
            self.internal.reset(self.start_state(start))

    @property
    def applied_force(self) -> np.ndarray:
        """The attractor force (N, >= 0) the higher-order torque applied in each control
        period of the current or last movement, from onset (empty before onset, without a
        force or with the analytic source)."""
        return np.array(self._applied, dtype=float)

    def finish(self) -> None:
        """Back to idle; the higher-order torque off until a movement with a force."""
        super().finish()
        self.force_on = False
        self._pending = None

    def higher_order_force(self) -> float:
        """The attractor's force now (N, >= 0: its ``out`` as Brian2 computed it, clipped)."""
        c = self.higher_order.config
        return c.force_scale * float(np.clip(self._ho_out.get_value()[0], 0.0, DRIVE_CLIP))

    def _start_force(self, t) -> None:
        """At movement onset: the attractor set free for the pending force, its torque on."""
        force, label = self._pending
        self.higher_order.start_trial(force, t * second, closed=True, object_label=label)
        self._ho_index = DIRECTIONS.index(force.direction)
        self._pending, self.force_on = None, True

    def higher_order_torque(self, q, force: float | None = None) -> np.ndarray:
        """Joint torque (N·m) of the attractor's force (default: :meth:`higher_order_force`)."""
        a = np.zeros(len(DIRECTIONS))
        a[self._ho_index] = self.higher_order_force() if force is None else force
        return self.circuit.primitives.torque(q, a)

    def torque(self, t, y) -> np.ndarray:
        """Reaching + higher-order torque; in covert mode, on the internal copy, which it steps."""
        y = self.internal.state if self.covert else y
        tau = super().torque(t, y)
        if self.force_on and self.movement.mode not in ("idle", "distance"):
            force = self.higher_order_force()
            self._applied.append(force)
            if force != 0.0:     # no force, no torque: the field need not be evaluated
                tau = tau + self.higher_order_torque(y[:2], force)
        if self.covert:
            self.internal.step(tau)
        return tau

    def on_period(self, t, y) -> None:
        """State estimation, then the reaching controller's period (on the copy when covert)."""
        if self.covert:
            if not np.array_equal(y, self._frozen_state):
                raise PlantError(f"covert observation: the real arm moved at t={t:.3f} s "
                                 f"(state {y.tolist()}, frozen at "
                                 f"{self._frozen_state.tolist()})")
            y = self.internal.state
        if self.movement.mode not in ("idle", "distance"):
            self.proprioception.output(t, y)
            self.internal_label(y)
        super().on_period(t, y)
        if self._pending is not None and self.movement.periods == self._settle_periods + 1:
            self._start_force(t)

    def internal_label(self, y) -> None:
        """Label the posture ``y`` (the copy's when covert) and tell the planner."""
        if self.covert:
            label = self.internal.label_now()
        else:
            hand = self.internal.models.forward.predict(np.asarray(y)[None, :2], noise=False)
            label = int(self.internal.models.som.label(hand)[0])
        self.higher_order.set_som_label(label)


class Agent:
    """The built agent: every pathway's named Brian2 objects and the controller (no Network).

    Attributes
    ----------
    config : AgentConfig
    reaching : circuits.reaching.ReachingCircuit
    higher_order : circuits.higher_order.HigherOrderCircuit
    dorsal : circuits.dorsal.DorsalStream
    ventral : circuits.visual.VentralStream
    state_estimation : circuits.observation.StateEstimation
    proprioception : circuits.state_estimation.ProprioceptionCode
    controller : AgentController
    bridge : spiking_obs.motor.coupling.ArmBridge
        The one bridge (``reaching_arm``).
    internal : circuits.observation.InternalArmModel
        The internal copy of the arm (one copy, driven by the controller in covert mode).
    substrate : spiking_obs.substrate.liquid.Substrate
        The merged substrate of every pathway's liquids and inputs (``.part(name)`` per pathway).
    seed : int
        The experiment seed the agent was built from (``None`` for an agent assembled by hand).
    structure_keys : dict
        The key of each pathway's structure generator after the seed
        (``rng_for(seed, *structure_keys[name])``), for :data:`STRUCTURE_PATHWAYS`.
    """

    def __init__(self, config, reaching, higher_order, dorsal, ventral, state_estimation,
                 proprioception, prefix: str, substrate=None, *, seed: int | None = None,
                 structure_keys: dict | None = None):
        self.config = config
        self.prefix = prefix
        self.seed = seed
        self.structure_keys = dict(structure_keys or {})
        self.substrate = substrate
        self.reaching, self.higher_order = reaching, higher_order
        self.dorsal, self.ventral = dorsal, ventral
        self.state_estimation = state_estimation
        self.proprioception = proprioception
        self.internal = InternalArmModel(
            reaching.primitives, state_estimation,
            ObservationConfig(period=config.reaching.control_period_s), driven=True)
        self.controller = AgentController(reaching, higher_order, proprioception, self.internal)
        self.bridge = self.controller.bridge
        self._extra: list = []
        code = proprioception.handle
        self._proprioception_rows = Subgroup(code.group, code.start, code.stop,
                                             name=f"{prefix}_proprioception")

    @property
    def objects(self) -> list:
        """Every Brian2 object of the agent (and the monitors made by its helpers), each once
        (the pathways share the merged substrate's objects)."""
        objs = [*self.reaching.objects, self.bridge.operation, *self.higher_order.objects,
                *self.dorsal.objects, *self.ventral.objects, *self._extra]
        return list({id(o): o for o in objs}.values())

    def _groups(self) -> dict:
        subs = {"distance_liquid": self.reaching.distance.liquid,
                "attractor": self.higher_order.attractor, "planner": self.higher_order.planner,
                "dorsal": self.dorsal.liquid, "ventral": self.ventral.liquid}
        named = {name: h.group for name, h in subs.items()}
        named["proprioception"] = self._proprioception_rows
        for obj in self.objects:
            named.setdefault(obj.name, obj)
        return named

    def group(self, name: str):
        """Any pathway's group (or other Brian2 object) by name; a ConfigError lists the names."""
        named = self._groups()
        if name not in named:
            raise ConfigError(f"Agent.group: no group {name!r}; known: {sorted(named)}")
        return named[name]

    def spike_monitor(self, name: str, **kwargs) -> SpikeMonitor:
        """A ``SpikeMonitor`` of :meth:`group` ``name``, named ``f"{prefix}_{name}_spikes"`` and
        added to :attr:`objects` (build the Network after calling it)."""
        mon = SpikeMonitor(self.group(name), name=f"{self.prefix}_{name}_spikes", **kwargs)
        self._extra.append(mon)
        return mon

    def state_monitor(self, name: str, variables, record=True, **kwargs) -> StateMonitor:
        """A ``StateMonitor`` of ``variables`` of :meth:`group` ``name`` (a readout: e.g.
        ``("reaching_critic", "value")``, ``(f"{prefix}_higher_order_unit", "out")``), named
        ``f"{prefix}_{name}_state"`` and added to :attr:`objects`."""
        mon = StateMonitor(self.group(name), variables, record=record,
                           name=f"{self.prefix}_{name}_state", **kwargs)
        self._extra.append(mon)
        return mon

    # -- modes ----------------------------------------------------------------------------------
    def execute(self, start, targets, force: HigherOrderForce | None = None,
                object_label: int | None = None, *, fixed_length: bool = False,
                force_source: str = "attractor") -> None:
        """Execution: the arm starts at rest at ``start`` (m) and reaches ``targets`` in order
        (the trained policy, no exploration or learning); with ``force``
        (:class:`~spiking_obs.motor.force.HigherOrderForce`) the attractor's free-running force
        for its ``(F0, decay)`` bends the reach along its direction from movement onset
        (:class:`AgentController`). ``fixed_length``: the last target stays shown for the whole
        run (a record of fixed length, as a demonstration); ``force_source``
        (:data:`FORCE_SOURCES`): ``"analytic"``, the force's ``F0·exp(−decay t)`` instead of the
        attractor's (a reference). Then ``run()`` the Network."""
        self.controller.begin("follow", start, self.controller.check_points(targets, "execute"),
                              force=force, object_label=object_label,
                              fixed_length=fixed_length, force_source=force_source)

    def observe(self, start, targets, force: HigherOrderForce | None = None,
                object_label: int | None = None, *, fixed_length: bool = False) -> None:
        """Covert observation: the real arm stays frozen where it is; the internal copy starts
        at ``start`` and the motor commands (with ``force`` as in :meth:`execute`) drive it to
        ``targets`` (``fixed_length`` as in :meth:`execute`). Then ``run()``; the copy's path
        is ``internal.path()``, its labels :meth:`covert_labels`."""
        self.controller.begin("follow", start, self.controller.check_points(targets, "observe"),
                              covert=True, force=force, object_label=object_label,
                              fixed_length=fixed_length)

    def finish(self) -> None:
        """After a ``run()``: the controller back to idle."""
        self.controller.finish()

    def covert_labels(self) -> np.ndarray:
        """The covert SOM labels of the internal copy, one per control period."""
        return self.internal.labels()[0]

    def see_hand(self, xy) -> None:
        """The demonstrator's hand (m) as the dorsal stream sees it (``None``: out of view)."""
        self.dorsal.set_hand(xy)

    # -- trained parts (docs/model.md §0: what is loaded from where) ----------------------------
    def _check_seed(self, who: str, seed) -> None:
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) \
                or self.seed is None or int(seed) != self.seed:
            raise ConfigError(f"{who}.seed: the trained circuit was drawn from seed {seed!r}; "
                              f"accepted: this agent's seed {self.seed!r} (build_agent(rng=...))")

    def _check_trained(self, who: str, circuit, cls: type, seed, config) -> None:
        """A trained ``cls`` of this agent's seed and of ``config`` (the agent's own), or one
        ConfigError naming what differs."""
        if not isinstance(circuit, cls):
            raise ConfigError(f"{who}.circuit: expected a trained {cls.__name__}, got "
                              f"{circuit!r}")
        self._check_seed(who, seed)
        check_same_config(who, "circuit.config", circuit.config, config)

    def load_policy(self, circuit: ReachingCircuit, *, seed: int,
                    rules: MovementRules | None = None) -> None:
        """Copy a trained reaching circuit's plastic values into the agent's reaching circuit.

        ``circuit`` is the circuit of a trained reaching experiment (Fig 16's), built from
        ``seed`` with the agent's reaching config. Its config is compared field by field and its
        structure array by array (:mod:`circuits.transfer`; the agent's liquid lives in the
        merged substrate, so Brian2's name-based restore cannot map it), then the trained values
        are copied through the circuits' setters: the distance readout (weights onto (dx, dy)
        and bias), the actor and the critic weights. ``rules``: the movement rules the policy
        was trained and tested with (the experiment's ``training.rules``; default: keep the
        controller's). Nothing else of a reach depends on training: eligibility traces and
        block values restart with every trial.

        Raises
        ------
        ConfigError
            Another seed, another reaching config, a structure that differs.
        """
        who = "Agent.load_policy"
        self._check_trained(who, circuit, ReachingCircuit, seed, self.config.reaching)
        check_same_structure(who, reaching_structure(self.reaching), reaching_structure(circuit))
        if rules is not None and not isinstance(rules, MovementRules):
            raise ConfigError(f"{who}.rules: expected a MovementRules or None, got {rules!r}")
        self.reaching.distance.set_weights(*circuit.distance.weights())
        ac = circuit.actor_critic
        self.reaching.actor_critic.set_weights(critic=ac.critic_matrix, actor=ac.actor_matrix)
        if rules is not None:
            self.controller.rules = rules

    def load_attractor(self, circuit: HigherOrderCircuit, *, seed: int) -> None:
        """Copy a trained higher-order circuit's attractor readout (``w_ro``, the unit's
        ``out_bias``) into the agent's higher-order circuit, after checking that the two are the
        same circuit (config, structure: :mod:`circuits.transfer`). The trained circuit of
        Figs 17–20 is drawn from its own key: build the agent with ``structure_keys=
        {"higher_order": that key}`` (:func:`analysis.experiments.agent.trained_agent` does).

        Raises
        ------
        ConfigError
            Another seed, another higher-order config, a structure that differs (another key).
        """
        who = "Agent.load_attractor"
        self._check_trained(who, circuit, HigherOrderCircuit, seed, self.config.higher_order)
        key = self.structure_keys.get("higher_order")
        check_same_structure(who, higher_order_structure(self.higher_order),
                             higher_order_structure(circuit),
                             f"; this agent's higher-order circuit is drawn from key {key!r}: "
                             f"build it with structure_keys={{'higher_order': <the trained "
                             f"circuit's key>}}")
        self.higher_order.install_readout(*circuit.installed_readout())


def build_agent(config: AgentConfig | None = None, *, rng, prefix: str = "agent",
                structure_keys: dict | None = None) -> Agent:
    """Build the agent's Brian2 objects (never builds a Network, never runs).

    Parameters
    ----------
    config : AgentConfig, optional
    rng : int
        Experiment seed: every pathway's structure derives from it and the pathway's key (the
        reaching circuit gets it as its ``seed``, so its structure is the reaching circuit's
        alone for the same seed).
    prefix : str
        Prefix of the higher-order and visual objects' names (fixed).
    structure_keys : dict, optional
        Pathway (of :data:`STRUCTURE_PATHWAYS`) → the key (a tuple of str/int) of its structure
        generator after the seed; default ``(prefix, pathway)``. A trained circuit drawn
        elsewhere (Fig 17's attractor: ``("fig17", "circuit")``) can be loaded only into a
        pathway drawn from the same key (:meth:`Agent.load_attractor`).
    """
    config = AgentConfig() if config is None else config
    if not isinstance(config, AgentConfig):
        raise ConfigError(f"build_agent.config: expected an AgentConfig, got {config!r}")
    if not isinstance(rng, (int, np.integer)) or isinstance(rng, bool):
        raise ConfigError(f"build_agent.rng: expected an int seed, got {rng!r}")
    keys = _structure_keys(structure_keys, prefix)
    with build_code():     # build-time code through the numpy target (spiking_obs.runtime)
        return _build(config, int(rng), prefix, keys)


def _structure_keys(given, prefix: str) -> dict:
    """Every pathway's structure key: ``given``'s, checked, else ``(prefix, pathway)``."""
    given = {} if given is None else given
    if not isinstance(given, dict):
        raise ConfigError(f"build_agent.structure_keys: expected a dict or None, got {given!r}")
    for name, key in given.items():
        if name not in STRUCTURE_PATHWAYS:
            raise ConfigError(f"build_agent.structure_keys: unknown pathway {name!r}; accepted: "
                              f"{STRUCTURE_PATHWAYS}")
        if not (isinstance(key, tuple) and key
                and all(isinstance(k, (str, int)) and not isinstance(k, bool) for k in key)):
            raise ConfigError(f"build_agent.structure_keys[{name!r}]: expected a non-empty "
                              f"tuple of str and int, got {key!r}")
    return {name: tuple(given.get(name, (prefix, name))) for name in STRUCTURE_PATHWAYS}


def _build(config: AgentConfig, seed: int, prefix: str, keys: dict) -> Agent:
    def rng(name):
        return rng_for(seed, *keys[name])

    arm = TwoLinkArm(damping=config.reaching.joint_damping)   # build_reaching_circuit's default
    models = train_state_estimation(rng("state_estimation"),
                                    n_reaches=config.n_reaches, n_labels=config.n_labels, arm=arm)
    code_cfg: JointCodeConfig = models.forward.config.code
    # every pathway's liquids and inputs: parts of one substrate, each drawn from its own
    # generator exactly as its builder alone would draw it
    merged = MergedSubstrateBuilder(prefix)
    names = {"higher_order": f"{prefix}_higher_order", "dorsal": f"{prefix}_dorsal",
             "ventral": f"{prefix}_ventral"}
    declare_reaching_circuit(merged, config.reaching, seed=seed)
    declare_higher_order_circuit(merged, config.higher_order,
                                 rng=rng("higher_order"),
                                 prefix=names["higher_order"])
    declare_dorsal_stream(merged, config.dorsal, rng=rng("dorsal"),
                          prefix=names["dorsal"])
    add_proprioception(merged.part(f"{prefix}_proprioception", rng("proprioception")),
                       "proprioception", code_cfg)
    declare_ventral_stream(merged, config.ventral, rng=rng("ventral"),
                           prefix=names["ventral"])
    substrate = merged.build()
    reaching = build_reaching_circuit(config.reaching, seed=seed, arm=arm, substrate=substrate)
    higher = build_higher_order_circuit(config.higher_order, prefix=names["higher_order"],
                                        substrate=substrate)
    dorsal = build_dorsal_stream(config.dorsal, prefix=names["dorsal"], substrate=substrate)
    proprioception = ProprioceptionCode(
        substrate.part(f"{prefix}_proprioception").input("proprioception"), code_cfg)
    ventral = build_ventral_stream(config.ventral, prefix=names["ventral"], substrate=substrate,
                                   clock=reaching.clock)
    return Agent(config, reaching, higher, dorsal, ventral, models, proprioception, prefix,
                 substrate, seed=seed, structure_keys=keys)
