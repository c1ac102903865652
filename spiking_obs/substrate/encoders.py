"""Input encoders: how values and events become spike rates.

Two layers live here:

* **Pure functions** (no Brian2, testable without a simulator): :func:`population_rates` and
  :func:`decode_population` (the population code of eq 12), :func:`grid_rates` (a 2-D position
  grid with a raised rate in the cell holding a point).
* **Handles** on the rows of the substrate's one merged input ``NeuronGroup`` (built by
  :class:`spiking_obs.substrate.liquid.SubstrateBuilder`): :class:`PoissonEventInput` (events scheduled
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

from dataclasses import dataclass

import numpy as np
from brian2 import Hz, second

from spiking_obs.config import (check_array, check_int, check_number, check_quantity, check_sequence)
from spiking_obs.config import integer, number, quantity, validate_fields
from spiking_obs.errors import ConfigError
from spiking_obs.ranges import IndexRange

__all__ = ["DEFAULT_DEV", "PEAK_RATE", "population_rates", "decode_population", "default_tunings",
           "grid_rates", "INPUT_EQUATIONS", "INPUT_THRESHOLD", "PoissonEventConfig",
           "PopulationCodeConfig", "GridInputConfig", "PoissonEventInput", "PopulationCodeInput",
           "GridInput", "AnalogInput"]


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
    return check_array(who, "tunings", tunings, (n_per_dim,))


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
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise ConfigError(f"population_rates.rng: expected a numpy Generator or None (noise-free "
                          f"rates), got {rng!r}")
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

    Raises
    ------
    ConfigError
        Rates of the wrong shape, negative or non-finite, or a dimension whose rates are all zero
        (silence says nothing about the value: every value would fit equally badly).
    """
    n = check_int("decode_population", "n_per_dim", n_per_dim, minimum=1)
    dev = check_number("decode_population", "dev", dev, low=0.0, low_open=True)
    res = check_int("decode_population", "resolution", resolution, minimum=3)
    t = _check_tunings(tunings, n, "decode_population")
    r = np.asarray(rates, dtype=float)
    if r.ndim == 0 or r.shape[-1] % n:
        raise ConfigError(f"decode_population.rates: last axis must be a multiple of n_per_dim={n},"
                          f" got shape {r.shape}")
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ConfigError("decode_population.rates: must be finite and >= 0 Hz, got "
                          f"{r[~np.isfinite(r) | (r < 0)].ravel()[:5]!r}")
    lead = r.shape[:-1]
    d = r.shape[-1] // n
    obs = r.reshape(-1, n)                                            # (M, n)
    silent = ~np.any(obs > 0, axis=1)
    if np.any(silent):
        first = int(np.flatnonzero(silent)[0])
        raise ConfigError(f"decode_population.rates: dimension {first % d} of sample {first // d} "
                          f"is silent (all {n} rates 0 Hz); a value can only be decoded from at "
                          "least one rate > 0 Hz per dimension")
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


# --------------------------------------------------------------------------------------------
# The merged Brian2 input group and handles on its rows
# --------------------------------------------------------------------------------------------

INPUT_EQUATIONS = """
rate_base : Hz
rate_event : Hz
event_start : second
event_stop : second
rate = rate_base + rate_event * int(t >= event_start and t < event_stop) : Hz
"""
INPUT_THRESHOLD = "rand() < rate * dt"


@dataclass(frozen=True)
class PoissonEventConfig:
    """Poisson event sources: ``rate_on`` while their event is on, ``rate_off`` otherwise.

    Attributes
    ----------
    rate_on : Quantity (Hz)
        Rate during an event (100 Hz; docs/model.md §3: the paper's "above 80 Hz"). Must keep ``rate * dt < 1``.
    rate_off : Quantity (Hz)
        Baseline rate (2 Hz).
    """

    rate_on: object = quantity(100 * Hz, Hz, nonnegative=True)
    rate_off: object = quantity(2 * Hz, Hz, nonnegative=True)

    def __post_init__(self):
        validate_fields(self)


