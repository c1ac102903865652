"""Basis fields, the torque->force map, the least-squares primitives and the basis search
(docs/model.md §2)."""

import dataclasses
import math

import numpy as np
import pytest

from spiking_obs.errors import ConfigError
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import (TORUS, WIDTH, WIDTH_LITERAL, WORKSPACE_BOX, BasisFields,
                                    PrimitiveSet, SamplingDomain, angular_deviation_deg,
                                    drive_arm, fit_primitives, grown_domain, joint_box,
                                    movement_direction_errors, search_basis, torque_to_force,
                                    wrap_angle)


@pytest.fixture(scope="module")
def prims():
    return fit_primitives(rng=np.random.default_rng(0), n_samples=1500, n_test=1500)


def _reference_field(q, q0, K, W):
    """eq 6 written out for one field at one configuration, with the wrap done by atan2."""
    d = np.array([math.atan2(math.sin(q[i] - q0[i]), math.cos(q[i] - q0[i])) for i in range(2)])
    return np.asarray(K) @ d * math.exp(-d @ np.asarray(W) @ d)


def test_basis_layout_matches_paper():
    basis = BasisFields(box=TORUS)
    assert basis.n_fields == 18
    assert basis.kinds.count("discrete") == 9 and basis.kinds.count("rotational") == 9
    levels = sorted(set(np.round(basis.centres[:, 0], 12)))
    np.testing.assert_allclose(levels, [-2 * math.pi / 3, 0.0, 2 * math.pi / 3])
    assert BasisFields(grid=5).n_fields == 50


def test_default_grid_sits_at_cell_centres_of_the_workspace_box():
    basis = BasisFields()
    assert basis.box == WORKSPACE_BOX and basis.width == WIDTH
    np.testing.assert_allclose(np.asarray(WIDTH), np.asarray(WIDTH_LITERAL) / 4)
    (a1, b1), (a2, b2) = WORKSPACE_BOX
    q1 = [a1 + (b1 - a1) * (k + 0.5) / 3 for k in range(3)]
    q2 = [a2 + (b2 - a2) * (k + 0.5) / 3 for k in range(3)]
    expected = [(wrap_angle(x), y) for x in q1 for y in q2]  # shoulder index slowest
    np.testing.assert_allclose(basis.centres, expected, atol=1e-12)


def test_workspace_box_is_the_joint_extent_of_the_workspace():
    arm = TwoLinkArm()
    box = joint_box(arm)
    np.testing.assert_allclose(box, WORKSPACE_BOX, atol=5e-3)
    # the elbow range from the law of cosines at the annulus' radii (elbow-up: q2 <= 0)
    q2_min = -math.acos((0.6**2 - 2) / 2)
    q2_max = -math.acos((1.7**2 - 2) / 2)
    assert box[1] == pytest.approx((q2_min, q2_max), abs=2e-3)
    # every configuration of the workspace lies in the box
    q = SamplingDomain().sample(arm, 2000, np.random.default_rng(12))
    d1 = np.mod(q[:, 0] - box[0][0], 2 * math.pi)  # the box spans more than π
    assert d1.max() <= box[0][1] - box[0][0] + 1e-3
    assert q[:, 1].min() >= box[1][0] - 1e-3 and q[:, 1].max() <= box[1][1] + 1e-3


def test_basis_torques_match_written_out_equation():
    basis = BasisFields()
    rng = np.random.default_rng(1)
    q = rng.uniform(-math.pi, math.pi, (30, 2))
    got = basis.torques(q)
    for n in range(len(q)):
        for i, q0 in enumerate(basis.equilibria):
            K = basis.k_discrete if basis.kinds[i] == "discrete" else basis.k_rotational
            np.testing.assert_allclose(got[n, i], _reference_field(q[n], q0, K, basis.width),
                                       atol=1e-12)


def test_discrete_fields_converge_and_rotational_fields_circulate():
    basis = BasisFields()
    rng = np.random.default_rng(2)
    q = rng.uniform(-math.pi, math.pi, (500, 2))
    tau = basis.torques(q)
    d = wrap_angle(q[:, None, :] - basis.equilibria)
    radial = np.einsum("nfi,nfi->nf", tau, d)
    assert np.all(radial[:, :9] < 0)  # pulls towards its equilibrium
    np.testing.assert_allclose(radial[:, 9:], 0.0, atol=1e-12)  # tangential: a curl
    # each field vanishes at its own equilibrium
    np.testing.assert_allclose(basis.torques(basis.centres)[np.arange(9), np.arange(9)], 0.0)


