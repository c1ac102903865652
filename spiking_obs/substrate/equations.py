"""Neuron and synapse models of every liquid (docs/model.md §3), after Maass, Natschläger & Markram (2002).

Neuron: leaky integrate-and-fire with current-based exponential PSCs
---------------------------------------------------------------------
::

    dv/dt      = (v_rest - v + R_in (I_exc + I_inh + I_bg + I_ext)) / tau_m   (unless refractory)
    dI_exc/dt  = -I_exc / tau_exc          excitatory PSCs (3 ms)
    dI_inh/dt  = -I_inh / tau_inh          inhibitory PSCs (6 ms)
    dtrace/dt  = -trace / tau_state        liquid state (30 ms), +1 per spike
    spike: v > v_thresh  →  v = v_reset, trace += 1, refractory for tau_refrac

The refractory period, threshold, reset, input resistance and background current are
**per-neuron variables**, so excitatory (3 ms refractory) and inhibitory (2 ms) neurons of every
liquid and column live in *one* ``NeuronGroup`` (see :mod:`spiking_obs.substrate.liquid`). The synaptic time
constant belongs to the *current* (``I_exc`` decays with 3 ms, ``I_inh`` with 6 ms, whatever the
postsynaptic type), so ``tau_exc``, ``tau_inh``, ``tau_m`` and ``tau_state`` are variables *shared*
by the group: Brian2 then computes each ``exp(-dt/tau)`` once per step instead of once per neuron,
which halved the state update (Cython, 1175 neurons: 30 → 15 µs per step). ``is_exc`` (1/0) marks
the type; ``x, y, z`` hold the neuron's grid position inside its liquid.

The state ``trace`` is what online readouts (critic, actors, the distance readout) read inside a
simulation: it equals the offline liquid state, the spike train filtered with the kernel
``exp(-t / 30 ms)``, i.e. ``trace(t) = sum_{t_k < t} exp(-(t - t_k) / tau_state)``. (Brian2 applies
the +1 in the reset of the spike's own step and a ``StateMonitor`` with ``when='start'`` sees it one
step later, so a recorded sample is the filter evaluated ``dt`` earlier: a factor
``exp(dt / tau_state)`` = 1.0033 at dt = 0.1 ms.)

Background current: Maass et al. (2002) give ``I_b = 13.5 nA`` (the Brian2 example
``examples/frompapers/Maass_Natschlaeger_Markram_2002.py`` uses that constant); their later liquids
(and CSIM's defaults) draw it per neuron, uniformly from [13.5, 14.5] nA. We draw it uniformly from
``[i_background_low, i_background_high]`` = **[13.5, 14.5] nA** by default (``R_in · I_b`` stays
below the 15 mV threshold, so a liquid is silent without input); set both ends to 13.5 nA for the
2002 constant.

Synapses: dynamic (Tsodyks–Markram) and static ("analog"), both with per-synapse delays
-----------------------------------------------------------------------------------------
The dynamic synapse follows Markram, Wang & Tsodyks (1998) as used by Maass 2002: the amplitude of
the n-th PSC is ``A u_n R_n`` with ``u_1 = U``, ``R_1 = 1`` and, for an inter-spike interval Δ,
``u_{n+1} = U + u_n (1 - U) exp(-Δ/F)``, ``R_{n+1} = 1 + (R_n - u_n R_n - 1) exp(-Δ/D)``.
It is written in Brian2's *event-driven* form: ``u`` and ``x`` (= R) relax between spikes by the
analytic solution applied at the next spike, so a synapse costs nothing between spikes::

    du/dt = -u / F        (event-driven)      on_pre:  u += U (1 - u)
    dx/dt = (1 - x) / D   (event-driven)               r = u x ; x -= r
                                                       I_exc_post += A r   (or I_inh_post)

The PSC's time constant is the target current's (3 ms excitatory, 6 ms inhibitory): adding the
jump ``A u x`` to an exponentially decaying postsynaptic current is exactly Maass's ``A · y(t)``
with ``dy/dt = -y / tau_I``, without a clock-driven variable per synapse. ``exc_syn`` (1/0) routes
the PSC to ``I_exc`` or ``I_inh`` (inhibitory ``A`` are negative), so one ``Synapses`` object holds
all four connection types. Static synapses add a fixed ``w`` the same way.

Parameters (Maass et al. 2002, their appendix): U, D, F drawn from Gaussians with s.d. 50 % of the
means below (a value ≤ 0, or U > 1, is replaced by a draw from uniform(0, 2·mean), U capped at 1);
``A`` drawn from a gamma distribution with s.d. 100 % of its mean; connection probability
``C exp(-(d/λ)^2)``, λ = 2; delays 1.5 ms (EE) and 0.8 ms (others).

========  =====  =======  =======  ========  =====  ========
type      U      D (s)    F (s)    A (nA)    C      delay
========  =====  =======  =======  ========  =====  ========
EE        0.5    1.1      0.05     30        0.3    1.5 ms
EI        0.05   0.125    1.2      60        0.2    0.8 ms
IE        0.25   0.7      0.02     -19       0.4    0.8 ms
II        0.32   0.144    0.06     -19       0.1    0.8 ms
========  =====  =======  =======  ========  =====  ========

(EI is excitatory → inhibitory.) Input synapses in Maass 2002 are static, 18 nA onto excitatory and
9 nA onto inhibitory neurons (:data:`INPUT_WEIGHT_EXC`, :data:`INPUT_WEIGHT_INH`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from brian2 import Hz, Mohm, amp, mV, ms, nA, ohm, second, volt

from spiking_obs.config import (check_delay, check_instance, check_number, check_probability,
                                check_quantity)
from spiking_obs.config import nested, number, quantity, validate_fields
from spiking_obs.errors import ConfigError

__all__ = ["LIFConfig", "SynapseTypeConfig", "DynamicSynapseConfig", "LIF_EQUATIONS",
           "LIF_THRESHOLD", "LIF_RESET", "DYNAMIC_SYNAPSE_MODEL", "DYNAMIC_SYNAPSE_ON_PRE",
           "STATIC_SYNAPSE_MODEL", "STATIC_SYNAPSE_ON_PRE", "INPUT_WEIGHT_EXC", "INPUT_WEIGHT_INH",
           "CONNECTION_TYPES", "lif_rate", "tm_steady_state", "draw_positive", "draw_amplitudes"]


#: Maass 2002 static input synapse onto an excitatory / inhibitory neuron.
INPUT_WEIGHT_EXC = 18 * nA
INPUT_WEIGHT_INH = 9 * nA

#: Connection types, (pre, post) with "E"/"I".
CONNECTION_TYPES = ("ee", "ei", "ie", "ii")

LIF_EQUATIONS = """
dv/dt = (v_rest - v + R_in * (I_exc + I_inh + I_bg + I_ext)) / tau_m : volt (unless refractory)
dI_exc/dt = -I_exc / tau_exc : amp
dI_inh/dt = -I_inh / tau_inh : amp
dtrace/dt = -trace / tau_state : 1
I_ext : amp
I_bg : amp (constant)
tau_m : second (shared, constant)
tau_exc : second (shared, constant)
tau_inh : second (shared, constant)
tau_state : second (shared, constant)
tau_refrac : second (constant)
v_rest : volt (constant)
v_thresh : volt (constant)
v_reset : volt (constant)
R_in : ohm (constant)
is_exc : 1 (constant)
x : 1 (constant)
y : 1 (constant)
z : 1 (constant)
"""
LIF_THRESHOLD = "v > v_thresh"
LIF_RESET = "v = v_reset\ntrace += 1"

DYNAMIC_SYNAPSE_MODEL = """
A : amp (constant)
U : 1 (constant)
D : second (constant)
F : second (constant)
exc_syn : 1 (constant)
du/dt = -u / F : 1 (event-driven)
dx_res/dt = (1 - x_res) / D : 1 (event-driven)
"""
# u jumps first and is used at once (u_1 = U); the resources x_res then drop by what was released.
DYNAMIC_SYNAPSE_ON_PRE = """
u += U * (1 - u)
r_rel = u * x_res
I_exc_post += exc_syn * A * r_rel
I_inh_post += (1 - exc_syn) * A * r_rel
x_res -= r_rel
"""

STATIC_SYNAPSE_MODEL = """
w : amp (constant)
exc_syn : 1 (constant)
"""
STATIC_SYNAPSE_ON_PRE = """
I_exc_post += exc_syn * w
I_inh_post += (1 - exc_syn) * w
"""


@dataclass(frozen=True)
class LIFConfig:
    """Leaky integrate-and-fire parameters (Maass et al. 2002 defaults).

    Attributes
    ----------
    tau_m : Quantity (time)
        Membrane time constant, 30 ms.
    v_rest, v_thresh, v_reset : Quantity (voltage)
        Resting potential 0 mV, threshold 15 mV, reset 13.5 mV.
    v_init_low, v_init_high : Quantity (voltage)
        Initial membrane potentials are drawn uniformly from [13.5, 15] mV.
    refractory_exc, refractory_inh : Quantity (time)
        Absolute refractory period, 3 ms (excitatory), 2 ms (inhibitory).
    r_in : Quantity (resistance)
        Input resistance, 1 MΩ.
    i_background_low, i_background_high : Quantity (current)
        Background current drawn per neuron uniformly from this range, default [13.5, 14.5] nA
        (equal ends give a constant; see the module docstring).
    tau_exc, tau_inh : Quantity (time)
        Decay of excitatory (3 ms) and inhibitory (6 ms) postsynaptic currents.
    tau_state : Quantity (time)
        Time constant of the liquid-state ``trace``, 30 ms.
    """

    tau_m: object = quantity(30 * ms, second, positive=True)
    v_rest: object = quantity(0 * mV, volt)
    v_thresh: object = quantity(15 * mV, volt)
    v_reset: object = quantity(13.5 * mV, volt)
    v_init_low: object = quantity(13.5 * mV, volt)
    v_init_high: object = quantity(15 * mV, volt)
    refractory_exc: object = quantity(3 * ms, second, nonnegative=True)
    refractory_inh: object = quantity(2 * ms, second, nonnegative=True)
    r_in: object = quantity(1 * Mohm, ohm, positive=True)
    i_background_low: object = quantity(13.5 * nA, amp)
    i_background_high: object = quantity(14.5 * nA, amp)
    tau_exc: object = quantity(3 * ms, second, positive=True)
    tau_inh: object = quantity(6 * ms, second, positive=True)
    tau_state: object = quantity(30 * ms, second, positive=True)

    def __post_init__(self):
        validate_fields(self)
        if not self.v_reset < self.v_thresh:
            raise ConfigError(f"LIFConfig.v_reset: must be below v_thresh={self.v_thresh!r}, got "
                              f"{self.v_reset!r}")
        if self.v_init_high < self.v_init_low:
            raise ConfigError(f"LIFConfig.v_init_high: must be >= v_init_low={self.v_init_low!r},"
                              f" got {self.v_init_high!r}")
        if self.i_background_high < self.i_background_low:
            raise ConfigError("LIFConfig.i_background_high: must be >= i_background_low="
                              f"{self.i_background_low!r}, got {self.i_background_high!r}")


@dataclass(frozen=True)
class SynapseTypeConfig:
    """Mean parameters of one connection type (EE, EI, IE or II).

    Attributes
    ----------
    c : float
        Peak connection probability of ``C exp(-(d/λ)^2)``, in [0, 1].
    U : float
        Mean utilisation (release probability), in (0, 1].
    D, F : Quantity (time)
        Mean depression and facilitation time constants (> 0).
    A : Quantity (current)
        Mean PSC scale; negative for inhibitory (I*) types.
    delay : Quantity (time)
        Transmission delay (≥ 0, a multiple of dt).
    """

    c: float
    U: float
    D: object
    F: object
    A: object
    delay: object

    def __post_init__(self):
        check_probability(self, "c", self.c)
        check_number(self, "U", self.U, low=0.0, high=1.0, low_open=True)
        check_quantity(self, "D", self.D, second, positive=True)
        check_quantity(self, "F", self.F, second, positive=True)
        check_quantity(self, "A", self.A, amp)
        check_quantity(self, "delay", self.delay, second, nonnegative=True)


def _ee():
    return SynapseTypeConfig(c=0.3, U=0.5, D=1.1 * second, F=0.05 * second, A=30 * nA,
                             delay=1.5 * ms)


def _ei():
    return SynapseTypeConfig(c=0.2, U=0.05, D=0.125 * second, F=1.2 * second, A=60 * nA,
                             delay=0.8 * ms)


def _ie():
    return SynapseTypeConfig(c=0.4, U=0.25, D=0.7 * second, F=0.02 * second, A=-19 * nA,
                             delay=0.8 * ms)


def _ii():
    return SynapseTypeConfig(c=0.1, U=0.32, D=0.144 * second, F=0.06 * second, A=-19 * nA,
                             delay=0.8 * ms)


@dataclass(frozen=True)
class DynamicSynapseConfig:
    """Tsodyks–Markram recurrent synapses of a liquid, per connection type (Maass 2002 defaults).

    Attributes
    ----------
    ee, ei, ie, ii : SynapseTypeConfig
        Means per type (pre → post; ``ei`` is excitatory → inhibitory).
    lam : float
        λ of the connection probability ``C exp(-(d/λ)^2)``, in grid units (2).
    parameter_cv : float
        s.d./mean of U, D and F (0.5).
    amplitude_cv : float
        s.d./mean of A (1.0; gamma distributed). 0 gives every synapse the mean.
    weight_scale : float
        Multiplies every A (1.0); a knob to tune a liquid's activity.
    autapses : bool
        Allow a neuron to connect to itself (False).
    """

    ee: SynapseTypeConfig = nested(SynapseTypeConfig, _ee)  # noqa: RUF009 - a field()
    ei: SynapseTypeConfig = nested(SynapseTypeConfig, _ei)  # noqa: RUF009 - a field()
    ie: SynapseTypeConfig = nested(SynapseTypeConfig, _ie)  # noqa: RUF009 - a field()
    ii: SynapseTypeConfig = nested(SynapseTypeConfig, _ii)  # noqa: RUF009 - a field()
    lam: float = number(2.0, low=0.0, low_open=True)
    parameter_cv: float = number(0.5, low=0.0)
    amplitude_cv: float = number(1.0, low=0.0)
    weight_scale: float = number(1.0, low=0.0)
    autapses: bool = False

    def __post_init__(self):
        validate_fields(self)
        for t in ("ee", "ei"):
            if getattr(self, t).A < 0 * nA:
                raise ConfigError(f"DynamicSynapseConfig.{t}.A: an excitatory synapse needs A >= 0,"
                                  f" got {getattr(self, t).A!r}")
        for t in ("ie", "ii"):
            if getattr(self, t).A > 0 * nA:
                raise ConfigError(f"DynamicSynapseConfig.{t}.A: an inhibitory synapse needs A <= 0,"
                                  f" got {getattr(self, t).A!r}")
        check_instance("DynamicSynapseConfig", "autapses", self.autapses, bool)

    def check_delays(self, dt) -> None:
        """Raise :class:`ConfigError` unless every type's delay is a multiple of ``dt``."""
        for t in CONNECTION_TYPES:
            check_delay(f"DynamicSynapseConfig.{t}", "delay", getattr(self, t).delay, dt)


