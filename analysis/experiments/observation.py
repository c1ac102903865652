"""The observational-learning experiment (paper §5.7, Figs 18–20; protocol in docs/observation.md).

For one seed, :class:`ObservationExperiment` fits the agent (motor primitives, forward model,
observation model at perception noise σ, symbolic map of ``n_labels``), builds the covert pathway
(:mod:`circuits.observation`) into **one** Brian2 ``Network`` and, per demonstration:

1. **perception** — :meth:`ObservationExperiment.perceive`: the demonstrated hand path, its start
   at rest and the object, seen from the demonstrator's side with noise σ
   (:class:`circuits.observation.Percept`). Nothing else of the demonstration reaches the agent;
2. **observation** — ``n_trials`` covert trials of 1500 ms: the executing plant stays still (its
   state is logged around every covert run), internal copies rehearse candidate higher-order
   forces from the perceived start posture to the perceived object (the internal model's arm
   copies, or the agent's internal copy of the trained policy); the planning liquid
   (:class:`circuits.observation.PlannerLearner`, its readout trained first on the agent's own
   rehearsals) reads the covert and the perceived labels, with the trained attractor's
   free-running readout as its analog input (:class:`circuits.higher_order.AttractorBank`,
   ``planner_input``), and updates ``(F0, decay)``; the
   direction comes from the dorsal stream (the label probes of trial 1 when it is ambiguous),
   the object class from the ventral stream (:func:`recognise_objects`) (``learner="lm"``: the
   NumPy reference :class:`circuits.observation.HigherOrderLearner`);
3. **references** (analysis only, after the learner has finished) — the true parameters and a
   grid of parameters rehearsed covertly (``sse_true_parameters``, ``sse_grid_min``);
4. **execution** — the learned parameters, the prior (the learner's initial parameters along the
   chosen direction) and the straight reach (force off), each one fixed-length trial on the
   executing plant. With the trained policy (``demonstrator="learned"``, the default) the
   executing plant is **the agent's** (:func:`analysis.experiments.agent.agent_rig`: the
   :mod:`circuits.agent` agent with the trained policy and attractor readout loaded, one
   ``Network`` per seed and size): every execution is ``agent.execute`` and a run of that
   Network (:meth:`analysis.experiments.agent.AgentRig.reach`), and the higher-order force of
   the first two is the agent's attractor liquid run free from movement onset for the learned
   (or prior) ``(F0, decay)``, its Brian2 readout pushing the arm live along the chosen
   direction; the force it applied is recorded (``executed_force``). The same execution with
   the analytic ``F0 exp(−decay t)`` is a reference (``executed_analytic``, analysis only:
   ``force_source="analytic"``). With ``demonstrator="reference"`` the pathway's arm executes
   with the reference controller and the attractor's readout is recorded in a run of its own
   and replayed (:class:`spiking_obs.motor.force.AttractorForce`).

Demonstrations (:func:`demonstration_set`) are made by the model itself with known parameters
``(F0, decay, direction)`` over the learner's whole range:
:func:`analysis.experiments.demonstrations.demonstrate_learned` (the trained spiking reaching
policy plus the force; ``demonstrator="learned"``, the default, which also executes on it) or
:func:`spiking_obs.motor.force.demonstrate` (the reference reaching controller plus the force;
``demonstrator="reference"``), toward an object of a known class.
"""

from __future__ import annotations

from dataclasses import dataclass

import brian2
import numpy as np
from brian2 import Network, ms, nA, second

from analysis.experiments.agent import AgentRig, agent_rig
from analysis.experiments.agent_standalone import StandaloneAgentRig
from analysis.experiments.attractor import (
    ATTRACTOR_SIZES,
    AttractorSizes,
    TrainedAttractor,
    trained_attractor,
)
from analysis.experiments.demonstrations import (
    DEMONSTRATORS,
    check_demonstrator,
    force_key,
    learned_policy,
    make_demonstrations,
    reach_key,
    trained_policy,
)
from analysis.experiments.higher_order import (LABEL_ALPHA, input_train_features,
                                               label_sequence_features)
from analysis.experiments.sizes import SizeTable
from analysis.experiments.store import STORE
from analysis.metrics.observation import readout_cv_r2, sse_per_trial
from circuits.dorsal import DorsalConfig, build_dorsal_bank
from circuits.higher_order import HigherOrderConfig, build_attractor_bank, build_planner_bank
from circuits.observation import (
    PERCEIVED,
    CovertDorsal,
    Percept,
    CovertPlanner,
    HigherOrderLearner,
    ObservationConfig,
    PlannerLearner,
    build_observation_pathway,
    dorsal_direction,
    dorsal_rehearsal_forces,
    fit_dorsal_direction_readout,
    train_state_estimation,
)
from circuits.visual import (
    VentralClassifier,
    VentralNetworkConfig,
    build_ventral_stream,
    gabor_grids,
    grid_rates,
    presentation_states,
)
from spiking_obs.config import check_choice, check_int
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import (
    AttractorForce,
    ForceProfile,
    HigherOrderForce,
    ReferenceReachConfig,
)
from spiking_obs.motor.primitives import fit_primitives
from spiking_obs.runner.progress import run_report
from spiking_obs.runner.settings import Setting
from spiking_obs.runtime import check_engine, frozen_gc, rng_for, seed_brian2
from spiking_obs.substrate.images import DEFAULT_CLASSES, make_object_images
from spiking_obs.substrate.liquid import LiquidConfig

__all__ = ["ENGINES", "ENGINE_NOTE", "DEMONSTRATION_REACHES", "demonstration_set",
           "ObservationExperiment",
           "ObservationResult", "Sizes", "SIZES", "agent_parts", "run_set", "rehearsal_sets",
           "planner_circuit_config", "PLANNER_INPUTS", "DORSAL", "VENTRAL", "recognise_objects",
           "agent_state_estimation", "DEMONSTRATORS", "INTERNAL_MODELS", "SETTINGS",
           "setting_options", "DEFAULT_OPTIONS", "NonLearningPlanner", "parameter_grid",
           "demonstration_forces", "GRID_SHAPE", "REST_VIEWS"]

#: What the covert rehearsals reach with: the internal model's reference controller, the
#: trained spiking reaching policy (``"policy"``, its internal copy, the analytic force added),
#: or the agent itself in its covert mode (``"agent"``: its reaching circuit drives its internal
#: copy of the arm and its attractor produces the rehearsed force live, as in an execution;
#: with the learned demonstrator, whose agent it is). The last two with the planner learner only.
INTERNAL_MODELS = ("reference", "policy", "agent")

#: What the planning liquid's analog input carries (:class:`ObservationExperiment`
#: ``planner_input``): the trained attractor's free-running readout of the parameters a copy is
#: told (``"attractor"``, the paper's "readout trained by the attractor circuit", default), or
#: their analytic force ``F0 exp(−k t)`` (``"analytic"``, the stand-in of before issue 24 §2).
PLANNER_INPUTS = ("attractor", "analytic")

#: The settings Figs 18–20 accept (``spiking-obs sweep … --set demonstrator=learned --set
#: internal_model=policy``; :func:`run_set`, docs/learned_demonstrations.md).
SETTINGS = {
    "demonstrator": Setting(str, "who demonstrates and executes: the reference reaching "
                            "controller or the trained reaching policy", choices=DEMONSTRATORS),
    "internal_model": Setting(str, "what the covert rehearsals reach with: the reference "
                              "controller, the trained reaching policy, or the agent in its "
                              "covert mode (the attractor's force live)",
                              choices=INTERNAL_MODELS),
    "planner_input": Setting(str, "what the planning liquid's analog input carries: the "
                             "trained attractor's readout or the analytic force F0 exp(-k t) (a "
                             "stand-in)", choices=PLANNER_INPUTS),
}


#: The defaults of :data:`SETTINGS`: the model demonstrates (the trained reaching policy plus the
#: force) and the agent rehearses covertly on its internal copy of that policy (with the internal
#: model's reference controller instead, the rehearsals do not reach as the policy does and the
#: direction is often wrong: docs/learned_demonstrations.md).
DEFAULT_OPTIONS = {"demonstrator": "learned", "internal_model": "policy",
                   "planner_input": "attractor"}


#: The engines Figs 18–20 run on (``--engine``), and what runs where on the standalone one.
ENGINES = ("runtime", "standalone")
ENGINE_NOTE = ("standalone: the trained policy's reaches; the executions on the agent; the "
               "policy's training, the planner, dorsal and attractor banks on runtime")


def setting_options(ctx) -> dict:
    """The :data:`SETTINGS` of a figure's context as :func:`run_set` keywords (defaults
    :data:`DEFAULT_OPTIONS`)."""
    return {name: ctx.setting(name, DEFAULT_OPTIONS[name]) for name in SETTINGS}

