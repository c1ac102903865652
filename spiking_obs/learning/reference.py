"""Reward-driven learning rules over time blocks: the TD(0) critic (eq 10) and the actor (eq 11).

These are engine-level rules on plain arrays: the independent NumPy reference of the Brian2
actor-critic (:mod:`spiking_obs.learning.actor_critic`, which the circuits use), for tests and offline
analysis. They know nothing of circuits.

Notation (one learning step = one 100 ms time block ``t``)
---------------------------------------------------------
``x_t``
    feature vector of the block (block average of the readout units), shape ``(n_features,)``.
``P_t = v^T x_t``
    the critic's prediction (eq 9: ``P_t`` estimates ``r_{t+1} + γ r_{t+2} + γ² r_{t+3} + …``).
``δ_t = r_t + γ P_t − P_{t−1}``
    the temporal-difference error, the dopamine-like signal.
Critic, eq 10 (TD(0))
    ``v ← v + η_c δ_t x_{t−1}``.
Actor, eq 11 as interpreted in docs/model.md §4
    The paper prints ``v ← v + η [r_t − P_t] x_{t−1}``; following docs/model.md the bracket is the
    critic's signal ``δ_t`` and ``x_{t−1}`` is an eligibility of the actor's own input and
    action. We use the Bernoulli policy-gradient eligibility of Williams (1992):
    each actor ``a`` is a linear neuron with drive ``u_a = w_a^T x``, emits a binary output
    ``A_a ∈ {0, 1}`` drawn with probability ``π_a = 1 / (1 + exp(−(u_a − θ) / T))`` (``T`` the
    exploration temperature), and learns ``w_a ← w_a + η_a δ_t x_{t−1} (A_{a,t−1} − π_{a,t−1})``.
    An action followed by a better-than-predicted outcome (``δ > 0``) becomes more likely, one
    followed by a worse outcome less likely; the critic's prediction is the baseline.

Episodes
--------
A trial is an episode. At its first block there is no previous block: ``P_{t−1}`` is taken as 0
(the prediction before any stimulus) and no weight changes, so ``δ`` at the first block is
``r + γ P`` — the classic response to an unpredicted cue.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spiking_obs.config import check_number
from spiking_obs.errors import ConfigError

__all__ = ["td_error", "critic_update", "actor_probabilities", "sample_actions",
           "actor_eligibility", "actor_update", "TDCritic"]


def _vector(name: str, value, length: int | None = None) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected a vector of finite numbers, got {value!r}") from None
    if arr.ndim != 1 or (length is not None and arr.shape[0] != length):
        want = f"({length},)" if length is not None else "(n,)"
        raise ConfigError(f"{name}: expected shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: must be finite, got {arr!r}")
    return arr


def td_error(reward, prediction, previous_prediction, gamma: float) -> np.ndarray:
    """The temporal-difference (dopamine-like) signal ``δ_t = r_t + γ P_t − P_{t−1}``.

    Parameters
    ----------
    reward : float or array_like, shape (n_critics,)
        Reward ``r_t`` received in block ``t``.
    prediction : array_like, shape (n_critics,)
        Critic prediction ``P_t`` in block ``t``.
    previous_prediction : array_like, shape (n_critics,)
        Critic prediction ``P_{t−1}`` in the previous block (0 at the start of an episode).
    gamma : float
        Discount factor in [0, 1].

    Returns
    -------
    numpy.ndarray, shape (n_critics,)

    Examples
    --------
    >>> td_error(1.0, [0.0], [0.0], 0.9).tolist()
    [1.0]
    >>> td_error(0.0, [1.0], [0.9], 0.9).round(3).tolist()
    [0.0]
    """
    gamma = check_number("td_error", "gamma", gamma, low=0.0, high=1.0)
    return (_vector("td_error.reward", reward) + gamma * _vector("td_error.prediction", prediction)
            - _vector("td_error.previous_prediction", previous_prediction))


def critic_update(weights: np.ndarray, previous_features, delta, learning_rate: float
                  ) -> np.ndarray:
    """Eq 10 in place: ``W[:, c] += η δ_c x_{t−1}`` for every critic ``c``.

    Parameters
    ----------
    weights : numpy.ndarray, shape (n_features, n_critics)
        Critic weights ``v`` (modified in place).
    previous_features : array_like, shape (n_features,)
        ``x_{t−1}``, the features of the previous block.
    delta : array_like, shape (n_critics,)
        ``δ_t`` from :func:`td_error`.
    learning_rate : float
        ``η_c >= 0``.

    Returns
    -------
    numpy.ndarray
        ``weights``, updated.
    """
    eta = check_number("critic_update", "learning_rate", learning_rate, low=0.0)
    x = _vector("critic_update.previous_features", previous_features)
    d = _vector("critic_update.delta", delta)
    if weights.shape != (x.size, d.size):
        raise ConfigError(f"critic_update.weights: expected shape {(x.size, d.size)}, "
                          f"got {weights.shape}")
    weights += eta * np.outer(x, d)
    return weights


def actor_probabilities(drive, threshold: float, temperature: float) -> np.ndarray:
    """Firing probability ``π = 1 / (1 + exp(−(u − θ) / T))`` of each binary actor.

    ``temperature`` ``T > 0`` sets the exploration: large ``T`` → outputs close to coin flips,
    small ``T`` → nearly deterministic ``u > θ``.
    """
    temperature = check_number("actor_probabilities", "temperature", temperature, low=0.0,
                               low_open=True)
    u = _vector("actor_probabilities.drive", drive)
    z = np.clip((u - float(threshold)) / temperature, -60.0, 60.0)
    return 1.0 / (1.0 + np.exp(-z))


def sample_actions(probabilities, rng: np.random.Generator) -> np.ndarray:
    """Binary actor outputs ``A_a ~ Bernoulli(π_a)`` as a float array of 0/1."""
    p = _vector("sample_actions.probabilities", probabilities)
    return (rng.random(p.shape) < p).astype(float)


def actor_eligibility(features, actions, probabilities) -> np.ndarray:
    """Eligibility ``e[i, a] = x_i (A_a − π_a)`` of every actor synapse, shape (n_features, n_actors)."""
    x = _vector("actor_eligibility.features", features)
    a = _vector("actor_eligibility.actions", actions)
    p = _vector("actor_eligibility.probabilities", probabilities)
    if a.shape != p.shape:
        raise ConfigError(f"actor_eligibility: actions {a.shape} and probabilities {p.shape} "
                          "differ in shape")
    return np.outer(x, a - p)


def actor_update(weights: np.ndarray, eligibility, delta: float, learning_rate: float
                 ) -> np.ndarray:
    """Eq 11 (interpreted) in place: ``W += η_a δ_t e_{t−1}``; returns ``weights``."""
    eta = check_number("actor_update", "learning_rate", learning_rate, low=0.0)
    e = np.asarray(eligibility, dtype=float)
    if weights.shape != e.shape:
        raise ConfigError(f"actor_update.weights: expected shape {e.shape}, got {weights.shape}")
    d = float(np.asarray(delta, dtype=float).reshape(-1)[0]) if np.ndim(delta) else float(delta)
    if not np.isfinite(d):
        raise ConfigError(f"actor_update.delta: must be finite, got {delta!r}")
    weights += eta * d * e
    return weights


@dataclass
class TDCritic:
    """The episode bookkeeping of eq 10: remembers ``x_{t−1}`` and ``P_{t−1}`` between blocks.

    Parameters
    ----------
    gamma : float
        Discount ``γ`` in [0, 1].
    learning_rate : float
        ``η_c >= 0``.

    Examples
    --------
    A two-block chain, a cue then a reward of 1, learned from zero weights:

    >>> import numpy as np
    >>> critic = TDCritic(gamma=0.9, learning_rate=0.5)
    >>> W = np.zeros((2, 1))
    >>> for _ in range(50):
    ...     critic.begin_episode()
    ...     for x, r in (([1.0, 0.0], 0.0), ([0.0, 1.0], 1.0)):
    ...         delta = critic.step(W, x, r)
    >>> round(float(W[0, 0]), 3), round(float(delta[0]), 3)   # P(cue) -> 1; reward now predicted
    (1.0, 0.0)
    """

    gamma: float
    learning_rate: float
    previous_features: np.ndarray | None = field(default=None, init=False, repr=False)
    previous_prediction: np.ndarray | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        self.gamma = check_number(self, "gamma", self.gamma, low=0.0, high=1.0)
        self.learning_rate = check_number(self, "learning_rate", self.learning_rate, low=0.0)

    def begin_episode(self) -> None:
        """Forget the previous block: the next block is the first of an episode."""
        self.previous_features = None
        self.previous_prediction = None

    def step(self, weights: np.ndarray, features, reward, prediction=None,
             learn: bool = True) -> np.ndarray:
        """One block: compute ``δ_t`` and (unless ``learn`` is False) apply eq 10 to ``weights``.

        Parameters
        ----------
        weights : numpy.ndarray, shape (n_features, n_critics)
            Modified in place.
        features : array_like, shape (n_features,)
            ``x_t``.
        reward : float or array_like, shape (n_critics,)
            ``r_t``.
        prediction : array_like, shape (n_critics,), optional
            ``P_t`` as computed elsewhere (e.g. by Brian2 from the same weights); default
            ``weights.T @ x_t``.
        learn : bool
            False evaluates ``δ`` without changing the weights (probe trials).

        Returns
        -------
        numpy.ndarray, shape (n_critics,)
            ``δ_t``.
        """
        if not isinstance(weights, np.ndarray) or weights.ndim != 2:
            raise ConfigError(f"TDCritic.weights: expected an array of shape (n_features, "
                              f"n_critics), got {getattr(weights, 'shape', weights)!r}")
        n_features, n_critics = weights.shape
        x = _vector("TDCritic.features", features, n_features)
        p = (weights.T @ x if prediction is None
             else _vector("TDCritic.prediction", prediction, n_critics))
        prev = np.zeros_like(p) if self.previous_prediction is None else self.previous_prediction
        delta = td_error(reward, p, prev, self.gamma)
        if learn and self.previous_features is not None:
            critic_update(weights, self.previous_features, delta, self.learning_rate)
        self.previous_features = x.copy()
        self.previous_prediction = p.copy()
        return delta

