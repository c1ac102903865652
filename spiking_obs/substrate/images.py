"""The synthetic object image set used by the ventral visual stream, and a way to bring your own.

The paper's object images are not published, so the package ships a procedural set instead: a few
filled shapes (circle, square, triangle, cross, ...) drawn on a dark background, each instance
with a small random shift, a random scale change and additive Gaussian pixel noise. Everything is
generated from a :class:`numpy.random.Generator`, so the same seed gives the same images on every
machine, and no image file is stored.

Examples
--------
>>> from spiking_obs.substrate.images import make_object_images
>>> data = make_object_images(n_per_class=3, rng=0)
>>> data.images.shape, data.class_names
((12, 40, 40), ('circle', 'square', 'triangle', 'cross'))

Your own images go through the same validation:

>>> import numpy as np
>>> own = ObjectImageSet.from_arrays(np.zeros((2, 40, 40)), [0, 1], class_names=("a", "b"))
>>> own.n_classes
2
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spiking_obs.config import check_int, check_number
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import rng_for

__all__ = ["SHAPES", "ObjectImageSet", "draw_shape", "make_object_images"]

#: Shapes :func:`draw_shape` knows, in the default class order.
SHAPES = ("circle", "square", "triangle", "cross", "diamond", "hbar", "vbar")
DEFAULT_CLASSES = ("circle", "square", "triangle", "cross")


def draw_shape(shape: str, size: int = 40, *, scale: float = 1.0,
               shift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """A noiseless binary image (values 0 or 1) of one filled shape.

    Parameters
    ----------
    shape : str
        One of :data:`SHAPES`.
    size : int
        Image side in pixels (square image).
    scale : float
        Size of the shape relative to its nominal size (about 60 % of the image side).
    shift : (float, float)
        Displacement (rows, columns) of the shape's centre from the image centre, in pixels.

    Returns
    -------
    ndarray, shape (size, size)
    """
    if shape not in SHAPES:
        raise ConfigError(f"shape: expected one of {list(SHAPES)}, got {shape!r}")
    size = check_int("draw_shape", "size", size, minimum=8)
    scale = check_number("draw_shape", "scale", scale, low=0.0, low_open=True)
    c = (size - 1) / 2.0
    rows, cols = np.mgrid[0:size, 0:size].astype(float)
    y = (rows - c - shift[0]) / size  # image-relative coordinates, centre 0, side 1
    x = (cols - c - shift[1]) / size
    r = 0.3 * scale  # half-extent of the nominal shape
    if shape == "circle":
        mask = x**2 + y**2 <= r**2
    elif shape == "square":
        mask = (np.abs(x) <= 0.85 * r) & (np.abs(y) <= 0.85 * r)
    elif shape == "diamond":
        mask = np.abs(x) + np.abs(y) <= 1.1 * r
    elif shape == "triangle":  # apex up; rows grow downwards
        top, bottom = -r, 0.8 * r
        half_width = (y - top) / (bottom - top) * r
        mask = (y >= top) & (y <= bottom) & (np.abs(x) <= half_width)
    elif shape == "cross":
        arm = 0.3 * r
        mask = (((np.abs(x) <= arm) & (np.abs(y) <= r))
                | ((np.abs(y) <= arm) & (np.abs(x) <= r)))
    elif shape == "hbar":
        mask = (np.abs(x) <= r) & (np.abs(y) <= 0.3 * r)
    else:  # vbar
        mask = (np.abs(y) <= r) & (np.abs(x) <= 0.3 * r)
    return mask.astype(float)


@dataclass(frozen=True)
class ObjectImageSet:
    """A labelled set of grey-level object images.

    Attributes
    ----------
    images : ndarray, shape (n_images, height, width)
        Finite grey levels (any range; the visual pathway normalises them).
    labels : ndarray of int, shape (n_images,)
        Class index of each image, in ``range(len(class_names))``.
    class_names : tuple of str
        Name of each class.
    """

    images: np.ndarray
    labels: np.ndarray
    class_names: tuple[str, ...]

    def __post_init__(self):
        images = np.asarray(self.images, dtype=float)
        if images.ndim != 3:
            raise ConfigError(f"ObjectImageSet.images: expected an array of shape "
                              f"(n_images, height, width), got shape {images.shape}")
        if images.shape[0] == 0:
            raise ConfigError("ObjectImageSet.images: the set is empty")
        if not np.all(np.isfinite(images)):
            bad = int(np.count_nonzero(~np.isfinite(images)))
            raise ConfigError(f"ObjectImageSet.images: {bad} non-finite pixel value(s) (NaN/inf)")
        labels = np.asarray(self.labels)
        if labels.shape != (images.shape[0],):
            raise ConfigError(f"ObjectImageSet.labels: expected shape ({images.shape[0]},) to "
                              f"match the images, got {labels.shape}")
        if labels.size and not np.issubdtype(labels.dtype, np.integer):
            if not np.all(np.equal(np.mod(labels, 1), 0)):
                raise ConfigError(f"ObjectImageSet.labels: expected integer class indices, "
                                  f"got {labels[:5]!r}...")
        labels = labels.astype(int)
        names = tuple(str(n) for n in self.class_names)
        if len(names) == 0:
            raise ConfigError("ObjectImageSet.class_names: at least one class is needed")
        if labels.min() < 0 or labels.max() >= len(names):
            raise ConfigError(f"ObjectImageSet.labels: class indices must lie in "
                              f"[0, {len(names) - 1}], got [{labels.min()}, {labels.max()}]")
        object.__setattr__(self, "images", images)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "class_names", names)

    @classmethod
    def from_arrays(cls, images, labels, class_names: Sequence[str] | None = None
                    ) -> ObjectImageSet:
        """Wrap one's own images (shape (n, height, width)) and integer labels.

        ``class_names`` defaults to ``"class0"``, ``"class1"``, ...
        """
        labels = np.asarray(labels)
        if class_names is None:
            n = int(labels.max()) + 1 if labels.size else 1
            class_names = tuple(f"class{k}" for k in range(n))
        return cls(images=images, labels=labels, class_names=tuple(class_names))

    @property
    def n_classes(self) -> int:
        """Number of classes."""
        return len(self.class_names)

    @property
    def image_shape(self) -> tuple[int, int]:
        """(height, width) in pixels."""
        return tuple(self.images.shape[1:])

    def __len__(self) -> int:
        return int(self.images.shape[0])

    def subset(self, index) -> ObjectImageSet:
        """The images selected by ``index`` (an index array or a boolean mask)."""
        return ObjectImageSet(self.images[index], self.labels[index], self.class_names)

    def split(self, test_fraction: float = 0.3, *, rng) -> tuple[ObjectImageSet, ObjectImageSet]:
        """A stratified (train, test) split: ``test_fraction`` of every class goes to the test set.

        ``rng`` (int seed, SeedSequence or Generator) chooses the test images; it is required
        (``None`` raises :class:`~spiking_obs.errors.ConfigError`) so that the split repeats.
        """
        frac = check_number("ObjectImageSet.split", "test_fraction", test_fraction,
                            low=0.0, high=1.0, low_open=True, high_open=True)
        rng = rng_for(rng, "objects-split", name="ObjectImageSet.split.rng")
        test = np.zeros(len(self), dtype=bool)
        for k in range(self.n_classes):
            members = np.flatnonzero(self.labels == k)
            if members.size < 2:
                raise ConfigError(f"ObjectImageSet.split: class {self.class_names[k]!r} has "
                                  f"{members.size} image(s); at least 2 are needed to split")
            n_test = min(max(1, int(round(frac * members.size))), members.size - 1)
            test[rng.choice(members, size=n_test, replace=False)] = True
        return self.subset(~test), self.subset(test)


def make_object_images(n_per_class: int = 20, *, classes: Sequence[str] = DEFAULT_CLASSES,
                       size: int = 40, noise_sd: float = 0.1, max_shift: float = 2.0,
                       scale_range: tuple[float, float] = (0.85, 1.15), rng=0,
                       shuffle: bool = True) -> ObjectImageSet:
    """Generate the synthetic object set.

    Parameters
    ----------
    n_per_class : int
        Images per class.
    classes : sequence of str
        Shapes to draw (a subset of :data:`SHAPES`); class index = position in this sequence.
    size : int
        Image side in pixels.
    noise_sd : float
        Standard deviation of the additive Gaussian pixel noise (shape = 1, background = 0).
    max_shift : float
        Largest displacement of a shape's centre along each axis, in pixels (uniform).
    scale_range : (float, float)
        Range of the uniform random scale factor.
    rng : int, SeedSequence or Generator
        Source of randomness (an int seed is turned into a generator with :func:`rng_for`).
    shuffle : bool
        Shuffle the image order (otherwise grouped by class).

    Returns
    -------
    ObjectImageSet
    """
    n = check_int("make_object_images", "n_per_class", n_per_class, minimum=1)
    classes = tuple(classes)
    if len(classes) == 0:
        raise ConfigError("make_object_images.classes: at least one shape is needed")
    for name in classes:
        if name not in SHAPES:
            raise ConfigError(f"make_object_images.classes: unknown shape {name!r}; "
                              f"known: {list(SHAPES)}")
    check_number("make_object_images", "noise_sd", noise_sd, low=0.0)
    check_number("make_object_images", "max_shift", max_shift, low=0.0)
    lo = check_number("make_object_images", "scale_range[0]", scale_range[0], low=0.0,
                      low_open=True)
    hi = check_number("make_object_images", "scale_range[1]", scale_range[1], low=lo)
    gen = rng_for(rng, "objects", name="make_object_images.rng")
    images, labels = [], []
    for k, name in enumerate(classes):
        for _ in range(n):
            shift = tuple(gen.uniform(-max_shift, max_shift, size=2))
            img = draw_shape(name, size, scale=gen.uniform(lo, hi), shift=shift)
            images.append(img + gen.normal(0.0, noise_sd, size=img.shape))
            labels.append(k)
    images = np.stack(images)
    labels = np.asarray(labels)
    if shuffle:
        order = gen.permutation(len(labels))
        images, labels = images[order], labels[order]
    return ObjectImageSet(images=images, labels=labels, class_names=classes)