#: Start, target (m) and the perpendicular force directions that bend them: the reaches of the
#: demonstration set (across the front, in and out on either side, diagonals), inside the task
#: workspace. Each reach is demonstrated with each of its directions.
DEMONSTRATION_REACHES = (
    ((-0.5, 1.1), (0.5, 1.1), ("up", "down")),
    ((0.6, 0.6), (0.6, 1.4), ("left", "right")),
    ((-0.6, 1.4), (-0.6, 0.6), ("right", "left")),
    ((0.4, 0.8), (-0.4, 1.4), ("up", "right")),
)


#: The dorsal stream of the agent (paper §4.3, :mod:`circuits.dorsal`).
DORSAL = DorsalConfig()


#: The ventral stream of the agent (paper §4.3, :mod:`circuits.visual`): each view shown for
#: 100 ms, the class read from its last 60 ms (the quick size of the visual figure).
VENTRAL = VentralNetworkConfig(presentation=100 * ms, state_window=60 * ms)


def recognise_objects(seed: int, classes, n_views: int = 10) -> np.ndarray:
    """The class the agent's ventral stream sees in each demonstration's object image.

    The stream (:func:`circuits.visual.build_ventral_stream`, the seed's structure) is shown, in
    one ``run()`` of a Network of its own, the agent's own views of the objects — ``n_views``
    images per class of :data:`spiking_obs.substrate.images.DEFAULT_CLASSES` — then one new image of
    each demonstration's object (class ``classes[i]``; images from a generator of their own,
    none of them a training view). Its readout (:class:`circuits.visual.VentralClassifier`) is
    fitted on the agent's views only. Returns the seen class per demonstration.
    """
    views = make_object_images(check_int("recognise_objects", "n_views", n_views),
                               rng=rng_for(seed, "observation", "ventral", "views"))
    shown = [make_object_images(1, classes=(DEFAULT_CLASSES[int(k)],),
                                rng=rng_for(seed, "observation", "ventral", "demonstration", i)
                                ).images[0] for i, k in enumerate(classes)]
    images = np.concatenate([views.images, shown])
    stream = build_ventral_stream(VENTRAL, rng=rng_for(seed, "observation", "ventral"),
                                  prefix="observation_ventral")
    monitor = stream.substrate.spike_monitor("spikes", liquid="liquid")
    duration = stream.schedule(grid_rates(gabor_grids(images, VENTRAL.front), VENTRAL.front))
    Network(stream.objects, monitor, name="observation_ventral_network").run(duration,
                                                                             namespace={})
    i, t = stream.liquid.spikes(monitor)
    states = presentation_states(i, t, stream.liquid.size, len(images), VENTRAL)
    clf = VentralClassifier(VENTRAL.readout_alpha).fit(states[:len(views)], views.labels)
    return clf.predict(states[len(views):]).astype(int)


#: The thirds of a parameter range the demonstrations draw from in turn, F0 and decay: 0 the
#: lower, 1 the middle, 2 the upper third. Per six demonstrations F0 lies four times and decay
#: four times outside the middle third; the weak, fast-decaying forces of the lower F0 and upper
#: decay thirds bend a reach by a few cm or less.
F0_THIRDS = (0, 2, 1, 2, 0, 1)
DECAY_THIRDS = (2, 0, 1, 2, 1, 0)


def demonstration_forces(n: int, rng, f0_range, decay_range) -> list[tuple[float, float]]:
    """``n`` ``(F0, decay)`` draws: demonstration ``i``'s uniform in third
    :data:`F0_THIRDS` ``[i % 6]`` of ``f0_range`` and :data:`DECAY_THIRDS` ``[i % 6]`` of
    ``decay_range`` (so at least a third of any six lie outside the middle third of each)."""
    out = []
    for i in range(check_int("demonstration_forces", "n", n, minimum=1)):
        pair = []
        for (lo, hi), third in ((f0_range, F0_THIRDS[i % 6]), (decay_range, DECAY_THIRDS[i % 6])):
            w = (hi - lo) / 3.0
            pair.append(float(rng.uniform(lo + third * w, lo + (third + 1) * w)))
        out.append(tuple(pair))
    return out


