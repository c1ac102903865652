"""Demonstrations and executions on the learned reaching policy (Figs 18–20, ``"learned"``).

The observation experiment's default demonstrator (the NumPy reference reaching controller of
:func:`spiking_obs.motor.force.demonstrate` is the other). Here the reach is the **learned** one: the spiking
actor-critic of :mod:`circuits.reaching`, trained as Fig 16 trains it
(:class:`analysis.experiments.reaching.ReachingExperiment`: the distance readout, then the actors;
``quick``: :data:`analysis.experiments.reaching.SIZES` ``.quick``), run with
exploration and learning off, plus the analytic higher-order force
``F0 · exp(−decay · t) · d`` (:class:`spiking_obs.motor.force.HigherOrderForce`) from movement
onset, through the reaching circuit's own fitted primitives
(:class:`circuits.reaching.DemonstratingController`). The arm is the reaching circuit's; its
state at rest at the start is the one :func:`spiking_obs.motor.force.demonstrate` starts from
(the same arm, the elbow-up inverse kinematics).

:class:`LearnedPolicy` wraps a trained experiment; :func:`trained_policy` trains one per
``(seed, quick)`` once per process, so Figs 18, 19, 20 and every noise or map condition share it;
:func:`demonstrate_learned` makes one demonstration. Protocol and measurements:
docs/learned_demonstrations.md.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import tempfile
import time
from collections import OrderedDict
from pathlib import Path

import brian2
import numpy as np
from brian2 import Quantity, second

from analysis.experiments.reaching import ReachingExperiment, reach_record
from analysis.experiments.store import STORE, key_of
from circuits.reaching import DemonstratingController, ReachingConfig, TrainingReport
from spiking_obs.config import check_array, check_choice, check_int
from spiking_obs.engine import Closing, check_engine
from spiking_obs.errors import ConfigError, EngineError
from spiking_obs.motor.force import (
    Demonstration,
    ForceProfile,
    HigherOrderForce,
    ReferenceReachConfig,
    demonstrate,
)
from spiking_obs import recording
from spiking_obs.runtime import frozen_gc, rng_for, seed_brian2

__all__ = ["LearnedPolicy", "StandalonePolicy", "trained_policy", "demonstrate_learned", "reach_key", "force_key",
           "DURATION_PERIODS", "DEMONSTRATORS", "make_demonstrations", "check_demonstrator",
           "learned_policy", "POLICY_ROLES"]

#: Who makes the demonstrations (and, for ``"learned"``, executes them): the NumPy reference
#: reaching controller, or the trained spiking reaching policy (docs/learned_demonstrations.md).
DEMONSTRATORS = ("reference", "learned")

#: Control periods of one record (1.5 s of 10 ms from movement onset: an observation trial).
DURATION_PERIODS = 150

class LearnedPolicy:
    """A trained :class:`ReachingExperiment` that reaches from rest under a known extra force.

    On construction the experiment's controller is replaced by a
    :class:`circuits.reaching.DemonstratingController` on the same circuit (it trains and
    follows as the plain controller does) and the trained network's state is stored; every
    :meth:`reach` restores it and seeds Brian2 from the seed and the reach's key, so a reach
    does not depend on what ran before it.

    Parameters
    ----------
    experiment : ReachingExperiment
        Trained (distance readout and actors).
    training_wall_s : float
        Wall time (s) its training took, for the record (default 0).
    report : circuits.reaching.TrainingReport, optional
        What its policy training did, for the record.
    """

    def __init__(self, experiment: ReachingExperiment, training_wall_s: float = 0.0,
                 report=None):
        if not isinstance(experiment, ReachingExperiment):
            raise ConfigError(f"LearnedPolicy.experiment: expected a trained ReachingExperiment,"
                              f" got {experiment!r}")
        if not experiment.distance.fitted:
            raise ConfigError("LearnedPolicy.experiment: train the distance readout and the "
                              "actors first (train_distance(), train_policy())")
        self.experiment = experiment
        self.training_wall_s = float(training_wall_s)
        self.report = report
        # the reaches made so far, by their arguments (:meth:`reach`), least recently used first
        self._reaches: OrderedDict[str, tuple] = OrderedDict()
        if not isinstance(experiment.controller, DemonstratingController):
            _install_demonstrating_controller(experiment)
        experiment.network.store("learned_policy")

    def replica(self) -> LearnedPolicy:
        """A second instance of this trained policy, without a second training: the circuit built
        again from the same seed and config (the same structure), the trained network's stored
        state (every Brian2 variable, undelivered spikes, the clocks) restored into it through
        Brian2's ``store``/``restore``. Its own arm, bridge and ``Network``; it reaches as this
        policy does, bit for bit (tests/integration/test_learned_demonstrations.py)."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "policy"
            self.save(path)
            twin = LearnedPolicy.load(path, self.experiment.training, self.seed)
        twin.training_wall_s = 0.0
        return twin

    def save(self, path) -> None:
        """Write this trained policy into the new directory ``path``: the trained network's
        stored state (Brian2's ``Network.store`` file, a pickle: ``state.pickle``) and what its
        training did (``training.json``). :meth:`load` reads it back into a new build of the
        same circuit (the disk store of :func:`trained_policy`)."""
        path = Path(path)
        path.mkdir()
        net = self.experiment.network
        net.restore("learned_policy")
        # after a run Brian2 keeps the network's time as a view of its clock's, which cannot
        # be pickled: the same time as a number
        net.t_ = float(net.t / second)
        net.store("learned_policy", filename=str(path / "state.pickle"))
        report = None if self.report is None else dataclasses.asdict(self.report)
        (path / "training.json").write_text(json.dumps(
            {"training_wall_s": self.training_wall_s, "report": report}))

    @classmethod
    def load(cls, path, config: ReachingConfig, seed: int) -> LearnedPolicy:
        """The policy :meth:`save` wrote into ``path``, trained with ``config`` from ``seed``:
        the circuit built again from them (the same structure), the trained state restored
        into it (every Brian2 variable, undelivered spikes, the clocks). It reaches as the
        saved policy did, bit for bit (tests/integration/test_learned_demonstrations.py).
        Only read what this package wrote: the state file is a pickle."""
        path = Path(path)
        exp = ReachingExperiment(config, seed=int(seed))
        exp.network.restore("learned_policy", filename=str(path / "state.pickle"))
        exp.distance.fitted = True     # its readout weights came with the state
        record = json.loads((path / "training.json").read_text())
        report = None if record["report"] is None else TrainingReport(**record["report"])
        return cls(exp, record["training_wall_s"], report)

    def store_key(self) -> tuple:
        """What the policy depends on: its seed and its reaching config (the store's key)."""
        return (self.seed, self.experiment.config)

    @property
    def controller(self) -> DemonstratingController:
        return self.experiment.controller

    @property
    def plant(self):
        """The arm that reaches (its ``arm`` and ``state``): the experiment's bridge."""
        return self.experiment.bridge

    @property
    def seed(self) -> int:
        return self.experiment.seed

    def _fresh(self, *key) -> None:
        """The trained network's stored state, Brian2's generator seeded from the key."""
        self.experiment.network.restore("learned_policy")
        seed_brian2(self.seed, "learned-policy", *key)

    #: How many reaches :meth:`reach` keeps (the least recently used goes first): ~15 kB each.
    REMEMBERED = 4096

    def reach(self, start, target, force, n_periods: int = DURATION_PERIODS, key=(), *,
              recall: bool = True) -> tuple:
        """One reach from rest at ``start`` to ``target`` (m) under ``force`` (``None``: none).

        Runs ``settle`` plus ``n_periods + 1`` control periods whatever the hand does. Returns
        ``(time (n + 1,) s from onset, states (n + 1, 4), hand (n + 1, 2) m)``, row ``k`` at
        ``k`` control periods after movement onset (row 0: at rest at ``start``).

        A reach is a function of its arguments alone (it starts from the stored trained state,
        its draws seeded from ``key`` and the seed), so a reach asked again (a learner that
        rehearses the same parameters, the same reference in two runs) is returned from memory
        (:data:`REMEMBERED` of them; copies), not run again: only its return value is the same,
        the network and bridge keep the state of the last reach run. Inside a recording
        session (``reproduce --export nwb``) every reach runs, so its spikes are recorded.
        ``recall=False`` runs it whatever the memory holds (and remembers the new run);
        :meth:`forget` empties the memory.
        """
        n = check_int("LearnedPolicy.reach", "n_periods", n_periods, minimum=1)
        check_choice("LearnedPolicy.reach", "recall", recall, (True, False))
        points = self.controller.check_points([start, target], "LearnedPolicy.reach")
        slot = None if recording.active() is not None else key_of(points, force, n, key)
        if recall and slot in self._reaches:
            self._reaches.move_to_end(slot)
            return tuple(a.copy() for a in self._reaches[slot])
        out = self._run_reach(start, target, force, n, key)
        if slot is not None:
            self._reaches[slot] = tuple(a.copy() for a in out)
            while len(self._reaches) > self.REMEMBERED:
                self._reaches.popitem(last=False)
        return out

    def forget(self) -> None:
        """Empty the memory of :meth:`reach`: every reach runs again."""
        self._reaches.clear()

    def _run_reach(self, start, target, force, n: int, key) -> tuple:
        """Run one reach (:meth:`reach`)."""
        ctl, exp = self.controller, self.experiment
        self._fresh("reach", *key)
        ctl.demonstrate(start, target, force)
        onset = ctl.onset_period()
        dt = self.experiment.config.control_period_s
        try:
            with frozen_gc():
                exp.network.run((onset + n + 1) * dt * second, namespace={})
        finally:
            ctl.finish()
        states = np.vstack([exp.bridge.history()["y"][onset:], exp.bridge.state])
        return reach_record("LearnedPolicy.reach", exp.circuit.arm, states, n, dt)

    def follow(self, target, start, key=()) -> dict:
        """:meth:`ReachingExperiment.follow` ``([target], start)`` from the same stored state and
        seed as :meth:`reach` with the same ``key`` (to compare the two)."""
        self._fresh("reach", *key)
        return self.experiment.follow([target], start)

    def on_standalone(self, directory: str | None = None) -> StandalonePolicy:
        """This trained policy on the standalone engine: a :class:`StandalonePolicy` (a
        ``cpp_standalone`` build of the same circuit holding the trained weights; close it, or
        use it as a context manager). ``directory``: the build's project directory (default a
        slot of :func:`spiking_obs.engine.standalone_directory`)."""
        return StandalonePolicy(self, directory=directory)


