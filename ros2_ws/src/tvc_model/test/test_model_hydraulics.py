"""PDHV orifice model, incompressible chamber pressures and Stribeck friction (ch. 4)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tvc_model.hydraulics import ValveHydraulics, friction_force
from tvc_model.params import load_platform

DEG = math.pi / 180.0


@pytest.fixture(scope='module')
def platform():
    return load_platform()


@pytest.fixture(scope='module')
def valve(platform):
    return ValveHydraulics(platform)


def test_segment_area_matches_grid_integration(platform, valve):
    """The uncovered port (edge at height h over a 9.5 mm circle) against a brute-force pixel count."""
    h = platform.hydraulics
    r = h.port_diameter / 2
    n = 2001
    xs = np.linspace(-r, r, n)
    cell = (xs[1] - xs[0]) ** 2
    xx, yy = np.meshgrid(xs, xs)
    inside = xx ** 2 + yy ** 2 <= r * r
    for theta_g in (-0.05, 0.0, 0.02, 0.1, 0.2):
        a_open, _ = valve.areas(theta_g - platform.valve.null_offset)
        height = h.spool_diameter / 2 * (h.underlap + theta_g)   # arc travel R * angle
        counted = np.count_nonzero(inside & (yy <= -r + height)) * cell
        expected = h.port_area_factor * counted + h.leakage_area
        assert a_open == pytest.approx(expected, rel=5e-3, abs=3e-9)


def test_areas_symmetric_and_never_zero(platform, valve):
    th = np.linspace(-platform.valve.stroke, platform.valve.stroke, 401)
    a14, a43, a12, a23 = valve.orifice_areas(th)
    assert np.array_equal(a14, a23) and np.array_equal(a12, a43)        # sec. 4.2 symmetry
    assert np.all(a14 >= platform.hydraulics.leakage_area) and np.all(a43 > 0.0)
    assert np.all(np.diff(a14) >= 0.0) and np.all(np.diff(a43) <= 0.0)
    # mirror symmetry about the geometric centre
    for t in (0.01, 0.1, 0.2):
        o1, c1 = valve.areas(t - platform.valve.null_offset)
        o2, c2 = valve.areas(-t - platform.valve.null_offset)
        assert o1 == pytest.approx(c2, rel=1e-12) and c1 == pytest.approx(o2, rel=1e-12)


def test_null_flow_angle_near_thesis(platform, valve):
    """Zero no-load speed at -0.08 deg from the geometric centre (sec. 4.2)."""
    null = valve.null_flow_angle()
    assert null / DEG == pytest.approx(-0.08, abs=0.002)
    assert valve.steady_speed(null - platform.valve.null_offset, 0.0) == pytest.approx(0.0, abs=1e-9)
    # at the geometric centre the single rod extends (positive speed, sec. 4.2)
    assert valve.steady_speed(-platform.valve.null_offset, 0.0) > 0.0


@pytest.mark.parametrize('theta_deg', [-14.4, -5.0, -0.5, 0.0, 0.3, 3.0, 14.4])
@pytest.mark.parametrize('speed', [-0.3, -0.05, -1e-4, 0.0, 2e-3, 0.08, 0.4])
def test_incompressible_pressures_satisfy_continuity(valve, theta_deg, speed):
    """The pressures give Q_a = A_e v and Q_b = A_c v through eq. 4.2 (unless cavitating), with the
    seals' leakage above their rating (tvc_model.seal_leakage) taken out of each chamber."""
    th = theta_deg * DEG
    p_a, p_b = valve.incompressible_pressures(th, speed)
    q_a, q_b = valve.chamber_flows(th, p_a, p_b)
    q_a -= valve.seal.flow(p_a)[0]
    q_b += valve.seal.flow(p_b)[0]
    scale = 1e-9 + 1e-9 * abs(speed)
    if p_a > valve.vapour:
        assert q_a == pytest.approx(valve.area_a * speed, abs=scale)
    else:   # cavitating: the orifices cannot feed the chamber fast enough
        assert q_a < valve.area_a * speed
    if p_b > valve.vapour:
        assert q_b == pytest.approx(valve.area_b * speed, abs=scale)
    else:
        assert q_b > valve.area_b * speed
    assert p_a >= valve.vapour and p_b >= valve.vapour


def test_pressures_match_a_numerical_root(valve):
    """Against brentq on eq. 4.2-4.6 directly (with the seals' leakage above their rating),
    including beyond supply and below tank."""
    rng = np.random.default_rng(3)
    seal = valve.seal.flow
    for _ in range(200):
        th = rng.uniform(-0.25, 0.25)
        v = rng.uniform(-0.4, 0.4)
        p_a, p_b = valve.incompressible_pressures(th, v)
        for p, flow, demand in ((p_a, lambda x: valve.chamber_flows(th, x, 0.0)[0] - seal(x)[0], valve.area_a * v),
                                (p_b, lambda x: valve.chamber_flows(th, 0.0, x)[1] + seal(x)[0], valve.area_b * v)):
            def g(x, flow=flow, demand=demand):
                return flow(x) - demand

            lo, hi = valve.vapour, 1e10
            if (g(lo) > 0.0) == (g(hi) > 0.0):
                assert p == valve.vapour      # even at the vapour pressure the flow falls short
            else:
                assert p == pytest.approx(brentq(g, lo, hi, xtol=1e-6), abs=1e-3)