def demonstration_set(prims, n: int, rng, *, f0_range=None, decay_range=None,
                      config: ObservationConfig | None = None,
                      demonstrator: str = "learned", policy=None) -> list:
    """``n`` demonstrations of the observation experiment: reaches of
    :data:`DEMONSTRATION_REACHES` in turn, each direction of a reach in turn (eight
    demonstrations hold every direction), ``F0`` and ``decay`` over the learner's whole
    admissible range (default ``config.planner.f0_range``, ``decay_range``: 5–40 N,
    1.5–7.5 /s) by thirds (:func:`demonstration_forces`), object classes in turn, made by
    :func:`analysis.experiments.demonstrations.make_demonstrations`.

    ``demonstrator``: ``"learned"`` (default: the paper's demonstrations come from "simulating
    the model using predefined parameters") makes each reach with
    :func:`analysis.experiments.demonstrations.demonstrate_learned` on ``policy`` (a trained
    :class:`~analysis.experiments.demonstrations.LearnedPolicy`; its own arm and primitives);
    ``"reference"`` with :func:`spiking_obs.motor.force.demonstrate` on ``prims``. The
    parameter draws are the same for both, demonstration by demonstration.

    Returns :class:`spiking_obs.motor.force.Demonstration` objects (``object_label`` is the
    class index in :data:`spiking_obs.substrate.images.DEFAULT_CLASSES`).
    """
    n = check_int("demonstration_set", "n", n, minimum=1)
    check_demonstrator("demonstration_set", demonstrator, policy)
    config = ObservationConfig() if config is None else config
    f0_range = config.planner.f0_range if f0_range is None else f0_range
    decay_range = config.planner.decay_range if decay_range is None else decay_range
    gen = rng_for(rng, "demonstrations")
    reach = ReferenceReachConfig(stiffness=config.reach.stiffness,
                                 max_force=config.reach.max_force,
                                 duration=config.trial_duration, dt=config.period)
    forces, reaches = [], []
    for i, (f0, decay) in enumerate(demonstration_forces(n, gen, f0_range, decay_range)):
        start, target, dirs = DEMONSTRATION_REACHES[i % len(DEMONSTRATION_REACHES)]
        direction = dirs[(i // len(DEMONSTRATION_REACHES)) % len(dirs)]
        forces.append(HigherOrderForce(f0, decay, direction))
        reaches.append((start, target, i % len(DEFAULT_CLASSES)))
    return make_demonstrations(prims, forces, reaches, reach, demonstrator=demonstrator,
                               policy=policy, n_periods=config.n_steps)


@dataclass
class ObservationResult:
    """What one demonstration's observation and execution produced (arrays in SI units)."""

    demonstrated: np.ndarray          # (T, 2) m, the demonstrator's hand (its own frame)
    perceived: np.ndarray             # (T, 2) m, the agent's egocentric estimate
    perceived_labels: np.ndarray      # (T,)
    covert_labels: np.ndarray         # (n_trials, T): candidate 0 of every trial
    covert_hand: np.ndarray           # (n_trials, T, 2) m, forward-model estimate
    sse: np.ndarray                   # (n_trials,) node spacings²
    params: np.ndarray                # (n_trials, 2): (F0, decay) rehearsed in each trial
    arm_states: np.ndarray            # (n_trials, T, 4) real arm during observation
    arm_hand: np.ndarray              # (n_trials, T, 2) m
    executed: np.ndarray              # (T, 2) m
    baseline: np.ndarray              # (T, 2) m
    demonstrated_force: HigherOrderForce
    learned_force: HigherOrderForce
    object_label: int                 # the demonstration's object class
    rehearsal_arm_hand: np.ndarray | None = None   # (n, 2) m real arm over every covert run
    prior_force: HigherOrderForce | None = None    # the learner's initial parameters
    prior_only: np.ndarray | None = None           # (T, 2) m the prior executed
    sse_grid: np.ndarray | None = None             # (n_f0, n_decay) covert SSE on the grid
    grid_f0: np.ndarray | None = None              # (n_f0,) N
    grid_decay: np.ndarray | None = None           # (n_decay,) 1/s
    readout_perceived: np.ndarray | None = None    # (n_trials − 1, 2) (F0, decay) per trial
    readout_covert: np.ndarray | None = None       # (n_trials − 1, 2) (F0, decay) per trial
    plant_states: np.ndarray | None = None         # (n_runs, 2, 4) executing plant before/after
    plant_hand: np.ndarray | None = None           # (2 n_runs, 2) m its hand at those states
    side: int = 9                                  # the map's side
    percept: Percept | None = None                 # all the agent took from the demonstration
    n_rehearsals: int = 0             # the planner's training rehearsals
    direction_source: str = "probes"  # where the direction came from: "dorsal" or "probes"
    direction_probes: str | None = None   # the label probes' choice
    direction_dorsal: str | None = None   # the dorsal stream's (None: ambiguous or not used)
    dorsal_estimate: np.ndarray | None = None   # (2,) N the dorsal readout's F0·d estimate
    object_label_seen: int | None = None   # the class the higher-order pathway received
    reference_labels: np.ndarray | None = None   # (T,) covert labels of the demonstrated force
    true_hand_labels: np.ndarray | None = None   # (T,) the map's labels of the true hand path
    executed_force: AttractorForce | None = None   # the attractor's force applied (learned)
    prior_only_force: AttractorForce | None = None   # the attractor's force of the prior
    executed_analytic: np.ndarray | None = None  # (T, 2) m the learned analytic force executed
    settled_force: HigherOrderForce | None = None  # the planner's parameters after its last step
    executed_settled: np.ndarray | None = None  # (T, 2) m settled executed (None: = the learned)
    readout_cv_r2: dict | None = None   # the planner readout's cross-validated R² (READOUT)

    @property
    def plant_unchanged(self) -> bool:
        """Whether the executing plant's state was bit-identical before and after every covert
        run of the observation phase, and the same from the first to the last."""
        s = self.plant_states
        return bool(s is not None and np.array_equal(s, np.broadcast_to(s[0, 0], s.shape)))


#: Views of the demonstrator's hand at rest before it moves that give the perceived start.
REST_VIEWS = 20

#: Points of the (F0, decay) grid of :meth:`ObservationExperiment.covert_grid`: start forces
#: evenly spaced over the learner's rehearsal range of F0, decays log-evenly over its range.
GRID_SHAPE = (15, 12)


def parameter_grid(config: ObservationConfig, shape=GRID_SHAPE) -> tuple[np.ndarray, np.ndarray]:
    """The grid's ``F0`` (N) and ``decay`` (1/s) values over ``config``'s rehearsal ranges (the
    learner's admissible range of parameters)."""
    n_f0, n_decay = (check_int("parameter_grid", "shape", n, minimum=2) for n in shape)
    return (np.linspace(*config.planner.f0_range, n_f0),
            np.geomspace(*config.planner.decay_range, n_decay))


def agent_state_estimation(seed: int, noise_sd: float, n_labels: int, n_reaches: int, arm,
                           forward=None):
    """Agent ``seed``'s state-estimation pathway at perception noise ``noise_sd`` (m) and map
    size ``n_labels`` (:func:`circuits.observation.train_state_estimation`; the map from a
    generator of its own, so it does not depend on the noise), reusing ``forward`` if given."""
    return train_state_estimation(rng_for(seed, "observation", noise_sd, n_labels),
                                  noise_sd=noise_sd, n_labels=n_labels, n_reaches=n_reaches,
                                  forward=forward, arm=arm,
                                  map_rng=rng_for(seed, "observation", "map", n_labels))


#: The planning liquid Figs 18–20 were measured with: the substrate's liquid, 18 nA inputs (the
#: SOM code's too: ``planner_som_weight=None``), a 20 ms readout. Fig 17's circuit has since been
#: tuned out of its solid-block regime and its SOM code given a weight of its own (6 nA;
#: :class:`circuits.higher_order.HigherOrderConfig`, docs/higher_order.md); the observation
#: experiment keeps the measured copies until its protocol has been re-measured on the new ones
#: (Fig 17's 6 nA SOM code in these copies, quick seeds 0–2: the F0 error to the prior's 0.30 →
#: 0.53, executed deviation 5.7 → 6.4 cm, docs/higher_order.md).
MEASURED_PLANNER = dict(attractor=LiquidConfig(), planner=LiquidConfig(), input_weight=18 * nA,
                        planner_som_weight=None, tau_readout=20 * ms, loop_gain=0.85)


def planner_circuit_config(config: ObservationConfig, side: int) -> HigherOrderConfig:
    """The higher-order circuit whose planning liquid the experiment copies: start forces up to
    the rehearsals' largest, the map's side, the liquid of :data:`MEASURED_PLANNER`."""
    return HigherOrderConfig(force_scale=config.planner.f0_range[1], som_side=side,
                             **MEASURED_PLANNER)


class ObservationExperiment:
    """One seed's agent and its Network; :meth:`run` observes then executes a demonstration.

    Parameters
    ----------
    seed : int
    noise_sd : float
        Perception noise σ (m) of the observation model (0.05 for Figs 18/19).
    n_labels : int
        Size of the symbolic map (81 for Figs 18/19).
    config : ObservationConfig, optional
    n_reaches : int
        Reaches that train each state-estimation model.
    prims, forward : optional
        Reuse fitted primitives / a trained forward model (they depend on the seed only).
    agent : analysis.experiments.agent.AgentRig, optional
        Execute on this trained agent (``demonstrator="learned"``; :func:`~analysis.
        experiments.agent.agent_rig` of the seed): the execution, the prior-only control and
        the straight baseline are the agent's fixed-length reaches
        (:meth:`~analysis.experiments.agent.AgentRig.reach`), with its attractor's readout as
        the higher-order force, live; the agent's arm is the executing plant (:attr:`plant`).
        Default ``None``: the reference controller on the estimated hand
        (:meth:`circuits.observation.ObservationPathway.execute`).
    learner_type : type
        The planner learner's class (:class:`circuits.observation.PlannerLearner`, default; a
        subclass for controls, e.g. one that never steps).
    internal_policy : analysis.experiments.demonstrations.LearnedPolicy, optional
        Rehearse covertly on this trained reaching policy (``internal_model="policy"``; the
        planner learner only): every candidate of a covert trial is the policy's reach from the
        start under the candidate force (its own spike draws, keyed ``"covert"``), made on the
        policy's plant between runs, and the internal copies follow it
        (:attr:`circuits.observation.InternalArmModel.rehearse`). Default ``None``: the
        internal model's reference controller.
    attractor : analysis.experiments.attractor.TrainedAttractor, optional
        The agent's trained attractor liquid (the one loaded into ``agent``): the planning
        liquid's input (``planner_input``) and, without an ``agent``, the higher-order force of
        the executions, its readout recorded free running for the executed parameters and
        replayed (:meth:`attractor_force`; :func:`run_set` always gives one). Default ``None``:
        the analytic force (for tests of the observation alone; no figure executes so).
    covert_agent : bool
        Rehearse covertly on the :attr:`agent` in its covert mode (``internal_model="agent"``;
        the planner learner only): every candidate of a covert trial is the agent's
        :meth:`~analysis.experiments.agent.AgentRig.observe` from the start under the
        candidate's parameters, the force produced live by its attractor told the seen object
        class, the executing arm frozen and checked every period, and the internal copies
        follow it. Default ``False``.
    planner_input : str
        :data:`PLANNER_INPUTS`: ``"attractor"`` (default) makes the planning liquid's analog
        input the readout of ``attractor``, one free-running copy per planner copy
        (:class:`circuits.higher_order.AttractorBank`; copies told the same parameters share one
        run); ``"analytic"``, or no ``attractor``, makes it ``F0 exp(−k t)``, a stand-in.
    """

    def __init__(self, seed: int, *, noise_sd: float = 0.05, n_labels: int = 81,
                 config: ObservationConfig | None = None, n_reaches: int = 60, prims=None,
                 forward=None, agent: AgentRig | None = None, internal_policy=None,
                 learner_type=PlannerLearner, attractor: TrainedAttractor | None = None,
                 planner_input: str = "attractor", covert_agent: bool = False):
        self.seed = int(seed)
        self.noise_sd = float(noise_sd)
        if attractor is not None and not isinstance(attractor, TrainedAttractor):
            raise ConfigError(f"ObservationExperiment.attractor: expected a TrainedAttractor "
                              f"(analysis.experiments.attractor.trained_attractor) or None, got "
                              f"{attractor!r}")
        self.attractor = attractor
        check_choice("ObservationExperiment", "planner_input", planner_input, PLANNER_INPUTS)
        #: the attractor the planning liquid reads (None: the analytic force, a stand-in)
        self._planner_attractor = attractor if planner_input == "attractor" else None
        if not (isinstance(learner_type, type) and issubclass(learner_type, PlannerLearner)):
            raise ConfigError(f"ObservationExperiment.learner_type: expected PlannerLearner or "
                              f"a subclass, got {learner_type!r}")
        self.learner_type = learner_type
        if agent is not None and not isinstance(agent, (AgentRig, StandaloneAgentRig)):
            raise ConfigError(f"ObservationExperiment.agent: expected an AgentRig or a "
                              f"StandaloneAgentRig (analysis.experiments.agent.agent_rig(seed, "
                              f"quick, engine=...)) or None, got {agent!r}")
        if agent is not None and agent.seed != self.seed:
            raise ConfigError(f"ObservationExperiment.agent: the agent was built from seed "
                              f"{agent.seed!r}; accepted: an agent of this experiment's seed "
                              f"{self.seed!r}")
        #: the trained agent that executes (None: the pathway's reference controller)
        self.agent = agent
        self.internal_policy = None if internal_policy is None else learned_policy(
            "ObservationExperiment", internal_policy, "internal_policy",
            "internal_model='policy'")
        self.config = ObservationConfig() if config is None else config
        check_choice("ObservationExperiment", "covert_agent", covert_agent, (True, False))
        if covert_agent and (agent is None or self.internal_policy is not None
                             or self.config.learner != "planner"):
            raise ConfigError("ObservationExperiment.covert_agent: rehearsing on the agent needs "
                              "an agent, no internal_policy and learner='planner', got agent="
                              f"{agent!r}, internal_policy={internal_policy!r}, learner="
                              f"{self.config.learner!r}")
        self.covert_agent = bool(covert_agent)
        #: the object class the covert rehearsals tell the agent's attractor (observe_planner)
        self._object_label: int | None = None
        if self.internal_policy is not None and self.config.learner != "planner":
            raise ConfigError("ObservationExperiment.internal_policy: covert rehearsals on the "
                              "policy need learner='planner' (the 'lm' learner rehearses inside "
                              "a run), got learner=" + repr(self.config.learner))
        brian2.seed(self.seed)
        self.prims = prims if prims is not None else fit_primitives(
            rng=rng_for(self.seed, "observation", "primitives"), n_samples=1000, n_test=200)
        self.models = agent_state_estimation(self.seed, noise_sd, n_labels, n_reaches,
                                             self.prims.arm, forward)
        # what the agent learns from its own covert rehearsals depends on what it rehearses
        # with: readouts are cached per internal model (the policy object is one per process)
        internal = ("agent", agent.store_key()) if self.covert_agent else (
            "reference" if self.internal_policy is None else (
                "policy", self.internal_policy.store_key()))
        # ... and on the attractor whose readout the planning liquid reads
        # ... and, when it reads its rehearsals as seen, on the noise it sees them with
        self._readout_key = (self.seed, int(n_labels), int(n_reaches), self.config, internal,
                             None if self._planner_attractor is None
                             else self._planner_attractor.store_key(),
                             self.noise_sd if self.config.planner.seen_rehearsals else None)
        self.pathway = build_observation_pathway(self.prims, self.models, self.config)
        objects = list(self.pathway.objects)
        self.planner = self.attractor_bank = None
        if self.config.learner == "planner":
            side = self.models.side
            bank = build_planner_bank(
                planner_circuit_config(self.config, side),
                self.config.planner.copies, rng=rng_for(self.seed, "observation", "planner"),
                prefix="observation_planner")
            self.planner = CovertPlanner(bank, self.pathway.internal, self.config,
                                         "observation_planner_feed", self.pathway.clock)
            objects += [*bank.objects, self.planner.operation]
            # the planning liquid's analog input: the trained attractor's readout, one
            # free-running copy per planner copy (issue 24 §2; without an attractor the
            # analytic target F0 exp(-k t), a stand-in)
            self.attractor_bank = None
            if self._planner_attractor is not None:
                self.attractor_bank = build_attractor_bank(
                    self._planner_attractor.rig.circuit, self.config.planner.copies,
                    prefix="observation_attractor")
                self.attractor_bank.link(bank, "observation_attractor")
                objects += self.attractor_bank.objects
            self._planner_active(False)
        self.dorsal = None
        if self.config.learner == "planner" and self.config.direction_source == "dorsal":
            dbank = build_dorsal_bank(DORSAL, self.config.dorsal.copies,
                                      rng=rng_for(self.seed, "observation", "dorsal"),
                                      prefix="observation_dorsal")
            self.dorsal = CovertDorsal(dbank, self.pathway.internal, self.config,
                                       "observation_dorsal_feed", self.pathway.clock)
            objects += [*dbank.objects, self.dorsal.operation]
            self._dorsal_active(False)
        self.network = Network(objects, name="observation_network")
        self._plant_log: list[tuple[np.ndarray, np.ndarray]] = []
        if self.internal_policy is not None:
            self.pathway.internal.rehearse = self._policy_rehearsal
        if self.covert_agent:
            self.pathway.internal.rehearse = self._agent_rehearsal
        if self.planner is not None and self.config.planner.seen_rehearsals \
                and self.pathway.internal.rehearse is None:
            # the copies' paths are needed ahead, to be seen: the reference controller's,
            # made ahead as the internal model makes them period by period
            self.pathway.internal.rehearse = self.pathway.internal.reference_rehearsal

    def _policy_rehearsal(self, start_state, target, force) -> np.ndarray:
        """The trained policy's covert reach under ``force``: states (n_steps + 1, 4)."""
        arm = self.internal_policy.experiment.circuit.arm
        start = arm.forward_kinematics(np.asarray(start_state)[:2])
        _, states, _ = self.internal_policy.reach(
            start, target, force, self.config.n_steps,
            key=("covert", *reach_key(start, target, force)))
        return states

    def _agent_rehearsal(self, start_state, target, force) -> np.ndarray:
        """The agent's covert rehearsal of ``force`` (:meth:`~analysis.experiments.agent.
        AgentRig.observe`, told the seen object class): the copy's states (n_steps + 1, 4)."""
        start = self.agent.agent.reaching.arm.forward_kinematics(np.asarray(start_state)[:2])
        out = self.agent.observe(start, target, force, self.config.n_steps,
                                 self._object_label, key=("covert",))
        return out.states

    def _trial(self, key: tuple) -> None:
        """One execution trial on the pathway, its spike draws keyed by ``key``."""
        self._seed_draws("execution", *key)
        with frozen_gc():
            self.network.run(self.config.trial_duration * second, namespace={}, **run_report())

    def _seed_draws(self, *key) -> None:
        """Seed Brian2's generator from the seed and ``key`` (the trial's whole key) before a
        run of :attr:`network`: the banks' Poisson spikes (``rand()``) of a covert trial are
        then a function of what it rehearses, never of what ran before it in the process (a
        policy reach recalled from memory, :meth:`~analysis.experiments.demonstrations.
        LearnedPolicy.reach`, reseeds nothing; an execution or an analysis reference between
        two demonstrations draws from it)."""
        seed_brian2(self.seed, "covert-trial", *key)

    @property
    def plant(self):
        """The bridge of the plant that executes (the agent's arm with an :attr:`agent`, else
        the pathway's real arm): no covert run may move it."""
        return self.agent.plant if self.agent is not None else self.pathway.bridge

    def _plant_hand(self, states) -> np.ndarray:
        """The executing plant's hand (m, (..., 2)) at joint states (..., 4)."""
        arm = self.plant.arm
        q = np.asarray(states, float)[..., :2]
        return np.array([arm.forward_kinematics(x) for x in q.reshape(-1, 2)]).reshape(
            q.shape[:-1] + (2,))

    def _logged(self, covert_run):
        """Run ``covert_run()`` and log the executing plant's state before and after it
        (:attr:`_plant_log`, copies); returns what it returns. Its ``run()`` calls skip the
        full garbage collection of the objects that exist now (:func:`frozen_gc`)."""
        before = np.array(self.plant.state, dtype=float, copy=True)
        with frozen_gc():
            out = covert_run()
        self._plant_log.append((before, np.array(self.plant.state, dtype=float, copy=True)))
        return out

    def _plant_record(self) -> dict:
        """The plant log of the observation so far as result fields."""
        states = np.array(self._plant_log).reshape(-1, 2, 4)
        return {"plant_states": states, "plant_hand": self._plant_hand(states).reshape(-1, 2)}

    def _planner_active(self, on: bool) -> None:
        self.planner.bank.active = on
        self.planner.operation.active = on
        if self.attractor_bank is not None:
            self.attractor_bank.active = on

    def _dorsal_active(self, on: bool) -> None:
        self.dorsal.bank.active = on
        self.dorsal.operation.active = on

    def _dorsal_trial(self, *args):
        """:meth:`_dorsal_run`, the executing plant's state logged around it."""
        return self._logged(lambda: self._dorsal_run(*args))

    def _dorsal_run(self, start_state, target, forces, perceived, key):
        """Trial 1 with the dorsal stream: the internal model rehearses ``forces``; copy ``k <
        len(forces)`` of the dorsal bank watches candidate ``k``'s covert hand, the others the
        perceived hand, during the planner's window. Returns the covert labels and the copies'
        states ``(n_copies, n_samples, n_neurons)``."""
        c, feed = self.config, self.dorsal
        self.pathway.internal.start(start_state, target, forces)
        feed.bank.reset(rng_for(self.seed, "dorsal-trial", *key))
        src = np.full(feed.bank.n_copies, PERCEIVED)
        src[:len(forces)] = np.arange(len(forces))
        feed.start(src, perceived)
        self._seed_draws("dorsal", *key)
        self._dorsal_active(True)
        self.network.run(c.planner.window * second, namespace={}, **run_report())
        self._dorsal_active(False)
        self.network.run((c.trial_duration - c.planner.window) * second, namespace={}, **run_report())
        return self.pathway.internal.labels(), self.pathway.internal.hands(), feed.states()

    def _first_trial(self, learner, start, target, perceived, perceived_labels, tag):
        """Trial 1: the straight reach and the probes (and, with the dorsal stream, its training
        rehearsals and the watched demonstration); the learner takes a direction. Returns the
        covert labels and hands, the SSE of the straight reach and the direction record."""
        forces = learner.candidates()
        info = {"direction_source": "probes", "direction_dorsal": None, "dorsal_estimate": None}
        if self.dorsal is None:
            labels, hands, _ = self._covert_trial(start, target, forces, key=(tag, "probes"))
            sse = learner.update(labels, perceived_labels)
            info["direction_probes"] = learner.direction
            return labels, hands, sse, info
        own = forces + dorsal_rehearsal_forces(self.config,
                                               rng_for(self.seed, "dorsal-rehearsals", tag))
        labels, hands, states = self._dorsal_trial(start, target, own, perceived, (tag,))
        sse = learner.update(labels[:len(forces)], perceived_labels)
        info["direction_probes"] = learner.direction
        key = (self.seed, self._readout_key[2], self.config, self._readout_key[4],
               tuple(np.round(start, 9)), tuple(np.round(target, 9)))
        readout = STORE.get("observation.dorsal_readout", key, lambda: fit_dorsal_direction_readout(
            states[:len(own)], own, self.config, DORSAL.force_scale, seed=self.seed))
        direction, est = dorsal_direction(readout, states[len(own):], self.config,
                                          DORSAL.force_scale)
        info.update(direction_dorsal=direction, dorsal_estimate=est)
        if direction is not None:
            learner.take_direction(direction)
            info["direction_source"] = "dorsal"
        return labels[:len(forces)], hands[:len(forces)], sse, info

    def _covert_trial(self, *args, **kwds):
        """:meth:`_covert_run`, the executing plant's state logged around it."""
        return self._logged(lambda: self._covert_run(*args, **kwds))

    def _covert_run(self, start_state, target, forces, sources=None, context=None,
                    perceived=None, object_label=None, *, key: tuple):
        """One covert trial of the internal model rehearsing ``forces``; with ``sources``, the
        planning liquid's copies read their labels during the first ``planner.window``
        (``context``: per copy the ``(F0, decay)`` its start-force and attractor inputs carry).
        ``key``: the trial's key, after the seed, of every draw it makes (:meth:`_seed_draws`).
        Returns the covert labels, hands and the copies' features (or ``None``)."""
        c = self.config
        self.pathway.internal.start(start_state, target, forces)
        self._seed_draws("covert", *key)
        t = c.trial_duration * second
        if sources is not None:
            if c.planner.seen_rehearsals:
                sources, perceived = self._seen(sources, perceived, key)
            bank = self.planner.bank
            bank.start_trial(context[0], context[1], object_label, self.network.t,
                             rng_for(self.seed, "planner-trial", *key))
            if self.attractor_bank is not None:
                self.attractor_bank.start_trial(context[0], context[1], object_label,
                                                rng_for(self.seed, "attractor-bank-trial", *key))
            self.planner.start(sources, perceived)
            self._planner_active(True)
            self.network.run(c.planner.window * second, namespace={}, **run_report())
            self._planner_active(False)
            t = (c.trial_duration - c.planner.window) * second
        if t > 0 * second:
            self.network.run(t, namespace={}, **run_report())
        internal = self.pathway.internal
        feats = self.planner.features() if sources is not None else None
        return internal.labels(), internal.hands(), feats

    def _seen(self, sources, perceived, key) -> tuple[np.ndarray, np.ndarray]:
        """What the planner's copies read when they read the rehearsals as seen
        (``PlannerLearnerConfig.seen_rehearsals``): a copy of source ``k ≥ 0`` reads candidate
        ``k``'s hand path as the agent perceives a demonstration — through the observation
        model, with its noise (a generator of the copy's own, keyed by ``key``) and the percept's
        smoothing, then the map's labels — and every copy becomes :data:`PERCEIVED`, with its
        own sequence. Returns the sources and the per-copy labels ``(T, n_copies)``."""
        src = np.asarray(sources, dtype=int)
        hands = self.pathway.internal.planned_hands()
        table = np.tile(np.asarray(perceived, dtype=int).reshape(-1, 1), (1, len(src)))
        for c in np.flatnonzero(src >= 0):
            gen = rng_for(self.seed, "seen-rehearsal", *key, int(c))
            table[:, c] = self.models.perceive(hands[src[c]], self.config.smoothing, gen)[1]
        return np.full(len(src), PERCEIVED), table

    def _rehearse(self, learner, start, target, n_rehearsals, perceived, object_label, key):
        """The agent's own training rehearsals along the learner's direction (``planner.copies``
        per run); fits the planner's readout. Returns ``(readout, n_rehearsals, (features,
        targets, covert labels))``."""
        m = self.config.planner.copies
        # the draws depend on what is rehearsed (the seed, reach, direction, counts), not on
        # a repr of the configuration
        what = (*(float(v) for v in np.round(start, 9)),
                *(float(v) for v in np.round(target, 9)), learner.direction,
                int(n_rehearsals), int(object_label), int(m))
        gen = rng_for(self.seed, "rehearsals", *what)
        feats, labels, used = [], [], []
        for run in range(int(np.ceil(n_rehearsals / m))):
            forces = learner.rehearsal_forces(m, gen)
            guess = learner.rehearsal_forces(m, gen)
            lab, _, f = self._covert_trial(start, target, forces, np.arange(m),
                                           ([g.f0 for g in guess], [g.decay for g in guess]),
                                           perceived, object_label, key=(*what, run))
            feats.append(f)
            labels.append(lab)
            used += forces
        feats = np.concatenate(feats)
        learner.fit(feats, used)
        targets = learner.to_target([f.f0 for f in used], [f.decay for f in used])
        return learner.readout, len(used), (feats, targets, np.concatenate(labels))

    def _readout_r2(self, features, targets, labels, tag) -> dict:
        """:data:`~analysis.metrics.observation.READOUT` of the training rehearsals: the
        planner readout's cross-validated R² on their liquid features; Fig 17's two controls
        without the liquid on their covert labels over the planner's window, a ridge readout
        of the labels themselves (α = :data:`~analysis.experiments.higher_order.LABEL_ALPHA`)
        and of the Poisson input trains the liquid receives for them (the planner's α;
        :func:`~analysis.experiments.higher_order.input_train_features`). With
        ``planner.seen_rehearsals`` the liquid read the rehearsals as seen, the two controls
        still the covert labels: then they bound a noise-free reader, not this liquid's input."""
        c, side = self.config, self.models.side
        window = [lab[:c.planner_blocks * c.samples_per_block] for lab in labels]
        rows = np.array([label_sequence_features(lab, side, c.samples_per_block)
                         for lab in window])
        gen = rng_for(self.seed, "readout-cv", "input-trains", tag)
        code = planner_circuit_config(c, side)
        trains = np.array([input_train_features(lab, code, gen, c.samples_per_block)
                           for lab in window])
        out = readout_cv_r2(features, targets, c.planner.alpha,
                            rng_for(self.seed, "readout-cv", tag))
        for name, x, alpha in (("labels", rows, LABEL_ALPHA), ("input", trains, c.planner.alpha)):
            out |= readout_cv_r2(x, targets, alpha, rng_for(self.seed, "readout-cv", name, tag),
                                 name=f"readout_cv_r2_{name}")
        return out

    def perceive(self, demo) -> Percept:
        """What the agent perceives of ``demo`` (:meth:`circuits.observation.StateEstimation.
        perceive_demonstration`): the hand path of one trial, its start at rest and the object
        at the demonstration's target, seen from the demonstrator's side. The only thing of a
        demonstration that reaches the learner, the rehearsals and the execution."""
        T = self.config.n_steps
        if len(demo.hand) < T:
            raise ConfigError(f"ObservationExperiment.perceive: the demonstration has "
                              f"{len(demo.hand)} samples, a trial needs {T}")
        return self.models.perceive_demonstration(demo.hand[:T], demo.target, self.prims.arm,
                                                  self.config.smoothing, REST_VIEWS)

    def observe_planner(self, percept: Percept, n_trials: int, n_rehearsals: int,
                        object_label: int) -> dict:
        """The observation phase with the planning liquid (``learner="planner"``; protocol in
        docs/observation.md) on what the agent perceived: trial 1 finds the direction from
        probes; ``n_rehearsals`` covert rehearsals of random parameters along it train the
        planner's readout; then ``n_trials − 1`` trials rehearse the current parameters and
        move them by the difference of the readouts of the perceived and the covert labels.
        Every rehearsal starts at the perceived start posture and reaches the perceived object.
        ``object_label``: the class the higher-order pathway receives (the ventral stream's)."""
        c = self.config
        seen = int(object_label)
        self._object_label = seen
        T, m = c.n_steps, c.planner.copies
        perceived, perceived_labels = percept.hand, percept.labels
        learner = self.learner_type(c, self.models.side)
        rec = {k: [] for k in ("covert_labels", "covert_hand", "sse", "params",
                               "readout_perceived", "readout_covert")}
        start, target = percept.start_state, percept.target
        self.pathway.observe(start, start, target, learner.candidates(), None)
        self._plant_log = []
        tag = percept.key
        init = learner.force()

        def record(labels, hands, sse, f):
            rec["sse"].append(sse)
            rec["covert_labels"].append(labels[0])
            rec["covert_hand"].append(hands[0])
            rec["params"].append((f.f0, f.decay))

        labels, hands, sse, info = self._first_trial(learner, start, target, perceived,
                                                     perceived_labels, tag)
        record(labels, hands, sse, init)
        prior = learner.prior()
        n_obs = T
        key = self._readout_key + (tuple(np.round(start, 9)), tuple(np.round(target, 9)),
                                   learner.direction, int(n_rehearsals), seen)
        learner.readout, n_used, rehearsed = STORE.get(
            "observation.planner_readout", key, lambda: self._rehearse(
                learner, start, target, n_rehearsals, perceived_labels, seen, key))
        readout_r2 = self._readout_r2(*rehearsed, tag)
        rehearsal_rows = len(self.pathway.bridge.history()["hand"]) - n_obs
        half = np.arange(m) % 2 == 0
        sources = np.where(half, PERCEIVED, 0)
        for trial in range(1, n_trials):
            f = learner.force()
            labels, hands, feat = self._covert_trial(
                start, target, [f], sources, (f.f0, f.decay), perceived_labels,
                seen, key=(tag, "o", trial))
            seen_p, seen_c = learner.estimate(feat[half]), learner.estimate(feat[~half])
            rec["readout_perceived"].append(learner.from_target(seen_p))
            rec["readout_covert"].append(learner.from_target(seen_c))
            sse = learner.update_from_planner(labels, perceived_labels, seen_p, seen_c)
            record(labels, hands, sse, f)
        history = self.pathway.bridge.history()
        keep = np.r_[0:n_obs, n_obs + rehearsal_rows:len(history["hand"])]
        out = {k: np.asarray(v) for k, v in rec.items()}
        out["readout_perceived"] = out["readout_perceived"].reshape(-1, 2)
        out["readout_covert"] = out["readout_covert"].reshape(-1, 2)
        out.update(arm_states=history["y"][keep].reshape(n_trials, T, 4),
                   arm_hand=history["hand"][keep].reshape(n_trials, T, 2),
                   rehearsal_arm_hand=history["hand"], n_rehearsals=n_used, **info,
                   perceived=perceived, perceived_labels=perceived_labels,
                   learned_force=learner.learned(), prior_force=prior,
                   settled_force=learner.settled(), readout_cv_r2=readout_r2,
                   **self._plant_record())
        return out

    def observe(self, percept: Percept, n_trials: int) -> dict:
        """The observation phase (``learner="lm"``): ``n_trials`` covert trials on what the
        agent perceived in one ``run()`` (the learner updates between trials, inside it);
        returns the records."""
        n_trials = check_int("ObservationExperiment.observe", "n_trials", n_trials, minimum=1)
        T = self.config.n_steps
        perceived, perceived_labels = percept.hand, percept.labels
        learner = HigherOrderLearner(self.config, self.models.side)
        rec = {k: [] for k in ("covert_labels", "covert_hand", "sse", "params")}

        def on_trial_end(internal):
            labels = internal.labels()
            rec["sse"].append(learner.update(labels, perceived_labels))
            rec["covert_labels"].append(labels[0])
            rec["covert_hand"].append(internal.hands()[0])
            if len(rec["sse"]) == n_trials:
                return None
            forces = learner.candidates()
            rec["params"].append((forces[0].f0, forces[0].decay))
            return forces

        forces = learner.candidates()
        rec["params"].append((forces[0].f0, forces[0].decay))
        self.pathway.observe(percept.start_state, percept.start_state, percept.target, forces,
                             on_trial_end)
        self._plant_log = []
        self._seed_draws("lm", percept.key, n_trials)
        self._logged(lambda: self.network.run(n_trials * self.config.trial_duration * second,
                                              namespace={}, **run_report()))
        self.pathway.internal.finish()
        history = self.pathway.bridge.history()
        rec["arm_states"] = history["y"].reshape(n_trials, T, 4)
        rec["arm_hand"] = history["hand"].reshape(n_trials, T, 2)
        out = {k: np.asarray(v) for k, v in rec.items()}
        out.update(perceived=perceived, perceived_labels=perceived_labels,
                   learned_force=learner.learned(), prior_force=learner.prior(),
                   **self._plant_record())
        return out

    def covert_reference(self, demo, percept: Percept) -> np.ndarray:
        """The covert labels (T,) of the demonstrated parameters themselves, rehearsed on the
        internal model after observation (the real arm still frozen). An analysis reference:
        the learner never sees it. Its SSE against the perceived labels is
        ``sse_true_parameters``: not a floor — other parameters can fit the perceived labels
        better (:meth:`covert_grid`). Rehearsed as the learner rehearses: from the perceived
        start to the perceived object."""
        labels, _, _ = self._covert_trial(percept.start_state, percept.target, [demo.force],
                                          key=(percept.key, "true-parameters",
                                               force_key(demo.force)))
        return labels[0]

    def covert_grid(self, percept: Percept, direction: str, shape=GRID_SHAPE) -> tuple:
        """The covert SSE against the perceived labels of every ``(F0, decay)`` of
        :func:`parameter_grid` along ``direction``, rehearsed side by side on the internal model
        after observation (an analysis reference, as :meth:`covert_reference`). Returns
        ``(sse (n_f0, n_decay), f0 (n_f0,) N, decay (n_decay,) 1/s)``; its minimum is
        ``sse_grid_min``, the floor the convergence is measured against."""
        f0, decay = parameter_grid(self.config, shape)
        forces = [HigherOrderForce(float(a), float(b), direction) for a in f0 for b in decay]
        labels, _, _ = self._covert_trial(percept.start_state, percept.target, forces,
                                          key=(percept.key, "grid", direction, *shape))
        sse = sse_per_trial(labels, np.broadcast_to(percept.labels, labels.shape),
                            self.models.side, self.config.samples_per_block)
        return sse.reshape(len(f0), len(decay)), f0, decay

    def _analysis_reference(self, kind: str, percept: Percept, make, *what):
        """``make()``, once per process for this agent, ``percept`` and ``what`` (the store's
        ``"observation.{kind}"``): a covert rehearsal of parameters the learner did not choose
        depends on the agent's internal model and the percept alone, so a control learner's run
        of the same percept (:class:`NonLearningPlanner`) gets the learner's, the same values
        (every rehearsal's draws are keyed by what it rehearses), without rehearsing them again.
        A reference taken from the store adds no entry to the executing plant's log."""
        key = (*self._readout_key[:5], self.noise_sd, percept.key, *what)
        return STORE.get(f"observation.{kind}", key, make)

    def attractor_force(self, percept: Percept, force: HigherOrderForce,
                        object_label: int) -> HigherOrderForce | AttractorForce:
        """The higher-order force an execution on the pathway (no :attr:`agent`) applies for
        ``force``'s parameters: the trained attractor's readout run free for its
        ``(F0, decay)`` and the object class ``object_label``, recorded over a trial
        (:meth:`analysis.experiments.attractor.TrainedAttractor.force`, its draws keyed by the
        seed and the percept), to be replayed along ``force.direction``; ``force`` itself
        without an :attr:`attractor`. (An execution on the agent runs its own attractor live.)"""
        if self.attractor is None:
            return force
        return self.attractor.force(force, object_label, self.config.n_steps,
                                    self.config.period, key=(percept.key,))

    def execute_on_agent(self, percept: Percept, force: HigherOrderForce | None,
                         object_label: int | None = None, *,
                         force_source: str = "attractor") -> tuple:
        """One execution on the :attr:`agent` from the perceived start posture to the
        perceived object: :meth:`analysis.experiments.agent.AgentRig.reach` of
        ``config.n_steps`` control periods from onset (the demonstration's length; the settle
        before onset as the policy's demonstrations have it), its Brian2 seed keyed by the
        seed, the percept and the reach. ``force``: its ``(F0, decay)`` drive the agent's
        attractor, whose readout pushes the arm live (``None``: no higher-order torque);
        ``force_source="analytic"``: ``F0 exp(−decay t)`` instead (the reference). Returns
        ``(hand (T, 2) m, the applied attractor force or None)``."""
        if self.agent is None:
            raise ConfigError("ObservationExperiment.execute_on_agent: this experiment has no "
                              "agent (ObservationExperiment(agent=agent_rig(seed, quick)))")
        T = self.config.n_steps
        start = self.agent.agent.reaching.arm.forward_kinematics(percept.start_state[:2])
        out = self.agent.reach(start, percept.target, force, T, object_label,
                               key=(percept.key,), force_source=force_source)
        return out.hand[:T], out.force

    def execute(self, percept: Percept, force: HigherOrderForce | ForceProfile) -> np.ndarray:
        """One execution trial from the perceived start posture to the perceived object; the
        real hand path (T, 2) m. ``force``: the higher-order force applied (an
        :class:`~spiking_obs.motor.force.AttractorForce` record, or an analytic force).

        With an :attr:`agent`: :meth:`execute_on_agent` with the analytic ``force``
        (``force_source="analytic"``; a recorded profile is refused: the agent's attractor
        runs live). Else the pathway's reference controller: the rate noise of the
        proprioceptive code comes from a generator keyed by the seed, the percept and the
        force, so a trial does not depend on what ran before it.
        """
        if self.agent is not None:
            if not isinstance(force, HigherOrderForce):
                raise ConfigError(f"ObservationExperiment.execute.force: the agent executes an "
                                  f"analytic HigherOrderForce (its attractor runs live: "
                                  f"execute_on_agent), got {force!r}")
            return self.execute_on_agent(percept, force, force_source="analytic")[0]
        key = (percept.key, force_key(force))
        self.pathway.execute(percept.start_state, percept.target, force,
                             rng=rng_for(self.seed, "execution", *key))
        self._trial(key)
        return self.pathway.bridge.history()["hand"]

    def observe_and_execute(self, percept: Percept, n_trials: int, n_rehearsals: int,
                            object_label: int) -> dict:
        """The agent's part: observe what it perceived for ``n_trials`` trials, then execute
        the learned parameters, the prior (the learner's initial parameters along the chosen
        direction) and the straight reach (force off). Nothing but ``percept`` and the seen
        ``object_label`` of the demonstration reaches it."""
        obs = self._observe(percept, n_trials, n_rehearsals, object_label)
        obs.update(self._executions(percept, obs["learned_force"], obs["prior_force"],
                                    object_label))
        return obs

    def _observe(self, percept: Percept, n_trials: int, n_rehearsals: int,
                 object_label: int) -> dict:
        if self.config.learner == "planner":
            return self.observe_planner(percept, n_trials, n_rehearsals, object_label)
        return self.observe(percept, n_trials)

    def _executions(self, percept: Percept, learned: HigherOrderForce,
                    prior: HigherOrderForce, object_label: int) -> dict:
        """The learned parameters, the prior and the straight reach executed; the first two
        with the attractor's force (on the :attr:`agent`, live; else :meth:`attractor_force`
        replayed), the straight reach with the force off (on the agent: no force; else
        F0 = 0)."""
        if self.agent is not None:
            executed, executed_force = self.execute_on_agent(percept, learned, object_label)
            prior_only, prior_force = self.execute_on_agent(percept, prior, object_label)
            return {"executed": executed, "prior_only": prior_only,
                    "baseline": self.execute_on_agent(percept, None)[0],
                    "executed_force": executed_force, "prior_only_force": prior_force}
        straight = HigherOrderForce(0.0, self.config.decay_init, learned.direction)
        executed = self.attractor_force(percept, learned, object_label)
        prior_only = self.attractor_force(percept, prior, object_label)
        out = {"executed": self.execute(percept, executed),
               "prior_only": self.execute(percept, prior_only),
               "baseline": self.execute(percept, straight)}
        if self.attractor is not None:
            out.update(executed_force=executed, prior_only_force=prior_only)
        return out

    def analytic_reference(self, percept: Percept, learned: HigherOrderForce) -> dict:
        """The execution of the learned parameters with the analytic force ``F0 exp(−decay t)``
        instead of the attractor's (``executed_analytic``): an analysis reference, run after
        the agent's executions (on the :attr:`agent`: ``force_source="analytic"``, the same
        spike draws' key as the attractor's execution; ``{}`` without an agent or an
        :attr:`attractor`: then the execution is this one)."""
        if self.agent is None and self.attractor is None:
            return {}
        return {"executed_analytic": self.execute(percept, learned)}

    def settled_reference(self, percept: Percept, learned: HigherOrderForce,
                          settled: HigherOrderForce | None, object_label: int) -> dict:
        """The planner's settled parameters executed as the learned ones are
        (``executed_settled``; the learned execution itself when they are the learned ones):
        an analysis reference for ``PlannerLearnerConfig.executes``, run last (every execution
        and covert trial draws from its own key, so it changes no other); ``{}`` without them."""
        if settled is None:
            return {}
        if settled == learned:
            return {"executed_settled": None}
        if self.agent is not None:
            return {"executed_settled": self.execute_on_agent(percept, settled, object_label)[0]}
        return {"executed_settled": self.execute(
            percept, self.attractor_force(percept, settled, object_label))}

    def run(self, demo, n_trials: int, n_rehearsals: int = 96,
            object_label: int | None = None, grid=GRID_SHAPE) -> ObservationResult:
        """Perceive ``demo``, observe it for ``n_trials`` trials and execute
        (:meth:`observe_and_execute`; ``learner="planner"``: after ``n_rehearsals`` rehearsals
        that train the planner, the higher-order pathway receiving the class ``object_label``,
        default the demonstration's), with the analysis references on the internal model
        between the two (the true parameters, and the ``grid`` of :meth:`covert_grid` along the
        chosen direction; covert, after the learner has finished, so it never sees them)."""
        seen = int(demo.object_label if object_label is None else object_label)
        percept = self.perceive(demo)
        obs = self._observe(percept, n_trials, n_rehearsals, seen)
        learned = obs.pop("learned_force")
        reference = self._analysis_reference(
            "covert_reference", percept, lambda: self.covert_reference(demo, percept),
            force_key(demo.force))
        sse_grid, grid_f0, grid_decay = self._analysis_reference(
            "covert_grid", percept, lambda: self.covert_grid(percept, learned.direction, grid),
            learned.direction, tuple(int(n) for n in grid))
        obs.update(self._plant_record())
        obs.update(self._executions(percept, learned, obs["prior_force"], seen))
        obs.update(self.analytic_reference(percept, learned))
        obs.update(self.settled_reference(percept, learned, obs.get("settled_force"), seen))
        truth = self.models.som.label(demo.hand[:self.config.n_steps])
        return ObservationResult(demonstrated=demo.hand[:self.config.n_steps],
                                 demonstrated_force=demo.force, learned_force=learned,
                                 object_label=int(demo.object_label), object_label_seen=seen,
                                 reference_labels=reference, true_hand_labels=truth,
                                 sse_grid=sse_grid, grid_f0=grid_f0, grid_decay=grid_decay,
                                 side=self.models.side, percept=percept, **obs)


class NonLearningPlanner(PlannerLearner):
    """A control: the planner learner that never takes a step. It chooses the direction as
    :class:`~circuits.observation.PlannerLearner` does and rehearses and scores its prior
    (``probe_f0``, ``decay_init``) in every trial, so it executes the prior. The observation
    tests must tell it from the learner (tests/integration/test_observation.py)."""

    def update_from_planner(self, covert, perceived, est_perceived, est_covert) -> float:
        r = self._residuals(np.asarray(covert)[:1], np.asarray(perceived))
        self.trial += 1
        self.steps += 1
        return float(np.sum(r**2))


# --------------------------------------------------------------------------------- sets of runs
@dataclass(frozen=True)
class Sizes:
    """Sizes of an observation run set (paper size or ``--quick``)."""

    n_seeds: int
    n_demos: int
    n_trials: int
    n_reaches: int = 60
    n_rehearsals: int = 96
    n_views: int = 10
    quick_policy: bool = False    # a learned demonstrator or internal model: Fig 16's --quick policy
    grid: tuple = GRID_SHAPE      # the (F0, decay) grid of sse_grid_min
    attractor: AttractorSizes = ATTRACTOR_SIZES.paper   # the executing attractor's training


#: Paper-size, quick and per-condition sizes, one agent seed each (``spiking-obs sweep --seeds``
#: spreads seeds, one task per seed). Paper size: 8 demonstrations (every direction) × the
#: paper's 40 trials. ``grid``: the (F0, decay) grid of ``sse_grid_min`` (each point a covert
#: reach of the policy's internal copy by default: 10 × 8 at paper size, 8 × 6 otherwise). ``sweep`` (Fig 20's noise and map sweep) runs fewer demonstrations and
#: trials per condition; the quick size one demonstration of 6 trials. ``n_rehearsals``: the
#: agent's own rehearsals that train the planner, per reach and direction (96 quick, 128 at
#: paper size: the readout's held-out error hardly changes beyond, docs/observation.md).
#: ``attractor``: the training of the attractor that produces the executed force, once per agent
#: (:data:`analysis.experiments.attractor.ATTRACTOR_SIZES`; paper size everywhere but quick).
SIZES = SizeTable(paper=Sizes(n_seeds=1, n_demos=8, n_trials=40, n_rehearsals=128, grid=(10, 8)),
                  quick=Sizes(n_seeds=1, n_demos=1, n_trials=6, n_reaches=30, n_rehearsals=96,
                              quick_policy=True, grid=(8, 6), attractor=ATTRACTOR_SIZES.quick),
                  sweep=Sizes(n_seeds=1, n_demos=4, n_trials=8, n_rehearsals=128, grid=(8, 6)))


# What is made once and reused lives in the one store (analysis.experiments.store.STORE), under
# these kinds: "observation.agent" (an agent's primitives and forward model), "observation.run_set"
# (a set of runs, shared by Figs 18 and 19), "observation.planner_readout" (what an agent learned
# from its own rehearsals of one perceived reach and direction: a run of the same percept, e.g. a
# control learner's, reuses it; another noise condition perceives another start and retrains),
# "observation.dorsal_readout" (likewise for the dorsal stream), "observation.covert_reference"
# and "observation.covert_grid" (the analysis references of a percept, shared likewise) and
# "observation.objects".


def rehearsal_sets() -> list[tuple[np.ndarray, np.ndarray]]:
    """The planner's training sets of this process so far: per agent, reach and direction,
    ``(features (n, n_features), targets (n, 2))`` (:class:`circuits.observation.PlannerLearner`
    targets), to score the readout on held-out rehearsals."""
    return [rehearsals[:2] for _, _, rehearsals in STORE.values("observation.planner_readout")]


def _seen_objects(seed: int, demos, n_views: int) -> np.ndarray:
    """:func:`recognise_objects` of the demonstrations, once per process (it depends neither on
    the perception noise nor on the map)."""
    classes = tuple(int(d.object_label) for d in demos)
    return STORE.get("observation.objects", (int(seed), classes, int(n_views)),
                     lambda: recognise_objects(seed, classes, n_views))


def agent_parts(seed: int, n_reaches: int = 60) -> tuple:
    """The seed's fitted primitives and forward model (fitted once per process and reused by
    every condition: they do not depend on the perception noise or the map size)."""
    ex = _agent(seed, n_reaches)
    return ex.prims, ex.models.forward


def _agent(seed: int, n_reaches: int) -> ObservationExperiment:
    """The experiment that fitted the seed's primitives and forward model, kept for the process
    (so that its Brian2 objects stay referenced)."""
    return STORE.get("observation.agent", (int(seed), int(n_reaches)),
                     lambda: ObservationExperiment(seed, n_reaches=n_reaches))


def run_set(seed: int, sizes: Sizes, *, noise_sd: float = 0.05, n_labels: int = 81,
            config: ObservationConfig | None = None,
            demonstrator: str = DEFAULT_OPTIONS["demonstrator"],
            internal_model: str = DEFAULT_OPTIONS["internal_model"],
            planner_input: str = DEFAULT_OPTIONS["planner_input"],
            learner_type=PlannerLearner, engine: str | None = None
            ) -> list[list[ObservationResult]]:
    """Observe and execute ``sizes.n_demos`` demonstrations for seeds ``seed … seed+n_seeds−1``.

    ``demonstrator`` (:data:`DEMONSTRATORS`): ``"learned"`` (default) demonstrates and executes
    (the learned force, the prior and the straight baseline) on seed ``s``'s trained reaching
    policy (:func:`analysis.experiments.demonstrations.trained_policy`, Fig 16's ``--quick``
    policy if ``sizes.quick_policy``, trained once per process); ``"reference"`` demonstrates
    with the reference reaching controller and executes with it on the estimated hand. The
    parameter draws are the same for both. ``internal_model`` (:data:`INTERNAL_MODELS`): the
    covert rehearsals on the internal model's reference controller, on the agent's internal
    copy of the trained policy (``"policy"``, default: a second instance, its own arm and
    network, :func:`~analysis.experiments.demonstrations.trained_policy` ``role="internal"``;
    :class:`ObservationExperiment` ``internal_policy``), or on the agent in its covert mode
    (``"agent"``: the executing agent's reaching circuit drives its internal copy, the force
    produced live by its attractor; :class:`ObservationExperiment` ``covert_agent``).

    ``planner_input`` (:data:`PLANNER_INPUTS`): what the planning liquid's analog input
    carries, the attractor's readout (default) or the analytic force.

    ``learner_type``: the planner learner's class (a control such as
    :class:`NonLearningPlanner`; it shares the agent's trained readouts).

    With ``demonstrator="learned"`` the executions run on seed ``s``'s trained agent
    (:func:`analysis.experiments.agent.agent_rig` at ``sizes.quick_policy``, one agent and
    Network per seed and size for the process, shared by every condition).

    ``engine`` (:mod:`spiking_obs.engine`): where the trained policy's reaches run (the
    demonstrations, the covert rehearsals and the (F0, decay) grid on the internal copy):
    ``"runtime"`` (default) or ``"standalone"`` (:class:`~analysis.experiments.
    demonstrations.StandalonePolicy`: the same trained policy, ~7× less wall time per reach,
    docs/performance.md §8), and the executions on the agent too (:class:`~analysis.experiments.
    agent_standalone.StandaloneAgentRig`, ``agent_rig(..., engine=engine)``: a build of its own
    beside the policy's). The policy's training, the planner, dorsal and attractor banks and the
    observation pathway run on the runtime engine either way.

    Returns ``results[s][i]``. Results are kept for the process (Figs 18 and 19 share one run);
    primitives and the forward model are fitted once per seed and shared by every condition.
    """
    config = ObservationConfig() if config is None else config
    check_choice("run_set", "demonstrator", demonstrator, DEMONSTRATORS)
    check_choice("run_set", "internal_model", internal_model, INTERNAL_MODELS)
    if internal_model == "agent" and demonstrator != "learned":
        raise ConfigError(f"run_set.internal_model: 'agent' rehearses on the agent of the "
                          f"learned demonstrator; accepted with demonstrator='learned', got "
                          f"demonstrator={demonstrator!r}")
    check_choice("run_set", "planner_input", planner_input, PLANNER_INPUTS)
    engine = check_engine(engine)
    key = (seed, sizes, float(noise_sd), int(n_labels), config, demonstrator, internal_model,
           planner_input, f"{learner_type.__module__}.{learner_type.__qualname__}", engine)
    return STORE.get("observation.run_set", key, lambda: _run_set(
        seed, sizes, noise_sd, n_labels, config, demonstrator, internal_model, learner_type,
        planner_input, engine))


def _run_set(seed, sizes, noise_sd, n_labels, config, demonstrator, internal_model,
             learner_type=PlannerLearner, planner_input="attractor", engine="runtime"):
    """:func:`run_set`'s runs, made afresh."""
    out = []
    for s in range(seed, seed + sizes.n_seeds):
        prims, forward = agent_parts(s, sizes.n_reaches)
        # trained before the experiment seeds Brian2; the covert copy is a plant of its own
        policy = (trained_policy(s, sizes.quick_policy, engine=engine)
                  if demonstrator == "learned" else None)
        internal = (trained_policy(s, sizes.quick_policy, role="internal", engine=engine)
                    if internal_model == "policy" else None)
        # the attractor the planner reads and the agent carries: once per agent, before the
        # experiment seeds Brian2
        attractor = trained_attractor(s, config, sizes.attractor)
        # the agent that executes (the trained policy and attractor loaded): one per process
        agent = (agent_rig(s, sizes.quick_policy, observation=config,
                           attractor_sizes=sizes.attractor, engine=engine)
                 if demonstrator == "learned" else None)
        ex = ObservationExperiment(
            s, noise_sd=noise_sd, n_labels=n_labels, config=config,
            n_reaches=sizes.n_reaches, prims=prims, forward=forward, agent=agent,
            internal_policy=internal, learner_type=learner_type, attractor=attractor,
            planner_input=planner_input, covert_agent=internal_model == "agent")
        demos = demonstration_set(ex.prims, sizes.n_demos, rng_for(s, "demonstrations"),
                                  config=config, demonstrator=demonstrator, policy=policy)
        seen = _seen_objects(s, demos, sizes.n_views)
        out.append([ex.run(d, sizes.n_trials, sizes.n_rehearsals, int(k), sizes.grid)
                    for d, k in zip(demos, seen)])
    return out