#: What a standalone reach starts from besides the built state: the trained network's liquid
#: and readout state (the runtime engine's reach restores it), by Brian2 object and variable.
#: Its spike times are shifted to the run's start; its spikes in flight are not carried.
CARRIED_STATE = {"distance_neurons": ("v", "I_exc", "I_inh", "trace", "lastspike",
                                      "not_refractory"),
                 "distance_dynamic": ("u", "x_res", "lastupdate"),
                 "distance_readout": ("out",)}
_TIMES = ("lastspike", "lastupdate")


def _trained_state(policy: LearnedPolicy) -> dict:
    """``policy``'s stored trained state (:data:`CARRIED_STATE`), ``{(object, variable):
    values}`` in SI units, its times relative to the end of training."""
    source = policy.experiment.network
    source.restore("learned_policy")
    t_end = float(source.t / second)
    state = {}
    for name, variables in CARRIED_STATE.items():
        for var in variables:
            values = np.asarray(source[name].variables[var].get_value(), dtype=float).copy()
            state[name, var] = values - t_end if var in _TIMES else values
    return state


def _state_args(state: dict, network) -> dict:
    """``run_args`` that start a run of ``network`` (a standalone build of the same circuit)
    from ``state`` (:func:`_trained_state`)."""
    views = {key: getattr(network[key[0]], key[1]) for key in state}
    return {view: Quantity(state[key], dim=view.dim) for key, view in views.items()}


