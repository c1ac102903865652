"""The engine seam: which coupling of network and plant runs an experiment.

Two engines run the same circuits (built by the same builders, so it is one model):

``"runtime"`` (the default)
    Brian2's runtime mode (Cython or numpy target, :mod:`spiking_obs.runtime`); the arm is a
    Python :class:`~spiking_obs.motor.arm.TwoLinkArm` stepped by ``solve_ivp`` from a network
    operation (:class:`~spiking_obs.motor.coupling.ArmBridge`), the trial logic is Python.
``"standalone"``
    Brian2's ``cpp_standalone`` device; the arm is Brian2 equations
    (:mod:`spiking_obs.motor.brian2_plant`), the trial logic Brian2 code, the whole loop one C++
    program, built once (:class:`StandaloneBuild`) and run once per trial with
    ``device.run(run_args=...)``. Single-threaded (OpenMP with 2 threads was 4× slower on a
    2-core machine, docs/performance.md). Builds share Brian2's one ``cpp_standalone`` device
    (a later one closes the one before), unless built with ``own_device=True`` (the agent's
    executions beside the policy's reaches: each keeps a device of its own).

A circuit registers the coupling of each engine it supports under a kind (``"reaching"``), with
:func:`register`; an experiment asks :func:`coupling` for the one of its engine and does not
branch on the engine itself. A kind that has no coupling for an engine refuses with one line.

Standalone mode never calls a Python ``network_operation`` (Brian2 drops it without a word), so
:class:`StandaloneBuild` refuses a network that holds one (:func:`refuse_network_operations`).
"""

from __future__ import annotations

import fcntl
import gc
import hashlib
import os
import resource
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterable

import brian2
from brian2 import Function, NetworkOperation
from brian2.core.variables import DynamicArrayVariable
from brian2.devices.cpp_standalone.device import CPPStandaloneDevice
from brian2.devices.device import reset_device

from spiking_obs.errors import EngineError
from spiking_obs.runtime import DEFAULT_ENGINE, ENGINES, check_engine  # defined there, re-exported

__all__ = ["Closing", "ENGINES", "DEFAULT_ENGINE", "check_engine", "register", "coupling",
           "supported", "network_operations", "refuse_network_operations", "StandaloneBuild",
           "standalone_directory", "cache_directory", "results_root", "stop_function",
           "reseed_function", "compile_project", "SETUP_SOURCES"]

_ENV_DIR = "SPIKING_OBS_STANDALONE_DIR"
_ENV_RESULTS = "SPIKING_OBS_STANDALONE_RESULTS"
_MEMORY = "/dev/shm"

_COUPLINGS: dict[tuple[str, str], Callable] = {}


def register(kind: str, engine: str):
    """Decorator: the factory of ``kind``'s coupling on ``engine``."""
    check_engine(engine)

    def decorate(factory):
        _COUPLINGS[(kind, engine)] = factory
        return factory
    return decorate


def supported(kind: str) -> tuple[str, ...]:
    """The engines that have a coupling for ``kind``."""
    return tuple(e for e in ENGINES if (kind, e) in _COUPLINGS)


def coupling(kind: str, engine: str | None = None) -> Callable:
    """The registered factory of ``kind`` on ``engine``.

    Raises
    ------
    EngineError
        ``kind`` has no coupling on ``engine`` (the message lists those it has).
    """
    engine = check_engine(engine)
    try:
        return _COUPLINGS[(kind, engine)]
    except KeyError:
        raise EngineError(f"{kind}: no coupling for engine {engine!r} (supported: "
                          f"{list(supported(kind)) or 'none'})") from None


def _cpu_s() -> float:
    """CPU seconds of this process and its finished children (the compiler, the program)."""
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _all_objects(objects: Iterable) -> list:
    """``objects`` and everything they contain, each once."""
    found, stack, seen = [], list(objects), set()
    while stack:
        obj = stack.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        found.append(obj)
        stack.extend(getattr(obj, "contained_objects", ()))
    return found


def network_operations(objects: Iterable) -> list[str]:
    """Names of the Python network operations among ``objects`` and everything they contain."""
    return sorted(o.name for o in _all_objects(objects) if isinstance(o, NetworkOperation))


def refuse_network_operations(objects: Iterable, what: str = "the network") -> None:
    """EngineError if ``objects`` hold a network operation (standalone mode would drop it)."""
    names = network_operations(objects)
    if names:
        raise EngineError(f"{what}: cpp_standalone cannot run Python network operations "
                          f"({', '.join(names)}); Brian2 would drop them silently. Use "
                          f"engine='runtime', or express them as Brian2 code")


