"""Ventral stream: object images, Gabor front end (against a direct reference), the spiking
presentation schedule, classification above chance, and what the liquid adds over its input."""

import brian2
import numpy as np
import pytest
from brian2 import Network, ms
from scipy import ndimage

from circuits.visual import (ORIENTATIONS, VentralClassifier, VentralConfig, VentralNetworkConfig,
                             build_ventral_stream, check_images, confusion_matrix, gabor_energy,
                             gabor_grids, gabor_kernel, grid_rates, pool_grid,
                             presentation_states, sharpen)
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.images import ObjectImageSet, draw_shape, make_object_images


def test_object_set_is_reproducible_and_labelled():
    a = make_object_images(3, rng=5)
    b = make_object_images(3, rng=5)
    np.testing.assert_array_equal(a.images, b.images)
    assert a.images.shape == (12, 40, 40)
    assert np.bincount(a.labels).tolist() == [3, 3, 3, 3]
    assert not np.array_equal(a.images, make_object_images(3, rng=6).images)
    train, test = a.split(0.34, rng=0)
    assert len(train) + len(test) == 12 and set(test.labels) == {0, 1, 2, 3}


def test_shapes_have_expected_area():
    size = 200
    circle = draw_shape("circle", size)
    square = draw_shape("square", size)
    # radius 0.3·size, half side 0.85·0.3·size
    assert circle.sum() == pytest.approx(np.pi * (0.3 * size) ** 2, rel=0.02)
    assert square.sum() == pytest.approx((2 * 0.85 * 0.3 * size) ** 2, rel=0.03)


def test_gabor_energy_matches_direct_convolution():
    cfg = VentralConfig()
    img = sharpen(make_object_images(1, rng=0).images[0], cfg.sharpen)
    energy = gabor_energy(img, cfg)
    for k, theta in enumerate(ORIENTATIONS):
        even = ndimage.correlate(img, gabor_kernel(theta)[::-1, ::-1], mode="constant")
        odd = ndimage.correlate(img, gabor_kernel(theta, phase=np.pi / 2)[::-1, ::-1],
                                mode="constant")
        np.testing.assert_allclose(energy[k], np.sqrt(even**2 + odd**2), atol=1e-9)


def test_gabor_orientation_selectivity():
    # vertical stripes (varying along x/columns) excite θ = 0 most, horizontal ones θ = π/2
    x = np.arange(40)
    vertical = np.tile(np.cos(2 * np.pi * x / 6.0), (40, 1))
    e_v = gabor_energy(vertical)[:, 15:25, 15:25].mean(axis=(1, 2))
    e_h = gabor_energy(vertical.T)[:, 15:25, 15:25].mean(axis=(1, 2))
    assert np.argmax(e_v) == 0 and np.argmax(e_h) == 2
    assert abs(gabor_kernel(0.3).sum()) < 1e-9  # no response to a uniform image


def test_pool_grid_and_rates():
    maps = np.arange(100.0).reshape(1, 10, 10)
    pooled = pool_grid(maps, 5)
    assert pooled.shape == (1, 5, 5)
    assert pooled[0, 0, 0] == pytest.approx(np.mean([0, 1, 10, 11]))
    cfg = VentralConfig()
    grids = gabor_grids(make_object_images(1, rng=1).images, cfg)
    assert grids.shape == (4, 4, 5, 5)
    rates = grid_rates(grids, cfg)
    assert rates.shape == (4, 100)
    np.testing.assert_allclose(rates.max(axis=1), cfg.rate_max)
    assert rates.min() >= cfg.rate_min


def test_bad_images_raise():
    cfg = VentralConfig()
    with pytest.raises(ConfigError, match="images.*image_shape"):
        gabor_grids(np.zeros((2, 30, 40)), cfg)
    bad = np.zeros((3, 40, 40))
    bad[1, 5, 5] = np.nan
    with pytest.raises(ConfigError, match=r"images: image\(s\) \[1\]"):
        check_images(bad, cfg)
    with pytest.raises(ConfigError, match="ObjectImageSet.images"):
        ObjectImageSet.from_arrays(bad, [0, 1, 0])
    with pytest.raises(ConfigError, match="ObjectImageSet.labels"):
        ObjectImageSet.from_arrays(np.zeros((2, 40, 40)), [0, 1, 2])
    with pytest.raises(ConfigError, match="presentation"):
        VentralNetworkConfig(presentation=105 * ms)
    with pytest.raises(ConfigError, match="shape"):
        make_object_images(2, classes=("blob",))


