"""Small helpers shared by the plotting modules: axes creation, unit conversion, axis labels.

Plot functions in :mod:`analysis` take arrays (or a Brian2 monitor), ``ax=None`` and ``**kwds``
passed on to matplotlib, and return the Axes; these helpers keep that convention uniform.
"""

from __future__ import annotations

import numpy as np
from brian2 import DimensionMismatchError, Quantity, Unit, ms

from spiking_obs.errors import ConfigError

__all__ = ["get_axes", "time_label", "to_unit", "merged"]


def get_axes(ax=None):
    """``ax`` itself, or the Axes of a new figure when ``ax`` is None."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def time_label(unit=ms, what: str = "Time") -> str:
    """Axis label naming the unit, e.g. ``"Time (ms)"``."""
    return f"{what} ({unit})"


def to_unit(values, unit=ms, name: str = "times") -> np.ndarray:
    """Express a Brian2 quantity (or a list of them) as a float array in ``unit``.

    Raises
    ------
    ConfigError
        ``values`` is unitless or of another dimension than ``unit``; ``unit`` is not a Brian2 unit.
    """
    if not isinstance(unit, (Unit, Quantity)):
        raise ConfigError(f"time_unit: expected a Brian2 unit such as ms, got {unit!r}")
    q = values
    if not isinstance(q, Quantity):
        try:
            q = Quantity(values)
        except (DimensionMismatchError, TypeError, ValueError) as err:
            raise ConfigError(f"{name}: expected a quantity in {unit}, got {values!r} ({err})"
                              ) from None
    if not q.has_same_dimensions(unit):
        raise ConfigError(f"{name}: expected a quantity in {unit} ({unit.dim}), got {values!r}")
    return np.asarray(q / unit, dtype=float)


def merged(defaults: dict, kwds: dict) -> dict:
    """``defaults`` updated by the caller's ``kwds`` (the caller wins)."""
    return {**defaults, **kwds}
