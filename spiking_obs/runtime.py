"""Code-generation target and random seeding: the two things that make a run reproducible.

One seed per experiment. :func:`seed_everything` seeds Brian2's own generator (used by ``rand()``
inside equations, Poisson groups, ...) and returns a :class:`numpy.random.SeedSequence` from which
every builder draws its own :class:`numpy.random.Generator` (connectivity, parameters), so the
network is the same on every target. Random *spike trains* still differ between targets.
:func:`seed_brian2` reseeds Brian2's generator from the seed and a component's key before a run
whose draws must not depend on what ran before it.
"""

from __future__ import annotations

import gc
import hashlib
import os
from contextlib import contextmanager

import brian2
import numpy as np
from brian2.devices.device import RuntimeDevice, get_device

from spiking_obs.errors import ConfigError

__all__ = ["TARGETS", "ENGINES", "DEFAULT_ENGINE", "check_engine", "default_target", "set_target",
           "check_target", "current_target", "seed_everything", "seed_brian2", "rng_for",
           "frozen_gc", "build_code", "connect", "one_blas_thread"]

TARGETS = ("cython", "numpy")
#: How an experiment couples network and plant (:mod:`spiking_obs.engine`): ``runtime`` (Brian2's
#: runtime mode, Python drives the run and steps the arm) or ``standalone`` (one C++ program).
ENGINES = ("runtime", "standalone")
DEFAULT_ENGINE = "runtime"
_ENV = "SPIKING_OBS_TARGET"


def check_engine(engine: str | None) -> str:
    """``engine`` if it is one of :data:`ENGINES` (None: :data:`DEFAULT_ENGINE`), else a
    :class:`ConfigError` naming them."""
    engine = DEFAULT_ENGINE if engine is None else engine
    if engine not in ENGINES:
        raise ConfigError(f"engine: expected one of {list(ENGINES)}, got {engine!r}")
    return engine


def default_target() -> str:
    """The target named by ``$SPIKING_OBS_TARGET``, else ``"cython"``."""
    target = os.environ.get(_ENV, "cython")
    if target not in TARGETS:
        raise ConfigError(f"${_ENV}: expected one of {list(TARGETS)}, got {target!r}")
    return target


def set_target(target: str | None = None) -> str:
    """Set Brian2's runtime code-generation target (``"cython"`` or ``"numpy"``) and return it.

    ``cpp_standalone`` is refused (:func:`check_target`): it silently drops the Python
    ``network_operation`` that couples the network to the arm; the standalone engine
    (:mod:`spiking_obs.engine`) runs it without one.
    """
    target = check_target(default_target() if target is None else target)
    brian2.prefs.codegen.target = target
    return target


def check_target(target) -> str:
    """``target`` if it is one of :data:`TARGETS`, else ConfigError; ``cpp_standalone`` is not a
    target here but an engine (``engine="standalone"``, ``--engine standalone``)."""
    if target == "cpp_standalone":
        raise ConfigError("codegen target: cpp_standalone is not a codegen target of the runtime "
                          "engine (it would drop the arm's network operation); use the "
                          "standalone engine instead: engine='standalone', CLI --engine "
                          "standalone")
    if target not in TARGETS:
        raise ConfigError(f"codegen target: expected one of {list(TARGETS)}, got {target!r}")
    return target


def current_target() -> str:
    """The Brian2 codegen target in force now."""
    return str(brian2.prefs.codegen.target)


@contextmanager
def frozen_gc():
    """Leave the Python objects that exist now out of the cyclic garbage collector in the block.

    ``brian2.Network.run`` begins with a full ``gc.collect()``, which walks every tracked Python
    object of the process (a built network with its SymPy and code-generation caches holds a few
    hundred thousand): a fixed cost of every ``run()`` that is large next to a short trial
    (docs/performance.md §4). Wrap ``run()`` in this context so that the collection only sees the
    objects created since; results do not change. Nothing is done if the caller has frozen the
    collector already (``gc.freeze``), and the objects are handed back to it on exit.
    """
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


_BLAS: dict = {}     # the process's threadpoolctl controller, made on first use


@contextmanager
def one_blas_thread():
    """Run the block's BLAS calls (NumPy's and scikit-learn's) on one thread, then restore.

    For the readouts' fits and predictions (:mod:`spiking_obs.substrate.readouts`) and the
    forward model's training: their matrices are small (a few thousand samples of at most a few
    hundred liquid neurons), and on a machine whose cores are busy with the simulation — two
    test workers, a sweep's jobs — BLAS threads spin against it. Measured in session 10 on the 2
    shared cores: an ``NNReadout`` fit of 2,100 × 125 states took 7.7–19.8 s with OpenBLAS's 2
    threads and 0.68 s with one. One thread also makes a fit's result independent of the
    machine's core count (threaded BLAS sums in another order). Usable as a decorator; about
    8 µs a use (one ``threadpoolctl.ThreadpoolController``, made once).
    """
    if "controller" not in _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS["controller"] = ThreadpoolController()
    with _BLAS["controller"].limit(limits=1, user_api="blas"):
        yield


