"""Hand/object distance component: an LSM whose linear readout subtracts two positions (docs/model.md §7).

The hand position (the arm's true end point; the forward model is another pathway's work) and the
target position enter one recurrent liquid as **analog currents**, one coordinate per input. Each
coordinate is normalised to [0, 1] over :attr:`DistanceConfig.bounds` and injected twice, as ``u``
and as ``1 - u`` into two random sets of neurons (a push-pull code: interpretation, so that both
ends of the range drive some neurons above threshold and a linear readout of the rectifying liquid
stays linear over the range). A ridge readout trained on the liquid state (spikes filtered by
exp(-t/30 ms), sampled every 10 ms) learns the difference ``target - hand`` per axis (m).

The trained readout runs **inside** the network: its weights are copied into a ``Synapses`` object
from the liquid to a small group of linear readout units that read the neurons' online ``trace``.
The units are rectified pairs, so downstream circuits (the reaching actors) see non-negative
features:

====  ==========  =============================================
unit  name        ``out`` (m)
====  ==========  =============================================
0     ``+dx``     ``x_target - x_hand``
1     ``-dx``     ``x_hand - x_target``
2     ``+dy``     ``y_target - y_hand``
3     ``-dy``     ``y_hand - y_target``
4     ``bias``    ``feature_scale`` (a constant unit, ``feature`` = 1)
====  ==========  =============================================

and ``feature = clip(out / feature_scale, 0, 1)``.

Ports (Brian2 objects, named ``f"{prefix}_<part>"``, default prefix ``"distance"``)
-----------------------------------------------------------------------------------
``substrate.neurons`` (``distance_neurons``)
    the liquid (LIF, :mod:`spiking_obs.substrate.equations`): monitor ``v``, ``trace``, ``I_ext``.
``substrate.dynamic_synapses`` (``distance_dynamic``)
    recurrent Tsodyks–Markram synapses.
``readout`` (``distance_readout``)
    five linear units (table above): ``out`` (m), ``feature`` (dimensionless), ``out_in``,
    ``out_bias``.
``readout_synapses`` (``distance_readout_weights``)
    liquid → readout units, all-to-all, weight ``w_ro`` (m per unit of trace).

Examples
--------
>>> from brian2 import Network, ms
>>> circuit = build_distance_circuit(DistanceConfig(), rng=0)
>>> circuit.set_positions(hand=(0.0, 1.0), target=(0.2, 1.1))
>>> net = Network(circuit.objects)
>>> # net.run(100 * ms); circuit.output()  -> (dx, dy) once the readout is fitted
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import NeuronGroup, Synapses, amp, ms, nA, second

from spiking_obs.config import check_number
from spiking_obs.config import nested, number, probability, quantity, validate_fields
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import LiquidConfig, MergedSubstrateBuilder, SubstrateBuilder
from spiking_obs.substrate.equations import DynamicSynapseConfig
from spiking_obs.substrate.readouts import LinearReadout
from spiking_obs.runtime import connect, rng_for

__all__ = [
    "READOUT_UNITS",
    "INPUT_NAMES",
    "DistanceConfig",
    "DistanceCircuit",
    "build_distance_circuit",
    "declare_distance_circuit",
    "distance_training_signals",
    "fit_distance_readout",
]

#: Names of the readout units, in index order.
READOUT_UNITS = ("+dx", "-dx", "+dy", "-dy", "bias")
#: The four analog coordinates, in the order of :meth:`DistanceCircuit.set_positions`.
INPUT_NAMES = ("hand_x", "hand_y", "target_x", "target_y")

_READOUT_EQUATIONS = """
dout/dt = (out_in + out_bias - out) / tau_readout : 1
feature = clip(out / feature_scale, 0, 1) : 1
out_in : 1
out_bias : 1
feature_scale : 1 (constant)
tau_readout : second (constant)
"""

_READOUT_SYNAPSES = """
w_ro : 1
out_in_post = w_ro * trace_pre : 1 (summed)
"""



@dataclass(frozen=True)
class DistanceConfig:
    """The distance LSM: liquid, analog input code and readout.

    Attributes
    ----------
    liquid : LiquidConfig
        The recurrent liquid: default 5 × 5 × 8 = 200 LIF neurons, Maass 2002 dynamic synapses
        with their amplitudes scaled by 0.25 (``weight_scale``): at full strength the liquid
        fires at 50–80 Hz and the readout is noisier (docs/reaching.md).
    input_gain : Quantity (current)
        Mean current per unit of normalised input (4 nA; with the [13.5, 14.5] nA background a
        neuron crosses threshold for inputs above ~0.1–1 of the range).
    gain_spread : float
        Each neuron's gain is drawn uniformly from ``input_gain · [1 - s, 1 + s]`` (0.75).
    input_fraction : float
        Fraction of the liquid's neurons each of the eight analog inputs (four coordinates, each
        as ``u`` and ``1 - u``) reaches (0.125: most neurons see one coordinate, which keeps
        their tuning monotonic in it).
    bounds : ((float, float), (float, float))
        ``((x_min, x_max), (y_min, y_max))`` in metres mapped onto [0, 1]: the region positions
        are expected in (default ``((-1.2, 1.2), (0.3, 1.8))``, which holds every trajectory of
        :mod:`spiking_obs.motor.trajectories`). Positions outside are clipped.
    feature_scale : float
        Distance (m) at which a rectified readout feature saturates at 1 (0.5 m).
    ridge_alpha : float
        L2 penalty of the ridge readout (1.0).
    tau_readout : Quantity (time)
        Membrane time constant of the linear readout units (20 ms): they low-pass the summed
        liquid input, which halves the readout's error near the target for a lag of 20 ms
        (docs/reaching.md).
    near_weight : float or None
        Distance ``d0`` (m) of the ridge fit's sample weights ``1 / (|target − hand| + d0)``
        (0.05 m). Interpretation: the force law scales each primitive by the readout, so the
        hand stops where the readout reads 0; a readout fitted with equal weights reads a few cm
        off there at some workspace positions, and weighting the near samples moves that zero
        onto the target at the cost of a larger error far from it, where only the sign and the
        saturated size matter (docs/reaching.md). None: equal weights.
    """

    liquid: LiquidConfig = nested(LiquidConfig, lambda: LiquidConfig(  # noqa: RUF009
        shape=(5, 5, 8), synapses=DynamicSynapseConfig(weight_scale=0.25)))
    input_gain: Any = quantity(4 * nA, amp, positive=True)
    gain_spread: float = number(0.75, low=0.0, high=1.0)
    input_fraction: float = probability(0.125)
    bounds: tuple = ((-1.2, 1.2), (0.3, 1.8))
    feature_scale: float = number(0.5, low=0.0, low_open=True)
    ridge_alpha: float = number(1.0, low=0.0)
    tau_readout: Any = quantity(20 * ms, second, positive=True)
    near_weight: float | None = 0.05

    def __post_init__(self):
        validate_fields(self)
        if self.input_fraction == 0:
            raise ConfigError("DistanceConfig.input_fraction: must be > 0, got 0")
        try:
            (x0, x1), (y0, y1) = self.bounds
            ok = all(np.isfinite([x0, x1, y0, y1])) and x1 > x0 and y1 > y0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ConfigError("DistanceConfig.bounds: expected ((x_min, x_max), (y_min, y_max)) "
                              f"in metres with min < max, got {self.bounds!r}")
        if self.near_weight is not None:
            check_number(self, "near_weight", self.near_weight, low=0.0, low_open=True)

    def normalise(self, xy) -> np.ndarray:
        """Map positions ``(..., 2)`` (m) onto [0, 1]² over :attr:`bounds` (clipped)."""
        (x0, x1), (y0, y1) = self.bounds
        p = np.asarray(xy, dtype=float)
        lo = np.array([x0, y0])
        span = np.array([x1 - x0, y1 - y0])
        return np.clip((p - lo) / span, 0.0, 1.0)


class DistanceCircuit:
    """The built distance LSM (see the module docstring for its ports).

    Attributes
    ----------
    config : DistanceConfig
    substrate : spiking_obs.substrate.liquid.Substrate
    readout : brian2.NeuronGroup
        The five readout units.
    readout_synapses : brian2.Synapses
        Liquid → readout weights (``w_ro``).
    liquid : spiking_obs.substrate.liquid.LiquidHandle
        The liquid's index range in ``substrate.neurons``.
    fitted : bool
        Whether readout weights have been set.
    """

    def __init__(self, config: DistanceConfig, substrate, readout, readout_synapses,
                 inputs: dict):
        self.config = config
        self.substrate = substrate
        self.readout = readout
        self.readout_synapses = readout_synapses
        self.liquid = substrate["liquid"]
        self._inputs = inputs
        self.fitted = False
        # the eight analog inputs' gains (A per unit value), one column each, for one write
        self._names = [n + s for n in INPUT_NAMES for s in ("", "_inv")]
        self._gains = np.column_stack([inputs[n].gain_vector for n in self._names])
        self._i_ext = substrate.neurons.variables["I_ext"]

    @property
    def objects(self) -> list:
        """Every Brian2 object of the circuit, for a ``Network``."""
        return [*self.substrate.objects, self.readout, self.readout_synapses]

    @property
    def n_neurons(self) -> int:
        return self.liquid.size

    @property
    def input_gains(self) -> tuple[list, np.ndarray]:
        """The eight analog inputs' names (each coordinate of :data:`INPUT_NAMES` as ``u`` and
        ``1 − u``, ``"_inv"``) and their gains per neuron (A per unit value), ``(n_neurons, 8)``:
        :meth:`set_positions` writes ``I_ext = gains @ values``."""
        return list(self._names), self._gains.copy()

    def set_positions(self, hand, target) -> None:
        """Write the hand and target positions (m) into the analog inputs (any time in a run)."""
        # DistanceConfig.normalise in float math (called every control period)
        (x0, x1), (y0, y1) = self.config.bounds
        hx, hy = np.asarray(hand, float).reshape(2).tolist()
        tx, ty = np.asarray(target, float).reshape(2).tolist()
        u = [min(max((p - lo) / (hi - lo), 0.0), 1.0)
             for p, lo, hi in ((hx, x0, x1), (hy, y0, y1), (tx, x0, x1), (ty, y0, y1))]
        if not all(map(math.isfinite, u)):
            raise ConfigError(f"DistanceCircuit.set_positions: positions must be finite, got "
                              f"hand={hand!r}, target={target!r}")
        values = [v for uk in u for v in (uk, 1.0 - uk)]    # in the order of self._names
        for name, v in zip(self._names, values):
            self._inputs[name].value = v
        # one write of the summed currents (what AnalogInput.set_value does input by input)
        self._i_ext.get_value()[self.liquid.slice] = self._gains @ np.array(values)

    def states_now(self) -> np.ndarray:
        """The liquid state (each neuron's ``trace``) now, shape ``(n_neurons,)``."""
        return self.substrate.neurons.variables["trace"].get_value()[self.liquid.slice].copy()

    def set_weights(self, weights, bias) -> None:
        """Install a fitted readout: ``weights (n_neurons, 2)`` onto (dx, dy) and ``bias (2,)``.

        The rectified pairs get ``±weights``; the bias unit is set to the constant feature 1.
        """
        w_ro, out_bias = self.readout_values(weights, bias)
        self.readout_synapses.w_ro = w_ro
        self.readout.out_bias = out_bias
        self.fitted = True

    def readout_values(self, weights, bias) -> tuple[np.ndarray, np.ndarray]:
        """What :meth:`set_weights` writes: ``w_ro`` of every synapse (all-to-all, source-major)
        and the units' ``out_bias``, for ``weights (n_neurons, 2)`` and ``bias (2,)``."""
        w = np.asarray(weights, dtype=float)
        b = np.asarray(bias, dtype=float).reshape(-1)
        n = self.n_neurons
        if w.shape != (n, 2) or b.shape != (2,) or not (np.isfinite(w).all() and
                                                        np.isfinite(b).all()):
            raise ConfigError(f"DistanceCircuit.set_weights: expected finite weights ({n}, 2) and "
                              f"bias (2,), got {w.shape} and {b.shape}")
        full = np.column_stack([w[:, 0], -w[:, 0], w[:, 1], -w[:, 1], np.zeros(n)])
        return full.ravel(), np.array([b[0], -b[0], b[1], -b[1], self.config.feature_scale])

    def weights(self) -> tuple[np.ndarray, np.ndarray]:
        """The installed readout ``(weights (n_neurons, 2), bias (2,))`` onto (dx, dy)."""
        w = np.asarray(self.readout_synapses.w_ro[:]).reshape(self.n_neurons, len(READOUT_UNITS))
        b = np.asarray(self.readout.out_bias[:])
        return w[:, [0, 2]].copy(), b[[0, 2]].copy()

    def output(self) -> np.ndarray:
        """The readout's current estimate ``(dx, dy) = target - hand`` (m)."""
        out = self.readout.variables["out"].get_value()
        return np.array([out[0], out[2]])

    def features(self) -> np.ndarray:
        """The five rectified features now (``+dx, -dx, +dy, -dy, bias``), each in [0, 1].

        For inspection: computed from the state variable ``out`` as the subexpression
        ``feature`` defines it (reading the subexpression itself would build a code object on
        every call, ~6 ms); the network's own users read ``feature`` inside Brian2.
        """
        out = self.readout.variables["out"].get_value()
        return np.clip(out / self.config.feature_scale, 0.0, 1.0)


def _declare(builder: SubstrateBuilder, config: DistanceConfig) -> SubstrateBuilder:
    """The liquid and its eight analog inputs, declared into ``builder``."""
    builder.add_liquid("liquid", config.liquid)
    for name in INPUT_NAMES:
        for suffix in ("", "_inv"):
            builder.add_analog_input(name + suffix, "liquid", gain=config.input_gain,
                                     fraction=config.input_fraction,
                                     gain_spread=config.gain_spread)
    return builder


def _rng(rng) -> np.random.Generator:
    return rng_for(rng, "distance") if not isinstance(rng, np.random.Generator) else rng


def declare_distance_circuit(merged: MergedSubstrateBuilder, config: DistanceConfig | None = None,
                             *, rng, prefix: str = "distance") -> SubstrateBuilder:
    """Declare the distance liquid and its inputs as part ``prefix`` of a merged substrate.

    Then ``build_distance_circuit(config, prefix=prefix, substrate=merged.build())`` binds the
    readout to it: the liquid is the one :func:`build_distance_circuit` draws alone from the same
    ``rng``, only sharing one ``NeuronGroup`` with the other parts. Returns the part.
    """
    config = DistanceConfig() if config is None else config
    return _declare(merged.part(prefix, _rng(rng)), config)


def build_distance_circuit(config: DistanceConfig | None = None, *, rng=None,
                           prefix: str = "distance", clock=None,
                           substrate=None) -> DistanceCircuit:
    """Build the distance LSM (never runs anything).

    Parameters
    ----------
    config : DistanceConfig, optional
    rng : numpy.random.Generator or int
        Structure source: the same seed gives the same liquid (so fitted weights transfer).
        Required unless ``substrate`` is given.
    prefix : str
        Prefix of every Brian2 object name.
    clock : brian2.Clock, optional
        Run the readout units and their synapses on this clock (e.g. a 10 ms control clock):
        the readout is then the sampled liquid state ``W · trace + b`` low-passed exactly over
        each period, ``out_k = a out_{k−1} + (1 − a)(W · trace_k + b)`` with
        ``a = exp(−period / tau_readout)``, and costs nothing between samples. Default: every
        simulation step.
    substrate : spiking_obs.substrate.liquid.Substrate, optional
        A merged substrate holding the part ``prefix`` that :func:`declare_distance_circuit`
        declared: the readout binds to it instead of a substrate of its own.

    Returns
    -------
    DistanceCircuit
    """
    config = DistanceConfig() if config is None else config
    if substrate is None:
        substrate = _declare(SubstrateBuilder(prefix, rng=_rng(rng)), config).build()
    else:
        substrate = substrate.part(prefix)
    inputs = {name + s: substrate.input(name + s) for name in INPUT_NAMES for s in ("", "_inv")}
    readout = NeuronGroup(len(READOUT_UNITS), _READOUT_EQUATIONS, method="exact",
                          name=f"{prefix}_readout", namespace={}, clock=clock)
    readout.feature_scale = config.feature_scale
    readout.tau_readout = config.tau_readout
    readout.out_bias = [0, 0, 0, 0, config.feature_scale]
    readout.out = [0, 0, 0, 0, config.feature_scale]
    syn = Synapses(substrate["liquid"].group, readout, model=_READOUT_SYNAPSES,
                   name=f"{prefix}_readout_weights", namespace={}, clock=clock)
    connect(syn)
    syn.w_ro = 0
    return DistanceCircuit(config, substrate, readout, syn, inputs)


def distance_training_signals(duration: float, rng: np.random.Generator, *,
                              bounds=((-1.0, 1.0), (0.5, 1.6)), dwell=(0.3, 1.0),
                              settle=(0.15, 0.6), period: float = 0.01
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Hand and target signals (m), sampled every ``period`` s, like those of closed-loop reaching.

    The target jumps to a uniformly random point of ``bounds`` every ``dwell`` s (uniform range);
    the hand follows it like a damped reach (a critically damped second-order lag whose settling
    time is drawn from ``settle``), with a small smooth wander. So small and large distances,
    steps and smooth approach all occur, as they do when the arm follows a trajectory.

    Returns
    -------
    hand, target : ndarray, each (n, 2)
        ``n = round(duration / period)`` samples.
    """
    n = int(round(check_number("distance_training_signals", "duration", duration, low=0.0,
                               low_open=True) / period))
    (x0, x1), (y0, y1) = bounds
    lo, hi = np.array([x0, y0]), np.array([x1, y1])
    target = np.empty((n, 2))
    hand = np.empty((n, 2))
    tgt = rng.uniform(lo, hi)
    pos = rng.uniform(lo, hi)
    vel = np.zeros(2)
    next_jump = 0
    omega = 8.0
    wander = np.zeros(2)
    for k in range(n):
        if k >= next_jump:
            tgt = rng.uniform(lo, hi)
            next_jump = k + int(rng.uniform(*dwell) / period)
            omega = 4.7 / rng.uniform(*settle)  # critically damped: ~settles in 4.7/ω
        wander += period * (-wander / 0.3) + 0.03 * np.sqrt(2 * period / 0.3) * rng.normal(size=2)
        acc = omega**2 * (tgt + wander - pos) - 2 * omega * vel
        vel = vel + period * acc
        pos = np.clip(pos + period * vel, lo - 0.1, hi + 0.1)
        target[k] = tgt
        hand[k] = pos
    return hand, target


def fit_distance_readout(states, hand, target, alpha: float = 1.0, skip: int = 10,
                         near_weight: float | None = None) -> LinearReadout:
    """Fit the ridge readout ``states -> target - hand`` (m, per axis).

    Parameters
    ----------
    states : ndarray (n, n_neurons)
        Liquid states sampled every 10 ms; sample ``k`` must have seen the positions of sample
        ``k - 1`` for a full 10 ms (the inputs are written at the start of each period), so the
        targets are shifted by one sample.
    hand, target : ndarray (n, 2)
        The positions written at each sample (m).
    alpha : float
        Ridge penalty.
    skip : int
        Leading samples left out (onset transient).
    near_weight : float or None
        If given (m), each sample is weighted ``1 / (|target − hand| + near_weight)`` in the
        ridge loss, so the fit trades accuracy far from the target for accuracy near it
        (:attr:`DistanceConfig.near_weight`); None: every sample weighs the same.

    Returns
    -------
    LinearReadout
        Two outputs, ``(dx, dy)``; ``.weights`` ``(n_neurons, 2)``, ``.bias`` ``(2,)``.
    """
    x = np.asarray(states, dtype=float)
    diff = np.asarray(target, float) - np.asarray(hand, float)
    if x.shape[0] != diff.shape[0]:
        raise ConfigError(f"fit_distance_readout: {x.shape[0]} state samples for "
                          f"{diff.shape[0]} position samples")
    y = diff[:-1][skip:]
    x = x[1:][skip:]
    weight = None
    if near_weight is not None:
        check_number("fit_distance_readout", "near_weight", near_weight, low=0.0, low_open=True)
        weight = 1.0 / (np.hypot(y[:, 0], y[:, 1]) + near_weight)
        weight /= weight.mean()
    return LinearReadout(alpha=alpha).fit(x, y, sample_weight=weight)
