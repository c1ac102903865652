"""The dorsal bank: copies of the dorsal stream with one structure, each seeing its own hand."""

import numpy as np
import pytest
from brian2 import Hz

from circuits.dorsal import DorsalConfig, build_dorsal_bank
from spiking_obs.errors import ConfigError


@pytest.fixture(scope="module")
def bank():
    return build_dorsal_bank(n_copies=3, rng=4, prefix="test_dorsal_bank")


def _synapses(syn, lo, hi):
    i, j = np.asarray(syn.i[:]), np.asarray(syn.j[:])
    keep = (j >= lo) & (j < hi)
    return i[keep], j[keep] - lo, np.asarray(syn.delay_[:])[keep]


def test_every_copy_has_the_structure_of_one_stream(bank):
    n = bank.size
    assert n == 125
    for c in range(bank.n_copies):
        i, j, d = _synapses(bank.substrate.dynamic_synapses, c * n, (c + 1) * n)
        # the same recurrent graph and delays, shifted by the copy's offset (no cross synapse)
        assert np.all((i >= c * n) & (i < (c + 1) * n))
        if c == 0:
            first = (i, j, d)
        np.testing.assert_array_equal(i - c * n, first[0])
        np.testing.assert_array_equal(j, first[1])
        np.testing.assert_allclose(d, first[2])
    assert len(first[0]) > 4 * n      # a recurrent liquid (λ-connectivity), not an empty one


def test_each_copy_sees_its_own_hand(bank):
    c = DorsalConfig().grid
    bank.set_hands([[-1.0, 0.4], [np.nan, np.nan], [1.0, 1.7]])
    rates = np.asarray(bank.substrate.inputs.rate_base_[:]).reshape(3, 25)
    rate_in, rate_out = float(c.rate_in / Hz), float(c.rate_out / Hz)
    assert (rates == rate_in).sum(axis=1).tolist() == [1, 0, 1]
    # the occupied cells: (0, 0) for the first copy's hand, (4, 4) for the third's
    assert rates[0, 0] == rate_in and rates[2, 24] == rate_in
    assert np.all(rates[1] == rate_out)
    with pytest.raises(ConfigError, match="set_hands"):
        bank.set_hands(np.zeros((2, 2)))
