"""Ventral stream: object images, Gabor front end (against a direct reference), the spiking
presentation schedule, and classification above chance."""

import numpy as np
import pytest
from brian2 import Network, ms
from scipy import ndimage

from circuits.visual import (ORIENTATIONS, VentralClassifier, VentralConfig, VentralNetworkConfig,
                             build_ventral_stream, check_images, confusion_matrix, gabor_energy,
                             gabor_grids, gabor_kernel, grid_rates, pool_grid,
                             presentation_states, sharpen)
from spiking_obs.errors import ConfigError
from spiking_obs.objects import ObjectImageSet, draw_shape, make_object_images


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


def test_ventral_accuracy_well_above_chance():
    cfg = VentralNetworkConfig(presentation=100 * ms, state_window=60 * ms)
    data = make_object_images(7, rng=11)
    train, test = data.split(0.3, rng=12)
    images = np.concatenate([train.images, test.images])
    stream = build_ventral_stream(cfg, rng=13, prefix="vacc")
    mon = stream.substrate.spike_monitor("vacc_spikes", liquid="liquid")
    duration = stream.schedule(grid_rates(gabor_grids(images, cfg.front), cfg.front))
    Network(stream.objects, mon).run(duration, namespace={})
    states = presentation_states(np.asarray(mon.i[:]), mon.t[:], stream.liquid.size,
                                 len(images), cfg)
    clf = VentralClassifier().fit(states[: len(train)], train.labels)
    acc = clf.accuracy(states[len(train):], test.labels)
    assert acc >= 0.6  # chance is 0.25 with four classes