@contextmanager
def build_code():
    """Run the block's code objects through Brian2's numpy target, then restore the target.

    For build-time code (``Synapses.connect``): it runs once, when a circuit is built, so
    compiling it with Cython costs a cold start 5–10 s per code object (the synapse-creation
    templates are the largest Brian2 has: 313 s of the 684 s of compile a cold test suite
    logged in its processes) and saves nothing. Objects' run-time code is generated at ``run()`` with the target in force then.
    Our connections are deterministic (explicit ``i``, ``j`` or all-to-all; the random draws are
    NumPy's, made before), so the numpy target builds the same synapses, in the same order.
    Does nothing on a standalone device, which generates its own code.
    """
    if not isinstance(get_device(), RuntimeDevice):
        yield
        return
    target = brian2.prefs.codegen.target
    brian2.prefs.codegen.target = "numpy"
    try:
        yield
    finally:
        brian2.prefs.codegen.target = target


def connect(synapses: brian2.Synapses, **kwargs) -> None:
    """``synapses.connect(**kwargs)`` as build-time code (:func:`build_code`). ``kwargs`` may
    not hold a connection probability or condition (Brian2's draws would differ by target)."""
    for name in ("p", "condition"):
        if kwargs.get(name) not in (None, 1, 1.0, True):
            raise ConfigError(f"connect({synapses.name}): {name}={kwargs[name]!r} draws inside "
                              f"Brian2; give explicit i, j (drawn with a generator of rng_for)")
    with build_code():
        synapses.connect(**kwargs)


def seed_everything(seed: int) -> np.random.SeedSequence:
    """Seed Brian2 and return the experiment's root :class:`~numpy.random.SeedSequence`."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed: expected a non-negative integer, got {seed!r}")
    brian2.seed(int(seed))
    return np.random.SeedSequence(int(seed))


def seed_brian2(seed: int | np.random.SeedSequence, *key: int | float | str) -> None:
    """Seed Brian2's generator (``rand()``, ``randn()``, Poisson inputs) from ``seed`` and the
    component's whole ``key``: ``brian2.seed`` with the first draw of :func:`rng_for`'s
    generator below 2**31. What a run then draws depends on the key, never on what ran
    before it in the process."""
    brian2.seed(int(rng_for(seed, *key).integers(2**31)))


def _canonical_key(key: tuple, name: str) -> bytes:
    """The key as bytes, one ``type:length:value`` record per part (lengths keep parts apart)."""
    parts = []
    for k in key:
        if isinstance(k, (bool, np.bool_)):
            kind, text = "bool", str(bool(k))
        elif isinstance(k, (int, np.integer)):
            kind, text = "int", str(int(k))
        elif isinstance(k, (float, np.floating)):
            kind, text = "float", repr(float(k))      # repr round-trips: every bit counts
        elif isinstance(k, str):
            kind, text = "str", k
        else:
            raise ConfigError(f"{name}: key parts must be str, int or float, got {k!r} "
                              f"({type(k).__name__}) in key {key!r}")
        parts.append(f"{kind}:{len(text)}:{text}")
    return "\x1f".join(parts).encode("utf-8", "surrogatepass")


def _key_words(key: tuple, name: str) -> tuple[int, ...]:
    digest = hashlib.sha256(_canonical_key(key, name)).digest()
    return tuple(int.from_bytes(digest[i:i + 4], "little") for i in range(0, len(digest), 4))


def rng_for(seed: int | np.random.SeedSequence | np.random.Generator, *key: int | float | str,
            name: str = "rng") -> np.random.Generator:
    """A generator for one component, derived from the experiment seed and the component's key.

    ``rng_for(7, "liquid", 2)`` is the same generator in every run and process with seed 7, and a
    different one from every other key. The whole key counts: it is written canonically (each part
    as ``type:length:value``; ``repr`` for floats, so floats differing in the last digit differ),
    hashed with SHA-256, and the eight 32-bit words of the digest extend the seed's spawn key.
    Deliberate canonicalisation: NumPy integers and floats count as the Python ``int``/``float`` of
    the same value; otherwise types differ, so ``1``, ``1.0``, ``True`` and ``"1"`` are four
    different streams.

    Parameters
    ----------
    seed : int, SeedSequence or Generator
        The experiment's seed (a non-negative int) or root sequence. A ``Generator`` is returned
        unchanged (the caller already derived it). ``None`` is refused: it would draw fresh entropy
        and the run could not be repeated.
    *key : str, int or float
        Names the component, e.g. ``("fig13", "model", 0.005)``.
    name : str
        How the caller calls ``seed`` in its error messages (``"SubstrateBuilder.rng"``).

    Raises
    ------
    ConfigError
        ``seed`` is None, a bool, a negative or non-integer number, or of another type; a key part
        is not a str, int or float.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence):
        root_entropy, root_key = seed.entropy, tuple(seed.spawn_key)
    elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)) \
            and seed >= 0:
        root_entropy, root_key = int(seed), ()
    else:
        hint = " (None would draw fresh entropy: pass the experiment's seed)" if seed is None else ""
        raise ConfigError(f"{name}: expected a non-negative integer seed, a numpy SeedSequence or "
                          f"a numpy Generator, got {seed!r}{hint}")
    words = root_key + _key_words(key, name)
    return np.random.default_rng(np.random.SeedSequence(root_entropy, spawn_key=words))
