"""Trajectories of sec. 6.1 and the reachability filter (core, no ROS)."""

import math

import numpy as np
import pytest

from tvc_control.trajectories import KINDS, Reachability, Setpoint, Trajectory, TrajectorySpec
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_model.rotations import table_axis

PLATFORM = load_platform()
H = PLATFORM.geometry.table_centre_height
DEG = math.pi / 180.0


def make(**kw):
    return Trajectory(TrajectorySpec(**kw), H)


@pytest.mark.parametrize('kind', KINDS)
def test_every_kind_rests_at_vertical_first(kind):
    tr = make(kind=kind, rest_duration=2.0)
    for t in np.arange(-1.0, 2.0, 0.02):
        sp = tr(t)
        assert sp.theta == 0.0 and sp.theta_rate == 0.0 and sp.phi_rate == 0.0


def test_circle_of_sec_6_1_3():
    """theta = 10 deg constant, phi from 0 to 2 pi at pi rad/s, then hold."""
    tr = make(kind='circle', amplitude=10 * DEG, angular_rate=math.pi, rest_duration=2.0, cycles=1)
    ts = np.arange(2.0, 4.0, 0.02)
    sps = [tr(t) for t in ts]
    assert all(abs(s.theta - 10 * DEG) < 1e-15 for s in sps)
    assert all(s.phi_rate == math.pi for s in sps)
    phis = np.array([s.phi for s in sps])
    np.testing.assert_allclose(np.diff(phis) / 0.02, math.pi, rtol=1e-9)   # finite difference of phi
    np.testing.assert_allclose(phis[0], 0.0, atol=1e-12)
    end = tr(4.5)
    assert end.theta == pytest.approx(10 * DEG) and end.phi == pytest.approx(2 * math.pi)
    assert end.phi_rate == 0.0 and end.theta_rate == 0.0
    assert tr.motion_duration == pytest.approx(2.0)


def test_two_point_alternates_every_second():
    """theta = 15 deg, phi 0 / 90 deg square wave of 1 Hz (sec. 6.1.1)."""
    tr = make(kind='two_point', amplitude=15 * DEG, period=2.0, rest_duration=2.0, cycles=3)
    for k in range(6):
        for frac in (0.01, 0.5, 0.99):
            sp = tr(2.0 + k + frac)
            assert sp.theta == pytest.approx(15 * DEG)
            assert sp.phi == pytest.approx(0.0 if k % 2 == 0 else math.pi / 2)
    assert tr(8.0 + 5.0).phi == pytest.approx(math.pi / 2)     # holds the last point


def test_tricuspoid_traces_a_deltoid_and_closes():
    amp, period = 10 * DEG, 4.0
    tr = make(kind='tricuspoid', amplitude=amp, period=period, rest_duration=0.0, cycles=0)
    r = H * math.sin(amp)
    ts = np.linspace(0.0, period, 2001)
    xy = []
    for t in ts:
        sp = tr(t)
        c = H * table_axis(sp.theta, sp.phi)           # table centre, fig. 6.1
        xy.append(c[:2])
        s = 2 * math.pi * t / period
        np.testing.assert_allclose(c[:2], [r * (2 * math.cos(s) + math.cos(2 * s)) / 3,
                                           r * (2 * math.sin(s) - math.sin(2 * s)) / 3], atol=1e-12)
    xy = np.array(xy)
    np.testing.assert_allclose(xy[0], xy[-1], atol=1e-12)                   # closes
    rho = np.hypot(xy[:, 0], xy[:, 1])
    assert rho.max() == pytest.approx(r, rel=1e-9)                          # three cusps at r
    assert rho.min() == pytest.approx(r / 3, rel=1e-5)                       # inner points at r/3
    assert max(tr(t).theta for t in ts) == pytest.approx(amp, rel=1e-9)      # max tilt = amplitude


def test_tricuspoid_rates_match_finite_differences():
    tr = make(kind='tricuspoid', amplitude=12 * DEG, period=3.0, rest_duration=0.0, cycles=0)
    h = 1e-6
    for t in np.linspace(0.05, 2.95, 37):
        sp = tr(t)
        a, b = tr(t - h), tr(t + h)
        dphi = math.remainder(b.phi - a.phi, 2 * math.pi)
        assert sp.theta_rate == pytest.approx((b.theta - a.theta) / (2 * h), rel=1e-5, abs=1e-6)
        assert sp.phi_rate == pytest.approx(dphi / (2 * h), rel=1e-5, abs=1e-6)


def test_step_and_hold():
    step = make(kind='step', amplitude=5 * DEG, azimuth=0.3, rest_duration=1.0)
    assert step(0.99).theta == 0.0 and step(1.0).theta == pytest.approx(5 * DEG)
    assert step(100.0).phi == pytest.approx(0.3)
    hold = make(kind='hold')
    assert all(hold(t).theta == 0.0 for t in (0.0, 3.0, 1e4))


@pytest.mark.parametrize('bad, named', [(dict(kind='spiral'), "trajectory 'spiral' unknown"),
                                        (dict(amplitude=-0.1), 'amplitude'),
                                        (dict(amplitude=math.nan), 'amplitude'),
                                        (dict(period=0.0), 'period'), (dict(rest_duration=-1.0), 'rest_duration'),
                                        (dict(cycles=-1), 'cycles'),
                                        (dict(kind='circle', angular_rate=0.0), 'angular_rate')])
def test_invalid_specs_are_rejected_with_the_reason(bad, named):
    with pytest.raises(ValueError, match=named):
        make(**bad)


def test_reachability_clips_an_out_of_stroke_request():
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    reach = Reachability(kin, 'clip', margin=1e-3)
    request = Setpoint(30 * DEG, 0.0, 0.1, 0.5)
    assert not kin.within_stroke(kin.lengths_for(request.theta, request.phi))
    sp, why = reach.apply(request)
    assert sp.clipped and 'clipped' in why
    assert sp.phi == request.phi and sp.theta < request.theta
    lengths = kin.lengths_for(sp.theta, sp.phi)
    assert kin.within_stroke(lengths, margin=1e-3)
    # on the boundary: 1e-4 rad more tilt leaves the stroke (minus margin)
    assert not kin.within_stroke(kin.lengths_for(sp.theta + 1e-4, sp.phi), margin=1e-3)
    inside = Setpoint(10 * DEG, 1.0, 0.0, math.pi)
    assert reach.apply(inside) == (inside, '')


def test_reachability_rejects_when_configured():
    kin = PlatformKinematics(PLATFORM, 'homokinetic')
    reach = Reachability(kin, 'reject')
    sp, why = reach.apply(Setpoint(40 * DEG, 2.0))
    assert sp is None and 'rejected' in why and 'mm' in why
    with pytest.raises(ValueError, match='out_of_reach'):
        Reachability(kin, 'ignore')