# --------------------------------------------------------------------------------------------
# Parameter draws (numpy Generator, so the network is the same on every target)
# --------------------------------------------------------------------------------------------

def draw_positive(rng: np.random.Generator, mean: float, cv: float, size: int,
                  upper: float | None = None) -> np.ndarray:
    """Gaussian draws (s.d. ``cv·mean``) with non-positive values (or values above ``upper``)
    replaced by uniform(0, 2·mean) draws (capped at ``upper``), as in Maass et al. 2002."""
    vals = rng.normal(mean, cv * mean, size=size) if cv > 0 else np.full(size, float(mean))
    hi = 2 * mean if upper is None else min(2 * mean, upper)
    bad = (vals <= 0) | ((vals > upper) if upper is not None else False)
    n_bad = int(np.count_nonzero(bad))
    if n_bad:
        repl = rng.uniform(0, hi, size=n_bad)
        repl[repl <= 0] = mean  # a draw of exactly 0 (measure zero) falls back to the mean
        vals[bad] = repl
    return vals


def draw_amplitudes(rng: np.random.Generator, mean: float, cv: float, size: int) -> np.ndarray:
    """Gamma-distributed magnitudes with mean ``|mean|`` and s.d. ``cv·|mean|``, sign of ``mean``."""
    m = abs(mean)
    if cv == 0 or m == 0:
        return np.full(size, float(mean))
    shape = 1.0 / cv ** 2
    return np.sign(mean) * rng.gamma(shape, m / shape, size=size)


