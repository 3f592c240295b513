"""The ``inertial`` free-motion filter (tvc_estimation.inertial_inclination) against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import butter
from tvc_model.params import load_platform
from tvc_model.rotations import rotation_vector_matrix

from tvc_estimation.estimator import AttitudeEstimator, EstimatorConfig
from tvc_estimation.inertial_inclination import InertialInclinationFilter, butterworth_coefficients

G = 9.81
DT = 0.02


def tilt_angle(rotation: np.ndarray, truth: np.ndarray) -> float:
    """Angle between the estimated and the true vertical in S (third rows of F_T_S), rad."""
    a, b = rotation[2, :], truth[2, :]
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


@pytest.mark.parametrize('tau, dt', [(3.0, 1 / 47.6), (0.5, 1 / 285.7), (10.0, 0.02)])
def test_butterworth_coefficients_match_scipy(tau, dt):
    b, a = butterworth_coefficients(tau, dt)
    b_ref, a_ref = butter(2, math.sqrt(2.0) / (2 * math.pi * tau), fs=1.0 / dt)
    np.testing.assert_allclose(b, b_ref, rtol=1e-10)
    np.testing.assert_allclose((1.0, *a), a_ref, rtol=1e-10, atol=1e-14)


def test_static_imu_converges_to_the_true_inclination():
    truth = rotation_vector_matrix(np.array([0.3, -0.2, 0.7]))          # 20.7 deg tilt, some heading
    force = truth.T @ np.array([0.0, 0.0, G])                           # -S g at rest
    f = InertialInclinationFilter(tau=1.0)
    f.reset(np.eye(3))                                                   # level start: 20 deg off
    f._start_lowpass(np.array([0.0, 0.0, G]))
    errors = [tilt_angle(f.update(DT, np.zeros(3), force), truth) for _ in range(750)]
    assert errors[0] > math.radians(15.0)
    assert errors[-1] < math.radians(0.01)
    assert f.accel_used


def test_initialise_is_level_with_the_measured_vertical():
    truth = rotation_vector_matrix(np.array([-0.4, 0.1, 0.0]))
    f = InertialInclinationFilter()
    f.initialise(truth.T @ np.array([0.0, 0.0, G]))
    assert tilt_angle(f.rotation, truth) < 1e-9
    assert tilt_angle(f.update(DT, np.zeros(3), truth.T @ np.array([0.0, 0.0, G])), truth) < 1e-9


def coning_rate(t: float, cone: float, spin: float) -> np.ndarray:
    """Body rate of ``R(t) = A(t) B A(t)^T``, ``A = Rz(spin t)``, ``B = Rx(cone)``: ``spin A (B^T e_z - e_z)``."""
    a = rotation_vector_matrix(np.array([0.0, 0.0, spin * t]))
    b = rotation_vector_matrix(np.array([cone, 0.0, 0.0]))
    ez = np.array([0.0, 0.0, 1.0])
    return spin * a @ (b.T @ ez - ez)


def coning_attitude(t: float, cone: float, spin: float) -> np.ndarray:
    a = rotation_vector_matrix(np.array([0.0, 0.0, spin * t]))
    return a @ rotation_vector_matrix(np.array([cone, 0.0, 0.0])) @ a.T


def test_gyro_only_coning_motion_follows_the_closed_form_with_the_coning_correction():
    """Mean rates over each interval (as a decimated or low-passed gyro gives): the two-sample
    coning term (Savage 1998) keeps the attitude on the closed form where exp(w dt) drifts."""
    cone, spin, dt, n = math.radians(10.0), 2 * math.pi * 2.0, 0.02, 100      # 2 s of 2 Hz coning
    sub = np.linspace(0.0, 1.0, 41)

    def mean_rate(k):
        return np.mean([coning_rate((k - 1 + s) * dt, cone, spin) for s in sub], axis=0)

    f = InertialInclinationFilter()
    f.reset(coning_attitude(0.0, cone, spin))
    plain = coning_attitude(0.0, cone, spin)
    for k in range(1, n + 1):
        w = mean_rate(k)
        f.update(dt, w, None)
        plain = plain @ rotation_vector_matrix(w * dt)
    truth = coning_attitude(n * dt, cone, spin)

    def angle(r):
        return math.acos(max(-1.0, min(1.0, (np.trace(r.T @ truth) - 1.0) / 2.0)))

    assert angle(plain) > math.radians(0.2)          # the uncorrected product drifts
    assert angle(f.rotation) < 0.05 * angle(plain)
    assert not f.accel_used


def test_known_constant_rotation_is_exact():
    w = np.array([0.3, -0.5, 1.1])
    f = InertialInclinationFilter()
    f.reset(np.eye(3))
    for _ in range(50):
        f.update(DT, w, None)
    np.testing.assert_allclose(f.rotation, rotation_vector_matrix(w * 50 * DT), atol=1e-9)


def test_gyro_bias_is_recovered_at_rest():
    residual = np.array([0.01, -0.006, 0.003])                           # rad/s, under rest_gyro
    truth = rotation_vector_matrix(np.array([0.1, 0.2, 0.0]))
    force = truth.T @ np.array([0.0, 0.0, G])
    f = InertialInclinationFilter()
    f.initialise(force)
    for _ in range(500):                                                 # 10 s
        f.update(DT, residual, force)
    assert f.at_rest
    np.testing.assert_allclose(f.bias, residual, atol=1e-5)
    np.testing.assert_allclose(f.angular_velocity, 0.0, atol=1e-5)


def test_gyro_bias_is_tracked_in_motion_with_ki():
    """Turning about the vertical at 1 rad/s with a 0.01 rad/s body-x bias: the horizontal bias is
    observable through the inclination, and ki > 0 learns it (rest detection stays off: turning)."""
    spin, bias = 1.0, np.array([0.01, 0.0, 0.0])
    force = np.array([0.0, 0.0, G])                                       # body z stays vertical

    def run(ki):
        f = InertialInclinationFilter(tau=1.0, ki=ki)
        f.initialise(force)
        for _ in range(2400):                                            # 120 s at 20 Hz
            f.update(0.05, np.array([0.0, 0.0, spin]) + bias, force)
        return f

    tracked, plain = run(0.1), run(0.0)
    assert not tracked.at_rest
    np.testing.assert_allclose(tracked.bias[:2], bias[:2], atol=1.5e-3)
    np.testing.assert_allclose(plain.bias, 0.0)
    # the uncorrected bias leaves a steady tilt error of about b tau; tracking removes most of it
    assert tilt_angle(tracked.rotation, np.eye(3)) < 0.2 * tilt_angle(plain.rotation, np.eye(3))


def test_estimator_runs_the_inertial_filter_and_retunes_it():
    est = AttitudeEstimator(load_platform(), EstimatorConfig(filter='inertial', inertial_tau=2.0))
    assert isinstance(est.filter, InertialInclinationFilter) and est.unconstrained
    for k in range(150):                                                 # 2 s rest calibration, then on
        e = est.update(k * DT, np.array([0.002, 0.0, 0.0]), np.array([0.0, 0.0, G]))
    assert est.calibrated and abs(e.theta) < 1e-6
    assert est.filter.bias_gate == EstimatorConfig().inertial_bias_gate
    est.retune(inertial_tau=4.0, inertial_ki=0.1, inertial_bias_gate=1.0)
    assert (est.filter.tau, est.filter.ki, est.filter.bias_gate) == (4.0, 0.1, 1.0)
    with pytest.raises(ValueError, match='inertial_bias_gate'):
        est.retune(inertial_bias_gate=0.0)
    with pytest.raises(ValueError, match='inertial_tau'):
        est.retune(inertial_tau=0.0)
    with pytest.raises(ValueError, match='inertial_ki'):
        AttitudeEstimator(load_platform(), EstimatorConfig(filter='inertial', inertial_ki=-1.0))


def test_bias_does_not_learn_while_the_specific_force_is_off_g():
    """A translation's acceleration left in the low-pass is no gyro error: |s| = g + 1 m/s^2 stops the learning."""
    f = InertialInclinationFilter(tau=1.0, ki=0.1, gravity=G)
    force = np.array([0.0, 0.0, G + 1.0])
    f.initialise(force)
    for _ in range(200):
        f.update(0.05, np.array([0.01, 0.0, 1.0]), force)
    np.testing.assert_allclose(f.bias, 0.0)
    assert tilt_angle(f.rotation, np.eye(3)) > 0.0