@dataclass(frozen=True)
class PopulationCodeConfig:
    """An eq-12 population code input in the network.

    Attributes
    ----------
    n_dims : int
        Number of encoded dimensions (2 for x, y or the two joint angles).
    n_per_dim : int
        Neurons per dimension (10).
    dev : float
        Selectivity (Hz per unit normalised input), :data:`DEFAULT_DEV`.
    noise_sd : float
        Hz; eq 12's s.d. sqrt(2), redrawn at every :meth:`PopulationCodeInput.set_values`.
        0 gives the mean rates.
    tunings : tuple of float, optional
        Preferred values; default evenly spaced over [0, 1].
    """

    n_dims: int = integer(2, minimum=1)
    n_per_dim: int = integer(10, minimum=1)
    dev: float = number(DEFAULT_DEV, low=0.0, low_open=True)
    noise_sd: float = number(float(np.sqrt(2.0)), low=0.0)
    tunings: tuple | None = None

    def __post_init__(self):
        validate_fields(self)
        if self.tunings is not None:
            t = _check_tunings(self.tunings, self.n_per_dim, "PopulationCodeConfig")
            object.__setattr__(self, "tunings", tuple(float(x) for x in t))

    @property
    def size(self) -> int:
        """Number of neurons, ``n_dims * n_per_dim``."""
        return self.n_dims * self.n_per_dim


@dataclass(frozen=True)
class GridInputConfig:
    """A 2-D grid of cells tiling a region; the cell holding a point fires at ``rate_in``.

    Attributes
    ----------
    shape : (int, int)
        Cells along x and y (5 × 5).
    bounds : ((float, float), (float, float))
        Tiled region ``((xmin, xmax), (ymin, ymax))`` in the point's units (default the arm's
        workspace, metres: [-2, 2]²).
    rate_in, rate_out : Quantity (Hz)
        Occupied cell (100 Hz) and every other cell (2 Hz).
    """

    shape: tuple = (5, 5)
    bounds: tuple = ((-2.0, 2.0), (-2.0, 2.0))
    rate_in: object = quantity(100 * Hz, Hz, nonnegative=True)
    rate_out: object = quantity(2 * Hz, Hz, nonnegative=True)

    def __post_init__(self):
        validate_fields(self)
        check_sequence(self, "shape", self.shape, 2)
        check_int(self, "shape[0]", self.shape[0])
        check_int(self, "shape[1]", self.shape[1])
        try:
            (x0, x1), (y0, y1) = self.bounds
            ok = float(x1) > float(x0) and float(y1) > float(y0)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ConfigError("GridInputConfig.bounds: expected ((xmin, xmax), (ymin, ymax)) with "
                              f"min < max, got {self.bounds!r}")

    @property
    def size(self) -> int:
        """Number of cells (= neurons)."""
        return int(self.shape[0]) * int(self.shape[1])


class _InputRows(IndexRange):
    """Rows ``[start, stop)`` of the merged input group."""

    def __init__(self, name: str, group, start: int, stop: int, config, rng):
        self.name = name
        self.group = group
        self.start = start
        self.stop = stop
        self.config = config
        self.rng = rng

    def _write_rates(self, rates, rows=None) -> None:
        """Write ``rate_base`` (Hz) of ``rows`` (default: all of this input's) into the group's
        own array: a ``VariableView`` write costs ~0.2 ms, this one a few µs (the bridge writes
        every control period)."""
        self.group.variables["rate_base"].get_value()[self.slice if rows is None else rows] = rates

    def _rows(self, which) -> np.ndarray:
        if which is None:
            return self.indices
        w = np.atleast_1d(np.asarray(which, dtype=int))
        if np.any((w < 0) | (w >= self.size)):
            raise ConfigError(f"{type(self).__name__}({self.name}).which: indices must lie in "
                              f"[0, {self.size}), got {w!r}")
        return self.start + w

    def set_rates(self, rates, which=None) -> None:
        """Write the baseline rates (Hz floats or a Quantity), all rows or local ``which``."""
        r = np.asarray(rates / Hz if hasattr(rates, "dim") else rates, dtype=float)
        if not np.all(np.isfinite(r)) or np.any(r < 0):
            raise ConfigError(f"{type(self).__name__}({self.name}).rates: must be finite and >= 0")
        self._write_rates(r, self._rows(which))

    def rates(self) -> np.ndarray:
        """Current baseline rates (Hz)."""
        return np.asarray(self.group.rate_base_[self.start:self.stop])

    def spikes(self, monitor) -> tuple[np.ndarray, object]:
        """This input's spikes from a ``SpikeMonitor`` on the merged input group: (local i, t)."""
        gi = np.asarray(monitor.i[:])
        sel = (gi >= self.start) & (gi < self.stop)
        return gi[sel] - self.start, monitor.t[sel]


