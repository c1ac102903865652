"""Liquid states and the readouts trained on them (docs/model.md §3 "Readouts").

The *liquid state* at time ``t`` is every neuron's spike train filtered by an exponential kernel,

.. math:: x_n(t) = \\sum_{t_k^{(n)} \\le t} \\exp\\bigl(-(t - t_k^{(n)}) / \\tau\\bigr),
   \\qquad \\tau = 30\\,\\mathrm{ms},

sampled every 10 ms. Readouts are scikit-learn estimators with fixed random states fitted on those
samples: :class:`LinearReadout` (ridge regression), :class:`ClassifierReadout` (logistic regression
or ridge classifier) and :class:`NNReadout` (feed-forward MLP). Readout outputs are usually shown
averaged over 100 ms blocks (:func:`block_average`).

Sampling convention (matches Brian2's online trace)
--------------------------------------------------
Samples are taken at ``t_start, t_start + sample_every, ...`` strictly before ``t_stop``: the
times a ``StateMonitor(..., dt=sample_every)`` records during ``run(t_stop - t_start)``. **A spike
at exactly a sample time counts, with weight 1**; spikes before ``t_start`` contribute their
decayed tail. This equals, to rounding, a per-neuron variable ``dx/dt = -x/tau`` (integrated
exactly), incremented by 1 in the neuron's reset, as recorded by ``StateMonitor(group, "x",
dt=sample_every, when="end")``, i.e. after the resets of the same time step. (The model's
``trace`` in :mod:`spiking_obs.substrate.equations` is such a variable.) Brian2's default ``when="start"``
records before that step's decay and spikes: its sample at ``t`` equals ours at ``t - dt``
(pass ``t_start=-dt`` to reproduce it).

Linear readouts expose :attr:`~LinearReadout.weights` and :attr:`~LinearReadout.bias` in the
*original* (unstandardised) state space, so ``states @ weights + bias`` reproduces
:meth:`~LinearReadout.predict` and the weights can be copied into Brian2 ``Synapses`` that read the
online trace.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from brian2 import DimensionMismatchError, Quantity, ms, second
from scipy.signal import lfilter
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression, Ridge, RidgeClassifier
from sklearn.metrics import r2_score
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler

from spiking_obs.config import check_int, check_number, check_quantity
from spiking_obs.errors import ConfigError, SpikingObsError
from spiking_obs.runtime import one_blas_thread

__all__ = ["TAU_STATE", "SAMPLE_EVERY", "SAMPLES_PER_BLOCK", "ReadoutError", "NotFittedError",
           "sample_times", "liquid_states", "liquid_states_from_monitor", "block_average", "nrmse",
           "rmse", "LinearReadout", "ClassifierReadout", "NNReadout"]

#: Time constant of the exponential filter that turns spikes into the liquid state.
TAU_STATE = 30 * ms
#: Sampling period of the liquid state (and of the readouts).
SAMPLE_EVERY = 10 * ms
#: Samples per 100 ms time block (the paper's x axes).
SAMPLES_PER_BLOCK = 10

# Tolerance, as a fraction of the sampling period, under which a spike time equals a sample time:
# spike and sample times are both ``step * dt`` products carrying float rounding.
_TIME_EPS = 1e-6


class ReadoutError(SpikingObsError, ValueError):
    """States or targets given to a readout/metric have the wrong shape, or hold NaN/inf."""


class NotFittedError(ReadoutError, AttributeError):
    """A readout was asked to predict (or for its weights) before :meth:`fit` was called."""


# --------------------------------------------------------------------------------------------
# Liquid states
# --------------------------------------------------------------------------------------------

def _as_quantity(owner: str, field: str, value):
    """Coerce a Brian2 ``VariableView`` (``clock.t``, ``monitor.t``) or a list of quantities to a
    ``Quantity``; anything unitless is returned unchanged so the error shows what was passed."""
    if isinstance(value, Quantity):
        return value
    try:
        q = Quantity(value)
    except DimensionMismatchError as err:
        raise ConfigError(f"{owner}.{field}: {err}") from None
    except (TypeError, ValueError):
        return value
    return value if q.is_dimensionless else q


def _check_time(owner: str, field: str, value, **kwds) -> float:
    """Validate a scalar time and return it in seconds."""
    value = _as_quantity(owner, field, value)
    check_quantity(owner, field, value, second, **kwds)
    if np.ndim(value) != 0:
        raise ConfigError(f"{owner}.{field}: expected a scalar time, got {value!r}")
    return float(value / second)


def sample_times(t_stop, sample_every=SAMPLE_EVERY, t_start=0 * ms) -> Quantity:
    """The times at which the liquid state is sampled: ``t_start + k * sample_every < t_stop``.

    Parameters
    ----------
    t_stop : Quantity (time)
        End of the recording (exclusive), e.g. the duration of the run.
    sample_every : Quantity (time), optional
        Sampling period, 10 ms by default.
    t_start : Quantity (time), optional
        First sample time, 0 ms by default.

    Returns
    -------
    Quantity (time), shape (n_samples,)
        The same times a ``StateMonitor(dt=sample_every)`` records over ``run(t_stop - t_start)``.
    """
    owner = "sample_times"
    stop = _check_time(owner, "t_stop", t_stop)
    start = _check_time(owner, "t_start", t_start)
    every = _check_time(owner, "sample_every", sample_every, positive=True)
    if stop <= start:
        raise ConfigError(f"{owner}.t_stop: must be > t_start={t_start!r}, got {t_stop!r}")
    n = int(np.ceil((stop - start) / every - _TIME_EPS))
    return (start + every * np.arange(n)) * second


def liquid_states(spike_indices, spike_times, n_neurons: int, t_stop, tau=TAU_STATE,
                  sample_every=SAMPLE_EVERY, t_start=0 * ms) -> tuple[Quantity, np.ndarray]:
    """Exponentially filtered spike trains sampled at regular times: the liquid state.

    Exact (no time discretisation) and vectorised: each spike is added, with its decay to the next
    sample time, to that sample; a first-order recursion (``scipy.signal.lfilter``) then carries
    the decay ``exp(-sample_every / tau)`` from sample to sample.

    Parameters
    ----------
    spike_indices : array_like of int, shape (n_spikes,)
        Neuron index of each spike, in ``[0, n_neurons)``.
    spike_times : Quantity (time), shape (n_spikes,)
        Time of each spike (any order).
    n_neurons : int
        Number of neurons (columns of the state), including silent ones.
    t_stop : Quantity (time)
        End of the recording; samples are taken strictly before it.
    tau : Quantity (time), optional
        Filter time constant, 30 ms by default.
    sample_every : Quantity (time), optional
        Sampling period, 10 ms by default.
    t_start : Quantity (time), optional
        First sample time, 0 ms by default. Spikes before it still contribute their decayed tail.

    Returns
    -------
    times : Quantity (time), shape (n_samples,)
        Sample times, see :func:`sample_times`.
    states : ndarray, shape (n_samples, n_neurons)
        ``states[j, n] = sum(exp(-(times[j] - t_k) / tau))`` over the spikes ``t_k <= times[j]``
        of neuron ``n`` (dimensionless; a spike exactly at a sample time counts with weight 1).

    Raises
    ------
    ConfigError
        A time without time units, a non-positive ``tau``/``sample_every``, ``t_stop <= t_start``,
        indices out of range or of a different length than the times.

    Examples
    --------
    >>> from brian2 import ms
    >>> times, states = liquid_states([0, 1], [5, 10] * ms, n_neurons=2, t_stop=30 * ms)
    >>> states.shape
    (3, 2)
    >>> round(float(states[1, 0]), 4), float(states[1, 1])   # exp(-5/30), a spike at 10 ms
    (0.8465, 1.0)
    """
    owner = "liquid_states"
    n_neurons = check_int(owner, "n_neurons", n_neurons, minimum=1)
    tau_s = _check_time(owner, "tau", tau, positive=True)
    every = _check_time(owner, "sample_every", sample_every, positive=True)
    start = _check_time(owner, "t_start", t_start)
    times = sample_times(t_stop, sample_every, t_start)

    spike_times = _as_quantity(owner, "spike_times", spike_times)
    check_quantity(owner, "spike_times", spike_times, second)
    t_spk = np.atleast_1d(np.asarray(spike_times / second, dtype=float))
    idx = _check_indices(owner, spike_indices, n_neurons, len(t_spk))
    if t_spk.ndim != 1:
        raise ConfigError(f"{owner}.spike_times: expected a 1-D array, got shape {t_spk.shape}")

    n_samples = len(times)
    # Sample that first sees each spike: the first j with t_start + j*every >= t_k.
    first = np.ceil((t_spk - start) / every - _TIME_EPS)
    first = np.maximum(first, 0.0).astype(np.int64)
    keep = first < n_samples
    first, idx, t_spk = first[keep], idx[keep], t_spk[keep]
    lag = np.maximum(start + every * first - t_spk, 0.0)  # >= 0 up to rounding
    increments = np.bincount(first * n_neurons + idx, weights=np.exp(-lag / tau_s),
                             minlength=n_samples * n_neurons).reshape(n_samples, n_neurons)
    decay = np.exp(-every / tau_s)
    states = lfilter([1.0], [1.0, -decay], increments, axis=0)
    return times, states


def _check_indices(owner: str, spike_indices, n_neurons: int, n_spikes: int) -> np.ndarray:
    idx = np.atleast_1d(np.asarray(spike_indices))
    if idx.ndim != 1 or len(idx) != n_spikes:
        raise ConfigError(f"{owner}.spike_indices: expected one index per spike time "
                          f"({n_spikes}), got shape {idx.shape}")
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        if not (np.issubdtype(idx.dtype, np.floating) and np.all(np.mod(idx, 1) == 0)):
            raise ConfigError(f"{owner}.spike_indices: expected integers, got dtype {idx.dtype}")
    idx = idx.astype(np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= n_neurons):
        raise ConfigError(f"{owner}.spike_indices: must lie in [0, {n_neurons}), got values in "
                          f"[{idx.min()}, {idx.max()}]")
    return idx


def _index_range(neurons, n_total: int, owner: str) -> tuple[int, int]:
    """``(start, stop)`` of a contiguous neuron range given as slice/range/pair/.start-.stop."""
    if neurons is None:
        return 0, n_total
    if isinstance(neurons, slice):
        start, stop, step = neurons.indices(n_total)
        if step != 1:
            raise ConfigError(f"{owner}.neurons: expected a contiguous range, got {neurons!r}")
    elif hasattr(neurons, "start") and hasattr(neurons, "stop"):
        start, stop = int(neurons.start), int(neurons.stop)
        if getattr(neurons, "step", 1) not in (1, None):
            raise ConfigError(f"{owner}.neurons: expected a contiguous range, got {neurons!r}")
    elif isinstance(neurons, Sequence) and len(neurons) == 2:
        start, stop = int(neurons[0]), int(neurons[1])
    else:
        raise ConfigError(f"{owner}.neurons: expected None, a slice, a range or a (start, stop) "
                          f"pair, got {neurons!r}")
    if not 0 <= start < stop <= n_total:
        raise ConfigError(f"{owner}.neurons: range [{start}, {stop}) is empty or outside the "
                          f"monitored group of {n_total} neurons")
    return start, stop


def liquid_states_from_monitor(monitor, t_stop=None, neurons=None, tau=TAU_STATE,
                               sample_every=SAMPLE_EVERY, t_start=0 * ms
                               ) -> tuple[Quantity, np.ndarray]:
    """:func:`liquid_states` from a Brian2 ``SpikeMonitor``, optionally for one index range.

    Parameters
    ----------
    monitor : brian2.SpikeMonitor
        Records the spikes (its ``i`` and ``t``).
    t_stop : Quantity (time), optional
        End of the sampled window; the monitor's current time (end of the last run) by default.
    neurons : LiquidHandle, slice, range, (start, stop) or object with ``start``/``stop``, optional
        One liquid: a :class:`spiking_obs.substrate.liquid.LiquidHandle` (``substrate["name"]``; its
        ``spikes(monitor)`` handles monitors on the merged group or on a subgroup), or a contiguous
        index range in the monitored group's own indices. Column 0 of the state is the range's
        first neuron. All neurons of the monitored group by default.
    tau, sample_every, t_start
        As in :func:`liquid_states`.

    Returns
    -------
    times : Quantity (time), shape (n_samples,)
    states : ndarray, shape (n_samples, stop - start)
    """
    owner = "liquid_states_from_monitor"
    if not (hasattr(monitor, "i") and hasattr(monitor, "t") and hasattr(monitor, "source")):
        raise ConfigError(f"{owner}.monitor: expected a brian2 SpikeMonitor, got {monitor!r}")
    if t_stop is None:
        t_stop = monitor.clock.t
    if callable(getattr(neurons, "spikes", None)) and hasattr(neurons, "size"):
        # a liquid handle knows where its range sits, whatever group the monitor records
        i, t = neurons.spikes(monitor)
        n = int(neurons.size)
    else:
        start, stop = _index_range(neurons, len(monitor.source), owner)
        i = np.asarray(monitor.i[:])
        t = monitor.t[:]
        sel = (i >= start) & (i < stop)
        i, t, n = i[sel] - start, t[sel], stop - start
    return liquid_states(i, t, n, t_stop, tau=tau, sample_every=sample_every, t_start=t_start)


def block_average(values, samples_per_block: int = SAMPLES_PER_BLOCK, axis: int = 0, *,
                  drop_partial: bool = False):
    """Average consecutive samples in blocks (10 samples of 10 ms = the paper's 100 ms blocks).

    Parameters
    ----------
    values : array_like or Quantity
        Samples along ``axis`` (e.g. readout outputs, shape (n_samples,) or (n_samples, k), or
        sample times — whose block average is each block's mean time).
    samples_per_block : int, optional
        Samples per block, 10 by default.
    axis : int, optional
        Time axis, 0 by default.
    drop_partial : bool, optional
        Drop a trailing incomplete block (``True``) instead of refusing it (``False``, the default:
        a silently shortened average would hide samples from the caller).

    Returns
    -------
    ndarray or Quantity
        Shape of ``values`` with ``n_samples // samples_per_block`` along ``axis``. Units are kept.

    Raises
    ------
    ConfigError
        ``samples_per_block`` not a positive integer, fewer samples than one block, or a trailing
        incomplete block without ``drop_partial=True``.
    """
    owner = "block_average"
    spb = check_int(owner, "samples_per_block", samples_per_block, minimum=1)
    if not isinstance(drop_partial, (bool, np.bool_)):
        raise ConfigError(f"{owner}.drop_partial: expected True or False, got {drop_partial!r}")
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        raise ConfigError(f"{owner}.values: expected an array of samples, got a scalar {values!r}")
    arr = np.moveaxis(arr, axis, 0)
    n_blocks = arr.shape[0] // spb
    if n_blocks == 0:
        raise ConfigError(f"{owner}.values: {arr.shape[0]} sample(s) along axis {axis}, fewer "
                          f"than one block of {spb}")
    rest = arr.shape[0] - n_blocks * spb
    if rest and not drop_partial:
        raise ConfigError(f"{owner}.values: {arr.shape[0]} samples along axis {axis} are "
                          f"{n_blocks} block(s) of {spb} and {rest} left over; pass "
                          "drop_partial=True to drop them, or trim the samples")
    blocks = arr[: n_blocks * spb].reshape((n_blocks, spb) + arr.shape[1:]).mean(axis=1)
    blocks = np.moveaxis(blocks, 0, axis)
    if isinstance(values, Quantity):
        return Quantity(blocks, dim=values.dim)
    return blocks


# --------------------------------------------------------------------------------------------
# Metrics
# --------------------------------------------------------------------------------------------

def _paired(y_true, y_pred, owner: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(y_true, dtype=float)
    p = np.asarray(y_pred, dtype=float)
    if t.shape != p.shape:
        raise ReadoutError(f"{owner}: y_true and y_pred must have the same shape, got {t.shape} "
                           f"and {p.shape}")
    if t.ndim not in (1, 2) or t.shape[0] < 2:
        raise ReadoutError(f"{owner}: expected 1-D or 2-D arrays of >= 2 samples, got shape "
                           f"{t.shape}")
    for name, a in (("y_true", t), ("y_pred", p)):
        if not np.all(np.isfinite(a)):
            raise ReadoutError(f"{owner}: {name} holds NaN or inf")
    return t, p


def rmse(y_true, y_pred):
    """Root-mean-square error over samples (axis 0): a float, or one value per output column."""
    t, p = _paired(y_true, y_pred, "rmse")
    out = np.sqrt(np.mean((t - p) ** 2, axis=0))
    return float(out) if out.ndim == 0 else out


def nrmse(y_true, y_pred):
    """Normalised RMSE: ``sqrt(mean((y_true - y_pred)**2)) / std(y_true)`` (population std).

    0 for a perfect prediction, 1 for predicting the constant ``mean(y_true)``; above 1 is worse
    than that constant.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    float or ndarray
        One value, or one per output column for 2-D input.

    Raises
    ------
    ReadoutError
        Shapes differ, fewer than 2 samples, NaN/inf, or a constant ``y_true`` (std 0).
    """
    t, p = _paired(y_true, y_pred, "nrmse")
    std = np.std(t, axis=0)
    if np.any(std == 0):
        raise ReadoutError("nrmse: y_true is constant (std 0), the NRMSE is undefined")
    out = np.sqrt(np.mean((t - p) ** 2, axis=0)) / std
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------------------------
# Readouts
# --------------------------------------------------------------------------------------------

class _Readout:
    """Validation and plumbing shared by every readout (``fit``/``predict``)."""

    def __init__(self, standardize: bool):
        if not isinstance(standardize, (bool, np.bool_)):
            raise ConfigError(f"{type(self).__name__}.standardize: expected a bool, got "
                              f"{standardize!r}")
        self.standardize = bool(standardize)
        self._scaler: StandardScaler | None = None
        self._model: Any = None
        self._n_features: int | None = None
        self._target_ndim: int | None = None

    # -- validation ---------------------------------------------------------------------------
    @property
    def n_features(self) -> int:
        """Number of state columns (neurons) the readout was fitted on."""
        self._require_fitted("n_features")
        return self._n_features

    def _require_fitted(self, what: str) -> None:
        if self._model is None:
            raise NotFittedError(f"{type(self).__name__}.{what}: the readout is not fitted; "
                                 "call fit(states, targets) first")

    def _check_states(self, states, what: str) -> np.ndarray:
        name = f"{type(self).__name__}.{what}"
        if isinstance(states, Quantity) and not states.is_dimensionless:
            raise ReadoutError(f"{name}: states must be dimensionless, got units {states.dim}")
        x = np.asarray(states, dtype=float)
        if x.ndim != 2:
            raise ReadoutError(f"{name}: states must be 2-D (n_samples, n_neurons), got shape "
                               f"{x.shape}")
        if x.shape[0] < 1 or x.shape[1] < 1:
            raise ReadoutError(f"{name}: states are empty, shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ReadoutError(f"{name}: states hold NaN or inf "
                               f"({int(np.sum(~np.isfinite(x)))} entries)")
        if self._n_features is not None and what != "fit" and x.shape[1] != self._n_features:
            raise ReadoutError(f"{name}: states have {x.shape[1]} columns, the readout was fitted "
                               f"on {self._n_features}")
        return x

    def _check_targets(self, targets, n_samples: int, numeric: bool = True) -> np.ndarray:
        name = f"{type(self).__name__}.fit"
        y = np.asarray(targets, dtype=float) if numeric else np.asarray(targets)
        if y.ndim not in (1, 2):
            raise ReadoutError(f"{name}: targets must be 1-D or 2-D, got shape {y.shape}")
        if y.shape[0] != n_samples:
            raise ReadoutError(f"{name}: {y.shape[0]} targets for {n_samples} state samples")
        if numeric and not np.all(np.isfinite(y)):
            raise ReadoutError(f"{name}: targets hold NaN or inf")
        return y

    def _scale_fit(self, x: np.ndarray) -> np.ndarray:
        self._n_features = x.shape[1]
        if not self.standardize:
            self._scaler = None
            return x
        self._scaler = StandardScaler().fit(x)
        return self._scaler.transform(x)

    def _scale(self, x: np.ndarray) -> np.ndarray:
        return x if self._scaler is None else self._scaler.transform(x)

    def _original_space(self, coef: np.ndarray, intercept: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
        """Weights ``(n_features, n_out)`` and bias ``(n_out,)`` acting on unscaled states."""
        coef = np.atleast_2d(coef)  # (n_out, n_features), sklearn's layout
        intercept = np.atleast_1d(np.asarray(intercept, dtype=float))
        if self._scaler is not None:
            coef = coef / self._scaler.scale_
            intercept = intercept - coef @ self._scaler.mean_
        return coef.T.copy(), intercept.copy()


class _RegressionReadout(_Readout):
    """Regression readouts: ``predict`` keeps the targets' shape; ``score`` (R²), ``nrmse``."""

    @one_blas_thread()
    def fit(self, states, targets, sample_weight=None):
        """Fit the readout (BLAS on one thread: :func:`spiking_obs.runtime.one_blas_thread`).

        Parameters
        ----------
        states : array_like, shape (n_samples, n_neurons)
            Liquid states (e.g. from :func:`liquid_states`), finite.
        targets : array_like, shape (n_samples,) or (n_samples, n_outputs)
            Desired outputs at the same sample times, finite.
        sample_weight : array_like, shape (n_samples,), optional
            Non-negative weight of each sample in the loss (default: all 1). Readouts whose
            model takes no weights reject it.

        Returns
        -------
        self
        """
        x = self._check_states(states, "fit")
        y = self._check_targets(targets, x.shape[0])
        self._target_ndim = y.ndim
        w = None if sample_weight is None else np.asarray(sample_weight, dtype=float)
        if w is not None and (w.shape != (x.shape[0],) or not np.all(np.isfinite(w))
                              or np.any(w < 0) or w.sum() <= 0):
            raise ReadoutError(f"{type(self).__name__}.fit: sample_weight must be {x.shape[0]} "
                               f"finite non-negative values, not all 0, got shape {w.shape}")
        self._model = self._fit_model(self._scale_fit(x), y, sample_weight=w)
        return self

    @one_blas_thread()
    def predict(self, states) -> np.ndarray:
        """Readout output for each state sample: shape (n_samples,) or (n_samples, n_outputs)."""
        self._require_fitted("predict")
        x = self._check_states(states, "predict")
        y = np.asarray(self._model.predict(self._scale(x)), dtype=float)
        if self._target_ndim == 1:
            return y.reshape(-1)
        return y.reshape(x.shape[0], -1)

    def score(self, states, targets) -> float:
        """Coefficient of determination R² of the prediction (averaged over outputs)."""
        pred = self.predict(states)
        t, p = _paired(targets, pred, f"{type(self).__name__}.score")
        return float(r2_score(t, p))

    def nrmse(self, states, targets):
        """:func:`nrmse` of the prediction on ``states`` against ``targets``."""
        return nrmse(targets, self.predict(states))


class LinearReadout(_RegressionReadout):
    """Ridge-regression readout: ``y = states @ weights + bias``.

    Parameters
    ----------
    alpha : float, optional
        L2 penalty (scikit-learn ``Ridge(alpha)``), >= 0; 1.0 by default. With
        ``standardize=False`` it acts on the raw trace values (order 1 per recent spike).
    standardize : bool, optional
        Z-score each state column before fitting (a constant column gets weight 0). The exposed
        weights are converted back to the raw state space either way. False by default: a neuron
        almost silent in the training data has a tiny s.d., so its raw weight becomes large and a
        few more spikes at test time swamp the output (held-out NRMSE 1.3–4.5 instead of ≈ 0.25
        for two of three seeds of the liquid in ``tests/integration/test_readout_liquid.py``).
    fit_intercept : bool, optional
        Fit a bias, True by default.
    seed : int, optional
        Random state of the solver (only stochastic solvers use it), 0 by default.

    Attributes
    ----------
    weights : ndarray, shape (n_neurons,) or (n_neurons, n_outputs)
        Weight of each liquid neuron's state onto each output (raw state space), ready to be
        copied into Brian2 ``Synapses`` from the liquid to a linear readout neuron
        (``W.ravel()`` matches ``connect()`` all-to-all order, source-major).
    bias : float or ndarray, shape (n_outputs,)

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).random((200, 3))
    >>> ro = LinearReadout(alpha=1e-9).fit(x, x @ [1.0, -2.0, 0.5] + 3.0)
    >>> np.round(ro.weights, 6).tolist(), round(ro.bias, 6)
    ([1.0, -2.0, 0.5], 3.0)
    """

    def __init__(self, alpha: float = 1.0, standardize: bool = False, fit_intercept: bool = True,
                 seed: int = 0):
        super().__init__(standardize)
        self.alpha = check_number(self, "alpha", alpha, low=0.0)
        self.fit_intercept = bool(fit_intercept)
        self.seed = check_int(self, "seed", seed, minimum=0)

    def _fit_model(self, x, y, sample_weight=None):
        return Ridge(alpha=self.alpha, fit_intercept=self.fit_intercept,
                     random_state=self.seed).fit(x, y, sample_weight=sample_weight)

    @property
    def weights(self) -> np.ndarray:
        """Weights in the raw state space, (n_neurons,) or (n_neurons, n_outputs)."""
        self._require_fitted("weights")
        w, _ = self._original_space(self._model.coef_, self._model.intercept_)
        return w[:, 0] if self._target_ndim == 1 else w

    @property
    def bias(self):
        """Bias in the raw state space, a float or (n_outputs,)."""
        self._require_fitted("bias")
        _, b = self._original_space(self._model.coef_, self._model.intercept_)
        return float(b[0]) if self._target_ndim == 1 else b


class NNReadout(_RegressionReadout):
    """Feed-forward neural-network readout (scikit-learn ``MLPRegressor``).

    Parameters
    ----------
    hidden_layer_sizes : tuple of int, optional
        Hidden layer widths, ``(50,)`` by default.
    activation : {"tanh", "relu", "logistic", "identity"}, optional
        Hidden-unit non-linearity, "tanh" by default (the paper's sigmoid networks).
    alpha : float, optional
        L2 penalty, 1e-4 by default.
    max_iter : int, optional
        Training epochs, 1000 by default.
    learning_rate_init : float, optional
        Adam step size, 1e-3 by default.
    standardize : bool, optional
        Z-score the states before the network, True by default (MLPs need it).
    seed : int, optional
        Random state of the weight initialisation and batch shuffling, 0 by default.

    Attributes
    ----------
    converged : bool
        False when training stopped at ``max_iter`` (scikit-learn's ``ConvergenceWarning`` is
        caught and recorded here instead of printed).
    """

    _ACTIVATIONS = ("tanh", "relu", "logistic", "identity")

    def __init__(self, hidden_layer_sizes=(50,), activation: str = "tanh", alpha: float = 1e-4,
                 max_iter: int = 1000, learning_rate_init: float = 1e-3,
                 standardize: bool = True, seed: int = 0):
        super().__init__(standardize)
        sizes = tuple(hidden_layer_sizes) if np.ndim(hidden_layer_sizes) else (hidden_layer_sizes,)
        self.hidden_layer_sizes = tuple(check_int(self, "hidden_layer_sizes", s) for s in sizes)
        if activation not in self._ACTIVATIONS:
            raise ConfigError(f"NNReadout.activation: expected one of {list(self._ACTIVATIONS)}, "
                              f"got {activation!r}")
        self.activation = activation
        self.alpha = check_number(self, "alpha", alpha, low=0.0)
        self.max_iter = check_int(self, "max_iter", max_iter)
        self.learning_rate_init = check_number(self, "learning_rate_init", learning_rate_init,
                                               low=0.0, low_open=True)
        self.seed = check_int(self, "seed", seed, minimum=0)
        self.converged: bool | None = None

    def _fit_model(self, x, y, sample_weight=None):
        if sample_weight is not None:
            raise ReadoutError("NNReadout.fit: sample_weight is not supported (the MLP has no "
                               "per-sample weights); fit without it")
        model = MLPRegressor(hidden_layer_sizes=self.hidden_layer_sizes,
                             activation=self.activation, alpha=self.alpha,
                             max_iter=self.max_iter, learning_rate_init=self.learning_rate_init,
                             random_state=self.seed)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            model.fit(x, y.ravel() if y.ndim == 2 and y.shape[1] == 1 else y)
        self.converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
        return model


class ClassifierReadout(_Readout):
    """Classification readout: logistic regression (default) or a ridge classifier.

    Parameters
    ----------
    kind : {"logistic", "ridge"}, optional
        scikit-learn ``LogisticRegression`` or ``RidgeClassifier``.
    alpha : float, optional
        Regularisation strength (> 0): ridge's ``alpha``, logistic ``C = 1 / alpha``; 1.0 by
        default.
    standardize : bool, optional
        Z-score the states first, True by default.
    max_iter : int, optional
        Solver iterations (logistic), 1000 by default.
    seed : int, optional
        Random state, 0 by default.

    Attributes
    ----------
    classes : ndarray
        The class labels seen by :meth:`fit`.
    weights, bias
        Decision-function weights in the raw state space: (n_neurons,) and a float for two
        classes (positive = ``classes[1]``), (n_neurons, n_classes) and (n_classes,) otherwise.
    """

    def __init__(self, kind: str = "logistic", alpha: float = 1.0, standardize: bool = True,
                 max_iter: int = 1000, seed: int = 0):
        super().__init__(standardize)
        if kind not in ("logistic", "ridge"):
            raise ConfigError(f"ClassifierReadout.kind: expected 'logistic' or 'ridge', got "
                              f"{kind!r}")
        self.kind = kind
        self.alpha = check_number(self, "alpha", alpha, low=0.0, low_open=True)
        self.max_iter = check_int(self, "max_iter", max_iter)
        self.seed = check_int(self, "seed", seed, minimum=0)

    @one_blas_thread()
    def fit(self, states, labels):
        """Fit on states (n_samples, n_neurons) and one class label per sample; returns self."""
        x = self._check_states(states, "fit")
        y = self._check_targets(labels, x.shape[0], numeric=False)
        if y.ndim != 1:
            raise ReadoutError(f"ClassifierReadout.fit: labels must be 1-D, got shape {y.shape}")
        if y.dtype.kind == "f" and not np.all(np.isfinite(y)):
            raise ReadoutError("ClassifierReadout.fit: labels hold NaN or inf")
        if len(np.unique(y)) < 2:
            raise ReadoutError("ClassifierReadout.fit: need at least two classes, got "
                               f"{np.unique(y).tolist()}")
        if self.kind == "logistic":
            model = LogisticRegression(C=1.0 / self.alpha, max_iter=self.max_iter,
                                       random_state=self.seed)
        else:
            model = RidgeClassifier(alpha=self.alpha, random_state=self.seed)
        self._model = model.fit(self._scale_fit(x), y)
        return self

    @property
    def classes(self) -> np.ndarray:
        """Class labels, in the order of the decision-function columns."""
        self._require_fitted("classes")
        return self._model.classes_

    @one_blas_thread()
    def predict(self, states) -> np.ndarray:
        """The predicted class label of each state sample, shape (n_samples,)."""
        self._require_fitted("predict")
        return self._model.predict(self._scale(self._check_states(states, "predict")))

    @one_blas_thread()
    def decision_function(self, states) -> np.ndarray:
        """Linear decision values ``states @ weights + bias``."""
        self._require_fitted("decision_function")
        return self._model.decision_function(
            self._scale(self._check_states(states, "decision_function")))

    @one_blas_thread()
    def predict_proba(self, states) -> np.ndarray:
        """Class probabilities (n_samples, n_classes); logistic readouts only."""
        self._require_fitted("predict_proba")
        if self.kind != "logistic":
            raise ReadoutError("ClassifierReadout.predict_proba: only kind='logistic' gives "
                               "probabilities")
        return self._model.predict_proba(self._scale(self._check_states(states, "predict_proba")))

    def score(self, states, labels) -> float:
        """Fraction of samples classified correctly."""
        pred = self.predict(states)
        y = np.asarray(labels)
        if y.shape != pred.shape:
            raise ReadoutError(f"ClassifierReadout.score: {y.shape} labels for {pred.shape} "
                               "predictions")
        return float(np.mean(pred == y))

    @property
    def weights(self) -> np.ndarray:
        """Decision-function weights in the raw state space."""
        self._require_fitted("weights")
        w, _ = self._original_space(self._model.coef_, self._model.intercept_)
        return w[:, 0] if w.shape[1] == 1 else w

    @property
    def bias(self):
        """Decision-function bias in the raw state space."""
        self._require_fitted("bias")
        _, b = self._original_space(self._model.coef_, self._model.intercept_)
        return float(b[0]) if b.shape[0] == 1 else b