@pytest.mark.parametrize('a', [0.3, 1.0, 2.0])
def test_gravity_alone_measures_the_acceleration_not_the_magnitude(a):
    """Level estimate, ``s = g u + a x``: the distance to gravity is ``a`` exactly, where the
    magnitude test sees ``sqrt(g^2 + a^2) - g`` (0.05 m/s^2 at a = 1: it would let the bias learn)."""
    f = InertialInclinationFilter(bias_gate=0.6, gravity=G)
    f.reset(np.eye(3))
    force = np.array([a, 0.0, G])
    assert math.hypot(G, a) - G < 0.3                                      # the magnitude test passes
    assert f.gravity_alone(force) == (a < 0.6)
    tilted = rotation_vector_matrix(np.array([0.0, 0.4, 0.0]))            # the estimate's up turns with it
    f.reset(tilted)
    assert f.gravity_alone(tilted.T @ force) == (a < 0.6)


def test_bias_does_not_learn_from_a_horizontal_acceleration_at_g():
    """Turning at 1 rad/s with a body-fixed 1 m/s^2 horizontal acceleration (|s| - g = 0.05 m/s^2):
    the low-pass in I averages it out, the vector test keeps the bias from learning it."""
    force = np.array([1.0, 0.0, math.sqrt(G ** 2 - 1.0)])                 # |s| = g exactly
    f = InertialInclinationFilter(tau=1.0, ki=0.1, gravity=G, bias_gate=0.6)
    f.initialise(np.array([0.0, 0.0, G]))
    for _ in range(400):                                                    # 20 s
        f.update(0.05, np.array([0.0, 0.0, 1.0]), force)
    assert not f.at_rest
    np.testing.assert_allclose(f.bias, 0.0)