class PoissonEventInput(_InputRows):
    """Poisson event neurons: ``rate_on`` inside their event window, ``rate_off`` outside.

    The window is checked by the group's threshold against the network time ``t`` (absolute, as
    after ``store()``/``restore()``), so events are scheduled inside one ``run()``.
    """

    def __init__(self, name, group, start, stop, config: PoissonEventConfig, rng):
        super().__init__(name, group, start, stop, config, rng)
        group.rate_base_[start:stop] = float(config.rate_off / Hz)
        group.rate_event_[start:stop] = float((config.rate_on - config.rate_off) / Hz)

    def set_event(self, start, stop, which=None) -> None:
        """Open the event window ``[start, stop)`` (absolute network times) for all neurons or
        the local indices ``which``."""
        check_quantity(f"PoissonEventInput({self.name})", "start", start, second)
        check_quantity(f"PoissonEventInput({self.name})", "stop", stop, second)
        if np.any(np.asarray(stop - start) < 0):
            raise ConfigError(f"PoissonEventInput({self.name}).stop: must be >= start={start!r}, "
                              f"got {stop!r}")
        rows = self._rows(which)
        self.group.event_start_[rows] = np.asarray(start / second, dtype=float)
        self.group.event_stop_[rows] = np.asarray(stop / second, dtype=float)

    def clear_events(self) -> None:
        """Close every event window (baseline only)."""
        self.group.event_start_[self.start:self.stop] = 0.0
        self.group.event_stop_[self.start:self.stop] = 0.0


class PopulationCodeInput(_InputRows):
    """Neurons firing at the eq-12 rates of a value that changes during a run.

    Call :meth:`set_values` (e.g. from the arm bridge's network operation every 10 ms); it writes
    the rates into the group's ``rate_base`` rows ``[start, stop)``. The noise of eq 12 is redrawn
    at each call from the handle's own generator.
    """

    def __init__(self, name, group, start, stop, config: PopulationCodeConfig, rng):
        super().__init__(name, group, start, stop, config, rng)
        group.rate_base_[start:stop] = 0.0

    def rates_for(self, values) -> np.ndarray:
        """The rates (Hz) :meth:`set_values` would write, for normalised ``values`` (n_dims,)."""
        c = self.config
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != (c.n_dims,):
            raise ConfigError(f"PopulationCodeInput({self.name}).values: expected {c.n_dims} "
                              f"values, got shape {np.shape(values)}")
        return population_rates(v, c.n_per_dim, c.dev, c.noise_sd,
                                self.rng if c.noise_sd > 0 else None, c.tunings)

    def set_values(self, values) -> np.ndarray:
        """Encode normalised ``values`` (shape (n_dims,), each in [0, 1]); returns the rates."""
        r = self.rates_for(values)
        self._write_rates(r)
        return r


class GridInput(_InputRows):
    """A 2-D position grid in the network: :meth:`set_point` raises the rate of one cell."""

    def __init__(self, name, group, start, stop, config: GridInputConfig, rng):
        super().__init__(name, group, start, stop, config, rng)
        group.rate_base_[start:stop] = float(config.rate_out / Hz)

    def rates_for(self, point) -> np.ndarray:
        """The rates (Hz) :meth:`set_point` would write for ``point`` (writes nothing)."""
        c = self.config
        return grid_rates(point, c.shape, c.bounds, float(c.rate_in / Hz), float(c.rate_out / Hz))

    def set_point(self, point) -> np.ndarray:
        """Raise the cell holding ``point`` (or none for ``None``); returns the rates (Hz)."""
        r = self.rates_for(point)
        self._write_rates(r)
        return r


class AnalogInput:
    """An analog value injected as current into some neurons of one liquid.

    Neuron ``k`` of ``targets`` (local indices of the liquid) receives ``gains[k] · value``
    (amperes) through the neuron variable ``I_ext``. Several analog inputs into one liquid add up.
    Call :meth:`set_value` at any time during a run (e.g. from a network operation).
    """

    def __init__(self, name: str, neurons, liquid, targets: np.ndarray, gains: np.ndarray):
        self.name = name
        self.neurons = neurons
        self.liquid = liquid
        self.targets = np.asarray(targets, dtype=int)
        self.gains = np.asarray(gains, dtype=float)
        self.value = 0.0
        self._siblings: list[AnalogInput] = [self]

    @property
    def gain_vector(self) -> np.ndarray:
        """Gain (A per unit value) of every neuron of the liquid, 0 where not targeted."""
        g = np.zeros(self.liquid.size)
        g[self.targets] = self.gains
        return g

    def set_value(self, value: float) -> None:
        """Set the injected value (a finite float; units are those the gain is given per)."""
        v = float(value)
        if not np.isfinite(v):
            raise ConfigError(f"AnalogInput({self.name}).value: must be finite, got {value!r}")
        self.value = v
        total = sum(s.gain_vector * s.value for s in self._siblings)
        self.neurons.I_ext_[self.liquid.start:self.liquid.stop] = total
