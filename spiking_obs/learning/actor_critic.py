"""One actor-critic in Brian2: linear critic and binary actor units learning once per time block.

Engine level: the actor-critic knows nothing of circuits. A circuit gives it a group of feature
units (a Brian2 ``NeuronGroup`` with a dimensionless variable, e.g. a readout's ``rate`` or
``feature``), the number of critics and actors, and the learning parameters; it returns the Brian2
objects that compute everything, every **control period** (one shared ``Clock``, 10 ms in our
circuits), with no NumPy copy in Python (docs/model.md §4):

``critic`` (``<prefix>_critic``)
    linear units; ``drive = Σ_i w_i x_i`` (a summed variable of ``critic_weights``), the block
    value ``value`` (``P_t``; with ``rectified_critic`` a firing rate, ``max(0, ·)``),
    ``previous`` (``P_{t−1}``), ``delta`` (``δ_t = r_t + γ P_t − P_{t−1}``), ``reward``
    (``r_t``, written by the trial logic), ``output`` (``r_t + P_t``, the dopamine-like neuron's
    response: a fixed unconditioned input of the reward plus the learned prediction).
``actor`` (``<prefix>_actor``)
    binary units; ``drive`` (``u = Σ_i w_i x_i``), ``value`` (the block's ``u``), ``draw`` (one
    uniform exploration draw per block, Brian2's ``rand()``), ``probability`` (``π = σ((u − θ) /
    T)``), ``output`` (``A = [ξ < π]`` exploring, ``[u > θ]`` otherwise), ``dopamine`` (the δ that
    trains them).
``critic_weights``, ``actor_weights`` (``<prefix>_critic_weights``, ``<prefix>_actor_weights``)
    feature units → units, all to all, learned ``w``; the actor synapses also hold the
    eligibility (``e_block``: the block's sum of ``x (A − π)`` over its decisions; ``trace``:
    ``e ← λ e + e_block / n_decisions`` at each block end) and ``plastic`` (1, or 0 for a
    synapse whose weight the circuit keeps fixed).
``dopamine`` (``<prefix>_dopamine``)
    critic ``k`` → every actor: ``dopamine_post = delta_pre`` (summed variable).

Per control period, in this order (Brian2's ``groups`` slot, after the feature units have
updated): the critic's summed drive; the critic's code (block bookkeeping and, at a block end, TD);
the critic synapses' code (eq 10); the actors' summed drive and dopamine; the actors' code (block
bookkeeping, decision); the actor synapses' code (eq 11 and the eligibility). The δ crosses from
the critic to the actors through a summed variable rather than a delayed synapse: the summed
variable is updated just before the actors' own code in the same period, so the actors learn from
the δ of the block that ends now, as eq 11 asks, without a one-period delay.

A block ends when the trial logic (Python: which target, when a reward arrives) calls
:meth:`ActorCritic.end_block` before the control period: it writes ``block_end``, ``reward`` and
``last`` into the groups, and the Brian2 code does the block-end work in that period. Blocks may
therefore have any number of control periods (a reaching block ends early when a target is
reached); every average (block value, eligibility) is over the periods the block really had.

Learning rules (:mod:`spiking_obs.learning.reference` holds the independent NumPy reference):

- critic, eq 10: ``w += η_c δ_t x_{t−1}`` per synapse (also with ``rectified_critic``: where
  ``P_{t−1}`` is clipped at 0, ``δ = r + γ P_t ≥ 0`` for rewards ``≥ 0``, so the weights can only
  move towards predicting again and the unit never falls silent for good);
- actors, eq 11 as interpreted (docs/model.md §4): ``w += η_a δ_t e`` with the Bernoulli
  eligibility ``x (A − π)`` of each decision of the block (Williams 1992), averaged over its
  decisions and decayed by ``λ`` across blocks.

At an episode's first block end nothing learns and ``P_{t−1} = 0``; at a ``last`` block the
outputs go off and the next block is an episode's first; with ``absorbing`` the last block's
value is 0 in δ (an episode that ends in a terminal state).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from brian2 import Clock, NeuronGroup, Synapses

from spiking_obs import recording
from spiking_obs.config import check_instance, check_int, check_number
from spiking_obs.config import choice, integer, number, validate_fields
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import connect

__all__ = ["ActorCriticConfig", "ActorCritic", "build_actor_critic", "matrix_to_synapses",
           "synapses_to_matrix"]

#: Brian2 ``order`` of the critic group; the actors run after it in the same slot.
CRITIC_ORDER = 10
ACTOR_ORDER = 14

_BLOCK_VARIABLES = """
drive : 1
acc : 1
periods : 1
value : 1
block_end : 1
last : 1
first : 1
restart : 1
fresh : 1
ended : 1
learning : 1
learn : 1
averaged : 1 (constant)
"""

CRITIC_MODEL = _BLOCK_VARIABLES + """
previous : 1
delta : 1
reward : 1
output : 1
absorbing : 1
rectified : 1 (constant)
gamma : 1 (constant)
"""

ACTOR_MODEL = _BLOCK_VARIABLES + """
dopamine : 1
draw : 1
probability : 1
output : 1
enabled : 1
decided : 1
decision_drive : 1
explore : 1
reevaluate : 1
opponent : 1
inhibition : 1 (constant)
threshold : 1 (constant)
temperature : 1 (constant)
"""

# block bookkeeping shared by both groups: accumulate the drive, detect a block end
_BLOCK_CODE = """
acc = acc*(1 - fresh) + drive
periods = periods*(1 - fresh) + 1
ended = int(block_end > 0.5)
value = ended*(averaged*acc/periods + (1 - averaged)*drive) + (1 - ended)*value
learning = ended*learn*(1 - first)
"""

_BLOCK_CODE_END = """
first = first*(1 - ended) + ended*last
fresh = int(ended + restart > 0.5)
block_end = 0
restart = 0
"""

CRITIC_CODE = _BLOCK_CODE + """
value = value*(1 - rectified*int(value < 0))
delta = ended*(reward + gamma*value*(1 - absorbing*last) - previous*(1 - first)) + (1 - ended)*delta
output = ended*(reward + value) + (1 - ended)*output
previous = ended*value + (1 - ended)*previous
""" + _BLOCK_CODE_END

ACTOR_CODE = _BLOCK_CODE + """
enabled = ended*(1 - last) + (1 - ended)*enabled
draw = ended*rand() + (1 - ended)*draw
decided = enabled*int(ended + reevaluate > 0.5)
decision_drive = ended*value + (1 - ended)*drive - inhibition*opponent
probability = decided/(1 + exp(-clip((decision_drive - threshold)/temperature, -60, 60))) + (1 - decided)*probability
output = enabled*(decided*(explore*int(draw < probability) + (1 - explore)*int(decision_drive > threshold)) + (1 - decided)*output)
""" + _BLOCK_CODE_END

_SYNAPSE_MODEL = """
w : 1
x_acc : 1
x_block : 1
drive_post = w*{feature}_pre : 1 (summed)
eta : 1 (shared, constant)
"""

CRITIC_SYNAPSE_MODEL = _SYNAPSE_MODEL + """
x_prev : 1
"""

ACTOR_SYNAPSE_MODEL = _SYNAPSE_MODEL + """
plastic : 1 (constant)
trace : 1
e_block : 1
decisions : 1
trace_decay : 1 (shared, constant)
"""

# the block's feature value, as the post unit's block value (mean over periods or last value)
_X_BLOCK = """
x_acc = x_acc*int(periods_post > 1.5) + {feature}_pre
x_block = averaged_post*x_acc/periods_post + (1 - averaged_post)*{feature}_pre
"""

CRITIC_SYNAPSE_CODE = _X_BLOCK + """
w += eta*learning_post*delta_post*x_prev
x_prev = ended_post*x_block + (1 - ended_post)*x_prev
"""

ACTOR_SYNAPSE_CODE = _X_BLOCK + """
trace = ended_post*(trace_decay*trace + e_block/clip(decisions, 1, 1e9)) + (1 - ended_post)*trace
w += eta*plastic*learning_post*dopamine_post*trace
trace = trace*(1 - ended_post*last_post)
e_block = e_block*(1 - ended_post)
decisions = decisions*(1 - ended_post)
e_block += decided_post*(ended_post*x_block + (1 - ended_post)*{feature}_pre)*(output_post - probability_post)
decisions += decided_post
"""


def _actor_indices(value, n_actors: int) -> bool:
    """Whether ``value`` is a tuple or list of ``n_actors`` integers in ``[-1, n_actors)``."""
    if not isinstance(value, (tuple, list)) or len(value) != n_actors:
        return False
    return all(isinstance(o, (int, np.integer)) and not isinstance(o, bool)
               and -1 <= o < n_actors for o in value)


@dataclass(frozen=True)
class ActorCriticConfig:
    """Sizes and learning parameters of an actor-critic.

    Attributes
    ----------
    n_critics, n_actors : int
        Critic units (>= 1) and binary actor units (>= 0).
    gamma : float or tuple of float
        TD discount per critic, each in [0, 1] (one float: the same for all).
    critic_learning_rate, actor_learning_rate : float
        η_c of eq 10 and η_a of eq 11, >= 0.
    threshold, temperature : float
        θ and T > 0 of the actors' firing probability ``σ((u − θ) / T)``.
    trace_decay : float
        λ in [0, 1] of the actors' eligibility across blocks (0: the last block only).
    averaged : bool
        True: a block's features and values are their means over the block's control periods
        (the reward pathway's sampled readouts); False: their values at the block's end (the
        reaching controller judges the state the actions produced).
    actor_critic : int
        Index of the critic whose δ trains the actors.
    opponents : tuple of int, optional
        Mutual inhibition between actors: ``opponents[k]`` is the actor that inhibits actor ``k``
        (−1: none). Default None: no inhibition synapses.
    inhibition : float
        Strength β >= 0 of that inhibition: actor ``k`` decides on ``u_k − β u_opp(k)``, with
        the opponent's drive ``u_opp`` as it was summed in the same control period (0.0).
    rectified_critic : bool
        The critic's prediction is a firing rate, ``P = max(0, Σ_i w_i x_i)`` (False: linear,
        ``P`` may be negative). With rewards ``≥ 0`` the value eq 9 defines is ``≥ 0``; a linear
        critic that predicts ``P < 0`` makes an episode that ends without reward better than
        predicted (``δ = 0 − P_{t−1} > 0``) and so reinforces the actions that led to the
        failure. The rectified unit cannot.
    """

    n_critics: int = integer(1, minimum=1)
    n_actors: int = integer(4, minimum=0)
    gamma: float | tuple = 0.9
    critic_learning_rate: float = number(0.1, low=0.0)
    actor_learning_rate: float = number(1.0, low=0.0)
    threshold: float = number(0.0)
    temperature: float = number(0.5, low=0.0, low_open=True)
    trace_decay: float = number(0.0, low=0.0, high=1.0)
    averaged: bool = True
    actor_critic: int = 0
    opponents: tuple | None = None
    inhibition: float = number(0.0, low=0.0)
    rectified_critic: bool = choice(False, (True, False))

    def __post_init__(self):
        validate_fields(self)
        for k, g in enumerate(self.gammas):
            check_number(self, f"gamma[{k}]" if isinstance(self.gamma, tuple) else "gamma", g,
                         low=0.0, high=1.0)
        check_int(self, "actor_critic", self.actor_critic, minimum=0, maximum=self.n_critics - 1)
        if self.opponents is not None and not _actor_indices(self.opponents, self.n_actors):
            raise ConfigError(f"ActorCriticConfig.opponents: expected {self.n_actors} actor "
                              f"indices in [-1, {self.n_actors - 1}], got {self.opponents!r}")

    @property
    def gammas(self) -> tuple:
        """The discount of every critic."""
        if isinstance(self.gamma, tuple):
            if len(self.gamma) != self.n_critics:
                raise ConfigError(f"ActorCriticConfig.gamma: expected one float or "
                                  f"{self.n_critics} (one per critic), got {self.gamma!r}")
            return self.gamma
        return (self.gamma,) * self.n_critics


def matrix_to_synapses(synapses: Synapses, matrix, variable: str = "w") -> None:
    """Write ``matrix[i, j]`` (pre ``i``, post ``j``) into each synapse's ``variable``."""
    m = np.asarray(matrix, dtype=float)
    i, j = np.asarray(synapses.i[:]), np.asarray(synapses.j[:])
    if m.ndim != 2 or i.max() >= m.shape[0] or j.max() >= m.shape[1]:
        raise ConfigError(f"{synapses.name}.{variable}: expected a (n_pre, n_post) matrix covering "
                          f"pre {i.max() + 1} x post {j.max() + 1}, got shape {m.shape}")
    synapses.variables[variable].set_value(m[i, j])