class _Plant:
    """A standalone policy's arm and its state ``(q1, q2, q̇1, q̇2)`` at the end of its last
    reach (what a runtime policy's bridge holds)."""

    def __init__(self, arm, state):
        self.arm = arm
        self.state = np.array(state, dtype=float, copy=True)


class StandalonePolicy(Closing):
    """A trained :class:`LearnedPolicy` on the standalone engine: its reaches as one C++
    program, built once and run once per reach (:meth:`StandaloneReachingExperiment.reach
    <analysis.experiments.reaching_standalone.StandaloneReachingExperiment.reach>`).

    The circuit is built again from the policy's seed and config (the same structure, the same
    fitted primitives) under ``cpp_standalone``, with the trained distance readout and actor
    weights as run inputs of every reach. :meth:`reach` has :meth:`LearnedPolicy.reach`'s
    arguments and return. What differs from the runtime engine, by design: a reach starts from
    the built liquid state, not from the one training left (the liquid has no noise and the
    readout settles within ``settle``; docs/learned_demonstrations.md gives the measured
    difference), and the run's ``rand()`` is seeded from the policy's seed and the reach's key
    (in follow mode no draw changes the reach), and so is Brian2's runtime generator, as
    :meth:`LearnedPolicy.reach` seeds it (the runtime Networks beside it draw on from there). Every run starts from the built state, so
    one build serves the executing and the internal roles (no reach moves another's arm).
    The build releases Brian2's device once built (:meth:`spiking_obs.engine.StandaloneBuild.
    release`): runtime Networks run beside it in the same process, and a later standalone build
    (another figure's, another seed's policy) closes it (:attr:`open`; :meth:`reach` refuses).

    Parameters
    ----------
    policy : LearnedPolicy
        The trained policy (runtime engine) whose weights it carries.
    directory : str, optional
        The build's project directory.

    Attributes
    ----------
    experiment : analysis.experiments.reaching_standalone.StandaloneReachingExperiment
    report : circuits.reaching.TrainingReport or None
        The policy's training report.
    training_wall_s : float
        The policy's training wall time (s).
    """

    engine = "standalone"

    def __init__(self, policy: LearnedPolicy, directory: str | None = None):
        from analysis.experiments.reaching_standalone import StandaloneReachingExperiment

        if not isinstance(policy, LearnedPolicy):
            raise ConfigError(f"StandalonePolicy.policy: expected a trained LearnedPolicy "
                              f"(trained_policy(seed, quick)), got {policy!r}")
        source = policy.experiment
        self._store_key = policy.store_key()
        self.report, self.training_wall_s = policy.report, policy.training_wall_s
        weights, bias = source.distance.weights()
        actor = source.circuit.actor_critic.actor_matrix
        state = _trained_state(policy)
        n = source.distance.n_neurons
        self.experiment = StandaloneReachingExperiment(source.training, seed=policy.seed,
                                                       directory=directory, name=f"policy-{n}")
        self.experiment._install_readout(weights, bias)
        self.experiment.set_actor_matrix(actor)
        self.experiment._carried.update(_state_args(state, self.experiment.network))
        # runtime Networks may run beside it; a later build closes it and its objects go
        self.experiment.build.release(on_close=self.experiment.close)
        self.plant = _Plant(self.experiment.circuit.arm, policy.plant.state)

    def with_role(self) -> StandalonePolicy:
        """A second handle on the same build with an arm state of its own (:attr:`plant`): the
        internal role's, so that its covert reaches never move the executing handle's arm
        (the runs share nothing else: each starts from the built state)."""
        other = copy.copy(self)
        other.plant = _Plant(self.plant.arm, self.plant.state)
        return other

    @property
    def seed(self) -> int:
        return self.experiment.seed

    @property
    def open(self) -> bool:
        """Whether its build still runs (a later standalone build closes it)."""
        return self.experiment.build.built

    def store_key(self) -> tuple:
        """The runtime policy's key (:meth:`LearnedPolicy.store_key`) and the engine: what it
        learns from its reaches is kept apart from the runtime engine's."""
        return (*self._store_key, "standalone")

    def reach(self, start, target, force, n_periods: int = DURATION_PERIODS, key=(), *,
              recall: bool = True) -> tuple:
        """:meth:`LearnedPolicy.reach` on the standalone engine: ``(time (n + 1,) s from onset,
        states (n + 1, 4), hand (n + 1, 2) m)``; :attr:`plant` ends where the reach ends."""
        if not self.open:
            raise EngineError("StandalonePolicy.reach: the policy's build was closed (another "
                              "standalone build opened since); trained_policy(..., "
                              "engine='standalone') builds it again")
        seed = int(rng_for(self.seed, "learned-policy", "reach", *key).integers(2**31))
        # as LearnedPolicy._fresh: the runtime Networks beside it (the agent's banks) draw on
        # from the state a reach leaves on either engine, whatever ran before it
        brian2.seed(seed)
        out = self.experiment.reach(start, target, force, n_periods, seed=seed)
        self.plant.state = out[1][-1].copy()
        return out

    def close(self) -> None:
        """Give the build (and Brian2's device) back; every handle on it (:meth:`with_role`)
        refuses to reach from then on."""
        self.experiment.close()


