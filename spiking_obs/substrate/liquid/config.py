"""Configuration of liquids and liquid columns (sizes, connectivity, background, inputs)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import (
    amp,
    ms,
    nA,
    second,
)

from spiking_obs.config import (
    check_int,
    check_quantity,
    declared,
    field_name,
    integer,
    nested,
    number,
    probability,
    quantity,
    validate_fields,
)
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.equations import (
    DynamicSynapseConfig,
)


def _check_background(owner, field: str, value) -> None:
    """``(low, high)`` currents with ``low <= high``, or ``None``."""
    if value is None:
        return
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ConfigError(f"{field_name(owner, field)}: expected (low, high) currents or None, "
                          f"got {value!r}")
    check_quantity(owner, f"{field}[0]", value[0], amp)
    check_quantity(owner, f"{field}[1]", value[1], amp)
    if value[1] < value[0]:
        raise ConfigError(f"{field_name(owner, field)}: need low <= high, got {value!r}")


@dataclass(frozen=True)
class LiquidConfig:
    """A recurrent liquid on a 3-D grid with λ-connectivity and dynamic synapses.

    Attributes
    ----------
    shape : (int, int, int)
        Grid size; 5 × 5 × 5 = 125 neurons by default (the higher-order liquids).
    inhibitory_fraction : float
        Fraction of inhibitory neurons, drawn at random positions (0.2).
    synapses : DynamicSynapseConfig
        Per-type U, D, F, A, C, delays, λ (Maass 2002 defaults).
    i_background : (Quantity, Quantity) or None
        Range of the uniform background current of this liquid's neurons; ``None`` uses the
        substrate's :class:`~spiking_obs.substrate.equations.LIFConfig` range ([13.5, 14.5] nA).
    """

    shape: tuple[int, int, int] = (5, 5, 5)
    inhibitory_fraction: float = probability(0.2)
    synapses: DynamicSynapseConfig = nested(DynamicSynapseConfig)  # noqa: RUF009 - a field()
    i_background: tuple | None = declared(None, _check_background)

    def __post_init__(self):
        validate_fields(self)
        if not isinstance(self.shape, (tuple, list)) or len(self.shape) != 3:
            raise ConfigError(f"LiquidConfig.shape: expected three integers, got {self.shape!r}")
        for k, s in enumerate(self.shape):
            check_int(self, f"shape[{k}]", s, minimum=1)
        object.__setattr__(self, "shape", tuple(int(s) for s in self.shape))
        n = int(np.prod(self.shape, dtype=object))
        if n > MAX_LIQUID_NEURONS:
            raise ConfigError(
                f"LiquidConfig.shape: {self.shape} is {n} neurons, more than the "
                f"{MAX_LIQUID_NEURONS} a liquid may have (λ-connectivity draws from N×N distance "
                f"arrays, ~{_PAIR_BYTES} bytes a pair: {_PAIR_BYTES * n * n / 1e9:.3g} GB here)")

    @property
    def size(self) -> int:
        """Number of neurons."""
        return int(np.prod(self.shape))


#: Most neurons one liquid may have. Its λ-connectivity is drawn from dense N×N arrays (about
#: :data:`_PAIR_BYTES` bytes a pair at the peak), so 10 000 neurons already need ~3 GB; the paper's
#: liquids have 27–200.
MAX_LIQUID_NEURONS = 10_000
_PAIR_BYTES = 32


@dataclass(frozen=True)
class ColumnConfig:
    """A liquid column: feedforward layers of excitatory neurons joined by static synapses.

    Column neurons start at their resting potential ``R_in · I_bg`` (liquids start uniformly in
    [13.5, 15] mV, as in Maass 2002), so a column is silent until an input arrives.

    Layer ``k`` projects to layer ``k + 1`` with probability ``p_connect`` per pair, weight
    ``weight`` (s.d. ``weight_cv``·weight, gamma) and delay ``layer_delay``, so an event entering
    layer 1 travels up the column, one layer per ``layer_delay`` plus the membrane's latency.

    Attributes
    ----------
    n_layers : int
        Number of layers (10).
    width : int
        Neurons per layer (10).
    layer_delay : Quantity (time)
        Synaptic delay added by each layer (5 ms).
    p_connect : float
        Probability of a connection from a neuron to one of the next layer (1.0: all to all).
    weight : Quantity (current) or None
        Mean PSC amplitude of a column synapse. ``None`` (default) gives ``50 nA / width``
        (5 nA for width 10, 0.39 mV per spike): a full layer volley drives the next layer ~4 mV,
        well above the 1.5–2 mV it needs, while a stray packet of two or three spikes dies out.
        The column is then a synfire chain with a threshold, at any width.
    weight_cv : float
        s.d./mean of the weights (0.2).
    i_background : (Quantity, Quantity) or None
        Range of the uniform background current, default [13.0, 13.5] nA: 1.5–2 mV below
        threshold, so a column is silent, a lone baseline input spike (18 nA → 1.4 mV) dies out
        and only coincident input (an event, a volley from the layer below) propagates.
        ``None`` uses the substrate's LIF range.
    """

    n_layers: int = integer(10)
    width: int = integer(10)
    layer_delay: Any = quantity(5 * ms, second, nonnegative=True)
    p_connect: float = probability(1.0)
    weight: Any = quantity(None, amp, optional=True)  # noqa: RUF009
    weight_cv: float = number(0.2, low=0.0)
    i_background: tuple | None = declared((13.0 * nA, 13.5 * nA), _check_background)

    def __post_init__(self):
        validate_fields(self)

    @property
    def size(self) -> int:
        """Number of neurons."""
        return self.n_layers * self.width

    @property
    def synapse_weight(self):
        """The mean weight in force (``weight`` or ``50 nA / width``)."""
        return 50 * nA / self.width if self.weight is None else self.weight