def stop_function() -> Function:
    """``stop_run(flag)``: under ``cpp_standalone``, end the run after this time step when
    ``flag > 0.5`` (what ``Network.stop()`` does in runtime mode); returns 0."""
    fn = Function(lambda flag: 0.0 * flag, arg_units=[1], return_unit=1, auto_vectorise=False,
                  stateless=False)
    fn.implementations.add_implementation(
        "cpp", "double stop_run(double flag)\n{\n"
               "    if (flag > 0.5) Network::_globally_stopped = true;\n"
               "    return 0.0;\n}\n",
        compiler_kwds={"headers": ['"network.h"']}, name="stop_run")
    return fn


def reseed_function() -> Function:
    """``reseed_random(seed, flag)``: under ``cpp_standalone``, when ``flag > 0.5`` reseed the
    generators of ``rand()`` with ``seed`` (a per-run seed passed in ``run_args``: the compiled
    ``brian2.seed`` is the same in every run); returns 0."""
    fn = Function(lambda s, flag: 0.0 * flag, arg_units=[1, 1], return_unit=1,
                  auto_vectorise=False, stateless=False)
    fn.implementations.add_implementation(
        "cpp", "double reseed_random(double seed, double flag)\n{\n"
               "    if (flag > 0.5)\n"
               "        for (size_t _g = 0; _g < brian::_random_generators.size(); _g++)\n"
               "            brian::_random_generators[_g].seed((unsigned long)seed + _g);\n"
               "    return 0.0;\n}\n",
        name="reseed_random")
    return fn


def cache_directory(*parts: str) -> str:
    """``$XDG_CACHE_HOME/spiking_obs/<parts>`` (``~/.cache`` by default; the system temp dir
    where there is no home): where this package keeps what it builds or trains for reuse."""
    home = os.path.expanduser("~")
    cache = os.environ.get("XDG_CACHE_HOME") or (
        tempfile.gettempdir() if home == "~" else os.path.join(home, ".cache"))
    return os.path.join(cache, "spiking_obs", *parts)


def standalone_directory(name: str) -> str:
    """The project directory root of standalone builds named ``name``:
    ``$SPIKING_OBS_STANDALONE_DIR/<name>``, else :func:`cache_directory` ``("standalone",
    name)``."""
    root = os.environ.get(_ENV_DIR)
    return os.path.join(root, name) if root else cache_directory("standalone", name)


def results_root() -> str | None:
    """Where the runs of standalone builds write their result files:
    ``$SPIKING_OBS_STANDALONE_RESULTS`` (``"project"``: each build's own project directory), else
    ``/dev/shm/spiking_obs_results`` (memory) where ``/dev/shm`` is a writable directory, else
    the project directory (None). Why memory: a run writes every array of the program (~375
    files for the reaching loop) and on a busy shared disk that took most of a short run's wall
    time (a 1.6 s reach: 0.6 s wall from the disk against 0.04 s from memory, docs/performance.md
    §8)."""
    root = os.environ.get(_ENV_RESULTS)
    if root == "project":
        return None
    if root:
        return root
    if os.path.isdir(_MEMORY) and os.access(_MEMORY, os.W_OK):
        return os.path.join(_MEMORY, "spiking_obs_results")
    return None


def _link_results(project: str) -> str:
    """Make ``<project>/results`` (where Brian2 writes a run's results) a link to a folder of
    its own under :func:`results_root` (named by a digest of the project's path, so two project
    directories never share one); returns the folder the results go to."""
    link = os.path.join(project, "results")
    root = results_root()
    os.makedirs(project, exist_ok=True)
    if os.path.islink(link):
        os.unlink(link)
    if root is None:
        return link
    digest = hashlib.sha256(os.path.abspath(project).encode()).hexdigest()[:16]
    target = os.path.join(root, digest)
    os.makedirs(target, exist_ok=True)
    if os.path.isdir(link):
        shutil.rmtree(link)
    os.symlink(target, link)
    return target