def _install_demonstrating_controller(experiment: ReachingExperiment) -> None:
    """Replace the experiment's controller (and its bridge's operation in the Network) by a
    :class:`DemonstratingController` on the same circuit."""
    old = experiment.controller
    new = DemonstratingController(experiment.circuit, on_done=experiment.network.stop)
    experiment.network.remove(old.bridge.operation)
    experiment.network.add(new.bridge.operation)
    experiment.controller = new


def _point_key(p) -> str:
    return f"{p[0]:.9g},{p[1]:.9g}"


def force_key(force) -> str:
    """The key of a force (``None``, an analytic force: its parameters; a recorded profile such
    as the attractor's: a digest of its magnitudes) in the keys of the draws that use it."""
    if force is None:
        return "none"
    if isinstance(force, HigherOrderForce):
        return f"{force.direction}:{force.f0:.9g}:{force.decay:.9g}"
    # bytes' hash() changes from process to process: a digest does not
    return f"{force.direction}:{hashlib.sha256(force.magnitudes.tobytes()).hexdigest()[:16]}"


def reach_key(start, target, force) -> tuple:
    """The key of a reach (start, target, force) that seeds its spike draws: the same reach
    draws the same spikes in every figure and condition."""
    return (_point_key(start), _point_key(target), force_key(force))


