"""The per-step paths written in float arithmetic give the array forms' results to the bit.

References: scipy's ``Rotation.from_matrix`` (an independent implementation of the
quaternion), and the numpy formulas these paths replace, written out here:
``U diag(1, 1, sign det(U V^T)) V^T`` for the polar factor, ``numpy.linalg.norm`` along
the rows for the actuator lengths, ``numpy.rint`` for the step quantization and the
array form of :meth:`SpoolMotion.state` (an array of times) for the scalar one.
Equality is exact (``==`` on the floats, sign of zero included where it reaches a message).
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_model.rotations import (gimbal_matrix, orthonormalize, quaternion_from_matrix, quaternion_xyzw,
                                 skew)
from tvc_model.stepper import StepperPlanner, quantize_target

PLATFORM = load_platform()
VALVE = PLATFORM.valve
RNG = np.random.default_rng(15)


def _rotations(n):
    """Gimbal attitudes within the stroke and uniform random rotations (every quaternion branch)."""
    out = [gimbal_matrix(*RNG.uniform(-0.6, 0.6, 2)) for _ in range(n)]
    out += list(Rotation.random(n, random_state=15).as_matrix())
    out += [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    return out


def test_quaternion_is_scipys_to_the_bit_with_w_non_negative():
    for r in _rotations(500):
        q = Rotation.from_matrix(r, assume_valid=True).as_quat()
        q = -q if q[3] < 0 else q
        assert quaternion_xyzw(r) == tuple(q.tolist())
        assert quaternion_xyzw(r)[3] >= 0.0
        assert np.array_equal(quaternion_from_matrix(r), q)


def test_orthonormalize_is_the_polar_factor_of_the_svd_to_the_bit():
    blends = [0.98 * (r + r @ skew(RNG.normal(0.0, 0.5, 3)) * 0.02) + 0.02 * gimbal_matrix(0.1, -0.2)
              for r in _rotations(200)]
    reflections = [RNG.standard_normal((3, 3)) for _ in range(200)]    # about half with det < 0
    assert any(np.linalg.det(m) < 0 for m in reflections)
    for m in blends + reflections:
        u, _, vt = np.linalg.svd(m)
        expected = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
        assert np.array_equal(orthonormalize(m), expected)
        assert np.linalg.det(orthonormalize(m)) == pytest.approx(1.0)


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_lengths_and_stroke_test_are_the_array_forms(joint):
    kin = PlatformKinematics(PLATFORM, joint)
    for q in RNG.uniform(-0.5, 0.5, (300, 2)):
        t = kin.joint.rotation(q)
        expected = np.linalg.norm(kin.platform.geometry.r_c3_s @ t.T - kin.platform.geometry.r_c2_f, axis=1)
        lengths = kin.lengths(q)
        assert np.array_equal(lengths, expected)
        assert np.array_equal(lengths, kin.actuators(q).length)
        for margin in (0.0, 2e-3):
            assert kin.within_stroke(lengths, margin) == bool(
                np.all(lengths >= kin.min_length + margin) and np.all(lengths <= kin.max_length - margin))
    assert not kin.within_stroke(np.array([math.nan, kin.neutral_length[1]]))


def test_quantize_target_rounds_as_numpy_rint_and_keeps_the_sign_of_zero():
    step = VALVE.step_angle
    n = math.floor(VALVE.stroke / step + 1e-9)
    angles = [0.0, -0.0, -0.3 * step, 0.3 * step, 0.5 * step, -0.5 * step, 1.5 * step, 2.5 * step,
              -2.5 * step, 10.0 * VALVE.stroke, -10.0 * VALVE.stroke] + list(RNG.normal(0.0, 0.1, 300))
    for a in angles:
        expected = min(max(float(np.rint(a / step)), -n), n) * step
        got = quantize_target(VALVE, a)
        assert got == expected and math.copysign(1.0, got) == math.copysign(1.0, expected)


def test_scalar_state_and_knots_are_the_array_forms():
    planner = StepperPlanner(VALVE)
    t = 0.0
    for k in range(200):
        t += (0.02, 0.001, 0.0065)[k % 3]
        motion = planner.plan(t, float(RNG.normal(0.0, 0.1)))
        d = motion.durations
        assert np.array_equal(motion._times, np.concatenate([[0.0], np.cumsum(d)]))
        for tau in (-0.01, 0.0, *RNG.uniform(0.0, motion.duration() + 0.01, 5), motion.duration()):
            angle, speed = motion.state(float(tau))
            angles, speeds = motion.state(np.array([tau, tau]))
            assert (angle, speed) == (angles[0], speeds[0])
            assert isinstance(angle, float) and isinstance(speed, float)