def test_torques_vectorised_and_periodic():
    basis = BasisFields()
    q = np.random.default_rng(3).uniform(-3, 3, (4, 6, 2))
    t = basis.torques(q)
    assert t.shape == (4, 6, 18, 2)
    np.testing.assert_allclose(basis.torques(q + 2 * math.pi), t, atol=1e-12)


def test_torque_to_force_inverts_jacobian_transpose_and_skips_singular():
    arm = TwoLinkArm()
    rng = np.random.default_rng(4)
    q = rng.uniform(-math.pi, math.pi, (200, 2))
    q[:10, 1] = 0.01  # stretched: near-singular
    F = rng.normal(size=(200, 2))
    tau = np.einsum("nji,nj->ni", arm.jacobian(q), F)  # tau = J^T F
    force, valid = torque_to_force(arm, q, tau, min_abs_sin_q2=0.05)
    assert not valid[:10].any() and np.isnan(force[:10]).all()
    ok = np.abs(np.sin(q[:, 1])) >= 0.05
    np.testing.assert_array_equal(valid, ok)
    np.testing.assert_allclose(force[ok], F[ok], rtol=1e-9, atol=1e-9)


def test_fit_returns_immutable_set_with_names(prims):
    assert isinstance(prims, PrimitiveSet)
    assert prims.names == ("up", "down", "left", "right")
    np.testing.assert_allclose(prims.directions, [[0, 1], [0, -1], [-1, 0], [1, 0]])
    assert prims.alpha.shape == (4, 18)
    with pytest.raises(dataclasses.FrozenInstanceError):
        prims.alpha = None
    with pytest.raises(ValueError):
        prims.alpha[0, 0] = 1.0


def test_fitted_forces_point_the_right_way_on_held_out_points(prims):
    arm = prims.arm
    fresh = prims.domain.sample(arm, 800, np.random.default_rng(99))  # neither fit nor test set
    errors = prims.angular_error_deg(fresh)
    for name in prims.names:
        assert errors[name] < 1.0, (name, errors)  # measured 0.55-0.75 deg (fit seeds 0-4)
    for name, d in zip(prims.names, prims.directions):
        p95 = np.percentile(angular_deviation_deg(prims.force_field(name, fresh), d), 95)
        assert p95 < 2.5  # measured 1.4-1.9 deg
    # and the magnitudes are about the unit force asked for, everywhere in the workspace
    mags = np.linalg.norm(prims.force_field("up", fresh), axis=-1)
    assert 0.93 < mags.min() and mags.max() < 1.1  # 0.953-1.078


def test_more_basis_fields_lower_the_error():
    rng = np.random.default_rng(5)
    err3 = fit_primitives(rng=rng, n_samples=1000, n_test=1000).angular_error_deg()
    err5 = fit_primitives(basis=BasisFields(grid=5), rng=rng, n_samples=1000,
                          n_test=1000).angular_error_deg()
    for name in err3:
        assert err5[name] < 0.5 * err3[name]


def test_torque_is_weighted_sum_of_fields(prims):
    rng = np.random.default_rng(6)
    for q in rng.uniform(-math.pi, math.pi, (20, 2)):
        a = rng.uniform(0, 2, 4)
        expected = sum(a[k] * prims.torque_field(n, q) for k, n in enumerate(prims.names))
        # and, independently, straight from alpha and the basis
        direct = (a @ prims.alpha) @ prims.basis.torques(q)
        np.testing.assert_allclose(prims.torque(q, a), expected, atol=1e-12)
        np.testing.assert_allclose(prims.torque(q, a), direct, atol=1e-12)


def test_force_of_torque_field_matches_force_field(prims):
    q = prims.test_q[:50]
    f = torque_to_force(prims.arm, q, prims.torque_field("left", q))[0]
    np.testing.assert_allclose(prims.force_field("left", q), f)


def test_arm_moves_in_the_primitive_direction(prims):
    arm = prims.arm
    starts = prims.domain.sample(arm, 8, np.random.default_rng(7))
    for k, d in enumerate(prims.directions):
        a = np.zeros(4)
        a[k] = 1.0
        errs = []
        for q0 in starts:
            y = np.r_[q0, 0.0, 0.0]
            for _ in range(30):
                y = arm.step(y, prims.torque(y[:2], a))
            disp = arm.forward_kinematics(y[:2]) - arm.forward_kinematics(q0)
            assert disp @ d > 0.5 * np.linalg.norm(disp)  # within 60 degrees, every start
            errs.append(angular_deviation_deg(disp, d))
        assert np.mean(errs) < 35.0  # the arm's anisotropic mobility bends the path (~20 deg)


