"""The trained agent's execution on the standalone engine against the runtime engine (issue 22).

One ``cpp_standalone`` build (``agent-<neurons>``: seed 0's quick agent, about 50 s of CPU time
cold, a few seconds warm); the runtime rig is the store's (:func:`analysis.experiments.agent.
agent_rig`, trained by the modules before this one on the same worker: conftest's
SHARED_TRAINING). Its runtime side runs on the Cython target, whose floating point is the
build's. The bounds are from seed 0's quick agent and, where stated, seed 1's (measured
2026-12-21 on the 2-core machine; docs/performance.md §8).
"""

import numpy as np
import pytest

from analysis.experiments.agent import agent_rig
from spiking_obs.engine import coupling, network_operations, supported
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import HigherOrderForce

#: Reaches of the demonstration set (start, target m, the force): both force directions across
#: the front and a diagonal, three (F0, decay) pairs inside what the attractor codes.
FORCED = (((-0.5, 1.1), (0.5, 1.1), HigherOrderForce(25.0, 4.0, "down"), 0),
          ((0.6, 0.6), (0.6, 1.4), HigherOrderForce(15.0, 2.0, "right"), 1),
          ((0.4, 0.8), (-0.4, 1.4), HigherOrderForce(35.0, 6.0, "up"), 3))
N = 150                          # Figs 19/20's execution: 1.5 s from onset


@pytest.fixture(scope="module")
def rigs():
    """Seed 0's trained quick agent on each engine."""
    import brian2

    brian2.prefs.codegen.target = "cython"
    return agent_rig(0, True), agent_rig(0, True, engine="standalone")


def _deviation(a, b) -> float:
    """Mean distance (m) between two reaches' hand paths, period by period."""
    return float(np.hypot(*(a.hand - b.hand).T).mean())


def _nrmse(reach, force) -> float:
    """RMS error of the applied readout force against ``F0 exp(−decay t)``, over ``F0``."""
    analytic = force.f0 * np.exp(-force.decay * reach.time[:N])
    return float(np.sqrt(np.mean((reach.force.magnitudes - analytic) ** 2)) / force.f0)


@pytest.mark.cython
def test_the_seam_gives_the_agent_of_each_engine(rigs):
    """``agent_rig(engine=)`` asks the seam; the standalone build holds the agent's objects
    without its two network operations (the arm bridge, the ventral presenter), which the
    runtime rig runs (and the runtime rig's readout monitor); it is kept open and refuses a
    reach longer than it was built for."""
    runtime, standalone = rigs
    assert supported("agent") == ("runtime", "standalone")
    assert coupling("agent", "runtime")(runtime) is runtime
    assert agent_rig(0, True, engine="standalone") is standalone and standalone.open
    assert network_operations(runtime.network.objects) == ["agent_ventral_presenter",
                                                           "reaching_arm"]
    assert network_operations(standalone.network.objects) == []
    names = {o.name for o in standalone.network.objects}
    assert {o.name for o in runtime.agent.objects} - names == {
        "agent_ventral_presenter", "reaching_arm", runtime.force_monitor.name}
    with pytest.raises(ConfigError, match="n_periods"):
        standalone.reach((0.0, 1.0), (0.3, 1.2), None, 1000)


@pytest.mark.cython
def test_the_agents_build_stays_open_beside_the_policys(rigs):
    """Figs 18–20 on the standalone engine reach on the trained policy's build (Brian2's one
    standalone device) and execute on the agent's (a device of its own): a build opened on
    Brian2's device, as the policy's is, does not close the agent's, and its reaches stay its
    own (the same reach again gives the same path; the plant ends where the reach ends)."""
    from spiking_obs.engine import StandaloneBuild

    _, standalone = rigs
    start, target, force, label = FORCED[0]
    first = standalone.reach(start, target, force, N, label).hand
    with StandaloneBuild("test-refusal"):
        assert standalone.open
    np.testing.assert_array_equal(standalone.reach(start, target, force, N, label).hand, first)
    last = standalone.reach(start, target, None, N)
    np.testing.assert_array_equal(standalone.plant.state, last.states[-1])


