"""Cross-check of the general Newton-Euler dynamics against the thesis's closed forms.

Gimbal: eq. 3.29-3.35 hold as printed (c4 = -(2 c1 - I3) sin a + I3 tan a cos a
is -2 (c1 - I3) sin a unsimplified).  Homokinetic: eq. 3.43 (theta) holds; eq.
3.44 (phi) is the projection that a constraint moment along z_S (eq. 3.42)
gives, and that moment is not workless: the ideal CVJ's constraint moment is
normal to both admissible angular-velocity directions, about the bisector of
the two shafts.  The workless phi equation, derived here, is

    phi_dd = [s (t2 c - t1 s_p) - (1 - ct) t3 - s (c2 + I3 (1 - ct)) th_d ph_d]
             / [c1 s^2 + I3 (1 - ct)^2],   s = sin theta, ct = cos theta.
"""

import math

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_sim.dynamics import RigidBodyDynamics


@pytest.fixture(scope='module')
def platform():
    return load_platform()


def _applied_moment(dyn, terms, forces):
    """tau of eq. 3.30/3.45: gravity and actuator moments about O, in S."""
    rot = terms.rotation
    act = terms.actuators
    return dyn.gravity_moment(rot) + rot.T @ sum(
        f * np.cross(c3, u) for f, c3, u in zip(forces, act.c3_f, act.axis))


def _states(seed, n=25):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (rng.uniform(0.05, 0.4), rng.uniform(-math.pi, math.pi), rng.normal(0, 1.0),
               rng.normal(0, 2.0), rng.uniform(-800, 800, size=2))


@pytest.mark.parametrize('load', ['none', 'load1', 'load2'])
def test_gimbal_matches_eq_3_29_to_3_35(platform, load):
    dyn = RigidBodyDynamics(platform, 'gimbaled', load)
    c1, i3 = dyn.c1, dyn.i3
    rng = np.random.default_rng(1)
    for _ in range(25):
        q = rng.uniform(-0.4, 0.4, size=2)
        qd = rng.normal(0, 1.5, size=2)
        forces = rng.uniform(-800, 800, size=2)
        t = dyn.terms(q, qd)
        tau = _applied_moment(dyn, t, forces)
        a, (ad, bd) = q[0], qd
        c2 = (c1 - i3) * math.sin(a) * math.cos(a)                                   # eq. 3.33
        c3 = c1 * math.cos(a) + i3 * math.tan(a) * math.sin(a)                       # eq. 3.34
        c4 = -(2 * c1 - i3) * math.sin(a) + i3 * math.tan(a) * math.cos(a)           # eq. 3.35
        beta_dd = (tau[1] - tau[2] * math.tan(a) - c4 * ad * bd) / c3                # eq. 3.29
        alpha_dd = (tau[0] - c2 * bd ** 2) / c1
        qdd = dyn.acceleration(q, qd, forces)
        assert qdd == pytest.approx([alpha_dd, beta_dd], rel=1e-10, abs=1e-10)


def _theta_phi_rates(q, qd, qdd, theta, phi):
    p = np.array([math.cos(phi), math.sin(phi)])
    pp = np.array([-math.sin(phi), math.cos(phi)])
    th_d = qd @ p
    ph_d = (qd @ pp) / theta
    th_dd = qdd @ p + theta * ph_d ** 2
    ph_dd = (qdd @ pp - 2 * th_d * ph_d) / theta
    return th_d, ph_d, th_dd, ph_dd


