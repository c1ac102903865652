"""Ventral visual stream: object image → class label (paper §4.3, MODEL.md §6 ventral).

Pipeline
--------
1. **Laplacian sharpening**: ``s = x − k·∇²x`` (``scipy.ndimage.laplace``), ``k`` =
   :attr:`VentralConfig.sharpen`, after scaling the image to [0, 1].
2. **Four Gabor filters**, orientations 0, π/4, π/2, 3π/4 (the paper's list is garbled; this is
   MODEL.md's interpretation). Each is a quadrature pair (even/cosine and odd/sine kernel, written
   here with numpy), and the **Gabor energy** is ``sqrt(even² + odd²)``.
3. **Four 5×5 grids** (100 input neurons): the energy image of each orientation is averaged over a
   5×5 tiling of the image; each neuron fires Poisson spikes at
   ``rate_min + (rate_max − rate_min) · E / max(E)``, ``E`` its pooled energy and ``max(E)`` the
   image's largest over the 100 cells (so the code does not depend on image contrast).
4. A **recurrent liquid** (the substrate's LSM) driven by the 100 inputs.
5. A **linear-regression readout** (one-vs-rest ridge on the sampled liquid states; label = argmax).

All images are presented in **one** long run: the input rates are a :class:`brian2.TimedArray`
indexed by presentation slot, so the cost is one ``run()`` for the whole set.

Brian2 objects built by :func:`build_ventral_stream` (every one named):

``ventral_input``  PoissonGroup, 100 neurons (4 orientations × 25 cells), monitorable: spikes.
``ventral_input_syn``  Synapses input → liquid excitatory neurons.
plus the liquid's own objects (see :mod:`spiking_obs.liquid`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage, signal

from spiking_obs.config import check_int, check_number
from spiking_obs.errors import ConfigError

__all__ = [
    "ORIENTATIONS",
    "VentralConfig",
    "gabor_kernel",
    "sharpen",
    "gabor_energy",
    "pool_grid",
    "gabor_grids",
    "grid_rates",
    "check_images",
]

#: Gabor orientations in radians (MODEL.md §6 interpretation of the paper's garbled list).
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
        Poisson rate (Hz) of a grid neuron at zero and at the image's largest energy. MODEL.md §3
        asks for inputs above 80 Hz while their event is present.
    """

    image_shape: tuple[int, int] = (40, 40)
    grid: int = 5
    orientations: tuple[float, ...] = ORIENTATIONS
    sharpen: float = 1.0
    gabor_wavelength: float = 6.0
    gabor_sigma: float = 2.5
    gabor_aspect: float = 0.6
    rate_min: float = 2.0
    rate_max: float = 100.0

    def __post_init__(self):
        shape = tuple(self.image_shape)
        if len(shape) != 2:
            raise ConfigError(f"VentralConfig.image_shape: expected (height, width), got {shape!r}")
        check_int(self, "grid", self.grid, minimum=1)
        for k, side in enumerate(shape):
            check_int(self, f"image_shape[{k}]", side, minimum=self.grid)
        object.__setattr__(self, "image_shape", (int(shape[0]), int(shape[1])))
        orients = tuple(float(o) for o in self.orientations)
        if not orients:
            raise ConfigError("VentralConfig.orientations: at least one orientation is needed")
        for o in orients:
            check_number(self, "orientations", o)
        object.__setattr__(self, "orientations", orients)
        check_number(self, "sharpen", self.sharpen, low=0.0)
        check_number(self, "gabor_wavelength", self.gabor_wavelength, low=2.0)
        check_number(self, "gabor_sigma", self.gabor_sigma, low=0.0, low_open=True)
        check_number(self, "gabor_aspect", self.gabor_aspect, low=0.0, low_open=True)
        check_number(self, "rate_min", self.rate_min, low=0.0)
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
