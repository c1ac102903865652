"""circuits.transfer: the first differing config field, named with both values."""

import dataclasses

from brian2 import ms

from circuits.distance import DistanceConfig
from circuits.reaching import ReachingConfig
from circuits.transfer import config_difference
from spiking_obs.substrate.liquid import LiquidConfig


def test_config_difference_names_the_first_differing_field_down_the_nesting():
    base = ReachingConfig()
    assert config_difference(base, ReachingConfig()) is None
    shape = dataclasses.replace(base, distance=DistanceConfig(liquid=LiquidConfig(shape=(4, 4, 4))))
    assert config_difference(shape, base) == ("distance.liquid.shape", (4, 4, 4),
                                              base.distance.liquid.shape)
    settle = dataclasses.replace(base, settle=200 * ms)
    assert config_difference(settle, base)[0] == "settle"           # a Quantity field
    assert config_difference(1, 1.0) == ("", 1, 1.0)                 # types count