@pytest.mark.parametrize('load', ['none', 'load1', 'load2'])
def test_homokinetic_against_eq_3_43_to_3_48(platform, load):
    dyn = RigidBodyDynamics(platform, 'homokinetic', load)
    c1, i3 = dyn.c1, dyn.i3
    worst_printed_gap = 0.0
    for theta, phi, th_d, ph_d, forces in _states(2):
        p = np.array([math.cos(phi), math.sin(phi)])
        pp = np.array([-math.sin(phi), math.cos(phi)])
        q = theta * p                                     # rotation vector theta p (eq. 3.38)
        qd = th_d * p + theta * ph_d * pp
        t = dyn.terms(q, qd)
        tau = _applied_moment(dyn, t, forces)
        qdd = dyn.acceleration(q, qd, forces)
        _, _, th_dd, ph_dd = _theta_phi_rates(q, qd, qdd, theta, phi)
        s, ct = math.sin(theta), math.cos(theta)
        c2 = 2 * c1 * ct + (1 - ct) * i3                                             # eq. 3.47
        c3 = c1 * ct + (1 - ct) * i3                                                 # eq. 3.48
        th_dd_printed = (tau[0] * math.cos(phi) + tau[1] * math.sin(phi) + c3 * s * ph_d ** 2) / c1
        ph_dd_printed = (tau[1] * math.cos(phi) - tau[0] * math.sin(phi) - c2 * ph_d * th_d) / (c1 * s)
        # theta: eq. 3.43 holds
        assert th_dd == pytest.approx(th_dd_printed, rel=1e-9, abs=1e-9)
        # phi: the workless-constraint form (module docstring)
        ph_dd_workless = ((s * (tau[1] * math.cos(phi) - tau[0] * math.sin(phi)) - (1 - ct) * tau[2]
                           - s * (c2 + i3 * (1 - ct)) * th_d * ph_d)
                          / (c1 * s * s + i3 * (1 - ct) ** 2))
        assert ph_dd == pytest.approx(ph_dd_workless, rel=1e-9, abs=1e-9)
        # eq. 3.44 is exactly the x, y rows of Euler's law with M_J along z_S (eq. 3.42)
        rows = np.linalg.solve((dyn.inertia @ t.jw)[:2],
                               (tau - dyn.inertia @ t.jwd_qd - np.cross(t.omega, dyn.inertia @ t.omega))[:2])
        assert _theta_phi_rates(q, qd, rows, theta, phi)[3] == pytest.approx(ph_dd_printed, rel=1e-9)
        worst_printed_gap = max(worst_printed_gap, abs(ph_dd_printed - ph_dd) / (1 + abs(ph_dd)))
        # a moment M_J along z_S would do work at M_J w_z, w_z = (cos theta - 1) phi_dot (eq. 3.41)
        assert t.omega[2] == pytest.approx((ct - 1) * ph_d, rel=1e-9, abs=1e-12)
    assert worst_printed_gap > 1e-3          # the two differ in general


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_joint_constraint_moment_is_workless(platform, joint):
    """The joint moment recovered from Newton-Euler does no work on admissible motions."""
    dyn = RigidBodyDynamics(platform, joint, 'load1')
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = rng.uniform(-0.35, 0.35, size=2)
        qd = rng.normal(0, 1.5, size=2)
        forces = rng.uniform(-800, 800, size=2)
        t = dyn.terms(q, qd)
        qdd = dyn.acceleration(q, qd, forces)
        wd = t.jw @ qdd + t.jwd_qd
        m_joint = (dyn.inertia @ wd + np.cross(t.omega, dyn.inertia @ t.omega)
                   - _applied_moment(dyn, t, forces))
        assert t.jw.T @ m_joint == pytest.approx([0.0, 0.0], abs=1e-9 * (1 + np.abs(m_joint).max()))
        if joint == 'gimbaled':
            # along the crosshead's z' axis, S_T_R e3 = [0, sin a, cos a] (eq. 3.28)
            axis = np.array([0.0, math.sin(q[0]), math.cos(q[0])])
            assert np.cross(m_joint, axis) == pytest.approx(np.zeros(3), abs=1e-8 * np.abs(m_joint).max())
        else:
            # not along z_S as eq. 3.42 assumes, but normal to both J_w columns,
            # which is the bisector of the shafts: tilted theta/2 from z_S
            normal = np.cross(t.jw[:, 0], t.jw[:, 1])
            normal /= np.linalg.norm(normal)
            assert math.acos(abs(normal[2])) == pytest.approx(np.linalg.norm(q) / 2, abs=1e-7)
            assert np.cross(m_joint, normal) == pytest.approx(np.zeros(3), abs=1e-8 * np.abs(m_joint).max())