def synapses_to_matrix(synapses: Synapses, shape, variable: str = "w") -> np.ndarray:
    """The synapses' ``variable`` as a ``(n_pre, n_post)`` matrix (0 where unconnected)."""
    m = np.zeros(shape)
    m[np.asarray(synapses.i[:]), np.asarray(synapses.j[:])] = synapses.variables[
        variable].get_value()
    return m


class ActorCritic:
    """The built actor-critic (see the module docstring); use :func:`build_actor_critic`.

    Attributes
    ----------
    config : ActorCriticConfig
    clock : brian2.Clock
        The control clock every object of the actor-critic runs on.
    critic, actor : brian2.NeuronGroup
    critic_weights, actor_weights, dopamine : brian2.Synapses
    n_features : int
    """

    def __init__(self, config, clock, critic, actor, critic_weights, actor_weights, dopamine,
                 n_features, opponents=None):
        self.config = config
        self.clock = clock
        self.critic = critic
        self.actor = actor
        self.critic_weights = critic_weights
        self.actor_weights = actor_weights
        self.dopamine = dopamine
        self.n_features = n_features
        self.opponents = opponents
        self._flags = [(g.variables[n], g) for g in (critic, actor)
                       for n in ("block_end", "last")]

    @property
    def objects(self) -> list:
        """Every Brian2 object (their ``run_regularly`` code is contained in them)."""
        objs = [self.critic, self.critic_weights]
        if self.actor is not None:
            objs += [self.actor, self.actor_weights, self.dopamine]
        if self.opponents is not None:
            objs.append(self.opponents)
        return objs

    # -- weights ---------------------------------------------------------------------------
    @property
    def critic_matrix(self) -> np.ndarray:
        """Critic weights, shape (n_features, n_critics)."""
        return synapses_to_matrix(self.critic_weights, (self.n_features, self.config.n_critics))

    @property
    def actor_matrix(self) -> np.ndarray:
        """Actor weights, shape (n_features, n_actors)."""
        if self.actor is None:
            return np.zeros((self.n_features, 0))
        return synapses_to_matrix(self.actor_weights, (self.n_features, self.config.n_actors))

    def set_weights(self, critic=None, actor=None) -> None:
        """Overwrite the critic (n_features, n_critics) and/or actor (n_features, n_actors)
        weights."""
        if critic is not None:
            matrix_to_synapses(self.critic_weights, np.asarray(critic, float).reshape(
                self.n_features, self.config.n_critics))
        if actor is not None and self.actor is not None:
            matrix_to_synapses(self.actor_weights, np.asarray(actor, float).reshape(
                self.n_features, self.config.n_actors))

    # -- the trial logic's handles -----------------------------------------------------------
    def begin_episode(self, *, learn: bool, explore: bool = True, reevaluate: bool = False,
                      restart: bool = True) -> None:
        """Start an episode: its first block will not learn; actors off until the first block end.

        ``restart`` discards what the current block has accumulated (the episode's first block
        starts at the next control period). Call it between control periods (outside a run, or
        from the trial logic's network operation).
        """
        for g in self.groups:
            g.first = 1
            g.learn = float(learn)
            g.block_end = 0
            g.last = 0
            if restart:
                g.restart = 1
        self.critic.previous = 0
        if self.actor is not None:
            self.actor.enabled = 0
            self.actor.output = 0
            self.actor.explore = float(explore)
            self.actor.reevaluate = float(reevaluate)
            self.actor_weights.trace = 0
            self.actor_weights.e_block = 0
            self.actor_weights.decisions = 0

    def end_block(self, reward=0.0, *, last: bool = False) -> None:
        """The current block ends at the next control period with reward ``r_t`` (float or one
        per critic); ``last``: the episode ends with it."""
        self.critic.variables["reward"].set_value(reward)
        rec = recording.active()
        if rec is not None:  # reproduce --export nwb: blocks, rewards and trials (block end times)
            rec.block_end(self.critic.name.removesuffix("_critic"),
                          float(np.ravel(self.clock.t_)[0]),
                          float(np.ravel(reward)[0]), last)
        for var, _ in self._flags:
            var.set_value(1.0 if var.name == "block_end" else float(last))

    def set_mode(self, *, learn: bool | None = None, explore: bool | None = None,
                 reevaluate: bool | None = None) -> None:
        """Switch learning, exploration or re-evaluation for the following blocks."""
        if learn is not None:
            for g in self.groups:
                g.learn = float(learn)
        if self.actor is not None:
            if explore is not None:
                self.actor.explore = float(explore)
            if reevaluate is not None:
                self.actor.reevaluate = float(reevaluate)

    @property
    def groups(self) -> list:
        return [g for g in (self.critic, self.actor) if g is not None]


