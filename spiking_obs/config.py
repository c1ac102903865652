"""Validation helpers shared by every configuration dataclass.

Configurations are frozen dataclasses whose ``__post_init__`` calls these helpers, so a bad value
fails where it is written, with a message of the form
``LiquidConfig.tau_mem: expected a time (second), got 5. mV``.

A field can declare its check once, where it is defined (as nengo's ``NumberParam(low=…)``
does), and ``__post_init__`` then calls :func:`validate_fields`::

    @dataclass(frozen=True)
    class PlannerConfig:
        copies: int = integer(32)                   # >= 1
        window: float = number(0.8, low=0, low_open=True)
        rate: float = number(1.0, low=0)

        def __post_init__(self):
            validate_fields(self)                   # then any check across fields
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np
from brian2 import Quantity, get_dimensions, second
from brian2.units.fundamentalunits import DIMENSIONLESS

from spiking_obs.errors import ConfigError

__all__ = ["check_quantity", "check_number", "check_probability", "check_int", "check_choice",
           "check_delay", "check_sequence", "check_array", "check_instance", "config_from_dict",
           "field_name", "number", "integer", "choice", "declared", "quantity", "probability",
           "nested", "validate_fields"]

T = TypeVar("T")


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
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return False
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
    if got != expected or isinstance(value, (bool, np.bool_, str)):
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


def _interval(low, high, low_open: bool, high_open: bool) -> str:
    lo = "(-inf" if low is None else ("(" if low_open else "[") + f"{low}"
    hi = "inf)" if high is None else f"{high}" + (")" if high_open else "]")
    return f"{lo}, {hi}"


def check_number(owner, field: str, value, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False) -> float:
    """Check a plain (dimensionless, finite) number lies in ``[low, high]`` (open ends optional).

    Accepted: Python and NumPy ints and floats, and dimensionless 0-d Brian2 quantities. Refused,
    with the interval in the message: bools (``True`` is not a rate), strings (``"0.9"``), arrays,
    NaN and infinities.
    """
    name = field_name(owner, field)
    interval = _interval(low, high, low_open, high_open)
    if isinstance(value, Quantity):
        if get_dimensions(value) != DIMENSIONLESS or np.ndim(value) != 0:
            raise ConfigError(f"{name}: expected a plain number in {interval}, got {_show(value)}")
        value = float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()                       # a 0-d numeric array is a number
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                       np.floating)):
        raise ConfigError(f"{name}: expected a number in {interval}, got {value!r} "
                          f"({type(value).__name__})")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{name}: must be a finite number in {interval}, got {value!r}")
    lo_bad = low is not None and (x <= low if low_open else x < low)
    hi_bad = high is not None and (x >= high if high_open else x > high)
    if lo_bad or hi_bad:
        raise ConfigError(f"{name}: must lie in {interval}, got {value!r}")
    return x


def check_probability(owner, field: str, value) -> float:
    """A probability in [0, 1]."""
    return check_number(owner, field, value, low=0.0, high=1.0)


def check_int(owner, field: str, value, *, minimum: int | None = 1,
              maximum: int | None = None) -> int:
    """An integer (bool rejected) in ``[minimum, maximum]``."""
    name = field_name(owner, field)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        span = f" in [{'-inf' if minimum is None else minimum}, " \
               f"{'inf' if maximum is None else maximum}]"
        raise ConfigError(f"{name}: expected an integer{span}, got {value!r} "
                          f"({type(value).__name__})")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{name}: must be >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{name}: must be <= {maximum}, got {value!r}")
    return int(value)


def check_choice(owner, field: str, value, choices) -> Any:
    """``value`` must be one of ``choices``."""
    try:
        known = value in choices
    except Exception:  # noqa: BLE001 - unhashable, or a quantity compared with a plain value
        known = False
    if not known:
        raise ConfigError(f"{field_name(owner, field)}: expected one of "
                          f"{sorted(map(str, choices))!r}, got {value!r}")
    return value


def check_sequence(owner, field: str, value, length: int | None = None) -> tuple:
    """``value`` as a tuple: a list, tuple or array (not a string or a mapping), of ``length``."""
    name = field_name(owner, field)
    if isinstance(value, (str, bytes, Mapping, Quantity)) or not hasattr(value, "__iter__"):
        raise ConfigError(f"{name}: expected a sequence{'' if length is None else f' of {length}'}"
                          f" values, got {value!r}")
    out = tuple(value)
    if length is not None and len(out) != length:
        raise ConfigError(f"{name}: expected {length} values, got {len(out)}: {value!r}")
    return out


def check_array(owner, field: str, value, shape: tuple | None = None) -> np.ndarray:
    """``value`` as a finite float array (of ``shape``, if given; ``-1`` matches any length)."""
    name = field_name(owner, field)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected an array of numbers, got {value!r}") from None
    if isinstance(value, Quantity) and get_dimensions(value) != DIMENSIONLESS:
        raise ConfigError(f"{name}: expected plain numbers, got {_show(value)}")
    if shape is not None and (arr.ndim != len(shape) or any(
            want not in (-1, got) for want, got in zip(shape, arr.shape))):
        raise ConfigError(f"{name}: expected shape {shape}, got shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: must be finite, got {value!r}")
    return arr


def check_instance(owner, field: str, value, cls: type) -> Any:
    """``value`` must be a ``cls`` (a nested configuration)."""
    if not isinstance(value, cls):
        article = "an" if cls.__name__[0] in "AEIOU" else "a"
        raise ConfigError(f"{field_name(owner, field)}: expected {article} {cls.__name__}, got "
                          f"{value!r}")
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
        target = ftype if isinstance(ftype, type) else _nested_class(fields[key])
        if isinstance(val, Mapping) and target is not None and dataclasses.is_dataclass(target):
            val = config_from_dict(target, val)
        kwargs[key] = val
    return cls(**kwargs)


def _nested_class(f: dataclasses.Field) -> type | None:
    """The class a :func:`nested` field holds (its annotation may be a string)."""
    check, kwargs = f.metadata.get("check", (None, {}))
    return kwargs.get("cls") if check is check_instance else None


# --------------------------------------------------------------------------- declared fields
def declared(default, check, **kwargs):
    """A dataclass field with ``default`` whose value :func:`validate_fields` passes through
    ``check(owner, name, value, **kwargs)`` (one of the ``check_*`` helpers).

    A Brian2 quantity is a numpy array underneath (mutable, unhashable), so dataclasses refuse it
    as a plain default: it becomes a default factory returning the same value."""
    meta = {"check": (check, kwargs)}
    if isinstance(default, (list, dict, set, Quantity)):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def number(default: float | None, *, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False, optional: bool = False):
    """A plain-number field in ``[low, high]`` (:func:`check_number`); ``optional``: ``None``
    is accepted too."""
    return declared(default, _optional(check_number) if optional else check_number, low=low,
                    high=high, low_open=low_open, high_open=high_open)


def integer(default: int, *, minimum: int | None = 1, maximum: int | None = None):
    """An integer field in ``[minimum, maximum]`` (:func:`check_int`)."""
    return declared(default, check_int, minimum=minimum, maximum=maximum)


def choice(default, choices):
    """A field that must be one of ``choices`` (:func:`check_choice`)."""
    return declared(default, check_choice, choices=tuple(choices))


def _optional(check):
    def optional(owner, name, value, **kwargs):
        return None if value is None else check(owner, name, value, **kwargs)
    return optional


def quantity(default, unit, *, positive: bool = False, nonnegative: bool = False,
             optional: bool = False):
    """A Brian2-quantity field with the dimensions of ``unit`` (:func:`check_quantity`);
    ``optional``: ``None`` is accepted too."""
    return declared(default, _optional(check_quantity) if optional else check_quantity,
                    unit=unit, positive=positive, nonnegative=nonnegative)


def probability(default: float):
    """A probability field in [0, 1] (:func:`check_probability`)."""
    return declared(default, check_probability)


def nested(cls: type, factory=None):
    """A field holding a ``cls`` (a nested configuration; default ``factory()``, or ``cls()``),
    checked by :func:`check_instance`."""
    return dataclasses.field(default_factory=cls if factory is None else factory,
                             metadata={"check": (check_instance, {"cls": cls})})


def validate_fields(config) -> None:
    """Check every declared field of the dataclass ``config`` (values are left as given)."""
    for f in dataclasses.fields(config):
        spec = f.metadata.get("check")
        if spec is not None:
            check, kwargs = spec
            check(config, f.name, getattr(config, f.name), **kwargs)
