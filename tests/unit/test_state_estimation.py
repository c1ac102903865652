"""State-estimation pathway: frames, population code (pure and spiking), forward and observation
models, symbolic map. References are written here independently of the implementation."""

import numpy as np
import pytest
from brian2 import Network, second

from circuits.state_estimation import (JointCodeConfig, ForwardModel, ForwardModelConfig,
                                       NotFittedError, ObservationFrame, ObservationModel,
                                       ObservationModelConfig, ProprioceptionCode, SymbolicMap,
                                       SymbolicMapConfig, add_proprioception, curved_reach,
                                       encode_joint_angles, label_agreement, reach_movements)
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import LiquidConfig, SubstrateBuilder


@pytest.fixture(scope="module")
def movements():
    return reach_movements(40, rng=1), reach_movements(15, rng=2)


def _rmse(a, b):
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=-1))))


def test_reaches_are_straight_and_reachable(movements):
    train, _ = movements
    # hand path from forward kinematics written out here: x = cos q1 + cos(q1+q2)
    q = train.q
    x = np.cos(q[..., 0]) + np.cos(q[..., 0] + q[..., 1])
    y = np.sin(q[..., 0]) + np.sin(q[..., 0] + q[..., 1])
    np.testing.assert_allclose(np.stack([x, y], -1), train.xy, atol=1e-9)
    # straight: every sample lies on the segment from start to end
    start, end = train.xy[:, :1], train.xy[:, -1:]
    d = end - start
    cross = (train.xy - start)[..., 0] * d[..., 1] - (train.xy - start)[..., 1] * d[..., 0]
    assert np.max(np.abs(cross)) < 1e-9
    assert np.all(train.q[..., 1] >= 0)  # one elbow branch


def test_frame_inverse_and_rotation():
    frame = ObservationFrame(demonstrator_offset=(0.3, 2.0))
    p = np.array([[0.5, 1.0], [-0.2, 1.4]])
    allo = frame.to_allocentric(p)
    np.testing.assert_allclose(allo, np.array([0.3, 2.0]) - p, atol=1e-12)  # R(π) = -I
    np.testing.assert_allclose(frame.to_egocentric(allo), p, atol=1e-12)


def test_joint_code_matches_eq12_and_wraps():
    cfg = JointCodeConfig(joint_range=((-np.pi, np.pi), (0.0, np.pi)))
    q = np.array([0.5, 1.0])
    rates = encode_joint_angles(q, cfg, noise=False)
    u = np.array([(0.5 + np.pi) / (2 * np.pi), 1.0 / np.pi])
    tunings = np.linspace(0, 1, 10)
    expected = np.maximum(100 - cfg.dev * np.abs(u[:, None] - tunings), 0).ravel()
    np.testing.assert_allclose(rates, expected, atol=1e-9)
    # 0.5 + 2π is the same angle
    np.testing.assert_allclose(encode_joint_angles(q + [2 * np.pi, 0], cfg, noise=False), rates,
                               atol=1e-9)


def test_forward_model_rmse_below_bound(movements):
    train, test = movements
    fm = ForwardModel(rng=0).fit(train.flat_q())
    pred = fm.predict(test.q)
    assert pred.shape == test.xy.shape
    err = _rmse(pred, test.xy)
    # bound: 5 cm on a 2 m reach (2.5 %); a constant mean predictor is ~40 cm
    baseline = _rmse(np.broadcast_to(train.flat_xy().mean(0), test.xy.shape), test.xy)
    assert err < 0.05 and err < 0.2 * baseline


def test_observation_error_grows_with_noise(movements):
    train, test = movements
    errs = []
    for sigma in (0.001, 0.01, 0.05):
        om = ObservationModel(ObservationModelConfig(noise_sd=sigma), rng=3).fit(train.flat_xy())
        errs.append(_rmse(om.observe(test.flat_xy()), test.flat_xy()))
    assert errs[0] < errs[1] < errs[2]
    assert errs[2] > 0.5 * 0.05 * np.sqrt(2)  # at least half the noise's own RMS on 2 axes
    demo = curved_reach()
    assert demo.xy.shape == (1, 151, 2)