class Closing:
    """``with obj:`` closes ``obj`` at the end: an experiment or a build that may hold an engine's
    resources (a standalone build and its locked project directory). :meth:`close` gives nothing
    back here (the runtime engine holds nothing); the standalone classes override it."""

    def close(self) -> None:
        """Nothing to give back (the runtime engine)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


#: The files of a standalone project that run once per program start, not per time step: the
#: arrays' allocation, files and ``run_args`` (``objects.cpp``, ~0.5 MB of code) and the sequence
#: of calls (``main.cpp``). Compiled at ``-O0``: 13.9 → 3.2 s and 2.1 → 1.0 s of one core for
#: the reaching loop's (session 12), most of a cold build's compile; they copy values and do no
#: arithmetic of the model, so the program's results do not change (the time-step loop,
#: ``network.cpp``, the synapses and every code object keep Brian2's flags).
SETUP_SOURCES = ("objects.cpp", "main.cpp")


def _setup_flags(directory: str) -> str | None:
    """The makefile's ``OPTIMISATIONS`` with every ``-O`` level set to ``-O0`` (None without
    one: then everything compiles with Brian2's flags)."""
    try:
        with open(os.path.join(directory, "makefile")) as f:
            line = next((l for l in f if l.startswith("OPTIMISATIONS =")), None)
    except OSError:
        return None
    if line is None:
        return None
    flags = line.split("=", 1)[1].split()
    return " ".join("-O0" if f.startswith("-O") else f for f in flags)


def compile_project(device, directory: str) -> None:
    """Compile the generated project in ``directory``: :data:`SETUP_SOURCES` first at ``-O0``,
    then Brian2's ``make`` (which finds them built). A failure is one :class:`EngineError`
    naming the project and the compiler's last lines."""
    from brian2.codegen.cpp_prefs import get_compiler_and_args

    flags = _setup_flags(directory)
    if flags is not None:
        targets = [f[:-len(".cpp")] + ".o" for f in SETUP_SOURCES
                   if os.path.exists(os.path.join(directory, f))]
        done = subprocess.run([brian2.prefs.devices.cpp_standalone.make_cmd_unix, *targets,
                               f"OPTIMISATIONS={flags}"], cwd=directory, capture_output=True,
                              text=True)
        if done.returncode != 0:
            tail = (done.stdout + done.stderr).strip().splitlines()[-5:]
            raise EngineError(f"standalone build in {directory}: compiling {targets} failed: "
                              + " | ".join(tail))
    device.compile_source(directory, get_compiler_and_args()[0], False, False)