# --------------------------------------------------------------------------------------------
# Analytic references (used by tests and to pick weights)
# --------------------------------------------------------------------------------------------

def lif_rate(current, config: LIFConfig | None = None):
    """Analytic firing rate of the LIF neuron under a constant total input current.

    ``f = 1 / (t_ref + tau_m ln((R I - v_reset') / (R I - v_thresh')))`` for
    ``R I > v_thresh'`` (primes: relative to ``v_rest``), else 0.

    Parameters
    ----------
    current : Quantity (current), scalar or array
        Constant input ``I_bg + I_ext``.
    config : LIFConfig, optional
        The neuron; excitatory refractoriness is used.

    Returns
    -------
    Quantity (Hz)
    """
    cfg = config or LIFConfig()
    check_quantity("lif_rate", "current", current, amp)
    drive = np.asarray(current * cfg.r_in / mV, dtype=float)
    th = float((cfg.v_thresh - cfg.v_rest) / mV)
    re = float((cfg.v_reset - cfg.v_rest) / mV)
    with np.errstate(divide="ignore", invalid="ignore"):
        isi = float(cfg.refractory_exc / second) + float(cfg.tau_m / second) * np.log(
            (drive - re) / (drive - th))
        rate = np.where(drive > th, 1.0 / isi, 0.0)
    return rate * Hz


def tm_steady_state(U: float, D, F, interval) -> tuple[float, float]:
    """Steady state of the Tsodyks–Markram synapse under periodic spikes.

    Returns ``(u*, R*)``: utilisation and available resources at each spike once the response has
    settled, so the steady PSC is ``A u* R*`` (the first PSC is ``A U``)::

        u* = U / (1 - (1 - U) e^{-Δ/F}),   R* = (1 - e^{-Δ/D}) / (1 - (1 - u*) e^{-Δ/D})
    """
    ef = float(np.exp(-float(interval / F)))
    ed = float(np.exp(-float(interval / D)))
    u = U / (1 - (1 - U) * ef)
    r = (1 - ed) / (1 - (1 - u) * ed)
    return u, r