def demonstrate_learned(policy: LearnedPolicy, start, target, force, object_label: int = -1,
                        n_periods: int = DURATION_PERIODS) -> Demonstration:
    """One demonstration on the learned policy: a 1.5 s reach from rest (``n_periods`` control
    periods from movement onset) with the trained actors plus ``force``.

    Returns a :class:`spiking_obs.motor.force.Demonstration` shaped as
    :func:`spiking_obs.motor.force.demonstrate`'s (``states`` (n + 1, 4), ``hand`` (n + 1, 2),
    ``time`` (n + 1,) s).

    Raises
    ------
    ConfigError
        ``policy`` not a :class:`LearnedPolicy`, ``force`` not a force, a bad point.
    """
    if not isinstance(policy, (LearnedPolicy, StandalonePolicy)):
        raise ConfigError(f"demonstrate_learned.policy: expected a LearnedPolicy or a "
                          f"StandalonePolicy (trained_policy(seed, quick)), got {policy!r}")
    if not isinstance(force, (HigherOrderForce, ForceProfile)):
        raise ConfigError(f"demonstrate_learned.force: expected a HigherOrderForce or "
                          f"ForceProfile, got {force!r}")
    s, e = (check_array("demonstrate_learned", name, p, (2,))
            for name, p in (("start", start), ("target", target)))
    time_s, states, hand = policy.reach(s, e, force, n_periods, key=reach_key(s, e, force))
    return Demonstration(force, s, e, time_s, states, hand, int(object_label))


#: The roles a trained policy plays in the observation experiment: the plant that demonstrates
#: and executes, and the agent's internal copy of it that rehearses covertly (a separate plant
#: and network holding the same trained state: no covert rehearsal drives the executing arm).
POLICY_ROLES = ("executing", "internal")


def trained_policy(seed: int, quick: bool, config: ReachingConfig | None = None,
                   role: str = "executing", engine: str | None = None):
    """The reaching policy of agent ``seed``, trained as Fig 16 trains it, once per machine and
    code version, and kept once per process and ``role`` (:data:`POLICY_ROLES`: ``"internal"``
    is a second instance, its own arm and network, the executing policy's
    :meth:`~LearnedPolicy.replica`: what a second training would give, bit for bit, at no
    training cost).

    The first process trains it and writes it to the disk store (:meth:`~analysis.experiments.
    store.Store.persistent`, :func:`~analysis.experiments.store.default_directory`;
    :meth:`LearnedPolicy.save`); every later one loads it (:meth:`LearnedPolicy.load`): the
    figures of a sweep, a notebook's kernel, the test workers. Why: the paper-size policy takes
    about a minute to train and a sweep runs each figure of a seed as its own task. The key is
    the seed, the configs and the package sources' digest. Inside an export (``--export nwb``)
    it is trained afresh, so that its spikes are recorded.

    ``quick``: Fig 16's ``--quick`` sizes (a 100-neuron distance liquid, 6 s of distance
    training, the reduced four-start task); else the paper size (the 200-neuron liquid, 30 s,
    the eight-point square). ``config`` overrides the reaching config (default the one Fig 16
    uses for that size). The structure and training draws are Fig 16's for the same seed.

    ``engine`` (:mod:`spiking_obs.engine`): ``"runtime"`` (default) or ``"standalone"``: the same
    trained policy (trained on the runtime engine) reaching on the standalone engine, a
    :class:`StandalonePolicy` kept open for the process (its build holds the standalone device:
    no other standalone build opens beside it); its ``"internal"`` role is a second handle on
    the same build (:meth:`StandalonePolicy.with_role`).
    """
    from analysis.experiments.reaching import quick_blocks, quick_config

    if config is None:
        config = quick_config() if quick else ReachingConfig()
    blocks = quick_blocks() if quick else None

    def train() -> LearnedPolicy:
        start = time.perf_counter()
        exp = ReachingExperiment(config, seed=int(seed))
        exp.train_distance()
        report = exp.train_policy(blocks)
        return LearnedPolicy(exp, time.perf_counter() - start, report)

    def executing() -> LearnedPolicy:
        if recording.active() is not None:     # an export records the training's spikes
            return STORE.get("reaching.policy", key, train)
        return STORE.persistent("reaching.policy", key, train, LearnedPolicy.save,
                                lambda path: LearnedPolicy.load(path, config, int(seed)))

    check_choice("trained_policy", "role", role, POLICY_ROLES)
    key = (int(seed), config, blocks)
    if check_engine(engine) == "standalone":
        return _standalone_policy(key, executing, role)
    if role == "executing":
        return executing()
    return STORE.get("reaching.policy", key + (role,), lambda: executing().replica())