def test_joint_domain_samples_torus_and_rejects_singular():
    arm = TwoLinkArm()
    q = SamplingDomain(kind="joint", min_abs_sin_q2=0.3).sample(arm, 500, np.random.default_rng(8))
    assert q.shape == (500, 2)
    assert np.all(np.abs(np.sin(q[:, 1])) >= 0.3)
    assert q[:, 0].min() < -2.5 and q[:, 0].max() > 2.5


def test_workspace_domain_hands_lie_in_workspace():
    arm = TwoLinkArm()
    dom = SamplingDomain()
    q = dom.sample(arm, 500, np.random.default_rng(9))
    assert dom.workspace.contains(arm.forward_kinematics(q)).all()
    assert np.all(q[:, 1] <= 0)  # elbow-up branch


def test_bad_inputs_raise():
    with pytest.raises(ConfigError, match="BasisFields.grid"):
        BasisFields(grid=0)
    with pytest.raises(ConfigError, match="BasisFields.width"):
        BasisFields(width=((1.0, 0.0), (0.0, -1.0)))
    with pytest.raises(ConfigError, match="BasisFields.box"):
        BasisFields(box=((1.0, 0.5), (0.0, 1.0)))
    with pytest.raises(ConfigError, match="search_basis.layouts"):
        search_basis(rng=np.random.default_rng(0), layouts=("grid",))
    with pytest.raises(ConfigError, match="SamplingDomain.kind"):
        SamplingDomain(kind="cartesian")
    with pytest.raises(ConfigError, match="rng"):
        fit_primitives(rng=0)
    prims = fit_primitives(rng=np.random.default_rng(0), n_samples=50, n_test=20)
    with pytest.raises(ConfigError, match="activations"):
        prims.torque([0.0, 1.0], [1.0, np.nan, 0.0, 0.0])
    with pytest.raises(ConfigError, match="activations"):
        prims.torque([0.0, 1.0], [1.0, 0.0])
    with pytest.raises(ConfigError, match="unknown primitive"):
        prims.torque_field("forward", [0.0, 1.0])
    with pytest.raises(ConfigError, match="n_samples"):
        fit_primitives(rng=np.random.default_rng(0), n_samples=3)


def test_fit_is_reproducible_from_the_generator():
    a = fit_primitives(rng=np.random.default_rng(11), n_samples=300, n_test=100)
    b = fit_primitives(rng=np.random.default_rng(11), n_samples=300, n_test=100)
    np.testing.assert_array_equal(a.alpha, b.alpha)


def test_drive_arm_and_movement_errors_match_a_hand_written_loop(prims):
    arm = prims.arm
    q0 = prims.test_q[3]
    a = np.array([0.0, 0.0, 1.0, 0.0])  # left
    t, ys = drive_arm(prims, np.r_[q0, 0.0, 0.0], a, duration=0.2)
    y = np.r_[q0, 0.0, 0.0]
    for _ in range(20):
        y = arm.step(y, prims.torque(y[:2], a))
    assert len(t) == 21 and t[-1] == pytest.approx(0.2)
    np.testing.assert_allclose(ys[-1], y)
    disp = arm.forward_kinematics(y[:2]) - arm.forward_kinematics(q0)
    expected = math.degrees(math.acos(-disp[0] / np.linalg.norm(disp)))
    got = movement_direction_errors(prims, [q0], duration=0.2)["left"][0]
    assert got == pytest.approx(expected)


def _cv_reference(arm, basis, q, fold, scored, n_folds):
    """k-fold CV written out with fit_primitives' pieces: lstsq per fold, angles by atan2."""
    forces = torque_to_force(arm, q, basis.torques(q), min_abs_sin_q2=0.2)[0]
    errs = []
    for k in range(n_folds):
        train, test = forces[fold != k], forces[(fold == k) & scored]
        rows = train.transpose(0, 2, 1).reshape(-1, basis.n_fields)
        alpha = np.linalg.lstsq(rows, np.tile([0.0, 1.0], len(train)), rcond=None)[0]  # "up"
        f = test.transpose(0, 2, 1) @ alpha
        errs.append(np.degrees(np.abs(np.arctan2(f[:, 0], f[:, 1]))).mean())
    return float(np.mean(errs))