def build_actor_critic(features: NeuronGroup, feature: str, config: ActorCriticConfig, *,
                       clock: Clock, prefix: str, absorbing: bool = False) -> ActorCritic:
    """Build the actor-critic on ``features.<feature>`` (never runs anything).

    Parameters
    ----------
    features : brian2.NeuronGroup
        The feature units (read through all-to-all synapses).
    feature : str
        Their dimensionless variable (state variable or subexpression) that is the feature.
    config : ActorCriticConfig
    clock : brian2.Clock
        The control clock (e.g. 10 ms); all objects run on it.
    prefix : str
        Prefix of every Brian2 object name.
    absorbing : bool
        The last block of an episode has value 0 in δ (a terminal state).

    Returns
    -------
    ActorCritic
    """
    check_instance("build_actor_critic", "config", config, ActorCriticConfig)
    if feature not in features.variables:
        raise ConfigError(f"build_actor_critic.feature: group {features.name!r} has no variable "
                          f"{feature!r}")
    n_f = len(features)
    critic = NeuronGroup(config.n_critics, CRITIC_MODEL, clock=clock, order=CRITIC_ORDER,
                         name=f"{prefix}_critic", namespace={})
    critic.gamma = np.asarray(config.gammas, dtype=float)
    critic.absorbing = float(absorbing)
    critic.rectified = float(config.rectified_critic)
    critic_w = _weights(features, critic, feature, CRITIC_SYNAPSE_MODEL, CRITIC_SYNAPSE_CODE,
                        clock, f"{prefix}_critic_weights", config.critic_learning_rate)
    critic.run_regularly(CRITIC_CODE, clock=clock, when="groups", order=CRITIC_ORDER,
                         name=f"{prefix}_critic_code")
    actor = actor_w = dopamine = opponents = None
    if config.n_actors:
        actor = NeuronGroup(config.n_actors, ACTOR_MODEL, clock=clock, order=ACTOR_ORDER,
                            name=f"{prefix}_actor", namespace={})
        actor.threshold = config.threshold
        actor.temperature = config.temperature
        actor_w = _weights(features, actor, feature, ACTOR_SYNAPSE_MODEL, ACTOR_SYNAPSE_CODE,
                           clock, f"{prefix}_actor_weights", config.actor_learning_rate)
        actor_w.trace_decay = config.trace_decay
        actor_w.plastic = 1.0
        dopamine = Synapses(critic, actor, "dopamine_post = delta_pre : 1 (summed)", clock=clock,
                            name=f"{prefix}_dopamine", namespace={})
        connect(dopamine, i=np.full(config.n_actors, config.actor_critic, dtype=np.int32),
                j=np.arange(config.n_actors, dtype=np.int32))
        actor.inhibition = config.inhibition
        if config.opponents is not None:
            opponents = _opponents(actor, config.opponents, clock, f"{prefix}_opponents")
        actor.run_regularly(ACTOR_CODE, clock=clock, when="groups", order=ACTOR_ORDER,
                            name=f"{prefix}_actor_code")
    for g in (critic, actor):
        if g is not None:
            g.averaged = float(config.averaged)
            g.first = 1
    return ActorCritic(config, clock, critic, actor, critic_w, actor_w, dopamine, n_f, opponents)


def _opponents(actor, opponents, clock, name) -> Synapses:
    """Actor → actor synapses summing each opponent's drive into ``opponent``; the summation
    runs after the actors' own drive is summed in the period (order between it and their code)."""
    pairs = [(int(o), k) for k, o in enumerate(opponents) if o >= 0]
    syn = Synapses(actor, actor, "opponent_post = drive_pre : 1 (summed)", clock=clock,
                   name=name, namespace={})
    connect(syn, i=np.array([p[0] for p in pairs], dtype=np.int32),
            j=np.array([p[1] for p in pairs], dtype=np.int32))
    for updater in syn.summed_updaters.values():
        updater.order = actor.order - 0.5
    return syn


def _weights(features, units, feature, model, code, clock, name, eta) -> Synapses:
    syn = Synapses(features, units, model.format(feature=feature), clock=clock, name=name,
                   namespace={})
    ii, jj = np.meshgrid(np.arange(len(features)), np.arange(len(units)), indexing="ij")
    connect(syn, i=ii.ravel().astype(np.int32), j=jj.ravel().astype(np.int32))
    syn.eta = eta
    syn.run_regularly(code.format(feature=feature), clock=clock, when="groups",
                      order=units.order + 1, name=f"{name}_code")
    return syn