def test_confusion_matrix_counts():
    m = confusion_matrix([0, 0, 1, 2], [0, 1, 1, 2], 3)
    assert m.tolist() == [[1, 1, 0], [0, 1, 0], [0, 0, 1]]


def test_presentation_schedule_switches_rates_inside_one_run():
    cfg = VentralNetworkConfig(presentation=50 * ms, state_window=30 * ms)
    stream = build_ventral_stream(cfg, rng=0, prefix="vtest")
    rates = np.full((3, 100), 2.0)
    rates[1, :50] = 100.0   # image 1 drives the first 50 input neurons hard
    duration = stream.schedule(rates)
    assert float(duration / ms) == pytest.approx(150.0)
    mon = stream.substrate.input_spike_monitor("vtest_in")
    Network(stream.objects, mon).run(duration, namespace={})
    i, t = np.asarray(mon.i[:]), np.asarray(mon.t / ms)
    in_1 = (t >= 50) & (t < 100)
    # ~50 neurons x 100 Hz x 50 ms = 250 spikes during image 1, ~2 Hz otherwise
    assert np.sum(in_1 & (i < 50)) > 150
    assert np.sum(~in_1 & (i < 50)) < 30
    with pytest.raises(ConfigError, match="rates"):
        stream.schedule(np.zeros((2, 99)))


def _cv_accuracy(states, labels) -> float:
    """Accuracy of the ventral readout in 5-fold stratified cross-validation (every image tested)."""
    from sklearn.model_selection import StratifiedKFold

    hits = 0
    for train, test in StratifiedKFold(5, shuffle=True, random_state=0).split(states, labels):
        clf = VentralClassifier().fit(states[train], labels[train])
        hits += int(np.sum(clf.predict(states[test]) == labels[test]))
    return hits / len(labels)


def _ventral_readouts(seed):
    """Cross-validated accuracy while the image is shown and 100-150 ms after it has gone, from
    the liquid and from the input neurons' spikes through the same 30-ms state filter."""
    brian2.seed(seed)                                   # the Poisson inputs' spikes
    cfg = VentralNetworkConfig(presentation=100 * ms, gap=150 * ms, state_window=60 * ms)
    data = make_object_images(10, rng=seed)
    stream = build_ventral_stream(cfg, rng=seed + 1, prefix="vacc")
    mon = stream.substrate.spike_monitor("vacc_spikes", liquid="liquid")
    in_mon = stream.substrate.input_spike_monitor("vacc_in")
    duration = stream.schedule(grid_rates(gabor_grids(data.images, cfg.front), cfg.front))
    Network(stream.objects, mon, in_mon).run(duration, namespace={})
    sources = {"liquid": (np.asarray(mon.i[:]), mon.t[:], stream.liquid.size),
               "raw": (*stream.gabor.spikes(in_mon), stream.gabor.size)}
    out = {}
    for when, window in (("shown", None), ("after", (200 * ms, 250 * ms))):
        for name, (i, t, n) in sources.items():
            states = presentation_states(i, t, n, len(data), cfg, window=window)
            out[when, name] = _cv_accuracy(states, data.labels)
    return out


def test_ventral_liquid_keeps_the_image_that_the_input_baseline_buries():
    """While shown, the class is read from the liquid well above chance (0.25). In the blank after
    the image every input fires at the same 2 Hz baseline; the liquid ignores it, so the fading
    trace of its response still gives the class, while the input's trace is buried in baseline
    spikes. Measured over 8 networks at this size (5 Cython, 3 numpy): liquid 0.90-0.975 while
    shown; after the offset liquid 0.35-0.80 against input 0.25-0.43, liquid - input 0.075-0.50
    (mean 0.33). Runs on the numpy target (its 14 code objects, compiled by no other test, cost
    more of a cold cache than the numpy run's 17 s); seeds 41, 51, 61, 71 there (session 10):
    shown 0.95, 0.975, 0.925, 0.95; after liquid 0.65, 0.70, 0.675, 0.50 against input 0.25,
    0.40, 0.25, 0.25."""
    runs = [_ventral_readouts(seed) for seed in (41, 51)]
    for r in runs:
        assert r["shown", "liquid"] >= 0.85
        assert r["after", "liquid"] > r["after", "raw"]
        assert r["after", "raw"] < 0.5                      # near chance: the input has forgotten
    gain = np.mean([r["after", "liquid"] - r["after", "raw"] for r in runs])
    assert gain >= 0.15