#: The process's open standalone policy, by its trained_policy key's digest: its build holds the
#: standalone device, so a policy of another key closes it first (a sweep's next seed).
_OPEN_STANDALONE: dict = {}


def _standalone_policy(key: tuple, runtime, role: str) -> StandalonePolicy:
    """The open :class:`StandalonePolicy` of ``key`` (``runtime()``: the trained runtime policy
    it carries), in ``role``: the executing handle, or its internal one
    (:meth:`StandalonePolicy.with_role`, made once)."""
    digest = key_of(*key)
    if digest not in _OPEN_STANDALONE or not _OPEN_STANDALONE[digest]["executing"].open:
        for other in _OPEN_STANDALONE.values():
            other["executing"].close()
        _OPEN_STANDALONE.clear()
        _OPEN_STANDALONE[digest] = {"executing": runtime().on_standalone()}
    handles = _OPEN_STANDALONE[digest]
    if role not in handles:
        handles[role] = handles["executing"].with_role()
    return handles[role]


def learned_policy(who: str, policy, name: str = "policy", why: str = "demonstrator='learned'"):
    """``policy`` if it is a trained :class:`LearnedPolicy`, else a ConfigError naming
    ``who.name``."""
    if not isinstance(policy, (LearnedPolicy, StandalonePolicy)):
        raise ConfigError(f"{who}.{name}: {why} needs the trained reaching "
                          f"policy (analysis.experiments.demonstrations.trained_policy(seed, "
                          f"quick)), got {policy!r}")
    return policy


def check_demonstrator(who: str, demonstrator: str, policy) -> None:
    """``demonstrator`` is one of :data:`DEMONSTRATORS`, with a trained ``policy`` if it is
    ``"learned"``; a ConfigError naming ``who`` otherwise."""
    check_choice(who, "demonstrator", demonstrator, DEMONSTRATORS)
    if demonstrator == "learned":
        learned_policy(who, policy)


def make_demonstrations(prims, forces, reaches, config: ReferenceReachConfig, *,
                        demonstrator: str = "reference", policy=None,
                        n_periods: int = DURATION_PERIODS) -> list[Demonstration]:
    """One demonstration per force: ``forces[i]`` (:class:`~spiking_obs.motor.force.
    HigherOrderForce`) bends the reach ``reaches[i] = (start, target, object_label)`` (m).

    ``demonstrator``: ``"reference"`` (default) reaches with the NumPy reference controller on
    ``prims`` (:func:`spiking_obs.motor.force.demonstrate`, spring and duration from ``config``);
    ``"learned"`` with the trained reaching policy ``policy`` (:func:`demonstrate_learned`,
    ``n_periods`` control periods). The one maker of demonstrations for every experiment.
    """
    check_demonstrator("make_demonstrations", demonstrator, policy)
    if len(forces) != len(reaches):
        raise ConfigError(f"make_demonstrations.reaches: expected one reach per force "
                          f"({len(forces)}), got {len(reaches)}")
    if demonstrator == "learned":
        return [demonstrate_learned(policy, start, target, force, label, n_periods=n_periods)
                for force, (start, target, label) in zip(forces, reaches)]
    return [demonstrate(prims, start, target, force, config, object_label=label)
            for force, (start, target, label) in zip(forces, reaches)]
