"""The executed higher-order force is the attractor liquid's readout (issue 24 §1): a tiny trained
attractor records its free-running readout for given (F0, decay), reproducibly, in newtons; a
reach replays the record without ever evaluating the analytic force, and it bends the path
(Cython target; a 2 × 2 grid × 4 classes of 0.5 s trials)."""

import numpy as np
import pytest

from analysis.experiments.attractor import (
    ATTRACTOR_SIZES,
    TrainedAttractor,
    attractor_circuit_config,
    training_grid,
)
from circuits.observation import ObservationConfig
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import AttractorForce, HigherOrderForce, demonstrate
from spiking_obs.motor.primitives import fit_primitives

pytestmark = [pytest.mark.cython]


@pytest.fixture(scope="module")
def attractor():
    import brian2

    brian2.prefs.codegen.target = "cython"
    config = attractor_circuit_config(ObservationConfig())
    return TrainedAttractor(1, config, f0s=(10.0, 40.0), decays=(1.5, 7.5), trial_s=0.5)


def test_the_circuit_spans_the_learners_range():
    c = ObservationConfig()
    hoc = attractor_circuit_config(c)
    assert hoc.force_scale == c.planner.f0_range[1]
    assert hoc.decay_range == c.planner.decay_range
    f0, decay = training_grid(c, ATTRACTOR_SIZES.paper)
    assert (f0[0], f0[-1]) == c.planner.f0_range
    assert decay[0] == pytest.approx(c.planner.decay_range[0])
    assert decay[-1] == pytest.approx(c.planner.decay_range[1])


def test_a_record_is_the_readout_in_newtons_and_reproducible(attractor):
    learned = HigherOrderForce(24.0, 3.0, "left")
    f = attractor.force(learned, 2, 150, key=("a",))
    assert isinstance(f, AttractorForce) and f.magnitudes.shape == (150,)
    assert f.analytic == learned and f.direction == "left"
    # the unit starts at the start value: normalised 24 / 40, scaled back to newtons
    assert f.magnitudes[0] == pytest.approx(24.0, rel=1e-6)
    assert np.all(f.magnitudes >= 0)
    assert f.magnitudes[-20:].mean() < 0.5 * f.magnitudes[0]
    # the same key gives the same record whatever ran in between; another key other spikes
    attractor.force(HigherOrderForce(8.0, 6.0, "up"), 0, 50, key=("b",))
    np.testing.assert_array_equal(attractor.force(learned, 2, 150, key=("a",)).magnitudes,
                                  f.magnitudes)
    assert not np.array_equal(attractor.force(learned, 2, 150, key=("c",)).magnitudes,
                              f.magnitudes)
    with pytest.raises(ConfigError, match="TrainedAttractor.force.learned"):
        attractor.force(f, 2, 150)


def test_a_reach_replays_the_record_without_the_analytic_force(attractor, monkeypatch):
    prims = fit_primitives(rng=np.random.default_rng(3), n_samples=400, n_test=100)
    start, target = (0.6, 0.6), (0.6, 1.4)
    f = attractor.force(HigherOrderForce(30.0, 2.0, "left"), 1, 150, key=("reach",))
    off = demonstrate(prims, start, target, HigherOrderForce(0.0, 2.0, "left"))

    def refuse(self, t):
        raise AssertionError("the analytic force was evaluated during the execution")

    monkeypatch.setattr(HigherOrderForce, "activations", refuse)
    bent = demonstrate(prims, start, target, f)
    monkeypatch.undo()
    # the attractor's leftward force bends the reach to the left of the straight one
    assert np.max(off.hand[:, 0] - bent.hand[:, 0]) > 0.03
