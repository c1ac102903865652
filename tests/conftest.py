"""Shared fixtures: every test starts from Brian2's default preferences, dt = 0.1 ms, a fixed seed,
and the numpy codegen target (instant start, no compile) unless it is marked ``cython``."""

import json
import os
import time

import matplotlib

matplotlib.use("Agg")

import brian2  # noqa: E402
import pytest  # noqa: E402

#: Modules in the order the parallel suite starts them (pytest-xdist ``--dist loadgroup
#: --no-loadscope-reorder``, Makefile): longest first, so that no slow module starts last and
#: runs alone (longest-processing-time-first scheduling), except where a module would compile or
#: train what another, already running, is compiling or training. The two workers take the
#: units in turn at the start: the shared quick observation run (test_observation.py, the
#: longest, with the modules that reuse its trained policy) and the standalone engine's tests
#: (C++ projects of their own: nothing shared with the observation run's Cython modules), then
#: the learning and state figures. The reference pipeline (test_observation_reference.py) and
#: the notebooks come after those: on a cold cache they compile the observation run's code
#: objects (the planner, dorsal, ventral and attractor liquids; the agent) and load its trained
#: policy, which by then are made. Started beside it, they waited on its compile locks (about a
#: third of their logged compile time, session 9) and trained the policy a second time (the
#: agent notebooks took 185 + 115 s cold against about 60 + 50 s warm, session 16; the store now
#: also makes a process wait for a policy another one is training, :meth:`analysis.experiments.
#: store.Store.persistent`).
#: Measured warm (2 idle workers, session 8): the quick run 250 s, Fig 20's contract and the noise
#: test 92 + 71 s, the notebooks 200 s together, every other test < 35 s.
SLOW_FIRST = ("test_observation.py", "test_standalone.py", "test_layout.py", "test_config.py",
              "test_learning_figures.py", "test_state_figures.py", "test_brian2_plant.py",
              "test_higher_order.py", "test_observation_reference.py", "test_notebooks.py",
              "test_sweep_runs.py", "test_learned_demonstrations.py", "test_reaching.py",
              "test_distance.py")


#: Modules that run on one worker, one after the other (``--dist loadgroup``, Makefile): the later
#: ones reuse what the first trained in the process's store (Fig 16's quick policy and its
#: replica, the attractor of Figs 18–20), which on the other worker they would train again (about
#: 45 s of CPU time, session 10). Every other module is a unit of its own, as with ``loadfile``.
SHARED_TRAINING = ("test_observation.py", "test_learned_demonstrations.py", "test_agent.py",
                   "test_agent_standalone.py")


def pytest_collection_modifyitems(config, items):
    """Start the slow modules first (:data:`SLOW_FIRST`); the rest keep their order. Each test
    gets its worker unit (an ``xdist_group``): its module, or :data:`SHARED_TRAINING`'s."""
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
    root = config.rootpath
    for item in items:
        unit = ("shared-training" if item.path.name in SHARED_TRAINING
                else str(item.path.relative_to(root)))
        item.add_marker(pytest.mark.xdist_group(unit))


@pytest.fixture(autouse=True)
def brian2_defaults(request):
    """Reset Brian2 prefs, the default clock and the seed around each test."""
    brian2.prefs.reset_to_defaults()
    target = "cython" if request.node.get_closest_marker("cython") else "numpy"
    brian2.prefs.codegen.target = target
    brian2.defaultclock.dt = 0.1 * brian2.ms
    brian2.seed(12345)
    yield target
    brian2.prefs.reset_to_defaults()
    brian2.defaultclock.dt = 0.1 * brian2.ms
    import matplotlib.pyplot as plt

    plt.close("all")


# ---------------------------------------------------------------- the compile log (diagnostic)
#: ``SPIKING_OBS_COMPILE_LOG=PREFIX make test`` writes, per worker process (``PREFIX.<pid>``),
#: one JSON line per Cython module that took over 0.2 s to get (a compile, or a wait on another
#: worker's compile lock): the test that asked, the code object's owner and the seconds. What a
#: cold suite spends compiling, by test (docs/performance.md); unset, nothing is patched.
_COMPILE_LOG = os.environ.get("SPIKING_OBS_COMPILE_LOG")
_ASKING = {"test": "collection"}


def _log_compiles(prefix: str) -> None:
    from brian2.codegen.runtime.cython_rt import extension_manager

    manager = extension_manager.CythonExtensionManager
    original = manager.create_extension

    def timed(self, code, *args, owner_name="", **kwds):
        start = time.perf_counter()
        try:
            return original(self, code, *args, owner_name=owner_name, **kwds)
        finally:
            took = time.perf_counter() - start
            if took > 0.2:
                with open(f"{prefix}.{os.getpid()}", "a") as log:
                    log.write(json.dumps({"test": _ASKING["test"], "owner": owner_name,
                                          "s": round(took, 3)}) + "\n")

    manager.create_extension = timed


if _COMPILE_LOG:
    _log_compiles(_COMPILE_LOG)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """The test now running, for the compile log."""
    _ASKING["test"] = item.nodeid
