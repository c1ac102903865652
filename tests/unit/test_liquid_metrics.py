"""analysis.metrics.liquids on cases with a known answer."""

import numpy as np
import pytest

from analysis.metrics.liquids import (active_fraction, isi_cv, liquid_regime, mean_rate_hz,
                                      memory_ms, separation_curve, state_distance)


def test_rate_active_fraction_and_cv_of_a_clock_and_of_poisson_trains():
    rng = np.random.default_rng(0)
    n, T = 20, 20.0
    # a clock: every neuron at 50 Hz exactly; Poisson: 20 Hz
    clock_t = np.tile(np.arange(0, T, 0.02), n)
    clock_i = np.repeat(np.arange(n), len(clock_t) // n)
    assert mean_rate_hz(clock_i, clock_t, n, 0.0, T) == pytest.approx(50.0, rel=1e-3)
    assert isi_cv(clock_i, clock_t, n, 0.0, T) == pytest.approx(0.0, abs=1e-6)
    times = [np.cumsum(rng.exponential(1 / 20.0, size=600)) for _ in range(n)]
    t = np.concatenate(times)
    i = np.concatenate([np.full(len(x), k) for k, x in enumerate(times)])
    keep = t < T
    assert mean_rate_hz(i[keep], t[keep], n, 0.0, T) == pytest.approx(20.0, rel=0.1)
    assert isi_cv(i[keep], t[keep], n, 0.0, T) == pytest.approx(1.0, abs=0.1)
    # half the neurons silent
    assert active_fraction(i[i < 10], t[i < 10], n, 0.0, T) == pytest.approx(0.5)
    assert np.isnan(isi_cv([], [], n, 0.0, T))


def test_identical_inputs_give_the_noise_floor_and_a_silent_liquid_separates_nothing():
    rng = np.random.default_rng(1)

    def states(u, noise=0.1):
        # a "liquid": 50 neurons tuned to a scalar input, plus trial noise
        tuning = np.linspace(-1, 1, 50)
        return np.tile(np.tanh(3 * u * tuning), (40, 1)) + noise * rng.normal(size=(40, 50))

    pairs = {d: [(states(0.3), states(0.3 + d)) for _ in range(3)] for d in (0.0, 0.1, 0.4)}
    curve = separation_curve(pairs)
    # distance 0: two draws of the noise, sqrt(2 · 50) · 0.1 apart
    assert curve["noise_floor"] == pytest.approx(np.sqrt(2 * 50) * 0.1, rel=0.05)
    assert curve["state_distance"][0] < curve["state_distance"][1] < curve["state_distance"][2]
    assert curve["separation"] > 1.0
    # the same input throughout: the curve stays at the floor
    same = separation_curve({d: [(states(0.3), states(0.3)) for _ in range(3)]
                             for d in (0.0, 0.1, 0.4)})
    assert abs(same["separation"]) < 0.1
    # a silent liquid: all states 0, nothing separated
    zeros = np.zeros((40, 50))
    silent = separation_curve({d: [(zeros, zeros)] for d in (0.0, 0.4)})
    assert silent["noise_floor"] == 0.0 and silent["separation"] == 0.0
    assert liquid_regime(0.0, np.nan, silent["separation"], 0.0) == "silent"
    with pytest.raises(ValueError):
        separation_curve({0.4: [(zeros, zeros)]})
    with pytest.raises(ValueError):
        state_distance(zeros, zeros[:3])


def test_memory_is_the_time_the_states_stay_apart():
    t = np.arange(50) * 10.0                  # ms
    same = np.ones(50)
    fading = 1.0 + 9.0 * np.exp(-t / 100.0)   # the excess falls to 1/e at 100 ms
    assert memory_ms(fading + 1e-9, same) == pytest.approx(110.0)
    assert memory_ms(1.0 + 9.0 * np.exp(-t / 30.0) + 1e-9, same) == pytest.approx(40.0)
    assert memory_ms(same, same) == 0.0
    assert memory_ms(np.full(50, 5.0), same) == 500.0
    assert liquid_regime(20.0, 0.8, 2.0, 110.0) == "liquid"
    assert liquid_regime(20.0, 0.05, 2.0, 110.0) == "rate code"
    assert liquid_regime(20.0, 0.8, 2.0, 40.0) == "rate code"
    assert liquid_regime(130.0, 0.4, 0.1, 40.0) == "noise-dominated"
