"""Reward-assignment pathway: an LSM actor-critic with dopamine-like critic neurons (docs/model.md §4).

Event inputs (Poisson, ``event_rate`` > 80 Hz while an event is on) drive one liquid column each
(ten feedforward layers, 5 ms per layer, :mod:`spiking_obs.substrate.liquid`). A linear **readout unit** per
column computes the column's average firing rate (ridge regression on the column's liquid state,
see :func:`fit_rate_readouts`). The readout units feed linear **critic** neurons ``P1 … Pn``
and linear **actor** neurons (one per primitive: up, down, left, right) through Brian2
``Synapses`` whose weights are learned, inside the simulation, once per 100 ms time block by
Brian2 code (:mod:`spiking_obs.learning.actor_critic`); Python keeps only the trial logic.

What is computed (per time block ``t``; Brian2 code of :mod:`spiking_obs.learning.actor_critic`)
-----------------------------------------------------------------------------------
- ``x_t``: block average of the readout units (sampled every 10 ms control period);
- critic prediction ``P_t = v^T x_t``: block average of the critic's ``drive``, the summed
  synaptic input ``Σ_i v_i rate_i``;
- ``δ_t = r_t + γ P_t − P_{t−1}``, the dopamine-like signal (``P_{t−1}`` = 0 at a trial's first
  block), and eq 10 ``v ← v + η_c δ_t x_{t−1}``;
- the critic neuron's **output** ``r_t + P_t``: interpretation (Fig 11a). A dopamine-like neuron
  responds to a primary reward (a fixed unconditioned input of weight 1) and, through its learned
  synapses, to what predicts it. In the first successful trial its output is the reward at block 4;
  with training the learned part appears at block 3 (which predicts the reward), then block 2.
- actors (eq 11 as interpreted in docs/model.md §4): drive ``u_a = w_a^T x``; at the end of block ``t``
  each actor is switched on for block ``t + 1`` with probability ``π_a = σ((ū_a − θ) / T)``
  (exploration), and learns ``w_a ← w_a + η_a δ_{t+1} x_t (A_a − π_a)`` at the end of block
  ``t + 1``, ``δ`` from critic ``actor_critic``.

Trials are episodes of ``n_blocks`` blocks queued with :meth:`RewardPathway.queue`; many trials run
back to back in **one** ``run()``; weights persist across trials (no ``restore()``).

Ports (Brian2 objects, fixed names with the builder's ``prefix``, default ``"reward"``)
-------------------------------------------------------------------------------------
``substrate.neurons`` (``reward_neurons``)
    every column neuron (LIF); monitor ``v``, ``trace``; column ``k`` is ``columns[k]`` (a
    :class:`~spiking_obs.substrate.liquid.LiquidHandle`, ``.slice``, ``.layer(l)``).
``substrate.inputs`` (``reward_inputs``)
    the Poisson event neurons (``rate_base`` is written by the network operation).
``readout`` (``reward_readout``)
    one linear unit per column: ``rate`` (the column-rate estimate, dimensionless, ≈ 1 while the
    column is driven), ``rate_in`` (summed liquid input), ``rate_bias``.
``critic`` (``reward_critic``), ``actor`` (``reward_actor``), ``critic_weights``,
``actor_weights``, ``dopamine`` (``reward_critic_weights``, ...)
    the actor-critic of :mod:`spiking_obs.learning.actor_critic` on the readout's ``rate``: the critics'
    ``value`` (``P_t``), ``delta``, ``reward``, ``output`` (``r_t + P_t``); the actors' ``value``
    (``ū``), ``probability``, ``output``, ``dopamine``; the learned ``w``. Everything runs on
    the control clock ``reward_control_clock`` (``sample_interval``, 10 ms).
``operation`` (``reward_learning``)
    the trial logic (a network operation on the control clock): which events are on, the reward
    of each block, when a block and a trial end.

Examples
--------
>>> from brian2 import Network, ms
>>> from circuits.reward import RewardConfig, TrialConfig, build_reward_pathway
>>> pathway = build_reward_pathway(RewardConfig(), rng=0)
>>> net = Network(pathway.objects)
>>> duration = pathway.queue([TrialConfig().trial()] * 2)
>>> # net.run(duration); pathway.history["delta"]  -> (2 trials, 6 blocks, 3 critics)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import Clock, Hz, NetworkOperation, NeuronGroup, Synapses, defaultclock, ms, nA, second
from brian2 import amp

from spiking_obs.learning.actor_critic import ActorCriticConfig, build_actor_critic, synapses_to_matrix
from spiking_obs.config import check_int, check_number
from spiking_obs.config import integer, nested, number, quantity, validate_fields
from spiking_obs.substrate.encoders import PoissonEventConfig
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import ColumnConfig, Substrate, SubstrateBuilder
from spiking_obs.motor.primitives import PRIMITIVES
from spiking_obs.substrate.readouts import LinearReadout, liquid_states
from spiking_obs.runtime import connect, rng_for

__all__ = [
    "PRIMITIVES",
    "RewardConfig",
    "TrialConfig",
    "Trial",
    "RewardPathway",
    "declare_reward_pathway",
    "attach_reward_pathway",
    "build_reward_pathway",
    "fit_rate_readouts",
]

_READOUT_EQUATIONS = """
rate = rate_in + rate_bias : 1
rate_in : 1
rate_bias : 1 (constant)
"""

_READOUT_SYNAPSE_MODEL = """
w_ro : 1 (constant)
rate_in_post = w_ro * trace_pre : 1 (summed)
"""


@dataclass(frozen=True)
class RewardConfig:
    """Sizes, rates and learning parameters of the reward pathway.

    Attributes
    ----------
    n_events : int
        Event inputs = liquid columns = readout units (3).
    n_critics : int
        Critic neurons P1 … Pn (3, as in the paper's Fig 6).
    primitives : tuple of str
        One actor per primitive (up, down, left, right).
    inputs_per_event : int
        Poisson neurons per event input (10).
    event_rate : Quantity (Hz)
        Rate of an event input while its event is on (100 Hz; the paper: "above 80 Hz").
    baseline_rate : Quantity (Hz)
        Rate while off (2 Hz).
    input_weight : Quantity (current)
        PSC amplitude input → layer 1 of its column (3 nA; ten inputs at 100 Hz drive layer 1 at
        ~100 Hz, while the 2 Hz baseline leaves it silent).
    column : ColumnConfig
        The liquid column (10 layers × 10 neurons, 5 ms per layer).
    block_duration : Quantity (time)
        One learning step (100 ms).
    sample_interval : Quantity (time)
        Readout sampling period (10 ms); must divide ``block_duration``.
    gamma : float, tuple of float or None
        Discount γ in [0, 1] of each critic: one float for all, or one per critic. Default
        (None): ``0.9 − 0.1 k`` for critic ``k``, i.e. P1–P3 get 0.9, 0.8, 0.7: they read the
        same columns but look ahead over different horizons (``1 / (1 − γ)`` = 10, 5 and 3.3
        blocks), so their predictions of the block-4 reward fall off at different rates towards
        the earlier blocks (docs/model.md §4). P1 (γ = 0.9) trains the actors and is plotted.
    critic_learning_rate : float
        η of eq 10, >= 0 (0.06; with features ≈ 1 the prediction at the block before the
        reward is small after 10 trials, passes half the reward after ~15 and the block before
        that responds by trial 20–30: the paper's Nt = 10, 20, 30 timescale).
    actor_learning_rate : float
        η of eq 11, >= 0 (1.0).
    actor_threshold : float
        θ of the actors' firing probability (0.5).
    actor_temperature : float
        Exploration temperature T > 0 (0.3).
    actor_critic : int
        Index of the critic whose δ trains the actors (0 = P1).
    """

    n_events: int = integer(3, minimum=1)
    n_critics: int = integer(3, minimum=1)
    primitives: tuple = PRIMITIVES
    inputs_per_event: int = integer(10, minimum=1)
    event_rate: Any = quantity(100 * Hz, Hz, positive=True)
    baseline_rate: Any = quantity(2 * Hz, Hz, nonnegative=True)
    input_weight: Any = quantity(3 * nA, amp)
    column: ColumnConfig = nested(ColumnConfig)  # noqa: RUF009 - a field()
    block_duration: Any = quantity(100 * ms, second, positive=True)
    sample_interval: Any = quantity(10 * ms, second, positive=True)
    gamma: Any = None
    critic_learning_rate: float = number(0.06, low=0.0)
    actor_learning_rate: float = number(1.0, low=0.0)
    actor_threshold: float = number(0.5)
    actor_temperature: float = number(0.3, low=0.0, low_open=True)
    actor_critic: int = 0

    def __post_init__(self):
        validate_fields(self)
        if (not isinstance(self.primitives, tuple) or not self.primitives
                or not all(isinstance(p, str) and p for p in self.primitives)
                or len(set(self.primitives)) != len(self.primitives)):
            raise ConfigError("RewardConfig.primitives: expected a non-empty tuple of distinct "
                              f"names, got {self.primitives!r}")
        if not self.event_rate > self.baseline_rate:
            raise ConfigError(f"RewardConfig.event_rate: must exceed baseline_rate="
                              f"{self.baseline_rate!r}, got {self.event_rate!r}")
        ratio = float(self.block_duration / self.sample_interval)
        if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(f"RewardConfig.sample_interval: must divide block_duration="
                              f"{self.block_duration!r}, got {self.sample_interval!r}")
        if isinstance(self.gamma, tuple) and len(self.gamma) != self.n_critics:
            raise ConfigError(f"RewardConfig.gamma: expected None, one float or {self.n_critics} "
                              f"floats (one per critic), got {self.gamma!r}")
        for g in self.gammas:
            check_number(self, "gamma", g, low=0.0, high=1.0)
        check_int(self, "actor_critic", self.actor_critic, minimum=0, maximum=self.n_critics - 1)

    @property
    def n_actors(self) -> int:
        """Number of actor neurons (one per primitive)."""
        return len(self.primitives)

    @property
    def gammas(self) -> tuple:
        """The discount of every critic."""
        if self.gamma is None:
            return tuple(max(0.0, round(0.9 - 0.1 * k, 10)) for k in range(self.n_critics))
        if isinstance(self.gamma, tuple):
            return self.gamma
        return (self.gamma,) * self.n_critics

    def actor_critic_config(self) -> ActorCriticConfig:
        """The pathway's actor-critic (:mod:`spiking_obs.learning.actor_critic`): block-averaged features,
        no trace across blocks (the decision's eligibility is the one block's)."""
        return ActorCriticConfig(
            n_critics=self.n_critics, n_actors=self.n_actors, gamma=self.gammas,
            critic_learning_rate=self.critic_learning_rate,
            actor_learning_rate=self.actor_learning_rate, threshold=self.actor_threshold,
            temperature=self.actor_temperature, trace_decay=0.0, averaged=True,
            actor_critic=self.actor_critic)

    @property
    def samples_per_block(self) -> int:
        """Readout samples per time block."""
        return int(round(float(self.block_duration / self.sample_interval)))


@dataclass(frozen=True)
class TrialConfig:
    """The Fig 11 trial: predicting events at early blocks, a binary reward at ``reward_block``.

    Blocks are numbered from 1, as in the paper.

    Attributes
    ----------
    n_blocks : int
        Blocks per trial (6: three event blocks, the reward block, two quiet blocks).
    reward_block : int
        Block of the reward, in [1, n_blocks] (4).
    event_blocks : tuple of int
        Block in which event input ``k`` is on, each in [1, n_blocks] ((1, 2, 3): three events
        predicting the reward at successively shorter delays).
    event_duration : Quantity (time)
        How long an event lasts from the start of its block (50 ms: the column has settled
        before the next block starts, so each block's features are mostly its own event's).
    reward : float
        Reward value of a successful trial (1).
    """

    n_blocks: int = integer(6, minimum=1)
    reward_block: int = 4
    event_blocks: tuple = (1, 2, 3)
    event_duration: Any = quantity(50 * ms, second, positive=True)
    reward: float = number(1.0)

    def __post_init__(self):
        validate_fields(self)
        check_int(self, "reward_block", self.reward_block, minimum=1, maximum=self.n_blocks)
        if not isinstance(self.event_blocks, tuple):
            raise ConfigError(f"TrialConfig.event_blocks: expected a tuple of block numbers, got "
                              f"{self.event_blocks!r}")
        for k, b in enumerate(self.event_blocks):
            check_int(self, f"event_blocks[{k}]", b, minimum=1, maximum=self.n_blocks)

    def trial(self, rewarded: bool = True, learn: bool = True) -> Trial:
        """The trial as a :class:`Trial` (``rewarded=False``: the reward is omitted)."""
        events = np.zeros((self.n_blocks, len(self.event_blocks)), dtype=bool)
        for k, b in enumerate(self.event_blocks):
            events[b - 1, k] = True
        rewards = np.zeros(self.n_blocks)
        if rewarded:
            rewards[self.reward_block - 1] = self.reward
        return Trial(events=events, reward=rewards, learn=learn,
                     event_duration=self.event_duration)


@dataclass
class Trial:
    """One episode of time blocks.

    Attributes
    ----------
    events : bool array, shape (n_blocks, n_events)
        ``events[b, k]``: event ``k`` is on at the start of block ``b`` (0-based).
    reward : array, shape (n_blocks,) or (n_blocks, n_critics), or callable
        Reward per block, or ``reward(block, actions) -> float or (n_critics,)`` called at the end
        of each block with the actors' binary outputs during that block (closed loop).
    learn : bool
        Apply eqs 10–11 (False: probe trial, weights frozen, δ still computed).
    event_duration : Quantity (time), optional
        How long an event lasts within its block (default: the whole block).
    """

    events: np.ndarray
    reward: Any
    learn: bool = True
    event_duration: Any = None

    @property
    def n_blocks(self) -> int:
        return int(np.shape(self.events)[0])


def declare_reward_pathway(builder: SubstrateBuilder, config: RewardConfig) -> list[str]:
    """Declare the pathway's event inputs and liquid columns on a (shared) substrate builder.

    Returns the column names (``"col0" …``); the inputs are ``"event0" …``.
    """
    names = []
    event_cfg = PoissonEventConfig(rate_on=config.event_rate, rate_off=config.baseline_rate)
    for k in range(config.n_events):
        builder.add_column(f"col{k}", config.column)
        builder.add_poisson_events(f"event{k}", config.inputs_per_event, event_cfg)
        builder.connect(f"event{k}", f"col{k}", layer=0, p=1.0, weight=config.input_weight,
                        delay=defaultclock.dt)
        names.append(f"col{k}")
    return names


def attach_reward_pathway(substrate: Substrate, config: RewardConfig,
                          rng: np.random.Generator | int | None = None,
                          prefix: str = "reward") -> RewardPathway:
    """Create the readout, critic/actor units, learned synapses and the learning operation on a
    built substrate that holds the columns/inputs of :func:`declare_reward_pathway`."""
    return RewardPathway(substrate, config, rng_for(rng if rng is not None else 0, "reward"),
                         prefix)


def build_reward_pathway(config: RewardConfig | None = None,
                         rng: np.random.Generator | int | None = None,
                         prefix: str = "reward") -> RewardPathway:
    """Build the whole pathway (its own substrate); never runs anything.

    Parameters
    ----------
    config : RewardConfig, optional
    rng : numpy.random.Generator or int, optional
        Source of structure (columns) and of the actors' exploration.
    prefix : str
        Prefix of every Brian2 object name.

    Returns
    -------
    RewardPathway
    """
    config = RewardConfig() if config is None else config
    if not isinstance(config, RewardConfig):
        raise ConfigError(f"build_reward_pathway.config: expected a RewardConfig, got {config!r}")
    builder = SubstrateBuilder(prefix, rng=rng_for(rng if rng is not None else 0, "columns"))
    declare_reward_pathway(builder, config)
    return attach_reward_pathway(builder.build(), config, rng, prefix)


class RewardPathway:
    """The built pathway: Brian2 objects, the trial logic, the trial queue and its log.

    Do not construct directly; use :func:`build_reward_pathway`. See the module docstring for the
    ports. Put :attr:`objects` in a ``Network``, :meth:`queue` trials, ``run`` for the returned
    duration, read :attr:`history`.
    """

    def __init__(self, substrate: Substrate, config: RewardConfig, rng: np.random.Generator,
                 prefix: str):
        self.config = config
        self.substrate = substrate
        self.rng = rng
        self.columns = [substrate[f"col{k}"] for k in range(config.n_events)]
        self.event_inputs = [substrate.input(f"event{k}") for k in range(config.n_events)]
        n_e = config.n_events

        self.readout = NeuronGroup(n_e, _READOUT_EQUATIONS, name=f"{prefix}_readout",
                                   namespace={})
        self.readout_synapses = Synapses(substrate.neurons, self.readout, _READOUT_SYNAPSE_MODEL,
                                         name=f"{prefix}_readout_synapses", namespace={})
        pre = np.concatenate([c.indices for c in self.columns])
        post = np.concatenate([np.full(c.size, k) for k, c in enumerate(self.columns)])
        connect(self.readout_synapses, i=pre.astype(np.int32), j=post.astype(np.int32))
        # until fit_rate_readouts: the column's mean trace scaled to ≈ 1 at ~100 Hz
        # (trace ≈ rate · 30 ms for a steady rate)
        self.readout_synapses.w_ro = np.concatenate(
            [np.full(c.size, 1.0 / (c.size * 3.0)) for c in self.columns])

        self.clock = Clock(dt=config.sample_interval, name=f"{prefix}_control_clock")
        self.actor_critic = build_actor_critic(
            self.readout, "rate", config.actor_critic_config(), clock=self.clock, prefix=prefix)
        self.critic = self.actor_critic.critic
        self.actor = self.actor_critic.actor

        self._queue: list[Trial] = []
        self._trial: Trial | None = None
        self._block = 0
        self._period = 0
        self._pending_learn: bool | None = None
        self._pending_log: np.ndarray | None = None   # the actions of the block that just ended
        self._log: list[dict[str, list]] = []
        self.operation = NetworkOperation(self._tick, clock=self.clock, when="start",
                                          name=f"{prefix}_learning")
        self._set_inputs(None)

    # -- public -------------------------------------------------------------------------------
    @property
    def objects(self) -> list:
        """Every Brian2 object of the pathway (substrate included), for a ``Network``."""
        return [*self.substrate.objects, self.readout, self.readout_synapses,
                *self.actor_critic.objects, self.operation]

    @property
    def critic_weights(self) -> np.ndarray:
        """Copy of the critic weights ``v``, shape (n_events, n_critics)."""
        return self.actor_critic.critic_matrix

    @property
    def actor_weights(self) -> np.ndarray:
        """Copy of the actor weights, shape (n_events, n_actors)."""
        return self.actor_critic.actor_matrix

    def set_weights(self, critic=None, actor=None) -> None:
        """Overwrite critic (n_events, n_critics) and/or actor (n_events, n_actors) weights."""
        self.actor_critic.set_weights(critic=critic, actor=actor)

    @property
    def block_duration(self):
        return self.config.block_duration

    def queue(self, trials: Sequence[Trial]) -> Any:
        """Append trials to run back to back; returns the simulated time they need.

        The queue is consumed by the trial logic during the next ``run()`` calls. A queue started
        from idle begins at the next control period, so the duration includes one control
        period more than the blocks; a partial block at the end of a run carries over.
        """
        n_blocks = 0
        for t in trials:
            if not isinstance(t, Trial):
                raise ConfigError(f"RewardPathway.queue: expected Trial objects, got {t!r}")
            ev = np.asarray(t.events, dtype=bool)
            if ev.ndim != 2 or ev.shape[1] != self.config.n_events or ev.shape[0] < 1:
                raise ConfigError(f"Trial.events: expected shape (n_blocks, "
                                  f"{self.config.n_events}), got {ev.shape}")
            if not callable(t.reward):
                r = np.asarray(t.reward, dtype=float)
                if r.shape not in ((ev.shape[0],), (ev.shape[0], self.config.n_critics)):
                    raise ConfigError(f"Trial.reward: expected shape ({ev.shape[0]},) or "
                                      f"({ev.shape[0]}, {self.config.n_critics}), got {r.shape}")
            n_blocks += ev.shape[0]
            self._queue.append(t)
        idle = self._trial is None
        return n_blocks * self.config.block_duration + (self.config.sample_interval if idle
                                                        else 0 * second)

    @property
    def history(self) -> dict[str, np.ndarray]:
        """Per-block records of every completed trial, arrays of shape (n_trials, n_blocks, …).

        Keys: ``features`` (x_t, n_events), ``prediction`` (P_t, n_critics), ``delta`` (δ_t),
        ``reward`` (r_t, n_critics), ``output`` (r_t + P_t), ``actor_drive`` (ū_t),
        ``actions`` (binary outputs during the block), ``probability`` (π chosen at the end of
        the block for the next one), ``learned`` (bool per trial). Trials must share ``n_blocks``.
        All values are read from the Brian2 variables the actor-critic computed.
        """
        self._flush_log()
        done = [t for t in self._log if len(t["delta"]) == t["n_blocks"]]
        if not done:
            return {}
        keys = [k for k in done[0] if k not in ("learned", "n_blocks")]
        out = {k: np.array([t[k] for t in done]) for k in keys}
        out["learned"] = np.array([t["learned"] for t in done])
        return out

    def clear_history(self) -> None:
        """Forget the records of completed trials (weights untouched)."""
        self._flush_log()
        self._log = [t for t in self._log if len(t["delta"]) < t["n_blocks"]]

    def reset_activity(self, rng=None) -> None:
        """Reset the columns' membrane potentials, currents and traces by hand (weights kept)."""
        self.substrate.reset_state(rng_for(rng if rng is not None else self.rng, "reset"))

    # -- the trial logic (a network operation on the control clock) ---------------------------
    def _set_inputs(self, events_on: np.ndarray | None, t=None, duration=None) -> None:
        """Open the event windows ``[t, t + duration)`` of the inputs marked in ``events_on``."""
        for k, handle in enumerate(self.event_inputs):
            handle.clear_events()
            if events_on is not None and bool(events_on[k]):
                handle.set_event(t, t + duration)

    def _begin_block(self, t) -> None:
        if self._trial is None:
            self._set_inputs(None)
            return
        events = np.asarray(self._trial.events, dtype=bool)[self._block]
        duration = self._trial.event_duration
        if duration is None or duration > self.config.block_duration:
            duration = self.config.block_duration
        self._set_inputs(events, t, duration)

    def _start_trial(self, t, from_idle: bool) -> None:
        self._trial = self._queue.pop(0) if self._queue else None
        self._block = 0
        self._period = 0
        if self._trial is not None:
            self._log.append({k: [] for k in ("features", "prediction", "delta", "reward",
                                              "output", "actor_drive", "actions", "probability")})
            self._log[-1]["learned"] = bool(self._trial.learn)
            self._log[-1]["n_blocks"] = self._trial.n_blocks
            if from_idle:   # this period's sample is discarded: block 1 starts now
                self.actor_critic.begin_episode(learn=self._trial.learn, explore=True)
            else:           # the last block of the previous trial ends in this period
                self._pending_learn = bool(self._trial.learn)
        self._begin_block(t)

    def _tick(self) -> None:
        t = float(self.clock.variables["t"].get_value().item()) * second
        self._flush_log()
        if self._pending_learn is not None:
            self.actor_critic.set_mode(learn=self._pending_learn)
            self._pending_learn = None
        if self._trial is None:
            if self._queue:
                self._start_trial(t, from_idle=True)
            return
        self._period += 1
        if self._period < self.config.samples_per_block:
            return
        self._end_block(t)

    def _end_block(self, t) -> None:
        cfg, trial = self.config, self._trial
        actions = np.asarray(self.actor.variables["output"].get_value(), dtype=float).copy()
        if callable(trial.reward):
            r = trial.reward(self._block, actions.copy())
        else:
            r = np.asarray(trial.reward, dtype=float)[self._block]
        r = np.broadcast_to(np.asarray(r, dtype=float), (cfg.n_critics,)).copy()
        if not np.all(np.isfinite(r)):
            raise ConfigError(f"Trial.reward: block {self._block} gave a non-finite reward {r!r}")
        last = self._block == trial.n_blocks - 1
        self.actor_critic.end_block(r, last=last)
        self._pending_log = actions
        self._period = 0
        self._block += 1
        if last:
            self._start_trial(t, from_idle=False)
        else:
            self._begin_block(t)

    def _flush_log(self) -> None:
        """Record the block that ended at the last control period (values Brian2 computed)."""
        if self._pending_log is None:
            return
        ac = self.actor_critic
        n_c = self.config.n_critics
        log = next(t for t in self._log if len(t["delta"]) < t["n_blocks"])
        x = synapses_to_matrix(ac.critic_weights, (self.config.n_events, n_c), "x_prev")[:, 0]
        crit, act = ac.critic.variables, ac.actor.variables
        for key, val in (("features", x), ("prediction", crit["value"].get_value()),
                         ("delta", crit["delta"].get_value()),
                         ("reward", crit["reward"].get_value()),
                         ("output", crit["output"].get_value()),
                         ("actor_drive", act["value"].get_value()),
                         ("actions", self._pending_log),
                         ("probability", act["probability"].get_value())):
            log[key].append(np.array(val, dtype=float))
        self._pending_log = None


def fit_rate_readouts(pathway: RewardPathway, monitor, t_start, t_stop, alpha: float = 1.0,
                      install: bool = True) -> dict[str, np.ndarray]:
    """Fit each column's readout unit to the column's average firing rate; write the weights.

    The target of readout ``k`` at each 10 ms sample is the column's population rate over the
    preceding sampling interval, divided by its mean over the samples where the column is
    active (population rate above a quarter of its maximum), so the readout is ≈ 1 while the
    column is driven and ≈ 0 when silent. The regression (ridge, :class:`LinearReadout`) is on the
    column's liquid state (exp-filtered spikes, the online ``trace``).

    Parameters
    ----------
    pathway : RewardPathway
    monitor : brian2.SpikeMonitor
        On ``pathway.substrate.neurons``, recorded over ``[t_start, t_stop)`` (a calibration run
        in which every event occurred several times).
    t_start, t_stop : Quantity (time)
        The window to fit on.
    alpha : float
        Ridge penalty.
    install : bool
        Write the weights into the pathway (False: only return them; the standalone engine
        passes them to its next run).

    Returns
    -------
    dict
        ``r2`` (n_events,) fit quality, ``scale`` (n_events,) the population rate (Hz) mapped to
        1, ``w_ro`` (every readout synapse's weight) and ``rate_bias`` (n_events,).
    """
    cfg = pathway.config
    every = cfg.sample_interval
    r2, scales, weights, biases = [], [], [], []
    for k, col in enumerate(pathway.columns):
        i, t = col.spikes(monitor)
        times, states = liquid_states(i, t, col.size, t_stop, sample_every=every,
                                      t_start=t_start)
        # spikes in (t_j - every, t_j] per sample, as a population rate
        t_s = np.asarray(t / second)
        edges = np.concatenate([[float(times[0] / second) - float(every / second)],
                                np.asarray(times / second)]) + 1e-9
        counts = np.histogram(t_s, bins=edges)[0]
        rate = counts / (col.size * float(every / second))
        if rate.max() <= 0:
            raise ConfigError(f"fit_rate_readouts: column {k} never fired in the calibration "
                              "window; check the event inputs")
        active = rate > 0.25 * rate.max()
        scale = float(rate[active].mean())
        ro = LinearReadout(alpha=alpha).fit(states, rate / scale)
        r2.append(ro.score(states, rate / scale))
        scales.append(scale)
        weights.append(ro.weights)
        biases.append(ro.bias)
    w_ro, rate_bias = np.concatenate(weights), np.asarray(biases)
    if install:
        pathway.readout_synapses.w_ro = w_ro
        pathway.readout.rate_bias = rate_bias
    return {"r2": np.asarray(r2), "scale": np.asarray(scales), "w_ro": w_ro,
            "rate_bias": rate_bias}