class StandaloneBuild(Closing):
    """One ``cpp_standalone`` build: activate the device, build the network once, run it per trial.

    The project directory is kept between processes (a warm one recompiles only what changed);
    each process locks its own slot (``<name>/0``, ``<name>/1``, ...) so that two processes (a
    sweep on two cores) never build into the same one.

    Parameters
    ----------
    name : str
        Names the build (e.g. ``"reaching-200"``: what its code depends on).
    directory : str, optional
        The project directory (default: a locked slot under :func:`standalone_directory`).
    own_device : bool
        Build on a ``cpp_standalone`` device of its own (a fresh
        ``CPPStandaloneDevice``) instead of Brian2's one: once released (:meth:`release`) it
        stays open beside later builds (each Brian2 variable keeps the device it was made on),
        and later builds do not close it. Default ``False``: Brian2's device, which the next
        build on it takes over (and so closes this one).

    Attributes
    ----------
    results : str
        Where its runs write their result files (:func:`results_root`).
    timings : dict
        ``build_s`` (code generation and compilation, wall), ``build_cpu_s`` (the same in CPU
        time, this process and the compiler's), ``run_s`` (the last ``device.run``), ``runs``
        (how many).

    Examples
    --------
    >>> build = StandaloneBuild("example")        # doctest: +SKIP
    >>> group = NeuronGroup(1, "v : 1")           # doctest: +SKIP
    >>> build.build(Network(group), 1 * second)   # doctest: +SKIP
    >>> build.run({group.v: 1.0}); build.close()  # doctest: +SKIP
    """

    _active: StandaloneBuild | None = None     # the last build (it holds the device until released)
    _shared: StandaloneBuild | None = None     # the open build on Brian2's one standalone device

    def __init__(self, name: str, directory: str | None = None, *, own_device: bool = False):
        active = StandaloneBuild._active
        if active is not None and not active.released:
            raise EngineError(f"StandaloneBuild({name!r}): the build {active.name!r} is still "
                              f"open; close() it first")
        if not own_device and StandaloneBuild._shared is not None:
            StandaloneBuild._shared.close()          # a released build gives way (release())
        StandaloneBuild._active = None
        self.name = name
        self.own_device = bool(own_device)
        self._lock = None
        self.directory = self._slot(name) if directory is None else directory
        self.results = _link_results(self.directory)
        self.timings = {"build_s": 0.0, "build_cpu_s": 0.0, "run_s": 0.0, "runs": 0}
        self.built = False
        self._recorded: list = []
        # objects of an earlier build that are still alive would rename this build's code
        # objects (``..._codeobject_1``): different code, a full recompile
        gc.collect()
        if self.own_device:
            brian2.set_device(CPPStandaloneDevice(), build_on_run=False, directory=self.directory)
        else:
            brian2.set_device("cpp_standalone", build_on_run=False, directory=self.directory)
            brian2.device.reinit()
            brian2.device.activate(build_on_run=False, directory=self.directory)
        brian2.prefs.devices.cpp_standalone.openmp_threads = 0
        self.device = brian2.get_device()
        self.released = False
        self._on_close = None
        StandaloneBuild._active = self
        if not self.own_device:
            StandaloneBuild._shared = self

    def _slot(self, name: str) -> str:
        root = standalone_directory(name)
        os.makedirs(root, exist_ok=True)
        for k in range(64):
            path = os.path.join(root, str(k))
            os.makedirs(path, exist_ok=True)
            fh = open(os.path.join(path, ".lock"), "w")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                continue
            self._lock = fh
            return path
        raise EngineError(f"StandaloneBuild({name!r}): every project slot under {root} is locked")

    def build(self, network, duration) -> float:
        """Refuse network operations, record ``network.run(duration)`` and compile; returns
        the seconds spent (code generation and compilation)."""
        refuse_network_operations(network.objects, f"network {network.name!r}")
        self._recorded = [var for obj in _all_objects(network.objects)
                          for var in getattr(obj, "variables", {}).values()
                          if isinstance(var, DynamicArrayVariable) and var.ndim == 2]
        start, cpu = time.perf_counter(), _cpu_s()
        network.run(duration, namespace={})
        brian2.device.build(run=False, compile=False, directory=self.directory,
                            with_output=False)
        compile_project(self.device, self.directory)
        self.timings["build_s"] = time.perf_counter() - start
        self.timings["build_cpu_s"] = _cpu_s() - cpu
        self.built = True
        return self.timings["build_s"]

    def run(self, run_args: dict | None = None) -> float:
        """One run of the compiled program with ``run_args`` (group variables, TimedArrays);
        returns its wall seconds (start, simulation, writing the results)."""
        if not self.built:
            raise EngineError(f"StandaloneBuild({self.name!r}).run: build() first")
        start = time.perf_counter()
        self.device.run(run_args=run_args or {}, with_output=False)
        # every value is read from this run's results: Brian2 invalidates only the variables in
        # run_args, and would give a monitor's size of the first run after that
        cache = self.device.array_cache
        for var in cache:
            cache[var] = None
        for var in self._recorded:      # a monitor's 2-d arrays: sized from this run's file
            var.size = (0, var.size[1])
        self.timings["run_s"] = time.perf_counter() - start
        self.timings["runs"] += 1
        return self.timings["run_s"]

    @property
    def last_loop_s(self) -> float:
        """CPU seconds of the last run's simulation loop (Brian2's ``_last_run_time``)."""
        return float(self.device._last_run_time)

    def release(self, on_close: Callable[[], None] | None = None) -> None:
        """Give Brian2's active device back to the runtime device while the build stays open:
        :meth:`run` still runs the compiled program and this build's objects still read its
        results (every Brian2 variable keeps the device it was made on), and Brian2 objects made
        from now on are runtime ones, run by runtime Networks in the same process (the planner
        and attractor banks beside a standalone policy). Nothing more can be added to this
        build, and a later :class:`StandaloneBuild` closes it (the standalone device is one):
        its owner reads :attr:`built` before a run (:meth:`run` refuses once closed).
        ``on_close``: called once the build closes, so that its owner lets go of the build's
        Brian2 objects (alive, they would rename the next build's code objects)."""
        if not self.built:
            raise EngineError(f"StandaloneBuild({self.name!r}).release: build() first")
        self._on_close = on_close
        if not self.released:
            reset_device("runtime")
            self.released = True

    def close(self) -> None:
        """Back to Brian2's runtime device (objects of this build are unusable afterwards)."""
        mine = self.own_device or StandaloneBuild._shared is self   # the device is still its
        if StandaloneBuild._active is self:
            if not self.released:
                reset_device("runtime")
            StandaloneBuild._active = None
        if StandaloneBuild._shared is self:
            StandaloneBuild._shared = None
        if mine:
            self.device.reinit()
        self.built = False
        if self._lock is not None:
            self._lock.close()
            self._lock = None
        hook, self._on_close = self._on_close, None
        if hook is not None:
            hook()

