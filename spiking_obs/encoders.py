"""Input encoders: how values and events become spike rates.

Two layers live here:

* **Pure functions** (no Brian2, testable without a simulator): :func:`population_rates` and
  :func:`decode_population` (the population code of eq 12), :func:`grid_rates` (a 2-D position
  grid with a raised rate in the cell holding a point).
* **Handles** on the rows of the substrate's one merged input ``NeuronGroup`` (built by
  :class:`spiking_obs.liquid.SubstrateBuilder`): :class:`PoissonEventInput` (events scheduled
  inside a run), :class:`PopulationCodeInput` (rates following a value that a bridge writes every
  control period), :class:`GridInput` and :class:`AnalogInput` (a value injected as current into a
  liquid's neurons).

The merged input group fires as an inhomogeneous Poisson process::

    rate = rate_base + rate_event * int(t >= event_start and t < event_stop)   (Hz)
    threshold: rand() < rate * dt

``rate_base`` is written from Python (population codes, grids, baselines) and ``rate_event`` /
``event_start`` / ``event_stop`` schedule one event window per neuron inside one ``run()``, at no
cost between events: no network operation, no short runs.

Eq 12 (population code)
-----------------------
For an input ``I`` normalised to [0, 1] and a neuron with tuning value ``T``::

    v = max(0, N(100 - dev * |I - T|, sigma^2 = 2))   Hz

``dev`` is not given by the paper. We choose **dev = 200 Hz** (per unit of the normalised input):
the rate falls linearly from 100 Hz at the preferred value to 0 Hz half a range away, so with ten
neurons (tuning spacing 1/9) about nine neurons carry graded information about any value and the
code is smooth enough for the feedforward forward model of the state-estimation pathway.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from brian2 import Hz, amp, nA, second

from .config import check_int, check_number, check_quantity
from .errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from .liquid import Substrate

__all__ = [
    "DEFAULT_DEV",
    "PEAK_RATE",
    "population_rates",
    "decode_population",
    "default_tunings",
    "grid_rates",
]

#: Default selectivity of eq 12, Hz per unit of normalised input (rate is 0 at |I - T| >= 0.5).
DEFAULT_DEV = 200.0
#: Peak rate of eq 12 (Hz).
PEAK_RATE = 100.0


# --------------------------------------------------------------------------------------------
# Pure population code (eq 12)
# --------------------------------------------------------------------------------------------

def default_tunings(n_per_dim: int) -> np.ndarray:
    """Tuning values evenly spaced over [0, 1] (both ends included), shape ``(n_per_dim,)``."""
    n = check_int("population_rates", "n_per_dim", n_per_dim, minimum=1)
    return np.linspace(0.0, 1.0, n) if n > 1 else np.array([0.5])


def _check_tunings(tunings, n_per_dim: int, who: str) -> np.ndarray:
    if tunings is None:
        return default_tunings(n_per_dim)
    t = np.asarray(tunings, dtype=float)
    if t.shape != (n_per_dim,):
        raise ConfigError(f"{who}.tunings: expected shape ({n_per_dim},), got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ConfigError(f"{who}.tunings: must be finite, got {t!r}")
    return t


def population_rates(values, n_per_dim: int = 10, dev: float = DEFAULT_DEV,
                     noise_sd: float = np.sqrt(2.0), rng: np.random.Generator | None = None,
                     tunings=None) -> np.ndarray:
    """Firing rates (Hz) of the eq-12 population code for normalised ``values``.

    Parameters
    ----------
    values : array_like, shape (..., D)
        The encoded values, each already normalised to [0, 1]. A scalar or 1-D array is read as
        ``D`` = its length (a scalar as ``D = 1``).
    n_per_dim : int
        Neurons per dimension (the paper uses 10).
    dev : float
        Selectivity in Hz per unit of normalised input: ``rate = 100 - dev * |I - T|``.
        Default :data:`DEFAULT_DEV` = 200 Hz (zero rate half a range from the preferred value).
    noise_sd : float
        Standard deviation (Hz) of the Gaussian noise of eq 12 (variance 2 → sqrt(2)); applied
        only if ``rng`` is given.
    rng : numpy.random.Generator, optional
        Source of the noise; ``None`` gives the noise-free mean rates.
    tunings : array_like, shape (n_per_dim,), optional
        Preferred values ``T_j``; default evenly spaced over [0, 1].

    Returns
    -------
    numpy.ndarray, shape (..., D * n_per_dim)
        Rates in Hz (floats, >= 0); dimension ``d``'s neurons are columns
        ``d * n_per_dim ... (d + 1) * n_per_dim - 1``.

    Raises
    ------
    ConfigError
        A value outside [0, 1] or NaN, a non-positive ``dev``, negative ``noise_sd``, bad tunings.

    Examples
    --------
    >>> r = population_rates([0.0, 1.0], n_per_dim=3)
    >>> r.round(1).tolist()
    [100.0, 0.0, 0.0, 0.0, 0.0, 100.0]
    """
    n = check_int("population_rates", "n_per_dim", n_per_dim, minimum=1)
    dev = check_number("population_rates", "dev", dev, low=0.0, low_open=True)
    noise_sd = check_number("population_rates", "noise_sd", noise_sd, low=0.0)
    t = _check_tunings(tunings, n, "population_rates")
    v = np.asarray(values, dtype=float)
    if v.ndim == 0:
        v = v[None]
    if v.shape[-1] == 0:
        raise ConfigError("population_rates.values: need at least one dimension, got shape "
                          f"{v.shape}")
    if np.any(~np.isfinite(v)) or np.any((v < 0.0) | (v > 1.0)):
        bad = v[~np.isfinite(v) | (v < 0) | (v > 1)]
        raise ConfigError("population_rates.values: must be finite and normalised to [0, 1], got "
                          f"{bad.ravel()[:5]!r}")
    mean = PEAK_RATE - dev * np.abs(v[..., :, None] - t)           # (..., D, n)
    if rng is not None and noise_sd > 0:
        mean = mean + rng.normal(0.0, noise_sd, size=mean.shape)
    rates = np.maximum(mean, 0.0)
    return rates.reshape(*v.shape[:-1], v.shape[-1] * n)


def decode_population(rates, n_per_dim: int = 10, tunings=None, dev: float = DEFAULT_DEV,
                      resolution: int = 1001) -> np.ndarray:
    """Decode eq-12 rates back into normalised values (template matching).

    For each dimension the value ``I`` in [0, 1] whose noise-free rate profile
    ``max(0, 100 - dev |I - T|)`` is closest (least squares) to the observed rates is returned,
    refined by a parabola through the three best grid points. Unlike a rate-weighted mean of the
    tunings it is unbiased near the ends of the range, where the profile is cut off.

    Parameters
    ----------
    rates : array_like, shape (..., D * n_per_dim)
        Rates in Hz (or spike counts scaled to Hz).
    n_per_dim : int
        Neurons per dimension.
    tunings : array_like, shape (n_per_dim,), optional
        Preferred values used to encode; default evenly spaced over [0, 1].
    dev : float
        The selectivity used to encode (Hz per unit input).
    resolution : int
        Number of grid points over [0, 1] searched before refinement.

    Returns
    -------
    numpy.ndarray, shape (..., D)
        Decoded values in [0, 1].
    """
    n = check_int("decode_population", "n_per_dim", n_per_dim, minimum=1)
    dev = check_number("decode_population", "dev", dev, low=0.0, low_open=True)
    res = check_int("decode_population", "resolution", resolution, minimum=3)
    t = _check_tunings(tunings, n, "decode_population")
    r = np.asarray(rates, dtype=float)
    if r.ndim == 0 or r.shape[-1] % n:
        raise ConfigError(f"decode_population.rates: last axis must be a multiple of n_per_dim={n},"
                          f" got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ConfigError("decode_population.rates: must be finite")
    lead = r.shape[:-1]
    d = r.shape[-1] // n
    obs = r.reshape(-1, n)                                            # (M, n)
    grid = np.linspace(0.0, 1.0, res)
    templates = np.maximum(PEAK_RATE - dev * np.abs(grid[:, None] - t), 0.0)   # (G, n)
    # ||o - T_g||^2 = ||o||^2 - 2 o.T_g + ||T_g||^2 ; the first term does not depend on g.
    sse = -2.0 * obs @ templates.T + np.sum(templates ** 2, axis=1)           # (M, G)
    best = np.argmin(sse, axis=1)
    k = np.clip(best, 1, res - 2)
    rows = np.arange(len(best))
    y0, y1, y2 = sse[rows, k - 1], sse[rows, k], sse[rows, k + 1]
    denom = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(denom > 0, 0.5 * (y0 - y2) / denom, 0.0)
    interior = (best > 0) & (best < res - 1)
    est = grid[best] + np.where(interior, np.clip(shift, -1, 1), 0.0) * (grid[1] - grid[0])
    return np.clip(est, 0.0, 1.0).reshape(*lead, d)


def grid_rates(point, shape: tuple[int, int] = (5, 5),
               bounds: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 1.0), (0.0, 1.0)),
               rate_in: float = 100.0, rate_out: float = 2.0) -> np.ndarray:
    """Rates (Hz) of a 2-D position grid: ``rate_in`` in the cell holding ``point``.

    Parameters
    ----------
    point : (float, float) or None
        The point (x, y) in the units of ``bounds``; ``None`` → every cell at ``rate_out``.
        A point outside the bounds is clipped to the nearest edge cell.
    shape : (int, int)
        Cells along x and y (5 × 5 for the dorsal stream).
    bounds : ((xmin, xmax), (ymin, ymax))
        The tiled region (e.g. the workspace in metres).
    rate_in, rate_out : float
        Rates (Hz) of the occupied cell and of every other cell.

    Returns
    -------
    numpy.ndarray, shape (shape[0] * shape[1],)
        Cell ``(ix, iy)`` is element ``ix * shape[1] + iy``.
    """
    nx = check_int("grid_rates", "shape[0]", shape[0])
    ny = check_int("grid_rates", "shape[1]", shape[1])
    rates = np.full(nx * ny, float(rate_out))
    if point is None:
        return rates
    p = np.asarray(point, dtype=float)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ConfigError(f"grid_rates.point: expected two finite coordinates, got {point!r}")
    (x0, x1), (y0, y1) = bounds
    if not (x1 > x0 and y1 > y0):
        raise ConfigError(f"grid_rates.bounds: need xmin < xmax and ymin < ymax, got {bounds!r}")
    ix = int(np.clip(np.floor((p[0] - x0) / (x1 - x0) * nx), 0, nx - 1))
    iy = int(np.clip(np.floor((p[1] - y0) / (y1 - y0) * ny), 0, ny - 1))
    rates[ix * ny + iy] = float(rate_in)
    return rates
