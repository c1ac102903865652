"""Pure encoders (eq 12 population code, position grid) and the Brian2 input handles."""

import numpy as np
import pytest

from spiking_obs.substrate.encoders import (DEFAULT_DEV, decode_population, default_tunings, grid_rates,
                                  population_rates)
from spiking_obs.errors import ConfigError


def reference_rate(value, tuning, dev):
    """Eq 12 written out for one neuron, without noise."""
    return max(0.0, 100.0 - dev * abs(value - tuning))


def test_population_rates_match_eq12_elementwise():
    values = np.array([[0.13, 0.87], [0.5, 0.0]])
    rates = population_rates(values, n_per_dim=10)
    assert rates.shape == (2, 20)
    tunings = np.linspace(0, 1, 10)
    for s in range(2):
        for d in range(2):
            for j in range(10):
                expected = reference_rate(values[s, d], tunings[j], DEFAULT_DEV)
                assert rates[s, d * 10 + j] == pytest.approx(expected)


@pytest.mark.parametrize("value", [0.0, 0.31, 0.5, 0.77, 1.0])
def test_population_code_peaks_at_encoded_value_and_decodes_back(value):
    rates = population_rates([value], n_per_dim=10)
    tunings = default_tunings(10)
    assert tunings[np.argmax(rates)] == pytest.approx(tunings[np.argmin(np.abs(tunings - value))])
    assert decode_population(rates, 10)[0] == pytest.approx(value, abs=1e-3)


def test_noisy_code_decodes_within_noise_and_noise_has_variance_two():
    rng = np.random.default_rng(3)
    values = rng.uniform(0, 1, size=(2000, 2))
    noisy = population_rates(values, rng=np.random.default_rng(4))
    clean = population_rates(values)
    # where the mean is far from the floor the noise is N(0, 2)
    resid = (noisy - clean)[clean > 20]
    assert np.var(resid) == pytest.approx(2.0, rel=0.1)
    assert np.all(noisy >= 0)
    err = decode_population(noisy, 10) - values
    assert np.sqrt(np.mean(err ** 2)) < 0.01


def test_custom_tunings_and_dev():
    t = np.array([0.1, 0.4, 0.9])
    r = population_rates(0.4, n_per_dim=3, dev=50.0, tunings=t)
    np.testing.assert_allclose(r, [85.0, 100.0, 75.0])
    assert decode_population(r, 3, tunings=t, dev=50.0)[0] == pytest.approx(0.4, abs=1e-3)


@pytest.mark.parametrize("bad", [[-0.01], [1.2], [np.nan], [[0.5, np.inf]]])
def test_population_rates_reject_unnormalised(bad):
    with pytest.raises(ConfigError, match="values"):
        population_rates(bad)


def test_population_rates_reject_bad_parameters():
    with pytest.raises(ConfigError, match="dev"):
        population_rates([0.5], dev=0.0)
    with pytest.raises(ConfigError, match="n_per_dim"):
        population_rates([0.5], n_per_dim=0)
    with pytest.raises(ConfigError, match="tunings"):
        population_rates([0.5], n_per_dim=3, tunings=[0.1, 0.2])
    with pytest.raises(ConfigError, match="rates"):
        decode_population(np.ones(7), n_per_dim=10)


def test_grid_rates_raise_the_occupied_cell():
    r = grid_rates((0.35, 0.95), shape=(5, 5), bounds=((0, 1), (0, 1)), rate_in=90, rate_out=1)
    assert r.shape == (25,)
    assert r[1 * 5 + 4] == 90 and np.sum(r == 90) == 1 and np.sum(r == 1) == 24
    assert np.all(grid_rates(None) == 2.0)
    with pytest.raises(ConfigError, match="point"):
        grid_rates((np.nan, 0.0))


# ---- Brian2 input handles ------------------------------------------------------------------

from brian2 import Hz, Network, ms, second  # noqa: E402

from spiking_obs.substrate.encoders import GridInputConfig, PoissonEventConfig, PopulationCodeConfig  # noqa: E402,E501
from spiking_obs.substrate.liquid import LiquidConfig, SubstrateBuilder  # noqa: E402


def _inputs_substrate():
    b = SubstrateBuilder("enc", rng=0)
    b.add_liquid("liq", LiquidConfig(shape=(2, 2, 2)))
    b.add_poisson_events("ev", 200, PoissonEventConfig(rate_on=100 * Hz, rate_off=5 * Hz))
    b.add_population_code("pop", PopulationCodeConfig(n_dims=2, n_per_dim=10, noise_sd=0.0))
    b.add_grid_input("grid", GridInputConfig(shape=(5, 5), bounds=((0, 1), (0, 1)),
                                             rate_in=150 * Hz, rate_out=0 * Hz))
    return b.build()


def test_poisson_event_rates_within_statistical_bounds_inside_one_run():
    sub = _inputs_substrate()
    ev = sub.input("ev")
    ev.set_event(200 * ms, 700 * ms)
    mon = sub.input_spike_monitor()
    Network(sub.objects, mon).run(1 * second, namespace={})
    i, t = ev.spikes(mon)
    t = np.asarray(t / second)
    on = np.sum((t >= 0.2) & (t < 0.7))
    off = len(t) - on
    for count, rate, dur in ((on, 100.0, 0.5), (off, 5.0, 0.5)):
        expected = 200 * rate * dur
        assert abs(count - expected) < 4 * np.sqrt(expected), (count, expected)
    # each neuron is an independent Poisson source: Fano factor of counts during the event ~1
    counts = np.bincount(i[(t >= 0.2) & (t < 0.7)], minlength=200)
    assert 0.7 < counts.var() / counts.mean() < 1.3


def test_population_and_grid_inputs_fire_at_the_encoded_rates():
    sub = _inputs_substrate()
    pop, grid = sub.input("pop"), sub.input("grid")
    rates = pop.set_values([0.25, 0.8])
    np.testing.assert_allclose(rates, population_rates([0.25, 0.8]))
    np.testing.assert_allclose(np.asarray(sub.inputs.rate_base[pop.slice] / Hz), rates)
    grid.set_point((0.5, 0.1))
    mon = sub.input_spike_monitor()
    Network(sub.objects, mon).run(2 * second, namespace={})
    i, _ = pop.spikes(mon)
    measured = np.bincount(i, minlength=20) / 2.0
    # decoding the measured rates gives the values back (rate noise of Poisson counts only)
    np.testing.assert_allclose(decode_population(measured, 10), [0.25, 0.8], atol=0.03)
    gi, _ = grid.spikes(mon)
    assert set(np.unique(gi)) == {2 * 5 + 0}
    with pytest.raises(ConfigError, match="values"):
        pop.set_values([0.5])
    with pytest.raises(ConfigError, match="values"):
        pop.set_values([0.5, 1.5])