def test_som_labels_stable_and_distinct(movements):
    train, _ = movements
    som = SymbolicMap(SymbolicMapConfig(n_labels=25, n_iterations=2000), rng=4).fit(
        train.flat_xy())
    pts = np.array([[-1.0, 0.8], [1.0, 0.8], [0.0, 1.6]])
    a, b = som.label(pts), som.label(pts.copy())
    np.testing.assert_array_equal(a, b)
    assert len(set(a.tolist())) == 3  # distant positions, different labels
    assert set(np.unique(som.label(train.flat_xy()))) <= set(range(25))
    # the label is the nearest prototype (brute force here)
    d = np.linalg.norm(pts[:, None] - som.prototypes[None], axis=-1)
    np.testing.assert_array_equal(a, d.argmin(1))
    assert 0 < som.quantization_error(train.flat_xy()) < 0.3
    assert label_agreement(a, b) == 1.0


def test_bad_inputs_raise():
    with pytest.raises(ConfigError, match="n_labels"):
        SymbolicMapConfig(n_labels=30)
    with pytest.raises(ConfigError, match="noise_sd"):
        ObservationModelConfig(noise_sd=-0.1)
    with pytest.raises(ConfigError, match="hidden"):
        ForwardModelConfig(hidden=())
    with pytest.raises(ConfigError, match="joint_range"):
        JointCodeConfig(joint_range=((1.0, 0.0), (0.0, 1.0)))
    with pytest.raises(ConfigError, match="demonstrator_offset"):
        ObservationFrame(demonstrator_offset=(0.0, float("nan")))
    with pytest.raises(NotFittedError):
        ForwardModel(rng=0).predict([[0.1, 0.2]])
    fm = ForwardModel(ForwardModelConfig(max_iter=2), rng=0).fit(reach_movements(3, rng=0).flat_q())
    with pytest.raises(ConfigError, match="q"):
        fm.predict([[np.nan, 0.2]])
    with pytest.raises(ConfigError, match="shape"):
        fm.predict([0.1, 0.2, 0.3])
    with pytest.raises(ConfigError, match="label_agreement"):
        label_agreement([1, 2], [1])


@pytest.mark.parametrize("make", [
    lambda: reach_movements(3, rng=None),
    lambda: ForwardModel(rng=None),
    lambda: ObservationModel(rng=None),
    lambda: SymbolicMap(rng=None),
    lambda: encode_joint_angles([[0.1, 0.2]]),
])
def test_random_components_refuse_to_run_without_a_seed(make):
    with pytest.raises(ConfigError, match=r"\.rng: expected a non-negative integer seed.*None"):
        make()


def test_proprioception_group_spikes_decode_to_angle():
    b = SubstrateBuilder("se_test", rng=0)
    b.add_liquid("dummy", LiquidConfig(shape=(2, 2, 1)))
    cfg = JointCodeConfig()
    add_proprioception(b, "proprio", cfg)
    sub = b.build()
    code = ProprioceptionCode(sub.input("proprio"), cfg)
    q = np.array([0.7, 1.9])
    code.output(0.0, np.r_[q, 0.0, 0.0])  # as the arm bridge calls it
    mon = sub.input_spike_monitor("proprio_spikes")
    duration = 1 * second
    Network(sub.objects, mon).run(duration, namespace={})
    counts = np.bincount(np.asarray(mon.i[:]) - code.handle.start, minlength=20)
    q_hat = code.decode(counts / float(duration))
    # 1 s of Poisson counts at <= 100 Hz: a few hundredths of a radian
    np.testing.assert_allclose(q_hat, q, atol=0.1)
