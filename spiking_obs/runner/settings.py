"""Named parameters a reproduction accepts from ``spiking-obs sweep --set name=value``.

A figure module declares what may be overridden, with its type and range::

    SETTINGS = {"noise_levels": Setting(float, many=True, low=0.0, high=0.1,
                                        help="observation noise σ of each panel, m")}

    @reproduction("fig13", "...", settings=SETTINGS)
    def run(ctx):
        levels = ctx.setting("noise_levels", NOISE_LEVELS)

Values arrive as text from the command line (:meth:`Setting.parse`) or as Python values from
:func:`~spiking_obs.runner.reproduce.run_reproduction` (:meth:`Setting.validate`); either way a bad value
is one :class:`~spiking_obs.errors.ConfigError` naming the parameter, the value and what is
accepted.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from spiking_obs.errors import ConfigError

__all__ = ["Setting", "validate_settings", "format_value"]

_KINDS = (int, float, bool, str)
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


@dataclass(frozen=True)
class Setting:
    """One overridable parameter of a reproduction.

    Parameters
    ----------
    kind : type
        ``int``, ``float``, ``bool`` or ``str``: the type of the value (of each element if ``many``).
    help : str
        What the parameter is and in which unit, shown when a name is unknown.
    low, high : float or None
        Inclusive bounds of a number (of every element if ``many``); ``None``: unbounded.
    many : bool
        The value is a tuple of ``kind``, written ``a,b,c`` on the command line.
    choices : tuple or None
        The accepted values, if only a few are.
    check : callable or None
        A further test of each value (``value -> bool``), described by ``must``.
    must : str
        What ``check`` requires, in words (``"perfect squares"``).
    """

    kind: type
    help: str = ""
    low: float | None = None
    high: float | None = None
    many: bool = False
    choices: tuple | None = None
    check: Callable[[Any], bool] | None = None
    must: str = ""

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ConfigError(f"Setting.kind: expected one of int, float, bool, str, got {self.kind!r}")

    def accepted(self) -> str:
        """What this setting accepts, in words (for error messages and listings)."""
        what = self.kind.__name__
        if self.choices is not None:
            what += f" in {list(self.choices)}"
        elif self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            what += f" in [{lo}, {hi}]"
        if self.must:
            what += f", {self.must}"
        return f"comma-separated list of {what}" if self.many else what

    def parse(self, name: str, text: str) -> Any:
        """The value written ``text`` on the command line, validated."""
        parts = [p.strip() for p in text.split(",")] if self.many else [text.strip()]
        if self.many and (not text.strip() or any(p == "" for p in parts)):
            raise ConfigError(f"--set {name}={text}: expected {self.accepted()}")
        values = tuple(self._parse_one(name, text, p) for p in parts)
        return self.validate(name, values if self.many else values[0])

    def _parse_one(self, name: str, text: str, part: str) -> Any:
        try:
            if self.kind is bool:
                if part.lower() not in _TRUE + _FALSE:
                    raise ValueError(part)
                return part.lower() in _TRUE
            return self.kind(part)
        except ValueError:
            raise ConfigError(f"--set {name}={text}: {part!r} is not a {self.kind.__name__}; "
                              f"expected {self.accepted()}") from None

    def validate(self, name: str, value: Any) -> Any:
        """``value`` checked against kind, bounds and choices (a tuple if ``many``)."""
        items = tuple(value) if self.many and isinstance(value, (list, tuple)) else (value,)
        if (self.many and not isinstance(value, (list, tuple))) or not items:
            raise ConfigError(f"setting {name}: expected {self.accepted()}, got {value!r}")
        for v in items:
            self._check_one(name, value, v)
        return tuple(self.kind(v) for v in items) if self.many else self.kind(value)

    def _check_one(self, name: str, value: Any, v: Any) -> None:
        number = isinstance(v, (int, float)) and not isinstance(v, bool)
        if self.kind is bool:
            ok_type = isinstance(v, bool)
        elif self.kind is str:
            ok_type = isinstance(v, str)
        else:  # an int setting takes 3 or 3.0, not 3.5
            ok_type = number and math.isfinite(v) and (self.kind is float or float(v).is_integer())
        if not ok_type:
            raise ConfigError(f"setting {name}: expected {self.accepted()}, got {value!r}")
        if self.choices is not None and v not in self.choices:
            raise ConfigError(f"setting {name}: expected {self.accepted()}, got {value!r}")
        if number and ((self.low is not None and v < self.low)
                       or (self.high is not None and v > self.high)):
            raise ConfigError(f"setting {name}: {v!r} out of range; expected {self.accepted()}")
        if self.check is not None and not self.check(v):
            raise ConfigError(f"setting {name}: {v!r} rejected; expected {self.accepted()}")


def validate_settings(owner: str, declared: Mapping[str, Setting],
                      values: Mapping[str, Any] | None) -> dict[str, Any]:
    """``values`` checked against the settings ``owner`` (a reproduction id) declares.

    Unknown names are rejected with the list of known ones.
    """
    out = {}
    for name, value in (values or {}).items():
        if name not in declared:
            known = ", ".join(f"{k} ({s.accepted()})" for k, s in declared.items()) or "none"
            raise ConfigError(f"{owner}: unknown setting {name!r}; known: {known}")
        out[name] = declared[name].validate(name, value)
    return out


def format_value(value: Any) -> str:
    """A setting's value as written on the command line (``0.01``, ``25,81``, ``true``)."""
    if isinstance(value, (list, tuple)):
        return ",".join(format_value(v) for v in value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}" if float(f"{value:g}") == value else repr(value)
    return str(value)
