"""Kinematics of both joints against the thesis's equations and finite differences."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tvc_model.kinematics import PlatformKinematics, make_joint
from tvc_model.params import load_platform
from tvc_model.rotations import (gimbal_angles_from_matrix, gimbal_matrix, homokinetic_matrix,
                                 orthonormalize, quaternion_from_matrix, matrix_from_quaternion,
                                 rotation_vector_matrix, table_axis, theta_phi_from_axis,
                                 theta_phi_from_matrix)

PLATFORM = load_platform()
RNG = np.random.default_rng(20261213)
JOINTS = ['gimbaled', 'homokinetic']


def random_q(n=20, scale=0.3):
    return [RNG.uniform(-scale, scale, 2) for _ in range(n)] + [np.zeros(2), np.array([1e-7, -2e-7])]


def test_gimbal_matrix_is_eq_3_1_times_3_2():
    a, b = 0.3, -0.7
    f_t_r = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])  # eq. 3.1
    r_t_s = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])  # eq. 3.2
    np.testing.assert_allclose(gimbal_matrix(a, b), f_t_r @ r_t_s, atol=1e-15)
    assert gimbal_angles_from_matrix(gimbal_matrix(a, b)) == pytest.approx((a, b))


def test_homokinetic_matrix_eq_3_39_is_rodrigues_eq_2_18():
    for theta, phi in [(0.2, 0.4), (1.0, -2.0), (0.0, 1.0)]:
        p = np.array([math.cos(phi), math.sin(phi), 0.0])
        pt = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
        eq_2_18 = np.eye(3) + pt * math.sin(theta) + (1 - math.cos(theta)) * pt @ pt
        np.testing.assert_allclose(homokinetic_matrix(theta, phi), eq_2_18, atol=1e-15)
        np.testing.assert_allclose(rotation_vector_matrix(theta * p), eq_2_18, atol=1e-15)
        np.testing.assert_allclose(Rotation.from_rotvec(theta * p).as_matrix(), eq_2_18, atol=1e-15)


def test_rotation_vector_series_near_zero():
    rv = np.array([3e-3, -4e-3, 1e-3])
    np.testing.assert_allclose(rotation_vector_matrix(rv), Rotation.from_rotvec(rv).as_matrix(), atol=1e-16)


def test_fig_6_1_definition_for_both_joints():
    # Table axis = [sin th sin ph, -sin th cos ph, cos th]: phi from -y towards +x.
    for joint in JOINTS:
        j = make_joint(joint)
        for theta, phi in [(math.radians(10), 0.0), (math.radians(15), math.pi / 2),
                           (0.3, -2.5), (0.05, 3.0)]:
            z = j.rotation(j.from_theta_phi(theta, phi))[:, 2]
            np.testing.assert_allclose(z, table_axis(theta, phi), atol=1e-14)
            assert theta_phi_from_axis(z) == pytest.approx((theta, phi))
    # phi = 0 tilts the table towards -y; phi = 90 deg towards +x.
    np.testing.assert_allclose(table_axis(0.1, 0.0), [0, -math.sin(0.1), math.cos(0.1)])
    np.testing.assert_allclose(table_axis(0.1, math.pi / 2), [math.sin(0.1), 0, math.cos(0.1)], atol=1e-17)


def test_homokinetic_angular_velocity_is_eq_3_41():
    j = make_joint('homokinetic')
    theta, phi, thd, phd = 0.4, 1.1, 0.7, -1.3
    q = j.from_theta_phi(theta, phi)
    qd = np.array([thd * math.cos(phi) - theta * math.sin(phi) * phd,
                   thd * math.sin(phi) + theta * math.cos(phi) * phd])
    eq_3_41 = np.array([math.cos(phi) * thd - math.sin(theta) * math.sin(phi) * phd,
                        math.sin(phi) * thd + math.sin(theta) * math.cos(phi) * phd,
                        (math.cos(theta) - 1.0) * phd])
    np.testing.assert_allclose(j.angular_velocity_jacobian(q) @ qd, eq_3_41, atol=1e-14)


@pytest.mark.parametrize('joint', JOINTS)
def test_angular_velocity_matches_matrix_derivative(joint):
    # S w~ = T^T T_dot (eq. 2.7 / 5.8), T_dot by central differences.
    j = make_joint(joint)
    h = 1e-6
    for q in random_q():
        qd = RNG.normal(size=2)
        t_dot = (j.rotation(q + h * qd) - j.rotation(q - h * qd)) / (2 * h)
        w_tilde = j.rotation(q).T @ t_dot
        w = np.array([w_tilde[2, 1], w_tilde[0, 2], w_tilde[1, 0]])
        np.testing.assert_allclose(j.angular_velocity_jacobian(q) @ qd, w, atol=1e-8)


@pytest.mark.parametrize('joint', JOINTS)
def test_jacobian_rate_matches_finite_difference(joint):
    j = make_joint(joint)
    h = 1e-6
    for q in random_q():
        qd = RNG.normal(size=2)
        fd = (j.angular_velocity_jacobian(q + h * qd) - j.angular_velocity_jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(j.angular_velocity_jacobian_rate(q, qd), fd, atol=1e-8)


def test_neutral_lengths_from_table_1():
    k = PlatformKinematics(PLATFORM, 'gimbaled')
    # |S r_C31 - F r_C21| at T = E: [-65+135, 0, 207.9+30] mm.
    expected = math.hypot(0.070, 0.2379)
    np.testing.assert_allclose(k.neutral_length, [expected, expected], rtol=1e-12)
    np.testing.assert_allclose(k.max_length - k.min_length, [0.1, 0.1])


@pytest.mark.parametrize('joint', JOINTS)
def test_lengths_eq_3_13_3_14(joint):
    k = PlatformKinematics(PLATFORM, joint)
    g = PLATFORM.geometry
    for q in random_q(5):
        t = k.joint.rotation(q)
        expected = [np.linalg.norm(t @ g.r_c31_s - g.r_c21_f), np.linalg.norm(t @ g.r_c32_s - g.r_c22_f)]
        np.testing.assert_allclose(k.lengths(q), expected, rtol=1e-14)


@pytest.mark.parametrize('joint', JOINTS)
def test_length_jacobian_matches_finite_difference(joint):
    k = PlatformKinematics(PLATFORM, joint)
    h = 1e-7
    for q in random_q():
        fd = np.column_stack([(k.lengths(q + h * e) - k.lengths(q - h * e)) / (2 * h) for e in np.eye(2)])
        np.testing.assert_allclose(k.actuators(q).jacobian, fd, atol=1e-8)


@pytest.mark.parametrize('joint', JOINTS)
def test_actuator_speed_is_eq_3_15(joint):
    # l_dot = F v_C3^T u with F v_C3 = F w~ F r_C3 (eq. 3.15-3.17).
    k = PlatformKinematics(PLATFORM, joint)
    q, qd = np.array([0.1, -0.15]), np.array([0.8, 0.3])
    a = k.actuators(q)
    w_f = k.joint.rotation(q) @ k.angular_velocity(q, qd)
    v = np.cross(w_f, a.c3_f)
    np.testing.assert_allclose(a.jacobian @ qd, np.sum(v * a.axis, axis=1), atol=1e-14)


@pytest.mark.parametrize('joint', JOINTS)
def test_table_centre(joint):
    k = PlatformKinematics(PLATFORM, joint)
    np.testing.assert_allclose(k.table_centre(np.zeros(2)), [0, 0, 0.3543])
    q = k.joint.from_theta_phi(0.2, 0.5)
    np.testing.assert_allclose(k.table_centre(q), 0.3543 * table_axis(0.2, 0.5), atol=1e-15)


@pytest.mark.parametrize('joint', JOINTS)
def test_imu_specific_force(joint):
    k = PlatformKinematics(PLATFORM, joint)
    # At rest and vertical the accelerometer reads +g along z (eq. 5.1-5.3).
    f, w = k.imu(np.zeros(2), np.zeros(2), np.zeros(2), 0.192)
    np.testing.assert_allclose(f, [0, 0, 9.81])
    np.testing.assert_allclose(w, 0)
    # Moving: the IMU point's acceleration by double finite difference of its position in F.
    q0, qd, qdd = np.array([0.1, 0.2]), np.array([0.5, -0.4]), np.array([2.0, 1.0])
    h, height = 1e-4, 0.302

    def pos(t):
        q = q0 + qd * t + 0.5 * qdd * t * t
        return k.joint.rotation(q) @ np.array([0, 0, height])

    a_f = (pos(h) - 2 * pos(0) + pos(-h)) / h ** 2
    t0 = k.joint.rotation(q0)
    f, _ = k.imu(q0, qd, qdd, height)
    np.testing.assert_allclose(f, t0.T @ (a_f - PLATFORM.geometry.gravity), atol=1e-5)
    # several IMUs in one call: one row per height, each the single-height reading
    heights = np.array([0.0, 0.192, height])
    rows, w = k.imu(q0, qd, qdd, heights)
    assert rows.shape == (3, 3)
    for row, hh in zip(rows, heights):
        f1, w1 = k.imu(q0, qd, qdd, float(hh))
        np.testing.assert_array_equal(row, f1)
        np.testing.assert_array_equal(w, w1)
    np.testing.assert_allclose(rows[2], f)


def test_gimbal_from_theta_phi_inverse():
    j = make_joint('gimbaled')
    for theta, phi in [(0.2, 0.3), (0.26, math.pi / 2), (0.1, -3.0)]:
        q = j.from_theta_phi(theta, phi)
        assert theta_phi_from_matrix(j.rotation(q)) == pytest.approx((theta, phi))


def test_clip_to_stroke():
    k = PlatformKinematics(PLATFORM, 'gimbaled')
    phi = math.radians(45)
    assert not k.within_stroke(k.lengths_for(math.radians(40), phi))
    clipped = k.clip_to_stroke(math.radians(40), phi)
    assert k.within_stroke(k.lengths_for(clipped, phi))
    assert not k.within_stroke(k.lengths_for(clipped + 1e-6, phi))
    assert k.clip_to_stroke(math.radians(10), phi) == math.radians(10)


def test_quaternion_round_trip_and_orthonormalize():
    r = gimbal_matrix(0.3, -0.2)
    q = quaternion_from_matrix(r)
    assert q[3] >= 0 and np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(matrix_from_quaternion(q), r, atol=1e-15)
    blended = 0.98 * r + 0.02 * gimbal_matrix(0.1, 0.1)   # eq. 5.10 is not a rotation
    assert abs(np.linalg.det(blended) - 1.0) > 1e-6
    o = orthonormalize(blended)
    np.testing.assert_allclose(o.T @ o, np.eye(3), atol=1e-14)
    assert np.linalg.det(o) == pytest.approx(1.0)


def test_unknown_joint():
    with pytest.raises(ValueError, match='unknown joint'):
        make_joint('ball')
