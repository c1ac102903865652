"""The attractor liquid that produces the executed higher-order force (paper §5.6; issue 24 §1).

The paper's higher-order force comes from the readout of the attractor liquid ("is used to
inhibit directly the force produced by the motor control component", §5.6). Here, per agent
(seed and size), one higher-order circuit (:mod:`circuits.higher_order`, Fig 17's liquids, in a
:class:`analysis.experiments.higher_order.Rig` of its own) is trained by teacher forcing over the
range the observation learner uses (:func:`attractor_circuit_config`, :func:`training_grid`):
start forces up to the rehearsals' largest, decay rates over the rehearsals' range, every object
class. When the agent executes, the trained attractor runs **free** (its readout fed back as its
analog input, ``closed=True``) for the learned ``(F0, decay)``, told them through its spiking
start-force and decay trains, and its readout force is recorded every control period
(:meth:`TrainedAttractor.force`). The execution replays that record along the chosen direction
(:class:`spiking_obs.motor.force.AttractorForce`): the attractor has no arm feedback, so its
output does not depend on the reach and is recorded first, in a Brian2 run of its own. Coupling
it live to the arm in one Network is issue 24 §3, not done here.

Units: the readout unit's output ``out`` is a normalised force (1 = ``force_scale`` N, the
circuit's :attr:`~circuits.higher_order.HigherOrderConfig.force_scale`, here the rehearsals'
largest start force); the recorded force is ``force_scale · clip(out, 0, DRIVE_CLIP)`` N, the
circuit's own ``force`` (:data:`circuits.higher_order.DRIVE_CLIP` = 1.5).

The analytic ``F0 exp(−decay t)`` (:class:`spiking_obs.motor.force.HigherOrderForce`) is the
teacher of the training and the reference of the metrics (``attractor_force_nrmse``,
``executed_deviation_cm_analytic``); no execution of Figs 19/20 applies it.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import brian2
import numpy as np

from analysis.experiments.higher_order import Rig, train_attractor
from analysis.experiments.sizes import SizeTable
from analysis.experiments.store import STORE
from circuits.higher_order import DRIVE_CLIP, HigherOrderConfig
from spiking_obs.config import check_int, check_number
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import AttractorForce, HigherOrderForce
from spiking_obs.runtime import rng_for

__all__ = [
    "ATTRACTOR_SIZES",
    "AttractorSizes",
    "TrainedAttractor",
    "attractor_circuit_config",
    "trained_attractor",
    "training_grid",
]


@dataclass(frozen=True)
class AttractorSizes:
    """Sizes of the attractor's training: ``n_f0`` start forces (evenly over the rehearsal range
    of F0) × ``n_decay`` decay rates (log-evenly over the rehearsal range of decay) × every
    object class, teacher-forced trials of ``trial_s`` s each."""

    n_f0: int
    n_decay: int
    trial_s: float

    def __post_init__(self):
        check_int(self, "n_f0", self.n_f0, minimum=2)
        check_int(self, "n_decay", self.n_decay, minimum=2)
        check_number(self, "trial_s", self.trial_s, low=0.1)


#: Paper size: a 5 × 4 grid × 4 classes, 1.5 s trials (80 trials, Fig 17's paper grid); quick:
#: 3 × 2 × 4 classes, 1 s trials (24 trials, ~30 s on the shared cores). Quick trials of 1.5 s
#: (the length of the record) did no better on quick seeds 0–2: ``attractor_force_nrmse``
#: 0.67 ± 0.09 against 0.52 ± 0.14, executed / analytic 1.38 against 1.32 (docs/observation.md).
ATTRACTOR_SIZES = SizeTable(paper=AttractorSizes(n_f0=5, n_decay=4, trial_s=1.5),
                            quick=AttractorSizes(n_f0=3, n_decay=2, trial_s=1.0))


@contextmanager
def _own_draws(seed: int | None):
    """Brian2 seeded with ``seed`` (``None``: left as it is) inside the block; afterwards
    numpy's global generator is given back as it was and Brian2's Cython buffers of random
    numbers are refilled from it, so what the caller draws next does not depend on what the
    block drew (it skips the rest of the buffer it would have used).

    Why not ``Device.get_random_state`` / ``set_random_state``: with the Cython target they save
    the buffers' *pointers*, and restoring one after the block refilled (freed) that buffer makes
    the next refill free it again (a crash, "double free or corruption", on a quick fig19)."""
    state = np.random.get_state()
    try:
        if seed is not None:
            brian2.seed(int(seed))
        yield
    finally:
        np.random.set_state(state)
        device = brian2.get_device()
        for name in ("rand_buffer_index", "randn_buffer_index"):
            index = getattr(device, name, None)
            if index is not None:
                index[:] = 0          # the next draw refills the buffer from numpy's state


def attractor_circuit_config(config) -> HigherOrderConfig:
    """The executing attractor's circuit for an :class:`circuits.observation.ObservationConfig`:
    Fig 17's liquids (:class:`~circuits.higher_order.HigherOrderConfig` defaults), ``force_scale``
    the rehearsals' largest start force (normalised force 1 = that many N) and ``decay_range``
    the rehearsals' decay range (what its decay train codes)."""
    return HigherOrderConfig(force_scale=float(config.planner.f0_range[1]),
                             decay_range=tuple(float(v) for v in config.planner.decay_range))


