"""Shared fixtures: every test starts from Brian2's default preferences, dt = 0.1 ms, a fixed seed,
and the numpy codegen target (instant start, no compile) unless it is marked ``cython``."""

import matplotlib

matplotlib.use("Agg")

import brian2  # noqa: E402
import pytest  # noqa: E402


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
