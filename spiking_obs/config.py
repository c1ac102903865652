"""Validation helpers shared by every configuration dataclass.

Configurations are frozen dataclasses whose ``__post_init__`` calls these helpers, so a bad value
fails where it is written, with a message of the form
``LiquidConfig.tau_mem: expected a time (second), got 5. mV``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np
from brian2 import Quantity, get_dimensions, second
from brian2.units.fundamentalunits import DIMENSIONLESS

from .errors import ConfigError

__all__ = [
    "check_quantity",
    "check_number",
    "check_probability",
    "check_int",
    "check_choice",
    "check_delay",
    "config_from_dict",
    "field_name",
    "quantity_field",
]

T = TypeVar("T")


def quantity_field(value):
    """A dataclass field defaulting to ``value``, a Brian2 quantity.

    Quantities are numpy arrays underneath (mutable, unhashable), so dataclasses refuse them as
    plain defaults; a default factory returning the same value is the usual way round.
    """
    return dataclasses.field(default_factory=lambda: value)


def field_name(owner: Any, field: str) -> str:
    """``"ClassName.field"`` for ``owner`` an instance, a class or a plain string."""
    if isinstance(owner, str):
        return f"{owner}.{field}"
    cls = owner if isinstance(owner, type) else type(owner)
    return f"{cls.__name__}.{field}"


# Names for the dimensions used in our configs, for error messages.
_KINDS = {"s": "time", "V": "voltage", "A": "current", "Hz": "rate", "1/s": "rate",
          "s^-1": "rate", "m^2 kg s^-3 A^-2": "resistance", "m": "length", "1": "plain number"}


def _unit_name(unit) -> str:
    return str(unit).replace("1. ", "") if isinstance(unit, Quantity) else str(unit)


def _show(value) -> str:
    """``5. mV`` rather than ``5. * mvolt``; plain repr for everything else."""
    if isinstance(value, Quantity):
        return str(value)
    return repr(value)


def _finite(x: Any) -> bool:
    arr = np.asarray(x, dtype=float)
    return bool(np.all(np.isfinite(arr)))


def check_quantity(owner, field: str, value, unit, *, positive: bool = False,
                   nonnegative: bool = False) -> Quantity:
    """Check that ``value`` has the dimensions of ``unit`` (a Brian2 unit), is finite and in range.

    Raises
    ------
    ConfigError
        Naming the field, the value and the expected dimension/range.
    """
    name = field_name(owner, field)
    expected = get_dimensions(unit)
    got = get_dimensions(value) if isinstance(value, Quantity) else DIMENSIONLESS
    if got != expected:
        kind = _KINDS.get(str(expected), "quantity")
        raise ConfigError(f"{name}: expected a {kind} (in {_unit_name(unit)}), got {_show(value)}")
    if not _finite(value):
        raise ConfigError(f"{name}: must be finite, got {_show(value)}")
    arr = np.asarray(value / unit, dtype=float)
    if positive and np.any(arr <= 0):
        raise ConfigError(f"{name}: must be > 0, got {_show(value)}")
    if nonnegative and np.any(arr < 0):
        raise ConfigError(f"{name}: must be >= 0, got {_show(value)}")
    return value


def check_number(owner, field: str, value, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False) -> float:
    """Check a plain (dimensionless, finite) number lies in ``[low, high]`` (open ends optional)."""
    name = field_name(owner, field)
    if isinstance(value, Quantity) and get_dimensions(value) != DIMENSIONLESS:
        raise ConfigError(f"{name}: expected a plain number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{name}: must be finite, got {value!r}")
    lo_bad = low is not None and (x <= low if low_open else x < low)
    hi_bad = high is not None and (x >= high if high_open else x > high)
    if lo_bad or hi_bad:
        lo = "" if low is None else ("(" if low_open else "[") + f"{low}"
        hi = "" if high is None else f"{high}" + (")" if high_open else "]")
        lo = lo or "(-inf"
        hi = hi or "inf)"
        raise ConfigError(f"{name}: must lie in {lo}, {hi}, got {value!r}")
    return x


def check_probability(owner, field: str, value) -> float:
    """A probability in [0, 1]."""
    return check_number(owner, field, value, low=0.0, high=1.0)


def check_int(owner, field: str, value, *, minimum: int | None = 1,
              maximum: int | None = None) -> int:
    """An integer (bool rejected) in ``[minimum, maximum]``."""
    name = field_name(owner, field)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name}: expected an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{name}: must be >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{name}: must be <= {maximum}, got {value!r}")
    return int(value)


def check_choice(owner, field: str, value, choices) -> Any:
    """``value`` must be one of ``choices``."""
    if value not in choices:
        raise ConfigError(f"{field_name(owner, field)}: expected one of {sorted(choices)!r}, "
                          f"got {value!r}")
    return value


def check_delay(owner, field: str, value, dt) -> Quantity:
    """A non-negative time that is a whole multiple of the simulation step ``dt``."""
    check_quantity(owner, field, value, second, nonnegative=True)
    steps = np.asarray(value / dt, dtype=float)
    if np.any(np.abs(steps - np.round(steps)) > 1e-6):
        raise ConfigError(f"{field_name(owner, field)}: must be a multiple of dt={dt!r}, "
                          f"got {value!r}")
    return value


def config_from_dict(cls: type[T], mapping: Mapping[str, Any]) -> T:
    """Build the dataclass ``cls`` from ``mapping``; an unknown key is a :class:`ConfigError`.

    Nested dataclass fields accept nested mappings.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(mapping) - set(fields))
    if unknown:
        raise ConfigError(f"{cls.__name__}: unknown key(s) {unknown}; accepted keys are "
                          f"{sorted(fields)}")
    kwargs = {}
    for key, val in mapping.items():
        ftype = fields[key].type
        target = ftype if isinstance(ftype, type) else None
        if isinstance(val, Mapping) and target is not None and dataclasses.is_dataclass(target):
            val = config_from_dict(target, val)
        kwargs[key] = val
    return cls(**kwargs)