def test_search_scores_match_a_written_out_cross_validation():
    arm = TwoLinkArm()
    rng = np.random.default_rng(13)
    search = search_basis(arm, rng=rng, width_scales=(0.25, 1.0), layouts=("torus", "workspace"),
                          margins=(0.1,), n_samples=600, n_folds=3)
    assert len(search.rows) == 4
    # replay the draws: same generator, same order (sample, then the fold permutation)
    rng = np.random.default_rng(13)
    domain = grown_domain(SamplingDomain().workspace, 0.1)
    q = domain.sample(arm, 600, rng)
    fold = rng.permutation(600) % 3
    scored = SamplingDomain().workspace.contains(arm.forward_kinematics(q))
    assert 0 < scored.sum() < 600  # the margin's points are fitted but never scored
    for row in search.rows:
        basis = BasisFields(box=row["box"], width=tuple(
            tuple(row["width_scale"] * v for v in r) for r in WIDTH_LITERAL))
        ref = _cv_reference(arm, basis, q, fold, scored, 3)
        assert row["error_deg"]["up"] == pytest.approx(ref, rel=1e-9)
        assert row["error_deg"]["down"] == pytest.approx(ref, rel=1e-9)  # alpha_down = -alpha_up
    assert search.best_row["mean_deg"] == min(r["mean_deg"] for r in search.rows)


def test_search_picks_the_documented_defaults_and_they_generalise():
    search = search_basis(rng=np.random.default_rng(14), width_scales=(0.25, 1.0),
                          margins=(0.0, 0.2), n_samples=1200)
    best = search.best_row
    assert (best["layout"], best["width_scale"], best["margin_m"]) == ("workspace", 0.25, 0.0)
    np.testing.assert_allclose(search.basis().box, BasisFields().box, atol=5e-3)
    literal = next(r for r in search.rows if r["layout"] == "torus" and r["width_scale"] == 1.0
                   and r["margin_m"] == 0.0)
    assert best["mean_deg"] < 0.2 * literal["mean_deg"]  # measured 0.64 against 6.7 deg
    # the cross-validated estimate holds on fresh points of a separate fit
    prims = fit_primitives(basis=search.basis(), domain=search.domain(),
                           rng=np.random.default_rng(15), n_samples=1200, n_test=1200)
    for name, err in prims.angular_error_deg().items():
        assert err == pytest.approx(best["error_deg"][name], abs=0.3)


def test_endpoint_damping_dissipates_hand_speed_and_straightens_the_hand():
    arm = TwoLinkArm(endpoint_damping=6.0)
    rng = np.random.default_rng(16)
    for y in np.c_[rng.uniform(-3, 3, (5, 2)), rng.normal(0, 1, (5, 2))]:
        # power balance with no torque: dE/dt = -qd (B + J^T D J) qd
        qd = y[2:]
        acc = np.array(arm.dynamics(0.0, y, (0.0, 0.0))[2:])
        eps = 1e-7
        m_dot = (arm.mass_matrix(y[:2] + eps * qd) - arm.mass_matrix(y[:2] - eps * qd)) / (2 * eps)
        power = qd @ arm.mass_matrix(y[:2]) @ acc + 0.5 * qd @ m_dot @ qd
        J = arm.jacobian(y[:2])
        assert power == pytest.approx(-qd @ (arm.damping + 6.0 * J.T @ J) @ qd, rel=1e-6)
    # a constant end-point force F: the hand's displacement turns towards F with the damper
    q0 = arm.inverse_kinematics((0.8, 0.6))
    force = np.array([0.0, 2.0])
    angles = {}
    for d in (0.0, 30.0):
        a = TwoLinkArm(endpoint_damping=d)
        y = np.r_[q0, 0.0, 0.0]
        for _ in range(20):
            y = a.step(y, a.jacobian(y[:2]).T @ force)
        angles[d] = angular_deviation_deg(a.forward_kinematics(y[:2]) - a.forward_kinematics(q0),
                                          force)
    assert angles[30.0] < 0.5 * angles[0.0]
    with pytest.raises(ConfigError, match="endpoint_damping"):
        TwoLinkArm(endpoint_damping=-1.0)
