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
**Execution**: the arm moves under the reaching torque plus the higher-order torque.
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

Interpretation: the reward pathway of :mod:`circuits.reward` (event columns, fig11) is the
paper's account of how the critic learns from events; in the agent the critic is the reaching
actor-critic's, on the distance features, so the event columns are not built here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from brian2 import SpikeMonitor, StateMonitor, Subgroup

from spiking_obs.errors import ConfigError, PlantError
from spiking_obs.motor.force import DIRECTIONS
from spiking_obs.substrate.liquid import LiquidConfig, MergedSubstrateBuilder
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.runtime import build_code, rng_for

from .distance import DistanceConfig
from .dorsal import DorsalConfig, build_dorsal_stream, declare_dorsal_stream
from .higher_order import (DRIVE_CLIP, HigherOrderConfig, build_higher_order_circuit,
                           declare_higher_order_circuit)
from .observation import InternalArmModel, ObservationConfig, train_state_estimation
from .reaching import (ReachingConfig, ReachingController, build_reaching_circuit,
                       declare_reaching_circuit)
from .state_estimation import JointCodeConfig, ProprioceptionCode, add_proprioception
from .visual import VentralNetworkConfig, build_ventral_stream, declare_ventral_stream

__all__ = ["AgentConfig", "Agent", "AgentController", "build_agent"]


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


class AgentController(ReachingController):
    """The reaching controller with the higher-order torque, state estimation and covert mode.

    Every control period it also writes the posture into the proprioceptive code and the SOM
    label of the forward model's estimate into the planner; in covert mode the posture, hand and
    torque are the internal copy's (:class:`~circuits.observation.InternalArmModel`, driven) and
    the real arm is checked still.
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

    def begin(self, mode: str, start=None, targets=None, *, covert: bool = False) -> None:
        """Start a trial (:meth:`ReachingController.begin`); ``covert``: the real arm stays
        where it is and the internal copy starts at ``start``."""
        real = self.bridge.state.copy()
        super().begin(mode, start, targets)
        self.covert = bool(covert) and mode != "distance"
        if self.covert:
            self.bridge.frozen = True
            self.bridge.reset(real)
            self._frozen_state = real.copy()
            self.internal.reset(self.start_state(start))

    def higher_order_force(self) -> float:
        """The attractor's force now (N, >= 0: its ``out`` as Brian2 computed it, clipped)."""
        c = self.higher_order.config
        return c.force_scale * float(np.clip(self._ho_out.get_value()[0], 0.0, DRIVE_CLIP))

    def higher_order_torque(self, q, force: float | None = None) -> np.ndarray:
        """Joint torque (N·m) of the attractor's force (default: :meth:`higher_order_force`)."""
        a = np.zeros(len(DIRECTIONS))
        a[self._ho_index] = self.higher_order_force() if force is None else force
        return self.circuit.primitives.torque(q, a)

    def torque(self, t, y) -> np.ndarray:
        """Reaching + higher-order torque; in covert mode, on the internal copy, which it steps."""
        y = self.internal.state if self.covert else y
        tau = super().torque(t, y)
        if self.movement.mode not in ("idle", "distance"):
            force = self.higher_order_force()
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
    """

    def __init__(self, config, reaching, higher_order, dorsal, ventral, state_estimation,
                 proprioception, prefix: str, substrate=None):
        self.config = config
        self.prefix = prefix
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
    def execute(self, start, targets) -> None:
        """Execution: the arm starts at rest at ``start`` (m) and reaches ``targets`` in order
        (the trained policy, no exploration or learning). Then ``run()`` the Network."""
        self.controller.begin("follow", start, self.controller.check_points(targets, "execute"))

    def observe(self, start, targets) -> None:
        """Covert observation: the real arm stays frozen where it is; the internal copy starts
        at ``start`` and the motor commands drive it to ``targets``. Then ``run()``."""
        self.controller.begin("follow", start, self.controller.check_points(targets, "observe"),
                              covert=True)

    def finish(self) -> None:
        """After a ``run()``: the controller back to idle."""
        self.controller.finish()

    def covert_labels(self) -> np.ndarray:
        """The covert SOM labels of the internal copy, one per control period."""
        return self.internal.labels()[0]

    def see_hand(self, xy) -> None:
        """The demonstrator's hand (m) as the dorsal stream sees it (``None``: out of view)."""
        self.dorsal.set_hand(xy)


def build_agent(config: AgentConfig | None = None, *, rng, prefix: str = "agent") -> Agent:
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
    """
    config = AgentConfig() if config is None else config
    if not isinstance(config, AgentConfig):
        raise ConfigError(f"build_agent.config: expected an AgentConfig, got {config!r}")
    if not isinstance(rng, (int, np.integer)):
        raise ConfigError(f"build_agent.rng: expected an int seed, got {rng!r}")
    with build_code():     # build-time code through the numpy target (spiking_obs.runtime)
        return _build(config, int(rng), prefix)


def _build(config: AgentConfig, seed: int, prefix: str) -> Agent:
    arm = TwoLinkArm(damping=config.reaching.joint_damping)   # build_reaching_circuit's default
    models = train_state_estimation(rng_for(seed, prefix, "state_estimation"),
                                    n_reaches=config.n_reaches, n_labels=config.n_labels, arm=arm)
    code_cfg: JointCodeConfig = models.forward.config.code
    # every pathway's liquids and inputs: parts of one substrate, each drawn from its own
    # generator exactly as its builder alone would draw it
    merged = MergedSubstrateBuilder(prefix)
    names = {"higher_order": f"{prefix}_higher_order", "dorsal": f"{prefix}_dorsal",
             "ventral": f"{prefix}_ventral"}
    declare_reaching_circuit(merged, config.reaching, seed=seed)
    declare_higher_order_circuit(merged, config.higher_order,
                                 rng=rng_for(seed, prefix, "higher_order"),
                                 prefix=names["higher_order"])
    declare_dorsal_stream(merged, config.dorsal, rng=rng_for(seed, prefix, "dorsal"),
                          prefix=names["dorsal"])
    add_proprioception(merged.part(f"{prefix}_proprioception",
                                   rng_for(seed, prefix, "proprioception")),
                       "proprioception", code_cfg)
    declare_ventral_stream(merged, config.ventral, rng=rng_for(seed, prefix, "ventral"),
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
                 substrate)