def training_grid(config, sizes: AttractorSizes) -> tuple[np.ndarray, np.ndarray]:
    """The training grid: ``sizes.n_f0`` start forces (N) evenly over the rehearsals' F0 range,
    ``sizes.n_decay`` decay rates (1/s) log-evenly over their decay range."""
    return (np.linspace(*config.planner.f0_range, sizes.n_f0),
            np.geomspace(*config.planner.decay_range, sizes.n_decay))


class TrainedAttractor:
    """One agent's trained attractor liquid (its own Rig, Network and Brian2 runs).

    Parameters
    ----------
    seed : int
        The agent's seed: the circuit's structure and the training draws.
    config : HigherOrderConfig
        The circuit (:func:`attractor_circuit_config`).
    f0s, decays : sequence of float
        The training grid (N, 1/s); every object class of ``config`` is trained under each.
    trial_s : float
        Length of a training trial (s).

    Attributes
    ----------
    rig : analysis.experiments.higher_order.Rig
    """

    def __init__(self, seed: int, config: HigherOrderConfig, f0s, decays, trial_s: float):
        self.seed = int(seed)
        self.config = config
        self.f0s = tuple(float(v) for v in f0s)
        self.decays = tuple(float(v) for v in decays)
        self.trial_s = float(trial_s)
        # the Rig seeds Brian2 with the seed; whoever runs next draws what it would have drawn
        with _own_draws(None):
            self.rig = Rig(self.seed, self.trial_s, config, dorsal_config=False)
            train_attractor(self.rig, self.f0s, self.decays)
            # every record starts from this state (time, liquids, spikes in flight, monitors)
            self.rig.net.store("trained")

    def store_key(self) -> tuple:
        """What the trained readout depends on (the store's key)."""
        return (self.seed, self.config, self.f0s, self.decays, self.trial_s)

    def inputs(self, f0: float, decay: float) -> tuple[float, float]:
        """``(F0, decay)`` as the attractor's spike trains can carry them: ``F0`` clipped into
        ``[0, force_scale]`` N, ``decay`` into its ``decay_range`` (a learned value outside
        them saturates the code)."""
        return self.config.coded(f0, decay)

    def record(self, f0: float, decay: float, object_label: int | None, n_steps: int,
               key=()) -> np.ndarray:
        """The readout force (N, ``(n_steps,)``, one value per 10 ms control period from onset)
        of one free-running trial of ``n_steps`` periods driven by ``(f0, decay)``
        (:meth:`inputs`) and the object class ``object_label``.

        Every record starts from the trained network's stored state and draws its potentials
        and spikes from generators keyed by the seed and ``key``, so it does not depend on what
        ran before it; numpy's generator is given back as it was (:func:`_own_draws`)."""
        n = check_int("TrainedAttractor.record", "n_steps", n_steps, minimum=1)
        f, k = self.inputs(f0, decay)
        self.rig.net.restore("trained")
        with _own_draws(rng_for(self.seed, "attractor-record", *key).integers(2**31)):
            _, _, traces = self.rig.run_trial(
                HigherOrderForce(f, k, self.config.direction), closed=True,
                object_label=object_label, duration=n * 0.01,
                reset_rng=rng_for(self.seed, "attractor-record", "reset", *key))
        out = np.asarray(traces["out"], float)
        if out.shape != (n,):
            raise ConfigError(f"TrainedAttractor.record: recorded {out.shape} readout samples, "
                              f"expected ({n},)")
        return self.config.force_scale * np.clip(out, 0.0, DRIVE_CLIP)

    def force(self, learned: HigherOrderForce, object_label: int | None, n_steps: int,
              period: float = 0.01, key=()) -> AttractorForce:
        """The force the attractor produces for ``learned``'s ``(F0, decay)``, recorded
        (:meth:`record`) and to be replayed along ``learned.direction``; its
        :attr:`~spiking_obs.motor.force.AttractorForce.analytic` is ``learned``."""
        if not isinstance(learned, HigherOrderForce):
            raise ConfigError(f"TrainedAttractor.force.learned: expected a HigherOrderForce, "
                              f"got {learned!r}")
        if abs(float(period) - 0.01) > 1e-12:
            raise ConfigError(f"TrainedAttractor.force.period: the attractor is sampled every "
                              f"10 ms, got {period!r} s")
        what = (f"{learned.f0:.9g}", f"{learned.decay:.9g}",
                -1 if object_label is None else int(object_label), int(n_steps), *key)
        return AttractorForce(self.record(learned.f0, learned.decay, object_label, n_steps,
                                          what), learned.f0, learned.decay, learned.direction,
                              period)


def trained_attractor(seed: int, config, sizes: AttractorSizes) -> TrainedAttractor:
    """Agent ``seed``'s attractor for the observation config ``config``, trained once per
    process (:data:`~analysis.experiments.store.STORE` kind ``"observation.attractor"``, keyed
    by the seed, the circuit, the grid and the trial length: everything its readout depends
    on) and shared by every figure and condition of that agent."""
    hoc = attractor_circuit_config(config)
    f0s, decays = training_grid(config, sizes)
    key = (int(seed), hoc, f0s, decays, float(sizes.trial_s))
    return STORE.get("observation.attractor", key, lambda: TrainedAttractor(
        seed, hoc, f0s, decays, sizes.trial_s))