def test_pressure_slopes_match_finite_differences(valve):
    a_o, a_c = valve.areas(0.05)
    for v in (-0.2, -0.01, 0.0, 0.003, 0.05):
        _, _, dpa, dpb = valve.pressures_and_slopes(a_o, a_c, v)
        e = 1e-7
        pa1, pb1, _, _ = valve.pressures_and_slopes(a_o, a_c, v + e)
        pa0, pb0, _, _ = valve.pressures_and_slopes(a_o, a_c, v - e)
        assert dpa == pytest.approx((pa1 - pa0) / (2 * e), rel=1e-4)
        assert dpb == pytest.approx((pb1 - pb0) / (2 * e), rel=1e-4)


def test_steady_speed_and_its_inverse(valve):
    for th in (-0.2, -0.03, 0.01, 0.1, 0.25):
        for load in (-300.0, 0.0, 250.0):
            v = valve.steady_speed(th, load)
            assert valve.net_force(th, v) == pytest.approx(load, abs=1e-6)
            assert valve.spool_angle_for(v, load) == pytest.approx(th, abs=1e-9)
    # speed grows with the opening and falls with the load
    assert valve.steady_speed(0.1, 0.0) > valve.steady_speed(0.05, 0.0) > 0.0
    assert valve.steady_speed(0.1, 500.0) < valve.steady_speed(0.1, 0.0)
    # unreachable speed: clipped to the stroke
    assert valve.spool_angle_for(5.0, 0.0) == pytest.approx(valve.stroke)


def test_full_stroke_flow_within_pump_delivery(valve):
    """No-load flow at full stroke stays under the vane pump's ~11 l/min (app. B; sec. 4.3)."""
    q = valve.steady_speed(valve.stroke, 0.0) * valve.area_a * 60000.0
    assert 5.0 < q < 11.0


def test_regularized_flow_is_eq_4_2_away_from_zero(platform, valve):
    a = 1e-6
    for dp in (-1e6, -2e4, 2e4, 1.5e6):
        q, slope = valve.regularized_flow(a, dp)
        exact = valve.k * a * math.copysign(math.sqrt(abs(dp)), dp)
        assert q == pytest.approx(exact, rel=3e-3)
        e = 1.0
        assert slope == pytest.approx((valve.regularized_flow(a, dp + e)[0]
                                       - valve.regularized_flow(a, dp - e)[0]) / (2 * e), rel=1e-5)
    q0, s0 = valve.regularized_flow(a, 0.0)
    assert q0 == 0.0 and math.isfinite(s0) and s0 > 0.0


def test_stribeck_friction_shape(platform):
    f = platform.friction
    v = np.linspace(-0.3, 0.3, 601)
    ff = friction_force(v, f)
    assert np.allclose(ff, -friction_force(-v, f))                    # odd
    assert friction_force(0.0, f) == 0.0
    # break-away near the static level just above the smoothing speed, Coulomb + viscous far out
    peak = friction_force(np.linspace(1e-4, 0.02, 2000), f).max()
    assert f.coulomb < peak <= f.static
    assert friction_force(0.2, f) == pytest.approx(f.coulomb + f.viscous * 0.2, rel=1e-6)
    # Stribeck dip: the force falls between the break-away and ~2 v_S
    assert friction_force(3 * f.smoothing_velocity, f) > friction_force(3 * f.stribeck_velocity, f)


def test_slope_of_scalar_friction_matches_finite_difference(valve):
    for v in (-0.1, -0.004, -1e-4, 0.0, 5e-4, 0.006, 0.2):
        _, slope = valve.stribeck.force_and_slope(v)
        e = 1e-8
        fd = (valve.stribeck.force_and_slope(v + e)[0] - valve.stribeck.force_and_slope(v - e)[0]) / (2 * e)
        assert slope == pytest.approx(fd, rel=1e-5)
        assert valve.stribeck.force_and_slope(v)[0] == pytest.approx(friction_force(v, valve.friction))


def test_parameters_are_read_from_the_platform(platform):
    """Changing the discharge coefficient scales the flow as eq. 4.2 says."""
    h2 = dataclasses.replace(platform.hydraulics, discharge_coefficient=0.7)
    v2 = ValveHydraulics(dataclasses.replace(platform, hydraulics=h2))
    v1 = ValveHydraulics(platform)
    assert v2.chamber_flows(0.1, 5e5, 5e5)[0] == pytest.approx(2 * v1.chamber_flows(0.1, 5e5, 5e5)[0])
