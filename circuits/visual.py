"""Ventral visual stream: object image → class label (paper §4.3, docs/model.md §6 ventral).

Pipeline
--------
1. **Laplacian sharpening**: ``s = x − k·∇²x`` (``scipy.ndimage.laplace``), ``k`` =
   :attr:`VentralConfig.sharpen`, after scaling the image to [0, 1].
2. **Four Gabor filters**, orientations 0, π/4, π/2, 3π/4 (the paper's list is garbled; this is
   the interpretation in docs/model.md §6). Each is a quadrature pair (even/cosine and odd/sine kernel, written
   here with numpy), and the **Gabor energy** is ``sqrt(even² + odd²)``.
3. **Four 5×5 grids** (100 input neurons): the energy image of each orientation is averaged over a
   5×5 tiling of the image; each neuron fires Poisson spikes at
   ``rate_min + (rate_max − rate_min) · E / max(E)``, ``E`` its pooled energy and ``max(E)`` the
   image's largest over the 100 cells (so the code does not depend on image contrast).
4. A **recurrent liquid** (the substrate's LSM) driven by the 100 inputs.
5. A **linear-regression readout** (one-vs-rest ridge on the sampled liquid states; label = argmax).

All images are presented in **one** long run: the input rates are a :class:`brian2.TimedArray`
indexed by presentation slot, so the cost is one ``run()`` for the whole set.

Brian2 objects built by :func:`build_ventral_stream` (prefix ``"ventral"`` by default; all named)
---------------------------------------------------------------------------------------------
``ventral_neurons``   the liquid (merged LIF group of :mod:`spiking_obs.substrate.liquid`); its subgroup
                      ``ventral_liquid`` is ``stream.liquid.group``. Monitor ``v``, ``trace``,
                      spikes.
``ventral_inputs``    the 100 Poisson grid neurons (``stream.gabor``; row = orientation · 25 +
                      row · 5 + column); ``rate_base`` holds the current image's rates.
``ventral_dynamic``   the liquid's recurrent dynamic synapses.
``ventral_input``     grid → liquid synapses.
``ventral_presenter`` the network operation switching images (default clock, step counter).

Examples
--------
>>> from brian2 import Network
>>> stream = build_ventral_stream(VentralNetworkConfig(), rng=0)   # doctest: +SKIP
>>> duration = stream.schedule(grid_rates(gabor_grids(images)))    # doctest: +SKIP
>>> Network(stream.objects, monitor).run(duration, namespace={})   # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import Clock, Hz, NetworkOperation, Quantity, amp, ms, nA, second
from scipy import ndimage, signal

from spiking_obs.config import (check_instance, check_int, check_number, check_quantity,
                                check_sequence)
from spiking_obs.config import integer, nested, number, probability, quantity, validate_fields
from spiking_obs.substrate.encoders import PoissonEventConfig
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import LiquidConfig, MergedSubstrateBuilder, Substrate, SubstrateBuilder
from spiking_obs.substrate.readouts import ClassifierReadout, liquid_states
from spiking_obs.runtime import rng_for

__all__ = ["ORIENTATIONS", "VentralConfig", "gabor_kernel", "sharpen", "gabor_energy", "pool_grid",
           "gabor_grids", "grid_rates", "check_images", "VentralNetworkConfig", "VentralStream",
           "build_ventral_stream", "declare_ventral_stream", "presentation_states",
           "VentralClassifier", "confusion_matrix"]

#: Sampling period of the liquid state (:func:`spiking_obs.substrate.readouts.liquid_states`).
SAMPLE_PERIOD = 10 * ms

#: Gabor orientations in radians (docs/model.md §6 interpretation of the paper's garbled list).
ORIENTATIONS = (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4)


@dataclass(frozen=True)
class VentralConfig:
    """Parameters of the ventral stream's image front end and spiking input.

    Attributes
    ----------
    image_shape : (int, int)
        (height, width) in pixels every image must have.
    grid : int
        Side of each orientation's neuron grid (5 → 25 neurons per orientation, 100 in all).
    orientations : tuple of float
        Gabor orientations in radians.
    sharpen : float
        Strength ``k`` of the Laplacian sharpening ``x − k ∇²x``.
    gabor_wavelength : float
        Wavelength of the Gabor carrier, pixels.
    gabor_sigma : float
        Standard deviation of the Gabor envelope along the carrier, pixels.
    gabor_aspect : float
        Envelope aspect ratio (σ across / σ along the carrier's stripes).
    rate_min, rate_max : float
        Poisson rate (Hz) of a grid neuron at zero and at the image's largest energy. docs/model.md §3
        asks for inputs above 80 Hz while their event is present.
    """

    image_shape: tuple[int, int] = (40, 40)
    grid: int = integer(5, minimum=1)
    orientations: tuple[float, ...] = ORIENTATIONS
    sharpen: float = number(1.0, low=0.0)
    gabor_wavelength: float = number(6.0, low=2.0)
    gabor_sigma: float = number(2.5, low=0.0, low_open=True)
    gabor_aspect: float = number(0.6, low=0.0, low_open=True)
    rate_min: float = number(2.0, low=0.0)
    rate_max: float = 100.0

    def __post_init__(self):
        validate_fields(self)
        shape = check_sequence(self, "image_shape", self.image_shape, 2)   # (height, width)
        for k, side in enumerate(shape):
            check_int(self, f"image_shape[{k}]", side, minimum=self.grid)
        object.__setattr__(self, "image_shape", (int(shape[0]), int(shape[1])))
        orients = tuple(check_number(self, "orientations", o)
                        for o in check_sequence(self, "orientations", self.orientations))
        if not orients:
            raise ConfigError("VentralConfig.orientations: at least one orientation is needed")
        object.__setattr__(self, "orientations", orients)
        check_number(self, "rate_max", self.rate_max, low=self.rate_min, low_open=True)

    @property
    def n_inputs(self) -> int:
        """Number of input neurons (orientations × grid²)."""
        return len(self.orientations) * self.grid**2


def check_images(images, config: VentralConfig, name: str = "images") -> np.ndarray:
    """Validate a stack of images (or one image) against ``config``; return shape (n, h, w).

    Raises
    ------
    ConfigError
        Naming ``name`` when the shape is not ``(n, *config.image_shape)`` or a pixel is not finite.
    """
    arr = np.asarray(images, dtype=float)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != config.image_shape:
        raise ConfigError(f"{name}: expected shape (n_images, {config.image_shape[0]}, "
                          f"{config.image_shape[1]}) (VentralConfig.image_shape), got "
                          f"{np.shape(images)}")
    if arr.shape[0] == 0:
        raise ConfigError(f"{name}: no images given")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.all(np.isfinite(arr.reshape(arr.shape[0], -1)), axis=1))
        raise ConfigError(f"{name}: image(s) {bad[:10].tolist()} contain NaN or inf pixels")
    return arr


def gabor_kernel(theta: float, wavelength: float = 6.0, sigma: float = 2.5, aspect: float = 0.6,
                 phase: float = 0.0, half_size: int | None = None) -> np.ndarray:
    """A 2-D Gabor kernel ``exp(−(x'² + γ² y'²)/2σ²) · cos(2π x'/λ + ψ)``.

    ``x' = x cos θ + y sin θ`` runs along the carrier (columns = x, rows = y), so ``θ = 0`` responds
    to vertical edges/stripes. The even (``ψ = 0``) kernel is made zero-mean so a uniform image
    gives no response.

    Parameters
    ----------
    theta : float
        Orientation in radians.
    wavelength, sigma : float
        Carrier wavelength λ and envelope standard deviation σ, pixels.
    aspect : float
        γ, the envelope's aspect ratio.
    phase : float
        ψ: 0 for the even (cosine) kernel, π/2 for the odd (sine) one.
    half_size : int, optional
        Kernel half-width in pixels (default ``ceil(3σ/γ)``).

    Returns
    -------
    ndarray, shape (2·half_size + 1, 2·half_size + 1)
    """
    if half_size is None:
        half_size = int(np.ceil(3.0 * sigma / min(aspect, 1.0)))
    y, x = np.mgrid[-half_size:half_size + 1, -half_size:half_size + 1].astype(float)
    xr = x * np.cos(theta) + y * np.sin(theta)
    yr = -x * np.sin(theta) + y * np.cos(theta)
    envelope = np.exp(-(xr**2 + (aspect * yr) ** 2) / (2.0 * sigma**2))
    kernel = envelope * np.cos(2.0 * np.pi * xr / wavelength + phase)
    # Remove the DC part with the envelope's shape so the kernel keeps its localisation.
    kernel -= envelope * (kernel.sum() / envelope.sum())
    return kernel


def sharpen(image: np.ndarray, strength: float = 1.0) -> np.ndarray:
    """Scale ``image`` to [0, 1] and sharpen it: ``x − strength · ∇²x`` (4-neighbour Laplacian)."""
    img = np.asarray(image, dtype=float)
    lo, hi = img.min(), img.max()
    img = (img - lo) / (hi - lo) if hi > lo else np.zeros_like(img)
    return img - strength * ndimage.laplace(img, mode="nearest")


def _quadrature_kernels(config: VentralConfig) -> np.ndarray:
    """Complex kernels ``even + i·odd``, one per orientation, shape (n_orientations, k, k)."""
    return np.stack([
        gabor_kernel(theta, config.gabor_wavelength, config.gabor_sigma, config.gabor_aspect, 0.0)
        + 1j * gabor_kernel(theta, config.gabor_wavelength, config.gabor_sigma,
                            config.gabor_aspect, np.pi / 2)
        for theta in config.orientations])


def gabor_energy(images: np.ndarray, config: VentralConfig = VentralConfig()) -> np.ndarray:
    """Gabor energy ``sqrt(even² + odd²)`` of (already sharpened) images.

    Parameters
    ----------
    images : ndarray, shape (h, w) or (n, h, w)

    Returns
    -------
    ndarray, shape (n_orientations, h, w) or (n, n_orientations, h, w)
        Zero padding outside the image; output the same size as the input ("same" convolution).
    """
    arr = np.asarray(images, dtype=float)
    single = arr.ndim == 2
    arr = arr[None] if single else arr
    kernels = _quadrature_kernels(config)
    # One FFT convolution per (image, orientation) with the complex quadrature kernel.
    # ("same" keeps in1's shape, so in1 is broadcast over orientations explicitly).
    stack = np.broadcast_to(arr[:, None], (arr.shape[0], kernels.shape[0]) + arr.shape[1:])
    response = signal.fftconvolve(stack, kernels[None], mode="same", axes=(-2, -1))
    energy = np.abs(response)
    return energy[0] if single else energy


def pool_grid(maps: np.ndarray, grid: int) -> np.ndarray:
    """Average each map (shape (..., h, w)) over a ``grid × grid`` tiling → shape (..., grid, grid).

    Cells are as equal as the image size allows (``numpy.array_split``).
    """
    maps = np.asarray(maps, dtype=float)
    rows = np.array_split(np.arange(maps.shape[-2]), grid)
    cols = np.array_split(np.arange(maps.shape[-1]), grid)
    out = np.empty(maps.shape[:-2] + (grid, grid))
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            out[..., i, j] = maps[..., r[0]:r[-1] + 1, c[0]:c[-1] + 1].mean(axis=(-2, -1))
    return out


def gabor_grids(images, config: VentralConfig = VentralConfig()) -> np.ndarray:
    """Pooled Gabor energies of each image, shape (n_images, n_orientations, grid, grid).

    Raises
    ------
    ConfigError
        If ``images`` has the wrong shape or contains NaN/inf (see :func:`check_images`).
    """
    arr = check_images(images, config)
    sharp = np.stack([sharpen(img, config.sharpen) for img in arr])
    return pool_grid(gabor_energy(sharp, config), config.grid)


def grid_rates(grids: np.ndarray, config: VentralConfig = VentralConfig()) -> np.ndarray:
    """Poisson rates (Hz) of the 100 input neurons for each image, shape (n_images, n_inputs).

    Neuron index = orientation · grid² + row · grid + column.
    """
    g = np.asarray(grids, dtype=float)
    flat = g.reshape(g.shape[0], -1)
    peak = flat.max(axis=1, keepdims=True)
    norm = np.divide(flat, peak, out=np.zeros_like(flat), where=peak > 0)
    return config.rate_min + (config.rate_max - config.rate_min) * norm


# --------------------------------------------------------------------------------- spiking part

@dataclass(frozen=True)
class VentralNetworkConfig:
    """The spiking part of the ventral stream: input grids → liquid, and the presentation schedule.

    Attributes
    ----------
    front : VentralConfig
        Image front end (sharpening, Gabor filters, grids, rates).
    liquid : LiquidConfig
        The recurrent liquid (default 5×5×5 = 125 LIF neurons, dynamic synapses, λ = 2).
    input_p : float
        Probability that a grid neuron projects to a given liquid neuron (0.1: ~10 inputs each).
    input_weight : Quantity (current)
        PSC amplitude of an input synapse onto excitatory neurons (half onto inhibitory ones).
        3 nA keeps the liquid near 50 Hz under the ~27 Hz mean input; 18 nA (Maass 2002's input
        weight) with p = 0.2 drives it to ~200 Hz, near saturation.
    presentation : Quantity (time)
        How long each image is shown (a multiple of 10 ms, the state sampling period).
    gap : Quantity (time)
        A blank after each image: every input at the baseline ``front.rate_min``, the same for
        every class, so the input says nothing about the image that has gone (a multiple of
        10 ms; default 0 ms, images back to back). Reading the class in the gap
        (:func:`presentation_states` ``window``) asks what of the image is left in the liquid.
    state_window : Quantity (time)
        The liquid state of an image is the mean of the 10-ms samples over the last
        ``state_window`` of its presentation (after the previous image's trace has decayed).
    readout_alpha : float
        Ridge penalty of the one-vs-rest linear-regression readout.
    """

    front: VentralConfig = nested(VentralConfig)  # noqa: RUF009 - a field()
    liquid: LiquidConfig = nested(LiquidConfig)  # noqa: RUF009 - a field()
    input_p: float = probability(0.1)
    input_weight: Any = quantity(3 * nA, amp)
    presentation: Any = quantity(150 * ms, second, positive=True)
    gap: Any = quantity(0 * ms, second, nonnegative=True)
    state_window: Any = quantity(100 * ms, second, positive=True)
    readout_alpha: float = number(1.0, low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)
        for name in ("presentation", "gap"):
            value = getattr(self, name)
            steps = float(value / SAMPLE_PERIOD)
            if abs(steps - round(steps)) > 1e-6:
                raise ConfigError(f"VentralNetworkConfig.{name}: must be a multiple of 10 ms "
                                  f"(the state sampling period), got {value!r}")
        if self.state_window > self.presentation:
            raise ConfigError(f"VentralNetworkConfig.state_window: must not exceed presentation="
                              f"{self.presentation!r}, got {self.state_window!r}")

    @property
    def period(self) -> Quantity:
        """Time from one image's onset to the next: ``presentation + gap``."""
        return self.presentation + self.gap


class VentralStream:
    """The built ventral stream (see :func:`build_ventral_stream`).

    Attributes
    ----------
    substrate : Substrate
        Liquid ``"liquid"`` (``substrate["liquid"]``) and input ``"gabor"`` (100 Poisson rows).
    presenter : brian2.NetworkOperation
        Named ``f"{prefix}_presenter"``; on a 10 ms clock (``presentation`` and ``gap`` are
        multiples of 10 ms, so it ticks at every change; runs start on 10 ms boundaries), it
        writes image ``k``'s rates into the input rows at ``t = k · period`` and the baseline at
        ``k · period + presentation`` when there is a gap (nothing in between but a counter
        check). Every simulation step would cost ~2 µs a step for nothing.
    objects : list
        Everything to put in the ``Network``.
    """

    def __init__(self, config: VentralNetworkConfig, substrate: Substrate, prefix: str,
                 clock=None):
        self.config = config
        self.substrate = substrate
        self.prefix = prefix
        self._schedule = np.zeros((0, config.front.n_inputs))
        self._shown = -1
        self._step = 0
        self._steps = None   # (per presentation, per period), from the clock at the first tick
        clock = Clock(dt=SAMPLE_PERIOD, name=f"{prefix}_presenter_clock") if clock is None \
            else clock
        self.presenter = NetworkOperation(self._tick, clock=clock, when="start",
                                          name=f"{prefix}_presenter")

    @property
    def objects(self) -> list:
        return [*self.substrate.objects, self.presenter]

    @property
    def gabor(self):
        """The input handle (100 Poisson rows, orientation-major)."""
        return self.substrate.input("gabor")

    @property
    def liquid(self):
        """The liquid's handle (``.group`` to monitor, ``.indices``)."""
        return self.substrate["liquid"]

    def schedule(self, rates) -> Quantity:
        """Queue images' input rates (Hz, shape (n_images, n_inputs)) from the next run's start.

        Returns the run duration that shows them all (``n_images · period``). The counter
        restarts, so call it before each ``run()`` that presents a new sequence.
        """
        r = np.asarray(rates, dtype=float)
        n_in = self.config.front.n_inputs
        if r.ndim != 2 or r.shape[1] != n_in or r.shape[0] == 0:
            raise ConfigError(f"VentralStream.schedule: rates: expected shape (n_images, {n_in}) "
                              f"Hz, got {r.shape}")
        if not np.all(np.isfinite(r)) or np.any(r < 0):
            raise ConfigError("VentralStream.schedule: rates must be finite and >= 0 Hz")
        self._schedule = r
        self._shown = -1
        self._step = 0
        return r.shape[0] * self.config.period

    def _tick(self):
        if self._steps is None:
            self._steps = tuple(int(round(float(d / self.presenter.clock.dt)))
                                for d in (self.config.presentation, self.config.period))
        on, period = self._steps
        k, phase = divmod(self._step, period)
        self._step += 1
        # slot 2k: image k shown; slot 2k + 1: the gap after it (baseline)
        slot = 2 * k + (phase >= on)
        if slot != self._shown:
            self._shown = slot
            if phase < on and k < len(self._schedule):
                self.gabor.set_rates(self._schedule[k])
            else:  # a gap, or past the schedule: back to the baseline
                self.gabor.set_rates(np.full(self.config.front.n_inputs,
                                             self.config.front.rate_min))


def _declare(b: SubstrateBuilder, config: VentralNetworkConfig) -> SubstrateBuilder:
    """The liquid, the Gabor input rows and their connection, into ``b``."""
    base = config.front.rate_min * Hz
    b.add_liquid("liquid", config.liquid)
    # rate_on = rate_off: the rows are driven only through set_rates (no event windows).
    b.add_poisson_events("gabor", config.front.n_inputs, PoissonEventConfig(rate_on=base,
                                                                             rate_off=base))
    b.connect("gabor", "liquid", p=config.input_p, weight=config.input_weight)
    return b


def declare_ventral_stream(merged: MergedSubstrateBuilder,
                           config: VentralNetworkConfig = VentralNetworkConfig(), *, rng,
                           prefix: str = "ventral") -> SubstrateBuilder:
    """Declare the stream's inputs and liquid as part ``prefix`` of a merged substrate.

    Then ``build_ventral_stream(config, prefix=prefix, substrate=merged.build())`` binds the
    stream to it: its structure is the one :func:`build_ventral_stream` draws alone from the
    same ``rng`` and ``prefix``. Returns the part.
    """
    check_instance("declare_ventral_stream", "config", config, VentralNetworkConfig)
    gen = rng_for(rng, "ventral", prefix, name="declare_ventral_stream.rng")
    return _declare(merged.part(prefix, gen), config)


def build_ventral_stream(config: VentralNetworkConfig = VentralNetworkConfig(), *, rng=None,
                         prefix: str = "ventral", substrate: Substrate | None = None,
                         clock=None) -> VentralStream:
    """Build the ventral stream's Brian2 objects (never runs anything).

    Parameters
    ----------
    config : VentralNetworkConfig
    rng : int, SeedSequence or Generator
        Structure (liquid connectivity, input projection, parameters); required unless
        ``substrate`` is given.
    prefix : str
        Name prefix of every Brian2 object (fixed names keep the compile cache valid).
    substrate : spiking_obs.substrate.liquid.Substrate, optional
        A merged substrate holding the part ``prefix`` that :func:`declare_ventral_stream`
        declared: the stream binds to it instead of building its own substrate.
    clock : brian2.Clock, optional
        The presenter's clock, of 10 ms (e.g. a control clock the network already has);
        default a clock of its own, ``f"{prefix}_presenter_clock"``.

    Returns
    -------
    VentralStream
    """
    check_instance("build_ventral_stream", "config", config, VentralNetworkConfig)
    if clock is not None and abs(float(clock.dt / SAMPLE_PERIOD) - 1.0) > 1e-9:
        raise ConfigError(f"build_ventral_stream.clock: expected a clock of dt = 10 ms, got "
                          f"dt = {clock.dt!r}")
    if substrate is not None:
        return VentralStream(config, substrate.part(prefix), prefix, clock)
    gen = rng_for(rng, "ventral", prefix, name="build_ventral_stream.rng")  # None: refused
    return VentralStream(config, _declare(SubstrateBuilder(prefix, rng=gen), config).build(),
                         prefix, clock)


def presentation_states(spike_indices, spike_times, n_neurons: int, n_images: int,
                        config: VentralNetworkConfig = VentralNetworkConfig(),
                        t_start=0 * ms, window=None) -> np.ndarray:
    """One state per presented image, shape (n_images, n_neurons).

    The mean of the 10-ms state samples (exp(-t/30 ms)-filtered spikes, see
    :func:`spiking_obs.substrate.readouts.liquid_states`) over a window of each image's period, the images
    shown every ``config.period`` from ``t_start``. The spikes may be the liquid's or, for a
    control readout, the input neurons'.

    Parameters
    ----------
    window : (Quantity, Quantity), optional
        ``[start, stop)`` measured from each image's onset, multiples of 10 ms within the period.
        Default: the last ``config.state_window`` of the presentation. ``(presentation + 50 ms,
        presentation + 100 ms)`` reads the state 50–100 ms after the image has gone.
    """
    n_images = check_int("presentation_states", "n_images", n_images, minimum=1)
    period = config.period
    if window is None:
        window = (config.presentation - config.state_window, config.presentation)
    start, stop = _window_samples(window, period)
    t_stop = t_start + n_images * period
    times, states = liquid_states(spike_indices, spike_times, n_neurons, t_stop, t_start=t_start)
    per = int(round(float(period / SAMPLE_PERIOD)))
    states = states[: n_images * per].reshape(n_images, per, n_neurons)
    return states[:, start:stop].mean(axis=1)


def _window_samples(window, period) -> tuple[int, int]:
    """``(start, stop)`` times from an image's onset → indices of its 10-ms state samples.

    Sample ``k`` of an image is the state ``k · 10 ms`` after its onset, so the window
    ``[a, b)`` holds samples ``a/10 ms … b/10 ms − 1``.
    """
    try:
        start, stop = window
    except (TypeError, ValueError):
        raise ConfigError(f"presentation_states.window: expected (start, stop) times, got "
                          f"{window!r}") from None
    for name, value in (("window[0]", start), ("window[1]", stop)):
        check_quantity("presentation_states", name, value, second, nonnegative=True)
    a, b = (float(x / SAMPLE_PERIOD) for x in (start, stop))
    if (abs(a - round(a)) > 1e-6 or abs(b - round(b)) > 1e-6 or not a < b
            or stop > period * (1 + 1e-9)):
        raise ConfigError(f"presentation_states.window: expected multiples of 10 ms with "
                          f"0 <= start < stop <= period={period!r}, got {window!r}")
    return int(round(a)), int(round(b))


class VentralClassifier:
    """The linear-regression readout giving the object's class (one-vs-rest ridge, argmax).

    A thin wrapper of :class:`spiking_obs.substrate.readouts.ClassifierReadout` (``kind="ridge"``) on the
    per-image liquid states of :func:`presentation_states`.
    """

    def __init__(self, alpha: float = 1.0):
        self.readout = ClassifierReadout(kind="ridge", alpha=alpha, standardize=True)

    def fit(self, states, labels) -> VentralClassifier:
        self.readout.fit(states, labels)
        return self

    def predict(self, states) -> np.ndarray:
        return self.readout.predict(states)

    def accuracy(self, states, labels) -> float:
        return float(np.mean(self.predict(states) == np.asarray(labels)))


def confusion_matrix(true_labels, predicted, n_classes: int) -> np.ndarray:
    """Counts ``C[i, j]`` of images of class ``i`` labelled ``j``."""
    t = np.asarray(true_labels, dtype=int)
    p = np.asarray(predicted, dtype=int)
    out = np.zeros((n_classes, n_classes), dtype=int)
    np.add.at(out, (t, p), 1)
    return out
