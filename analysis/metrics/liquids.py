"""Statistics of a liquid: its rate, the regularity of its firing, and its separation property.

These are the numbers that say whether a liquid works as a liquid (Maass, Natschläger & Markram
2002): an irregular, input-dependent state whose recurrence keeps a fading memory of what came
in, or as a feed-forward rate code (every neuron a filtered copy of its inputs, clock-like
firing, no memory beyond the state filter). The measured table is in docs/model.md §3.

Separation (Maass et al. 2002, their Fig 2): the distance ``‖x_u(t) − x_v(t)‖`` between the
liquid states for two inputs ``u``, ``v``, averaged over the trial, grows with the distance
``d(u, v)`` of the inputs; the curve starts at the *noise floor*, the distance for the same
input with its noise redrawn (Poisson spikes and initial potentials). A liquid "separates" when
the curve rises above the floor. Its *memory* is how long the excess of the state distance over the floor lasts after the
two inputs have become the same again (:func:`memory_ms`).

Everything here works on arrays (spike indices and times, sampled states); the experiment that
drives the liquids is :mod:`analysis.experiments.liquids`.
"""

from __future__ import annotations

import numpy as np

from spiking_obs.errors import ConfigError

__all__ = ["mean_rate_hz", "active_fraction", "isi_cv", "state_distance", "separation_curve",
           "memory_ms", "liquid_regime"]


def _window(i, t, n: int, t0: float, t1: float):
    i, t = np.asarray(i, dtype=int), np.asarray(t, dtype=float)
    if i.shape != t.shape:
        raise ConfigError(f"liquid statistics: spike indices {i.shape} and times {t.shape} differ")
    if not t1 > t0:
        raise ConfigError(f"liquid statistics: window ({t0}, {t1}) s is empty")
    sel = (t >= t0) & (t < t1) & (i >= 0) & (i < int(n))
    return i[sel], t[sel]


def mean_rate_hz(i, t, n: int, t0: float, t1: float) -> float:
    """Mean firing rate (Hz) of ``n`` neurons (indices ``0 … n−1``) over ``[t0, t1)`` s."""
    i, _ = _window(i, t, n, t0, t1)
    return float(len(i) / (int(n) * (t1 - t0)))


def active_fraction(i, t, n: int, t0: float, t1: float) -> float:
    """Fraction of the ``n`` neurons that fired at least once in ``[t0, t1)`` s."""
    i, _ = _window(i, t, n, t0, t1)
    return float(len(np.unique(i)) / int(n))


def isi_cv(i, t, n: int, t0: float, t1: float, min_spikes: int = 5) -> float:
    """Median over neurons of the coefficient of variation (s.d. / mean) of the inter-spike
    intervals in ``[t0, t1)`` s, over the neurons with at least ``min_spikes`` spikes (NaN when
    none has). About 1 for Poisson-like firing, near 0 for a clock."""
    i, t = _window(i, t, n, t0, t1)
    order = np.lexsort((t, i))
    i, t = i[order], t[order]
    cvs = []
    for k in np.unique(i):
        tk = t[i == k]
        if len(tk) >= int(min_spikes):
            d = np.diff(tk)
            cvs.append(d.std() / d.mean())
    return float(np.median(cvs)) if cvs else float("nan")


def state_distance(a, b) -> np.ndarray:
    """Euclidean distance between two liquid-state sequences ``(n_samples, n_neurons)``, per
    sample (Maass 2002's ``‖x_u(t) − x_v(t)‖``)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.ndim != 2:
        raise ConfigError(f"state_distance: expected two (n_samples, n_neurons) arrays of one "
                          f"shape, got {a.shape} and {b.shape}")
    return np.linalg.norm(a - b, axis=1)


def separation_curve(pairs: dict) -> dict:
    """Mean state distance per input distance.

    Parameters
    ----------
    pairs : dict
        ``{input distance: [(states_u, states_v), …]}``: the liquid states of each pair of
        trials, over the window in which their inputs differ. Distance ``0`` holds the pairs of
        trials with the same input and redrawn noise (the noise floor).

    Returns
    -------
    dict
        ``distances`` (sorted input distances), ``state_distance`` (mean over the pairs and
        samples, per input distance), ``noise_floor`` (the value at input distance 0, which
        ``pairs`` must hold) and ``separation`` (``state_distance / noise_floor − 1`` at the
        largest input distance: 0 for a liquid that separates nothing; ``inf`` for a floor of
        0 with a curve above it, ``0`` for a silent liquid).
    """
    if 0 not in pairs and 0.0 not in pairs:
        raise ConfigError("separation_curve.pairs: needs the pairs at input distance 0 (same "
                          "input, noise redrawn): they set the noise floor")
    distances = sorted(float(d) for d in pairs)
    curve = np.array([np.mean([state_distance(u, v).mean() for u, v in pairs[d]])
                      for d in sorted(pairs)])
    floor = float(curve[0])
    top = float(curve[-1])
    if floor > 0:
        sep = top / floor - 1.0
    else:
        sep = float("inf") if top > 0 else 0.0
    return {"distances": distances, "state_distance": [float(c) for c in curve],
            "noise_floor": floor, "separation": float(sep)}


def memory_ms(differ, same, dt_ms: float = 10.0) -> float:
    """How long (ms) two trials' states stay apart after their inputs have become the same.

    Parameters
    ----------
    differ : ndarray (n_samples,)
        State distance of two trials (:func:`state_distance`, mean over pairs) from the moment
        their inputs become the same.
    same : ndarray (n_samples,)
        The same for two trials whose inputs were always the same (their noise redrawn).
    dt_ms : float
        Sample period (10 ms).

    Returns
    -------
    float
        The time the excess ``differ − mean(same)`` takes to fall to ``1/e`` of its value at
        the switch (first sample at or below; the whole window if it never falls; 0 if there
        is no excess). A liquid state that is only the 30 ms filter of its input forgets in
        about that filter's time constant plus the membrane's; recurrence that carries the
        input makes it longer.
    """
    differ, same = np.asarray(differ, float), np.asarray(same, float)
    floor = float(np.mean(same))
    excess = differ - floor
    if excess.size == 0 or excess[0] <= 0:
        return 0.0
    below = np.flatnonzero(excess <= excess[0] / np.e)
    return float((below[0] if below.size else differ.size) * float(dt_ms))


def liquid_regime(rate_hz: float, cv: float, separation: float, memory: float,
                  state_tau_ms: float = 30.0) -> str:
    """Our verdict (docs/model.md §3): ``"silent"``; ``"noise-dominated"`` (the state for the
    largest input distance lies less than 20 % above the noise floor); ``"liquid"`` (irregular
    firing, ISI CV > 0.2, and a memory longer than twice the state filter's time constant:
    recurrence carries the input); else ``"rate code"`` (a filtered copy of its input)."""
    if not rate_hz > 0:
        return "silent"
    if not separation > 0.2:
        return "noise-dominated"
    if memory > 2 * state_tau_ms and cv > 0.2:
        return "liquid"
    return "rate code"