@pytest.mark.cython
def test_without_a_force_the_engines_execute_the_same_reach(rigs):
    """No force: the attractor does not reach the arm and the distance liquid has no noise, so
    the engines' hand paths differ only by the arm's integrators (rk4 every step against
    solve_ivp every period): measured at most 5.4e-10 m over the four reaches of the
    demonstration set (seed 0; 1e-8 m here)."""
    runtime, standalone = rigs
    for start, target, _, _ in FORCED:
        a, b = runtime.reach(start, target, None, N), standalone.reach(start, target, None, N)
        assert a.force is None and b.force is None
        np.testing.assert_allclose(b.hand, a.hand, rtol=0, atol=1e-8)


@pytest.mark.cython
def test_with_a_force_the_engines_execute_alike(rigs):
    """With a force the attractor's spikes differ (another generator): the engines' hand paths
    differ as two draws of the runtime engine do, and the readout force tracks the analytic
    force as closely on both. Measured over the demonstration set's 8 reaches (seed 0; seed 1):
    the paths 1.4 cm (1.9 cm) apart on average, the force's NRMSE 0.084 (0.098) runtime against
    0.085 (0.100) standalone, at most 0.0054 (0.0056) apart in a reach. On these three reaches
    the engines' paths are 1.38 cm apart on average, two runtime draws 1.40 cm."""
    runtime, standalone = rigs
    cross, within = [], []
    for start, target, force, label in FORCED:
        a = runtime.reach(start, target, force, N, label)
        b = standalone.reach(start, target, force, N, label)
        other = runtime.reach(start, target, force, N, label, key=("another-draw",))
        cross.append(_deviation(a, b))
        within.append(_deviation(a, other))
        assert abs(_nrmse(a, force) - _nrmse(b, force)) < 0.01
        # the standalone loop applies the readout at a period's start (the unit starts at
        # the coded F0), the runtime bridge at its end (one period of the unit's decay on)
        assert abs(b.force.magnitudes[0] - force.f0) < 0.05 * force.f0
        assert b.force.magnitudes[0] > a.force.magnitudes[0]
    assert np.mean(cross) < 0.02
    assert np.mean(cross) < 2.0 * np.mean(within)


@pytest.mark.cython
def test_covert_observation_never_moves_the_executing_plant_on_either_engine(rigs):
    """Covert mode on each engine: the internal copy reaches while the executing plant stays
    where the last execution left it, compared on the plant's own state (bit for bit). With
    the same key the copy moves as the execution does (runtime: the same draws, so the same
    path; a force bends both), and without a force the engines' copies agree as their
    executions do (test above) and give the same covert labels. On the standalone engine the
    executing plant is not in the build, so its checks there hold by construction (they guard
    that ``observe`` never writes the plant as ``reach`` does, and that a covert run is the
    execution's run); what tests the standalone copy is the comparison with the runtime copy."""
    runtime, standalone = rigs
    start, target, force, label = FORCED[1]
    for rig in rigs:
        executed = rig.reach(*FORCED[0][:2], None, N)     # the plant ends at that target
        ended = np.array(rig.plant.state, copy=True)
        np.testing.assert_array_equal(ended, executed.states[-1])
        covert = rig.observe(start, target, force, N, label)
        np.testing.assert_array_equal(covert.plant[0], ended)
        np.testing.assert_array_equal(covert.plant[1], ended)
        np.testing.assert_array_equal(rig.plant.state, ended)
        assert np.hypot(*(covert.hand[-1] - covert.hand[0])) > 0.4   # the copy reached
        again = rig.reach(start, target, force, N, label)
        np.testing.assert_allclose(covert.hand, again.hand, rtol=0, atol=1e-12)
        assert covert.labels.shape == (N,)
    a, b = (rig.observe(start, target, None, N) for rig in rigs)
    np.testing.assert_allclose(b.hand, a.hand, rtol=0, atol=1e-8)
    np.testing.assert_array_equal(b.labels, a.labels)
