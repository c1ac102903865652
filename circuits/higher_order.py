"""Higher-order control circuit: the attractor liquid and the planning liquid (paper §4.6, Fig 9).

Two liquids of 125 LIF neurons (5 × 5 × 5, the substrate of :mod:`spiking_obs.substrate.liquid`: dynamic
Tsodyks–Markram synapses, λ-connectivity, delays) in one substrate, so the whole circuit is a few
merged Brian2 objects.

**Attractor liquid** (``attractor``). Inputs:

* the **analog drive** ``u`` (normalised force, ``F / force_scale``), a current
  ``g (u)`` into a random ``input_fraction`` of its neurons and ``g (1 − u)`` into another
  (push-pull, so that zero force is an actively coded value, as in :mod:`circuits.distance`);
* the **start-force train**: ``n_start`` Poisson neurons at ``start_rate · F0 / force_scale``
  (the perceived start force; rate ∝ F0);
* the **decay train**: ``n_start`` Poisson neurons at ``start_rate · (0.1 + 0.9 v)`` with ``v``
  the decay rate normalised over ``decay_range``. Interpretation: the paper's attractor has two
  inputs (drive, start value); the second liquid learns *two* parameters (start force and decay
  rate), so to *execute* a learned decay the attractor must be told it: it gets the rate as a
  second spike train, like the start value;
* the ventral stream's **object label**: ``n_per_class`` Poisson neurons per class, the present
  class at ``label_rate``, the others at the baseline (object ↔ behaviour).

Its ridge readout (:class:`spiking_obs.substrate.readouts.LinearReadout` on the 30 ms-filtered spikes,
10 ms samples) learns the decaying force ``F0 exp(−k t) / force_scale``. The trained weights sit in
``Synapses`` from the liquid to a linear readout unit (``out``, low-passed with ``tau_readout``),
and the drive is computed **in Brian2** by that unit::

    teacher = f0_teach · exp(−decay_teach (t − onset)) · [t ≥ onset]
    drive   = (1 − closed) · teacher + closed · loop_gain · clip(out, 0, 1.5)

During training ``closed = 0`` (the analog input is the expected decaying force, teacher forcing);
after training ``closed = 1``: the readout, scaled by :attr:`HigherOrderConfig.loop_gain` (< 1, so
that the loop contracts), is fed back as the analog input through the analog ``Synapses`` (a
summed variable onto ``I_ext``), no Python copy. The readout then descends to
zero on its own (Fig 17), at the decay rate the decay train gives (the readout is fitted to
:func:`attractor_target`, the input that makes the unit's low-passed output follow the teacher). Its output, ``force = force_scale · max(out, 0)`` (N), modulates the
primitive the circuit belongs to (:attr:`HigherOrderConfig.direction`).

**Planning liquid** (``planner``, the paper's second liquid). Inputs: the attractor's readout
``out`` (analog, push-pull), the start-force train, an eq-12 population code of the
state-estimation SOM label (the label's node row and column on the map, each normalised to
[0, 1], ``n_per_dim`` neurons each) and the object label. Its states are sampled every 100 ms; a
feed-forward readout (:class:`spiking_obs.substrate.readouts.NNReadout`) learns the demonstrator's start
force and decay rate from them (:func:`planner_features`, :func:`fit_planner_readout`).

Ports (Brian2 objects, named ``f"{prefix}_<part>"``, default prefix ``"higher_order"``)
-----------------------------------------------------------------------------------------
``substrate.neurons`` (``_neurons``)
    both liquids; ``substrate["attractor"]``, ``substrate["planner"]`` are their index ranges
    (monitor ``v``, ``trace``, ``I_ext``).
``substrate.inputs`` (``_inputs``)
    the Poisson inputs ``start``, ``decay``, ``object``, ``som`` (rows; handles in
    :attr:`HigherOrderCircuit.start_input` etc.). An encoder or bridge writes their rates
    (:meth:`set_start`, :meth:`set_object`, :meth:`set_som_label`).
``unit`` (``_unit``)
    the attractor's readout unit: ``out`` (normalised force), ``force`` (N), ``drive``,
    ``teacher``; parameters ``closed``, ``f0_teach``, ``decay_teach`` (Hz), ``onset``,
    ``loop_gain`` (``shared``: the unit is one row, and shared values are computed once per step
    by the code that reads them).
``readout_synapses`` (``_readout_weights``)
    attractor liquid → unit, ``w_ro`` (per unit of trace).
``analog_synapses`` (``_analog``)
    unit → both liquids, ``I_ext_post = g_an (inv + (1 − 2 inv) s) (summed)`` with ``s`` the
    drive (attractor) or ``clip(out, 0, 1.5)`` (planner).

The analog synapses own ``I_ext`` of the circuit's substrate (a summed variable sets it every
step), so do not add :class:`~spiking_obs.substrate.encoders.AnalogInput` s to it. As a part of a merged
substrate (:func:`declare_higher_order_circuit`) they own only its part's rows: other parts'
analog inputs are untouched.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import Hz, NeuronGroup, Synapses, amp, mV, ms, nA, second

from spiking_obs.config import (check_int, check_number, check_quantity, choice, declared,
                                integer, nested, number, probability, quantity, validate_fields)
from spiking_obs.substrate.encoders import (INPUT_EQUATIONS, INPUT_THRESHOLD, PoissonEventConfig,
                                  PopulationCodeConfig, population_rates)
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import DIRECTIONS, HigherOrderForce, check_rate_range
from spiking_obs.substrate.liquid import LiquidConfig, MergedSubstrateBuilder, Substrate, SubstrateBuilder
from spiking_obs.substrate.equations import (DYNAMIC_SYNAPSE_MODEL, DynamicSynapseConfig, DYNAMIC_SYNAPSE_ON_PRE, LIF_EQUATIONS,
                                LIF_RESET, LIF_THRESHOLD, STATIC_SYNAPSE_MODEL,
                                STATIC_SYNAPSE_ON_PRE)
from spiking_obs.substrate.readouts import LinearReadout, NNReadout, block_average
from spiking_obs.runtime import connect, rng_for

__all__ = [
    "HigherOrderConfig",
    "HigherOrderCircuit",
    "build_higher_order_circuit",
    "declare_higher_order_circuit",
    "fit_attractor_readout",
    "attractor_target",
    "planner_features",
    "fit_planner_readout",
    "planner_sequence_features",
    "fit_planner_sequence_readout",
    "PlannerBank",
    "build_planner_bank",
    "AttractorBank",
    "build_attractor_bank",
    "TRACE_SCALE",
]

#: Largest value the fed-back readout may take (normalised force): keeps the loop bounded.
DRIVE_CLIP = 1.5

# One row: its parameters are ``shared``, so that code reading them (the analog synapses: the
# teacher's ``exp``) computes them once per step rather than once per synapse.
_UNIT_EQUATIONS = """
dout/dt = (out_in + out_bias - out) / tau_readout : 1
out_in : 1
out_bias : 1
tau_readout : second (shared, constant)
force_scale : 1 (shared, constant)
f0_teach : 1 (shared)
decay_teach : Hz (shared)
onset : second (shared)
closed : 1 (shared)
loop_gain : 1 (shared, constant)
teacher = f0_teach * exp(-decay_teach * (t - onset)) * int(t >= onset) : 1 (shared)
fed_back = clip(out, 0, drive_clip) : 1
drive = (1 - closed) * teacher + closed * loop_gain * fed_back : 1
force = force_scale * clip(out, 0, drive_clip) : 1
drive_clip : 1 (shared, constant)
"""

_READOUT_SYNAPSES = """
w_ro : 1
out_in_post = w_ro * trace_pre : 1 (summed)
"""

# ``from_out`` picks the readout (planner) or the drive (attractor); ``inv`` the push-pull half.
_ANALOG_SYNAPSES = """
g_an : amp (constant)
inv : 1 (constant)
from_out : 1 (constant)
signal = from_out * fed_back_pre + (1 - from_out) * drive_pre : 1
I_ext_post = g_an * (inv + (1 - 2 * inv) * signal) : amp (summed)
"""


#: Both liquids of the circuit: Maass 2002 dynamic synapses at half strength, background
#: [12.5, 13.5] nA (0.5–1.5 mV below threshold instead of 0.5 mV below to 0.5 mV below): the
#: liquid fires only where its inputs drive it, at ~25–30 Hz, irregularly (docs/higher_order.md
#: §3, "The liquid regime"). The substrate's default ([13.5, 14.5] nA, full-strength synapses)
#: with the 18 nA inputs of before made both liquids a solid block at 120–150 Hz.
_LIQUID = LiquidConfig(synapses=DynamicSynapseConfig(weight_scale=0.5),
                       i_background=(12.5 * nA, 13.5 * nA))

#: Time constant of the attractor's readout unit (docs/higher_order.md §3).
TAU_READOUT = 100 * ms


@dataclass(frozen=True)
class HigherOrderConfig:
    """The higher-order control circuit.

    Attributes
    ----------
    direction : str
        The primitive this circuit modulates (``up``, ``down``, ``left``, ``right``; default
        ``left``, the paper's Fig 4B example).
    attractor, planner : LiquidConfig
        The two liquids, 5 × 5 × 5 each (paper §4.6), Maass 2002 dynamic synapses at half
        strength, background [12.5, 13.5] nA (``_LIQUID``).
    force_scale : float
        Force (N) that the normalised drive value 1 stands for (default 20 N, the largest start
        force of the demonstrations).
    decay_range : (float, float)
        Decay rates (1/s) the decay train spans (default 1.5–6 /s: the force falls to a third
        within 0.2–0.7 s, well inside a 1.5 s trial).
    input_gain : Quantity (current)
        Mean analog current per unit of normalised input (4 nA; a neuron near the top of the
        [13.5, 14.5] nA background crosses threshold for inputs above ~0.1–0.4).
    gain_spread : float
        Each analog gain is uniform in ``input_gain · [1 − s, 1 + s]`` (0.75).
    input_fraction : float
        Fraction of a liquid's neurons each push-pull half of an analog input reaches (0.25).
    n_start : int
        Neurons of the start-force train and of the decay train (10 each).
    start_rate : Quantity (rate)
        Rate of a start neuron at ``F0 = force_scale`` (100 Hz: the inputs' event rate).
    n_classes, n_per_class : int
        Object classes of the ventral stream (4) and neurons per class (5).
    label_rate, base_rate : Quantity (rate)
        Present class (100 Hz) and every other input neuron at rest (2 Hz).
    som_side : int
        Side of the SOM whose labels the planner receives (9: 81 labels, paper §5.7).
    n_per_dim : int
        Neurons per dimension of the SOM-label population code (10, eq 12).
    p_input : float
        Connection probability of every Poisson input onto each neuron of its liquid (0.2).
    input_weight : Quantity (current)
        PSC amplitude of the input synapses onto excitatory neurons (2 nA; half onto inhibitory
        ones). Maass 2002's 18 nA from 25–45 input rows drove every neuron to 120–150 Hz.
    planner_input_weight : Quantity (current) or None
        The same for the Poisson inputs onto the planner (``None``: ``input_weight``).
    planner_som_weight : Quantity (current) or None
        PSC amplitude of the SOM label's population code onto the planner (6 nA; ``None``: the
        planner's input weight). The label sequence is what carries a demonstrator's F0 and
        decay; at the 2 nA of the other inputs its code moved the planner's state little against
        the Poisson noise of the start train, the object label and the analog input (a
        separation of 0.15, docs/model.md §3). A weight of its own strengthens that one code
        without driving the rest of the liquid harder (docs/higher_order.md §5).
    tau_readout : Quantity (time)
        Time constant of the attractor's readout unit (100 ms). Free running, a fitted gain off
        by δ changes the loop's decay rate by δ / τ: the slow unit keeps a few per cent of
        fitting error from setting the decay. Must stay below ``1 / max(decay_range)``.
    ridge_alpha : float
        L2 penalty of the attractor readout (1.0).
    loop_gain : float
        Gain of the fed-back readout in the free-running loop, in (0, 1] (1): the drive is
        ``loop_gain · clip(out, 0, 1.5)``. The readout is fitted to :func:`attractor_target`, so
        the teacher trajectory solves the closed loop at gain 1; a gain below 1 adds a decay of
        ``(1 − gain) / tau_readout`` to every start (docs/higher_order.md §3).
    """

    direction: str = choice("left", DIRECTIONS)
    attractor: LiquidConfig = nested(LiquidConfig, lambda: _LIQUID)  # noqa: RUF009 - a field()
    planner: LiquidConfig = nested(LiquidConfig, lambda: _LIQUID)  # noqa: RUF009 - a field()
    force_scale: float = number(20.0, low=0.0, low_open=True)
    decay_range: tuple = declared((1.5, 6.0), check_rate_range)
    input_gain: Any = quantity(4 * nA, amp, positive=True)
    gain_spread: float = number(0.75, low=0.0, high=1.0)
    input_fraction: float = number(0.25, low=0.0, high=0.5, low_open=True)  # two disjoint halves
    n_start: int = integer(10)
    start_rate: Any = quantity(100 * Hz, Hz, nonnegative=True)
    n_classes: int = integer(4)
    n_per_class: int = integer(5)
    label_rate: Any = quantity(100 * Hz, Hz, nonnegative=True)
    base_rate: Any = quantity(2 * Hz, Hz, nonnegative=True)
    som_side: int = integer(9)
    n_per_dim: int = integer(10)
    p_input: float = probability(0.2)
    input_weight: Any = quantity(2 * nA, amp)
    planner_input_weight: Any = quantity(None, amp, optional=True)  # noqa: RUF009
    planner_som_weight: Any = quantity(6 * nA, amp, optional=True)  # noqa: RUF009
    tau_readout: Any = quantity(TAU_READOUT, second, positive=True)
    ridge_alpha: float = number(1.0, low=0.0)
    loop_gain: float = number(1.0, low=0.0, high=1.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)
        if float(self.tau_readout / second) * self.decay_range[1] >= 1.0:
            raise ConfigError(f"HigherOrderConfig.tau_readout: must be below 1 / the fastest decay "
                              f"({1e3 / self.decay_range[1]:.0f} ms; the readout's target "
                              f"teacher · (1 − k τ) must stay positive), got {self.tau_readout}")

    def normalise_f0(self, f0: float) -> float:
        """Start force (N) as a fraction of :attr:`force_scale`, checked to lie in [0, 1]."""
        u = check_number(self, "f0", f0, low=0.0, high=self.force_scale) / self.force_scale
        return float(u)

    def normalise_decay(self, decay: float) -> float:
        """Decay rate (1/s) mapped onto [0, 1] over :attr:`decay_range` (checked inside it)."""
        lo, hi = self.decay_range
        k = check_number(self, "decay", decay, low=lo, high=hi)
        return float((k - lo) / (hi - lo))

    def coded(self, f0: float, decay: float) -> tuple[float, float]:
        """``(F0, decay)`` as the start-force and decay trains can carry them: ``F0`` (N)
        clipped into ``[0, force_scale]``, ``decay`` (1/s) into :attr:`decay_range` (a learned
        value outside them saturates the code; :meth:`normalise_f0` and
        :meth:`normalise_decay` would refuse it)."""
        return (float(np.clip(f0, 0.0, self.force_scale)),
                float(np.clip(decay, *self.decay_range)))


class HigherOrderCircuit:
    """The built circuit (ports in the module docstring). Never runs anything.

    Attributes
    ----------
    config : HigherOrderConfig
    substrate : spiking_obs.substrate.liquid.Substrate
    unit : brian2.NeuronGroup
        The attractor's readout unit (one row).
    readout_synapses, analog_synapses : brian2.Synapses
    attractor, planner : spiking_obs.substrate.liquid.LiquidHandle
    start_input, decay_input, object_input : spiking_obs.substrate.encoders.PoissonEventInput
    som_input : spiking_obs.substrate.encoders.PopulationCodeInput
    fitted : bool
        Whether attractor readout weights are installed.
    """

    def __init__(self, config: HigherOrderConfig, substrate, unit, readout_synapses,
                 analog_synapses):
        self.config = config
        self.substrate = substrate
        self.unit = unit
        self.readout_synapses = readout_synapses
        self.analog_synapses = analog_synapses
        self.attractor = substrate["attractor"]
        self.planner = substrate["planner"]
        self.start_input = substrate.input("start")
        self.decay_input = substrate.input("decay")
        self.object_input = substrate.input("object")
        self.som_input = substrate.input("som")
        self.fitted = False
        unit.loop_gain = config.loop_gain

    @property
    def objects(self) -> list:
        """Every Brian2 object of the circuit, for a ``Network``."""
        return [*self.substrate.objects, self.unit, self.readout_synapses, self.analog_synapses]

    # -- inputs (written between or during runs) -----------------------------------------------
    def start_rates(self, f0: float, decay: float) -> tuple[np.ndarray, np.ndarray]:
        """Rates (Hz) of the start-force and the decay trains for start force ``f0`` (N) and rate
        ``decay`` (1/s): ``start_rate · F0 / force_scale`` and ``start_rate · (0.1 + 0.9 v)``,
        ``v`` the rate normalised over ``decay_range``. Writes nothing."""
        c = self.config
        r = float(c.start_rate / Hz)
        return (np.full(c.n_start, r * c.normalise_f0(f0)),
                np.full(c.n_start, r * (0.1 + 0.9 * c.normalise_decay(decay))))

    def set_start(self, f0: float, decay: float) -> None:
        """Rates of the start-force and decay trains for start force ``f0`` (N), rate ``decay``
        (1/s)."""
        start, decay_rates = self.start_rates(f0, decay)
        self.start_input.set_rates(start)
        self.decay_input.set_rates(decay_rates)

    def object_rates(self, label: int | None) -> np.ndarray:
        """Rates (Hz) of the object neurons for class ``label`` (``None``: all at baseline): the
        class's ``n_per_class`` at ``label_rate``, the others at ``base_rate``. Writes nothing."""
        c = self.config
        rates = np.full(c.n_classes * c.n_per_class, float(c.base_rate / Hz))
        if label is not None:
            k = check_int("HigherOrderCircuit.set_object", "label", label, minimum=0,
                          maximum=c.n_classes - 1)
            rates[k * c.n_per_class:(k + 1) * c.n_per_class] = float(c.label_rate / Hz)
        return rates

    def set_object(self, label: int | None) -> None:
        """Raise the neurons of object class ``label`` (``None``: no object, all at baseline)."""
        self.object_input.set_rates(self.object_rates(label))

    def som_values(self, label: int) -> list[float]:
        """The eq-12 values of SOM label ``label`` (``row · side + column``): its node's row and
        column on the map, each normalised to [0, 1]."""
        c = self.config
        k = check_int("HigherOrderCircuit.set_som_label", "label", label, minimum=0,
                      maximum=c.som_side ** 2 - 1)
        side = max(c.som_side - 1, 1)
        return [(k // c.som_side) / side, (k % c.som_side) / side]

    def set_som_label(self, label: int | None) -> None:
        """Encode SOM label ``label`` (``row · side + column``) by its node's position (eq 12);
        ``None`` silences the code."""
        if label is None:
            self.som_input.set_rates(np.zeros(self.som_input.size))
            return
        self.som_input.set_values(self.som_values(label))

    def unit_values(self, force: HigherOrderForce, onset, *, closed: bool) -> dict:
        """The readout unit's values at the start of a movement for ``force`` (the teacher from
        ``onset``, absolute network time; the loop closed or open), by variable name: what
        :meth:`start_trial` writes into ``unit``. Writes nothing."""
        check_quantity("HigherOrderCircuit.start_trial", "onset", onset, second)
        c = self.config
        # both modes start the readout at the start value (a slow unit would otherwise spend its
        # first τ_readout rising to it while the teacher already decays)
        return {"f0_teach": c.normalise_f0(force.f0), "decay_teach": force.decay * Hz,
                "onset": onset, "closed": 1.0 if closed else 0.0,
                "out": c.normalise_f0(force.f0)}

    def start_trial(self, force: HigherOrderForce, onset, *, closed: bool,
                    object_label: int | None = None) -> None:
        """Set up one movement: inputs for ``force`` (its ``f0``, ``decay``), the teacher
        starting at ``onset`` (absolute network time), the loop closed (free running) or open
        (teacher forcing), and the object label."""
        values = self.unit_values(force, onset, closed=closed)
        self.set_start(force.f0, force.decay)
        self.set_object(object_label)
        for name, value in values.items():
            setattr(self.unit, name, value)

    # -- readout ------------------------------------------------------------------------------
    def readout_values(self, readout: LinearReadout) -> tuple[np.ndarray, float]:
        """A fitted attractor readout's Brian2 values: ``w_ro`` (n_attractor,) in synapse order
        and the unit's ``out_bias``, checked finite. Writes nothing."""
        return self._checked(readout.weights, readout.bias)

    def _checked(self, weights, bias) -> tuple[np.ndarray, float]:
        w = np.asarray(weights, dtype=float).reshape(-1)
        if w.shape != (self.attractor.size,) or not np.isfinite(w).all():
            raise ConfigError(f"HigherOrderCircuit.set_weights: expected {self.attractor.size} "
                              f"finite weights, got shape {w.shape}")
        if not np.isfinite(float(bias)):
            raise ConfigError(f"HigherOrderCircuit.set_weights: expected a finite bias, got "
                              f"{bias!r}")
        return w, float(bias)

    def set_weights(self, readout: LinearReadout) -> None:
        """Install a fitted attractor readout (weights (n_attractor,), bias) into Brian2."""
        self.install_readout(*self.readout_values(readout))

    def install_readout(self, weights, bias: float) -> None:
        """Install readout values as Brian2 holds them (:meth:`installed_readout` of another
        build of this circuit): ``w_ro`` (n_attractor,) in synapse order (per unit of trace)
        and the unit's ``out_bias`` (normalised force)."""
        w, bias = self._checked(weights, bias)
        self.readout_synapses.w_ro = w
        self.unit.out_bias = bias
        self.fitted = True

    def installed_readout(self) -> tuple[np.ndarray, float]:
        """The readout as Brian2 holds it now: ``(w_ro (n_attractor,), out_bias)`` (copies)."""
        return (np.array(self.readout_synapses.w_ro[:], dtype=float),
                float(self.unit.out_bias[0]))

    def force(self) -> float:
        """The force (N) the attractor exerts now, along :attr:`HigherOrderConfig.direction`."""
        return float(self.unit.force_[0])

    def primitive_activations(self) -> np.ndarray:
        """Activations (up, down, left, right) the circuit adds to the reaching ones now."""
        a = np.zeros(len(DIRECTIONS))
        a[DIRECTIONS.index(self.config.direction)] = self.force()
        return a


def _analog_targets(rng, size: int, fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Two disjoint random halves of ``fraction · size`` neurons each (push, pull)."""
    n = max(1, int(round(fraction * size)))
    perm = rng.permutation(size)
    return np.sort(perm[:n]), np.sort(perm[n:2 * n])


def _check_config(config, who: str) -> HigherOrderConfig:
    config = HigherOrderConfig() if config is None else config
    if not isinstance(config, HigherOrderConfig):
        raise ConfigError(f"{who}.config: expected a HigherOrderConfig, got {config!r}")
    return config


def _declare(b: SubstrateBuilder, c: HigherOrderConfig) -> SubstrateBuilder:
    """The circuit's liquids, inputs and input connections, declared into ``b``."""
    rest = PoissonEventConfig(rate_on=c.base_rate, rate_off=c.base_rate)
    b.add_liquid("attractor", c.attractor)
    b.add_liquid("planner", c.planner)
    b.add_poisson_events("start", c.n_start, rest)
    b.add_poisson_events("decay", c.n_start, rest)
    b.add_poisson_events("object", c.n_classes * c.n_per_class, rest)
    b.add_population_code("som", PopulationCodeConfig(n_dims=2, n_per_dim=c.n_per_dim))
    for source, targets in (("start", ("attractor", "planner")), ("decay", ("attractor",)),
                            ("object", ("attractor", "planner")), ("som", ("planner",))):
        for target in targets:
            w = c.input_weight if target == "attractor" or c.planner_input_weight is None \
                else c.planner_input_weight
            if source == "som" and c.planner_som_weight is not None:
                w = c.planner_som_weight
            b.connect(source, target, p=c.p_input, weight=w)
    return b


def declare_higher_order_circuit(merged: MergedSubstrateBuilder,
                                 config: HigherOrderConfig | None = None, *, rng,
                                 prefix: str = "higher_order") -> SubstrateBuilder:
    """Declare the circuit's liquids and inputs as part ``prefix`` of a merged substrate.

    Then ``build_higher_order_circuit(config, prefix=prefix, substrate=merged.build())`` binds
    the readout unit and its synapses to the part: the circuit's structure is the one
    :func:`build_higher_order_circuit` draws alone from the same ``rng`` (the part keeps the
    generator), only its liquids share one ``NeuronGroup`` with the other parts.

    Returns
    -------
    spiking_obs.substrate.liquid.SubstrateBuilder
        The part (declare nothing more into it: the circuit's analog synapses own its ``I_ext``).
    """
    config = _check_config(config, "declare_higher_order_circuit")
    rng = rng if isinstance(rng, np.random.Generator) else rng_for(rng, "higher_order")
    return _declare(merged.part(prefix, rng), config)


def build_higher_order_circuit(config: HigherOrderConfig | None = None, *, rng=None,
                               prefix: str = "higher_order",
                               substrate: Substrate | None = None) -> HigherOrderCircuit:
    """Build the two-liquid higher-order control circuit (never runs anything).

    Parameters
    ----------
    config : HigherOrderConfig, optional
    rng : numpy.random.Generator or int
        Structure source: the same seed gives the same circuit (so fitted weights transfer).
        Required unless ``substrate`` is given.
    prefix : str
        Prefix of every Brian2 object name (fixed: rebuilding does not recompile).
    substrate : spiking_obs.substrate.liquid.Substrate, optional
        A merged substrate holding the part ``prefix`` that
        :func:`declare_higher_order_circuit` declared: the circuit binds to it (its structure
        was drawn there, from that call's ``rng``) instead of building its own substrate.

    Returns
    -------
    HigherOrderCircuit
    """
    c = _check_config(config, "build_higher_order_circuit")
    if substrate is None:
        rng = rng if isinstance(rng, np.random.Generator) else rng_for(
            rng, "higher_order", name="build_higher_order_circuit.rng")
        part = _declare(SubstrateBuilder(prefix, rng=rng), c).build()
    else:
        part = substrate.part(prefix)
    rng = part.rng   # the generator after the substrate's draws (as the part's own build)

    unit = NeuronGroup(1, _UNIT_EQUATIONS, method="exact", name=f"{prefix}_unit", namespace={})
    unit.tau_readout = c.tau_readout
    unit.force_scale = c.force_scale
    unit.drive_clip = DRIVE_CLIP
    readout = Synapses(part["attractor"].group, unit, model=_READOUT_SYNAPSES,
                       name=f"{prefix}_readout_weights", namespace={})
    connect(readout)
    readout.w_ro = 0

    # analog synapses: unit -> push/pull halves of each liquid (onto this part's rows only:
    # the summed variable owns their I_ext, and only theirs)
    own = part.own_neurons
    j, g, inv, from_out = [], [], [], []
    for name, use_out in (("attractor", 0.0), ("planner", 1.0)):
        h = part[name]
        for half, targets in enumerate(_analog_targets(rng, h.size, c.input_fraction)):
            gains = float(c.input_gain / amp) * rng.uniform(1 - c.gain_spread, 1 + c.gain_spread,
                                                            size=len(targets))
            j.append(h.start - part.span[0] + targets)
            g.append(gains)
            inv.append(np.full(len(targets), float(half)))
            from_out.append(np.full(len(targets), use_out))
    analog = Synapses(unit, own, model=_ANALOG_SYNAPSES, name=f"{prefix}_analog", namespace={})
    jj = np.concatenate(j).astype(np.int32)
    connect(analog, i=np.zeros_like(jj), j=jj)
    analog.g_an = np.concatenate(g) * amp
    analog.inv = np.concatenate(inv)
    analog.from_out = np.concatenate(from_out)
    return HigherOrderCircuit(c, part, unit, readout, analog)


def attractor_target(teacher, decay: float, config: HigherOrderConfig | None = None
                     ) -> np.ndarray:
    """What the readout unit's input must be for its output to equal ``teacher``.

    The unit low-passes its input (``τ dout/dt = in − out``, ``τ`` =
    :attr:`HigherOrderConfig.tau_readout`), so the input that makes ``out`` follow
    ``teacher = F0 exp(−k t)`` is ``teacher + τ d teacher/dt = teacher · (1 − k τ)``. Fitting the
    ridge readout to the teacher itself (as before) makes the output lag it by ``τ``; free
    running, that lag is a loop gain of ``1 / (1 − k τ)`` per step too high, which a
    ``loop_gain`` below 1 had to cancel, and then cancelled for one decay rate only
    (docs/higher_order.md §3). With this target a loop gain of 1 follows every decay rate that
    the decay train tells the liquid.
    """
    c = HigherOrderConfig() if config is None else config
    k = check_number("attractor_target", "decay", decay, low=0.0)
    return np.asarray(teacher, float) * (1.0 - k * float(c.tau_readout / second))


def fit_attractor_readout(states, targets, alpha: float = 1.0, skip: int = 3) -> LinearReadout:
    """Ridge readout ``attractor states → normalised force``.

    Parameters
    ----------
    states : ndarray (n_trials, n_samples, n_neurons) or list of such per-trial arrays
        Attractor liquid states at 10 ms samples of each training trial.
    targets : same leading shape (n_trials, n_samples)
        The teacher (normalised force) at each sample.
    alpha : float
        Ridge penalty.
    skip : int
        Leading samples of each trial left out (the liquid's onset transient).
    """
    skip = check_int("fit_attractor_readout", "skip", skip, minimum=0)
    x = np.concatenate([np.asarray(s, float)[skip:] for s in states])
    y = np.concatenate([np.asarray(t, float)[skip:] for t in targets])
    return LinearReadout(alpha=alpha).fit(x, y)


def planner_features(states, samples_per_block: int = 10) -> np.ndarray:
    """The planner's features per 100 ms block: its mean state in every block up to that moment.

    Paper §4.6: "after collecting the states for the observer every 100 ms, the liquid states
    are trained for every label presented to the circuit up to that moment". Row ``b`` holds the
    mean states of blocks ``0 … b`` side by side and zeros for the blocks still to come, so a
    readout trained on every row answers at every block with what it has seen so far, and the
    last row is the whole movement (:func:`planner_sequence_features`). Why: a demonstrator's
    decay is in *when* the path bends, and one block's state forgets it within the liquid's
    ~30 ms memory (docs/higher_order.md §5).

    Parameters
    ----------
    states : ndarray (n_samples, n_neurons)
        Planner liquid states at 10 ms samples of one trial.
    samples_per_block : int
        Samples per block (10: 100 ms of 10 ms samples).

    Returns
    -------
    ndarray (n_blocks, n_blocks · n_neurons)
    """
    s = np.asarray(states, float)
    spb = check_int("planner_features", "samples_per_block", samples_per_block, minimum=1)
    n_blocks = s.shape[0] // spb
    if s.ndim != 2 or n_blocks < 1:
        raise ConfigError(f"planner_features.states: expected (n_samples, n_neurons) with at "
                          f"least one block of {spb} samples, got shape {s.shape}")
    means = block_average(s, spb, drop_partial=True)
    upto = np.tril(np.ones((n_blocks, n_blocks)))
    return (upto[:, :, None] * means[None]).reshape(n_blocks, -1)


#: Scale of the planner's features: the trace of a neuron firing at 100 Hz (100 Hz × 30 ms).
TRACE_SCALE = 3.0


def fit_planner_readout(features, targets, *, seed: int = 0,
                        hidden_layer_sizes=(30,), alpha: float = 1e-2) -> NNReadout:
    """Feed-forward readout ``planner features → (F0, decay)`` (both normalised to [0, 1]).

    ``features``: ``(n, n_features)`` rows of :func:`planner_features` of the training trials;
    ``targets``: ``(n, 2)``. A small network with a strong L2 penalty: there are few trials.
    The features are divided by :data:`TRACE_SCALE` instead of standardised per neuron: a
    neuron almost silent in the few training trials gets a tiny s.d., and a few spikes at test
    time then push its z-score, and the tanh units, far out of range (the estimates saturate).
    Predict with ``readout.predict(features / TRACE_SCALE)``.
    """
    return NNReadout(hidden_layer_sizes=hidden_layer_sizes, alpha=alpha, max_iter=2000,
                     standardize=False, seed=seed).fit(np.asarray(features, float) / TRACE_SCALE,
                                                       np.asarray(targets, float))


def planner_sequence_features(states, samples_per_block: int = 10) -> np.ndarray:
    """The planner's state sequence: its mean state in every 100 ms block, concatenated.

    Parameters
    ----------
    states : ndarray (..., n_samples, n_neurons)
        Planner liquid states at 10 ms samples of one window (leading axes: copies).

    Returns
    -------
    ndarray (..., n_blocks · n_neurons)
        One row per window: what the readout of a whole movement sees (where the path went and
        when), where :func:`planner_features` gives one row per block.
    """
    s = np.asarray(states, float)
    spb = check_int("planner_sequence_features", "samples_per_block", samples_per_block,
                    minimum=1)
    n_blocks = s.shape[-2] // spb
    if n_blocks < 1:
        raise ConfigError(f"planner_sequence_features.states: {s.shape[-2]} samples, fewer than "
                          f"one block of {spb}")
    blocks = s[..., :n_blocks * spb, :].reshape(*s.shape[:-2], n_blocks, spb, s.shape[-1])
    return blocks.mean(axis=-2).reshape(*s.shape[:-2], -1)


def fit_planner_sequence_readout(features, targets, alpha: float = 100.0) -> LinearReadout:
    """Readout ``state sequence → targets`` (:func:`planner_sequence_features` rows, one per
    movement). Ridge: with ~10² movements and 10³ features a strong L2 penalty (100) is what
    generalises; a one-layer tanh network on the same rows needs as strong a penalty and
    standardised inputs to do as well (docs/observation.md)."""
    return LinearReadout(alpha=check_number("fit_planner_sequence_readout", "alpha", alpha,
                                            low=0.0)).fit(np.asarray(features, float),
                                                          np.asarray(targets, float))


# --------------------------------------------------------------------------------- planner bank
#: The bank's analog input: the attractor's readout of the rehearsed force, ``f0_an`` (normalised
#: start force) decaying at ``k_an`` from ``onset_an``, clipped as the circuit clips its feedback.
# ``linked = 0``: the analytic target ``f0 exp(−k t)``; ``linked = 1``: ``attr_in``, the linked
# AttractorBank's readout (a summed variable its link synapses write every step).
_BANK_ANALOG = """
u_an = clip((1 - linked) * f0_an * exp(-k_an * (t - onset_an)) * int(t >= onset_an) + linked * attr_in, 0, drive_clip) : 1
attr_in : 1
linked : 1 (shared)
I_ext = g_an * (inv + (1 - 2 * inv) * u_an) : amp
g_an : amp (constant)
inv : 1 (constant)
f0_an : 1
k_an : Hz
onset_an : second
drive_clip : 1 (shared, constant)
"""


class _Bank:
    """What the banks of liquid copies share: switching all their objects on and off, and the
    input rows of one named input in every copy (``n_copies`` blocks of ``_rows`` rows,
    ``_layout``: name -> (start, stop) in a block)."""

    n_copies: int
    _rows: int
    _layout: dict

    @property
    def objects(self) -> list:
        raise NotImplementedError

    @property
    def active(self) -> bool:
        return bool(self.objects[0].active)

    @active.setter
    def active(self, value: bool) -> None:
        for o in self.objects:
            o.active = bool(value)

    def _block_rows(self, name: str) -> np.ndarray:
        a, b = self._layout[name]
        return (np.arange(self.n_copies)[:, None] * self._rows + np.arange(a, b)[None]).ravel()

    def _set_object(self, label: int | None, who: str) -> None:
        """Every copy's object rows: class ``label`` at ``label_rate``, the others at the
        baseline (``None``: all at the baseline)."""
        c = self.config
        obj = np.full((self.n_copies, c.n_classes * c.n_per_class), float(c.base_rate / Hz))
        if label is not None:
            k = check_int(who, "object_label", label, minimum=0, maximum=c.n_classes - 1)
            obj[:, k * c.n_per_class:(k + 1) * c.n_per_class] = float(c.label_rate / Hz)
        self.inputs.rate_base_[self._block_rows("object")] = obj.ravel()


class PlannerBank(_Bank):
    """``n_copies`` identical copies of the circuit's planning liquid, side by side in one merged
    ``NeuronGroup`` (and one group of inputs, one of dynamic synapses, one of input synapses).

    Every copy has the planner's structure of :func:`build_higher_order_circuit` for the same
    ``rng`` (neurons, dynamic synapses, input synapses, the push-pull analog gains), so a readout
    fitted on one copy's states applies to any copy and to the circuit's own planner. Each copy
    has its own inputs: the start-force train, the object label, the eq-12 code of a SOM label,
    and the analog input (the attractor's readout of the force rehearsed with the copy; here its
    target ``F0 exp(−k t)``, normalised by :attr:`HigherOrderConfig.force_scale`, computed by
    Brian2). Copies share no synapse: they run as independent liquids in one simulation, which is
    how many rehearsals cost one ``run()``.

    Attributes
    ----------
    config : HigherOrderConfig
    n_copies, size : int
        Copies and neurons per copy (125).
    neurons, inputs : brian2.NeuronGroup
    dynamic_synapses, input_synapses : brian2.Synapses
    """

    def __init__(self, config, n_copies, neurons, inputs, dynamic, input_syn, layout, rng):
        self.config, self.n_copies = config, int(n_copies)
        self.neurons, self.inputs = neurons, inputs
        self.dynamic_synapses, self.input_synapses = dynamic, input_syn
        self.size = len(neurons) // self.n_copies
        self._layout = layout          # input rows per copy: name -> (start, stop) in a block
        self._rows = sum(b - a for a, b in layout.values())
        self._rng = rng
        self._v_init = (13.5, 15.0)

    @property
    def objects(self) -> list:
        """Every Brian2 object of the bank, for a ``Network``."""
        return [self.neurons, self.inputs, self.dynamic_synapses, self.input_synapses]


    def start_trial(self, f0, decay, object_label, onset, rng) -> None:
        """Fresh liquids (every copy from the same random potentials drawn by ``rng``: the copies
        then differ only by their inputs' spikes), the start-force train and the analog input
        for start force ``f0`` (N) and rate ``decay`` (1/s) per copy (scalars or ``(n_copies,)``),
        the object label (``None``: none), the decay starting at ``onset`` (network time)."""
        c, m = self.config, self.n_copies
        f0 = np.broadcast_to(np.asarray(f0, float), (m,))
        decay = np.broadcast_to(np.asarray(decay, float), (m,))
        if np.any(f0 < 0) or np.any(decay <= 0) or not np.all(np.isfinite(f0 + decay)):
            raise ConfigError(f"PlannerBank.start_trial: expected start forces >= 0 N and decay "
                              f"rates > 0 /s, got {f0!r}, {decay!r}")
        gen = rng_for(rng, "planner-bank-reset")
        v = np.tile(gen.uniform(*self._v_init, size=self.size), m)
        self.neurons.v = v * mV
        self.neurons.I_exc = 0 * amp
        self.neurons.I_inh = 0 * amp
        self.neurons.trace = 0
        self.dynamic_synapses.u = 0
        self.dynamic_synapses.x_res = 1
        u = np.minimum(f0 / c.force_scale, 1.0)
        self.neurons.f0_an = np.repeat(f0 / c.force_scale, self.size)
        self.neurons.k_an = np.repeat(decay, self.size) * Hz
        self.neurons.onset_an = onset
        rate = float(c.start_rate / Hz)
        self.inputs.rate_base_[self._block_rows("start")] = np.repeat(u * rate, c.n_start)
        self._set_object(object_label, "PlannerBank.start_trial")

    def set_som_labels(self, labels) -> None:
        """Encode one SOM label per copy (``(n_copies,)`` ints, ``row · side + column``; eq 12
        with its rate noise); a negative label silences that copy's code."""
        c = self.config
        lab = np.asarray(labels, dtype=int).reshape(-1)
        if lab.shape != (self.n_copies,) or np.any(lab >= c.som_side ** 2):
            raise ConfigError(f"PlannerBank.set_som_labels: expected {self.n_copies} labels below "
                              f"{c.som_side ** 2}, got {labels!r}")
        side = max(c.som_side - 1, 1)
        values = np.stack([np.maximum(lab, 0) // c.som_side, np.maximum(lab, 0) % c.som_side],
                          axis=1) / side
        rates = population_rates(values, c.n_per_dim, rng=self._rng)
        rates[lab < 0] = 0.0
        self.inputs.rate_base_[self._block_rows("som")] = rates.ravel()

    def states(self) -> np.ndarray:
        """The liquid states now (filtered spikes, ``trace``), shape ``(n_copies, size)``."""
        # a copy: Brian2 hands out a view of its state array, which the next step overwrites
        return np.array(self.neurons.trace_[:], copy=True).reshape(self.n_copies, self.size)


def _liquid_structure(circuit: HigherOrderCircuit, name: str, inputs: tuple,
                      from_out: float) -> dict:
    """Liquid ``name``'s neurons, internal synapses, the input rows ``inputs`` and its analog
    gains (the analog synapses whose ``from_out`` is ``from_out``), cut out of a built circuit."""
    sub, h = circuit.substrate, circuit.substrate[name]
    a, b = h.start, h.stop
    n = sub.neurons
    dyn = sub.dynamic_synapses
    di, dj = np.asarray(dyn.i[:]), np.asarray(dyn.j[:])
    keep = (di >= a) & (di < b) & (dj >= a) & (dj < b)
    ins = sub.input_synapses
    ii, ij = np.asarray(ins.i[:]), np.asarray(ins.j[:])
    row_map = np.full(len(sub.inputs), -1)
    layout, pos = {}, 0
    for k in inputs:
        r0, r1 = sub.input(k).start, sub.input(k).stop
        row_map[r0:r1] = np.arange(pos, pos + r1 - r0)
        layout[k] = (pos, pos + r1 - r0)
        pos += r1 - r0
    ikeep = (ij >= a) & (ij < b) & (row_map[ii] >= 0)
    an = circuit.analog_synapses
    aj = np.asarray(an.j[:])
    g_an, inv = np.zeros(b - a), np.zeros(b - a)
    sel = (np.asarray(an.from_out[:]) == from_out) & (aj >= a) & (aj < b)
    g_an[aj[sel] - a] = np.asarray(an.g_an_[:])[sel]
    inv[aj[sel] - a] = np.asarray(an.inv[:])[sel]
    return {
        "neurons": {k: np.asarray(getattr(n, k + "_")[a:b]) for k in
                    ("I_bg", "tau_refrac", "v_rest", "v_thresh", "v_reset", "R_in", "is_exc")},
        "shared": {k: getattr(n, k)[:] for k in ("tau_m", "tau_exc", "tau_inh", "tau_state")},
        "dynamic": {"i": di[keep] - a, "j": dj[keep] - a,
                    **{k: np.asarray(getattr(dyn, k + "_")[:])[keep]
                       for k in ("A", "U", "D", "F", "exc_syn", "delay")}},
        "input": {"i": row_map[ii[ikeep]], "j": ij[ikeep] - a,
                  **{k: np.asarray(getattr(ins, k + "_")[:])[ikeep]
                     for k in ("w", "exc_syn", "delay")}},
        "analog": {"g_an": g_an, "inv": inv},
        "layout": layout, "rows": pos, "size": b - a,
    }


def _tile_liquid(st: dict, m: int, analog: str, prefix: str) -> tuple:
    """``m`` copies of the liquid structure ``st`` (:func:`_liquid_structure`) as four merged
    Brian2 objects: neurons (the LIF equations with ``analog``'s ``I_ext``), their Poisson
    inputs, the dynamic synapses and the input synapses (no synapse between copies)."""
    n, rows = st["size"], st["rows"]
    eqs = LIF_EQUATIONS.replace("I_ext : amp\n", "") + analog
    neurons = NeuronGroup(m * n, eqs, threshold=LIF_THRESHOLD, reset=LIF_RESET,
                          refractory="tau_refrac", method="exponential_euler",
                          name=f"{prefix}_neurons", namespace={})
    for k, v in st["shared"].items():
        setattr(neurons, k, v)
    for k, v in st["neurons"].items():
        getattr(neurons, k + "_")[:] = np.tile(v, m)
    neurons.g_an_[:] = np.tile(st["analog"]["g_an"], m)
    neurons.inv = np.tile(st["analog"]["inv"], m)
    neurons.drive_clip = DRIVE_CLIP
    inputs = NeuronGroup(m * rows, INPUT_EQUATIONS, threshold=INPUT_THRESHOLD,
                         name=f"{prefix}_inputs", namespace={})

    def tile(spec, n_pre, n_post):
        off = np.arange(m)[:, None]
        return ((spec["i"][None] + off * n_pre).ravel().astype(np.int32),
                (spec["j"][None] + off * n_post).ravel().astype(np.int32))

    dynamic = Synapses(neurons, neurons, DYNAMIC_SYNAPSE_MODEL, on_pre=DYNAMIC_SYNAPSE_ON_PRE,
                       name=f"{prefix}_dynamic", namespace={})
    i, j = tile(st["dynamic"], n, n)
    connect(dynamic, i=i, j=j)
    for k in ("A", "U", "D", "F", "exc_syn", "delay"):
        getattr(dynamic, k + "_")[:] = np.tile(st["dynamic"][k], m)
    dynamic.u = 0
    dynamic.x_res = 1
    input_syn = Synapses(inputs, neurons, STATIC_SYNAPSE_MODEL, on_pre=STATIC_SYNAPSE_ON_PRE,
                         name=f"{prefix}_input", namespace={})
    i, j = tile(st["input"], rows, n)
    connect(input_syn, i=i, j=j)
    for k in ("w", "exc_syn", "delay"):
        getattr(input_syn, k + "_")[:] = np.tile(st["input"][k], m)
    return neurons, inputs, dynamic, input_syn


def _unbuilt(circuit: HigherOrderCircuit) -> None:
    """Mark a prototype circuit as read, never run (no "unused object" warning)."""
    for o in circuit.objects:
        o._network = "structure only"


def build_planner_bank(config: HigherOrderConfig | None = None, n_copies: int = 16, *, rng,
                       prefix: str = "planner_bank") -> PlannerBank:
    """``n_copies`` copies of the planning liquid of ``build_higher_order_circuit(config,
    rng=rng)`` (the same structure), as four merged Brian2 objects named ``f"{prefix}_neurons"``,
    ``_inputs``, ``_dynamic``, ``_input`` (never runs anything).

    ``rng`` (a Generator or an int seed) is the circuit's structure source; the inputs' eq-12
    noise comes from a generator derived from it. The analog input is the analytic target until
    an :class:`AttractorBank` is linked to the bank (:meth:`AttractorBank.link`).
    """
    config = HigherOrderConfig() if config is None else config
    m = check_int("build_planner_bank", "n_copies", n_copies, minimum=1)
    gen = rng if isinstance(rng, np.random.Generator) else rng_for(rng, "higher_order")
    proto = build_higher_order_circuit(config, rng=gen, prefix=f"{prefix}_proto")
    st = _liquid_structure(proto, "planner", ("start", "object", "som"), from_out=1.0)
    _unbuilt(proto)
    noise = rng_for(int(gen.integers(2**63)), "planner-bank-noise")
    neurons, inputs, dynamic, input_syn = _tile_liquid(st, m, _BANK_ANALOG, prefix)
    neurons.k_an = 1 * Hz
    inputs.rate_base = float(config.base_rate / Hz) * Hz
    inputs.rate_base_[np.concatenate([np.arange(*st["layout"]["som"]) + c * st["rows"]
                                      for c in range(m)])] = 0.0
    return PlannerBank(config, m, neurons, inputs, dynamic, input_syn, st["layout"], noise)


# The attractor bank's readout units, one row per copy, free running (closed loop) only.
_BANK_UNIT = """
dout/dt = (out_in + out_bias - out) / tau_readout : 1
out_in : 1
out_bias : 1 (shared, constant)
tau_readout : second (shared, constant)
loop_gain : 1 (shared, constant)
drive_clip : 1 (shared, constant)
force_scale : 1 (shared, constant)
fed_back = clip(out, 0, drive_clip) : 1
drive = loop_gain * fed_back : 1
force = force_scale * fed_back : 1
"""
_BANK_DRIVE = """
I_ext = g_an * (inv + (1 - 2 * inv) * drive_in) : amp
drive_in : 1
g_an : amp (constant)
inv : 1 (constant)
drive_clip : 1 (shared, constant)
"""


class AttractorBank(_Bank):
    """``n_copies`` copies of a trained circuit's attractor liquid and its readout unit, running
    free (the readout fed back as the liquid's analog drive, as in Fig 17 after training), side
    by side in merged Brian2 objects; :meth:`link` feeds each copy's readout to the same copy of
    a :class:`PlannerBank` as its analog input (paper Fig 9: the planning liquid reads "the
    readout trained by the attractor circuit that outputs the decreasing force").

    Every copy has the trained circuit's attractor structure and readout weights, so it is that
    attractor, told its own ``(F0, decay)`` by its start-force and decay trains
    (:meth:`start_trial`), with its own input spikes and starting potentials.

    Attributes
    ----------
    config : HigherOrderConfig
        The trained circuit's.
    n_copies, size : int
    neurons, inputs, unit : brian2.NeuronGroup
        The liquids, their Poisson inputs, the readout units (``out``, ``force`` N).
    dynamic_synapses, input_synapses, readout_synapses, drive_synapses : brian2.Synapses
    link_synapses : brian2.Synapses or None
        Unit → linked planner copy (:meth:`link`).
    """

    def __init__(self, config, n_copies, liquid: tuple, readout: tuple, layout):
        self.config, self.n_copies = config, int(n_copies)
        self.neurons, self.inputs, self.dynamic_synapses, self.input_synapses = liquid
        self.unit, self.readout_synapses, self.drive_synapses = readout
        self.size = len(self.neurons) // self.n_copies
        self._layout = layout
        self._rows = sum(b - a for a, b in layout.values())
        self.link_synapses = None

    @property
    def objects(self) -> list:
        """Every Brian2 object of the bank (and its link), for a ``Network``."""
        objs = [self.neurons, self.inputs, self.dynamic_synapses, self.input_synapses,
                self.unit, self.readout_synapses, self.drive_synapses]
        return objs + ([self.link_synapses] if self.link_synapses is not None else [])

    def link(self, planner: PlannerBank, prefix: str) -> None:
        """Feed copy ``c``'s readout (``clip(out, 0, DRIVE_CLIP)``) to copy ``c`` of ``planner``
        as its analog input, in place of the analytic target (``Synapses`` named
        ``f"{prefix}_link"``; call once, before the ``Network`` is made)."""
        if not isinstance(planner, PlannerBank) or planner.n_copies != self.n_copies:
            raise ConfigError(f"AttractorBank.link.planner: expected a PlannerBank of "
                              f"{self.n_copies} copies, got {planner!r}")
        if self.link_synapses is not None:
            raise ConfigError("AttractorBank.link: the bank is already linked to a planner")
        syn = Synapses(self.unit, planner.neurons,
                       "w_link : 1\nattr_in_post = w_link * fed_back_pre : 1 (summed)",
                       name=f"{prefix}_link", namespace={})
        # two synapses onto every planner neuron: from its own copy's unit and from unit 0
        # (:meth:`start_trial` weighs one of them 1, the other 0)
        j = np.arange(len(planner.neurons), dtype=np.int32)
        connect(syn, i=np.concatenate([j // planner.size, np.zeros_like(j)]).astype(np.int32),
                j=np.concatenate([j, j]))
        planner.neurons.linked = 1.0
        self.link_synapses = syn
        self._share(False)

    def _share(self, shared: bool) -> None:
        """Weigh the link: every planner copy reads its own copy's unit, or (``shared``) unit 0
        (the link's synapses are made in that order: own units first)."""
        n = len(self.link_synapses) // 2
        w = np.zeros(2 * n)
        w[slice(n, None) if shared else slice(0, n)] = 1.0
        self.link_synapses.w_link = w


    def start_trial(self, f0, decay, object_label, rng) -> None:
        """Fresh liquids (potentials drawn by ``rng``, the same for every copy), the readouts at
        their start values, and each copy's start-force and decay trains for start force ``f0``
        (N) and rate ``decay`` (1/s) (scalars or ``(n_copies,)``; clipped into ``[0,
        force_scale]`` and ``decay_range``, the range the trains code), the object class
        ``object_label`` (``None``: none).

        Copies told the same parameters all read one attractor run, copy 0's (the agent has one
        attractor, and one ``(F0, decay)`` gives one readout): a linked planner's copies then
        share their analog input, so a difference between them is their labels' alone."""
        c, m = self.config, self.n_copies
        f0 = np.broadcast_to(np.asarray(f0, float), (m,))
        decay = np.broadcast_to(np.asarray(decay, float), (m,))
        if not np.all(np.isfinite(f0 + decay)):
            raise ConfigError(f"AttractorBank.start_trial: expected finite start forces and "
                              f"decay rates, got {f0!r}, {decay!r}")
        if self.link_synapses is not None:
            self._share(bool(np.all(f0 == f0[0]) and np.all(decay == decay[0])))
        u = np.clip(f0, 0.0, c.force_scale) / c.force_scale
        lo, hi = c.decay_range
        v_k = (np.clip(decay, lo, hi) - lo) / (hi - lo)
        gen = rng_for(rng, "attractor-bank-reset")
        self.neurons.v = np.tile(gen.uniform(13.5, 15.0, size=self.size), m) * mV
        self.neurons.I_exc = 0 * amp
        self.neurons.I_inh = 0 * amp
        self.neurons.trace = 0
        self.dynamic_synapses.u = 0
        self.dynamic_synapses.x_res = 1
        self.unit.out = u
        rate = float(c.start_rate / Hz)
        self.inputs.rate_base_[self._block_rows("start")] = np.repeat(u * rate, c.n_start)
        self.inputs.rate_base_[self._block_rows("decay")] = np.repeat(
            rate * (0.1 + 0.9 * v_k), c.n_start)
        self._set_object(object_label, "AttractorBank.start_trial")

    def forces(self) -> np.ndarray:
        """Each copy's readout force now (N, ``(n_copies,)``)."""
        return np.array(self.unit.force_[:], copy=True)


def build_attractor_bank(circuit: HigherOrderCircuit, n_copies: int = 16, *,
                         prefix: str = "attractor_bank") -> AttractorBank:
    """``n_copies`` free-running copies of ``circuit``'s trained attractor (its structure and
    installed readout weights, :meth:`HigherOrderCircuit.set_weights`), as seven merged Brian2
    objects named ``f"{prefix}_neurons"``, ``_inputs``, ``_dynamic``, ``_input``, ``_unit``,
    ``_readout``, ``_drive`` (never runs anything)."""
    if not isinstance(circuit, HigherOrderCircuit) or not circuit.fitted:
        raise ConfigError(f"build_attractor_bank.circuit: expected a HigherOrderCircuit with "
                          f"fitted readout weights, got {circuit!r}")
    m = check_int("build_attractor_bank", "n_copies", n_copies, minimum=1)
    c = circuit.config
    st = _liquid_structure(circuit, "attractor", ("start", "decay", "object"), from_out=0.0)
    neurons, inputs, dynamic, input_syn = _tile_liquid(st, m, _BANK_DRIVE, prefix)
    inputs.rate_base = float(c.base_rate / Hz) * Hz
    n = st["size"]
    unit = NeuronGroup(m, _BANK_UNIT, method="exact", name=f"{prefix}_unit", namespace={})
    unit.tau_readout = c.tau_readout
    unit.loop_gain = c.loop_gain
    unit.drive_clip = DRIVE_CLIP
    unit.force_scale = c.force_scale
    unit.out_bias = float(circuit.unit.out_bias_[0])
    w = np.asarray(circuit.readout_synapses.w_ro_[:], float)
    rows = np.asarray(circuit.readout_synapses.i[:])   # indices into the attractor liquid
    readout = Synapses(neurons, unit, _READOUT_SYNAPSES, name=f"{prefix}_readout", namespace={})
    i = np.arange(m * n, dtype=np.int32)
    connect(readout, i=i, j=(i // n).astype(np.int32))
    weights = np.zeros(n)
    weights[rows] = w
    readout.w_ro = np.tile(weights, m)
    drive = Synapses(unit, neurons, "drive_in_post = drive_pre : 1 (summed)",
                     name=f"{prefix}_drive", namespace={})
    connect(drive, i=(i // n).astype(np.int32), j=i)
    return AttractorBank(c, m, (neurons, inputs, dynamic, input_syn), (unit, readout, drive),
                         st["layout"])
