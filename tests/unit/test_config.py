"""Validation helpers: each bad value raises ConfigError naming the field, the value and the rule."""

import dataclasses

import pytest
from brian2 import Hz, mV, ms, nA, second

from spiking_obs.config import (check_choice, check_delay, check_int, check_number, check_probability,
                                check_quantity, config_from_dict, nested, quantity,
                                validate_fields)
from spiking_obs.errors import ConfigError, SpikingObsError


def test_quantity_wrong_unit_names_field_and_value():
    with pytest.raises(ConfigError, match=r"LiquidConfig\.tau_mem: expected a time \(in s\), got 5\. mV"):
        check_quantity("LiquidConfig", "tau_mem", 5 * mV, second)


def test_quantity_bare_float_is_rejected_where_a_time_is_meant():
    with pytest.raises(ConfigError, match="tau_mem"):
        check_quantity("LiquidConfig", "tau_mem", 0.03, second)


@pytest.mark.parametrize("value, kw", [(-1 * ms, {"nonnegative": True}), (0 * ms, {"positive": True})])
def test_quantity_range(value, kw):
    with pytest.raises(ConfigError, match="must be"):
        check_quantity("C", "delay", value, second, **kw)


def test_quantity_nan_rejected():
    with pytest.raises(ConfigError, match="finite"):
        check_quantity("C", "i_bg", float("nan") * nA, nA)


def test_good_values_pass_through():
    assert check_quantity("C", "rate", 80 * Hz, Hz, positive=True) == 80 * Hz
    assert check_probability("C", "p", 0.3) == 0.3
    assert check_int("C", "n", 5) == 5
    assert check_choice("C", "kind", "up", {"up", "down"}) == "up"
    assert check_delay("C", "delay", 1.5 * ms, 0.1 * ms) == 1.5 * ms


@pytest.mark.parametrize("p", [-0.1, 1.5, float("nan"), "x"])
def test_probability_outside_unit_interval(p):
    with pytest.raises(ConfigError, match=r"C\.p"):
        check_probability("C", "p", p)


def test_number_open_interval_message():
    with pytest.raises(ConfigError, match=r"\(0\.0, 1\.0\]"):
        check_number("C", "gamma", 0.0, low=0.0, high=1.0, low_open=True)


@pytest.mark.parametrize("n", [0, 2.5, True])
def test_int_rejects_non_integers_and_small(n):
    with pytest.raises(ConfigError, match=r"C\.n"):
        check_int("C", "n", n)


def test_delay_must_be_multiple_of_dt_and_nonnegative():
    with pytest.raises(ConfigError, match="multiple of dt"):
        check_delay("C", "delay", 0.15 * ms, 0.1 * ms)
    with pytest.raises(ConfigError, match=">= 0"):
        check_delay("C", "delay", -0.1 * ms, 0.1 * ms)


def test_errors_derive_from_package_base_and_builtin():
    assert issubclass(ConfigError, SpikingObsError) and issubclass(ConfigError, ValueError)


@dataclasses.dataclass(frozen=True)
class Inner:
    a: int = 1


@dataclasses.dataclass(frozen=True)
class Outer:
    inner: Inner = Inner()
    b: float = 2.0


def test_config_from_dict_nested_and_unknown_keys():
    cfg = config_from_dict(Outer, {"inner": {"a": 3}, "b": 4.0})
    assert cfg == Outer(Inner(3), 4.0)
    with pytest.raises(ConfigError, match=r"Outer: unknown key\(s\) \['c'\]"):
        config_from_dict(Outer, {"c": 1})
    with pytest.raises(ConfigError, match=r"Inner: unknown key\(s\) \['z'\]"):
        config_from_dict(Outer, {"inner": {"z": 1}})


@dataclasses.dataclass(frozen=True)
class WithQuantity:
    tau: object = quantity(30 * ms, second, positive=True)

    def __post_init__(self):
        validate_fields(self)


def test_a_quantity_field_gives_each_instance_the_default_and_checks_it():
    assert WithQuantity().tau == 30 * ms
    assert WithQuantity(tau=5 * ms).tau == 5 * ms
    with pytest.raises(ConfigError, match=r"WithQuantity.tau: expected a time"):
        WithQuantity(tau=5 * mV)
    with pytest.raises(ValueError, match="mutable default"):
        @dataclasses.dataclass(frozen=True)
        class Plain:  # what quantity() (a default factory) avoids
            tau: object = 30 * ms


@dataclasses.dataclass(frozen=True)
class Holder:
    # a string annotation, as under `from __future__ import annotations`
    inner: "Inner" = nested(Inner)  # noqa: RUF009 - a field()

    def __post_init__(self):
        validate_fields(self)


def test_a_nested_field_defaults_to_its_class_refuses_others_and_reads_a_mapping():
    assert Holder().inner == Inner()
    with pytest.raises(ConfigError, match=r"^Holder.inner: expected an Inner, got 3$"):
        Holder(3)
    assert config_from_dict(Holder, {"inner": {"a": 5}}) == Holder(Inner(5))
