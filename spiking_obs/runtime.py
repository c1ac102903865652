"""Code-generation target and random seeding: the two things that make a run reproducible.

One seed per experiment. :func:`seed_everything` seeds Brian2's own generator (used by ``rand()``
inside equations, Poisson groups, ...) and returns a :class:`numpy.random.SeedSequence` from which
every builder draws its own :class:`numpy.random.Generator` (connectivity, parameters), so the
network is the same on every target. Random *spike trains* still differ between targets.
"""

from __future__ import annotations

import os

import brian2
import numpy as np

from .errors import ConfigError

__all__ = ["TARGETS", "default_target", "set_target", "current_target", "seed_everything", "rng_for"]

TARGETS = ("cython", "numpy")
_ENV = "SPIKING_OBS_TARGET"


def default_target() -> str:
    """The target named by ``$SPIKING_OBS_TARGET``, else ``"cython"``."""
    target = os.environ.get(_ENV, "cython")
    if target not in TARGETS:
        raise ConfigError(f"${_ENV}: expected one of {list(TARGETS)}, got {target!r}")
    return target


def set_target(target: str | None = None) -> str:
    """Set Brian2's runtime code-generation target (``"cython"`` or ``"numpy"``) and return it.

    ``cpp_standalone`` is refused: it silently drops the Python ``network_operation`` that couples
    the network to the arm.
    """
    target = default_target() if target is None else target
    if target not in TARGETS:
        raise ConfigError(f"codegen target: expected one of {list(TARGETS)}, got {target!r} "
                          "(cpp_standalone drops the arm's network_operation)")
    brian2.prefs.codegen.target = target
    return target


def current_target() -> str:
    """The Brian2 codegen target in force now."""
    return str(brian2.prefs.codegen.target)


def seed_everything(seed: int) -> np.random.SeedSequence:
    """Seed Brian2 and return the experiment's root :class:`~numpy.random.SeedSequence`."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed: expected a non-negative integer, got {seed!r}")
    brian2.seed(int(seed))
    return np.random.SeedSequence(int(seed))


def rng_for(seed: int | np.random.SeedSequence | np.random.Generator | None, *key: int | str
            ) -> np.random.Generator:
    """A generator for one component, derived from the experiment seed and a key.

    ``rng_for(7, "liquid", 2)`` is the same generator in every run with seed 7. A ``Generator``
    passed in is returned unchanged; ``None`` draws fresh entropy (for interactive use only).
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        return np.random.default_rng()
    entropy = seed.entropy if isinstance(seed, np.random.SeedSequence) else int(seed)
    words = [int.from_bytes(str(k).encode(), "little") % (2**32) for k in key]
    return np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=tuple(words)))
