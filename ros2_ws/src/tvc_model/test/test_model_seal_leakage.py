"""The seals' leakage above their rating (tvc_model.seal_leakage) against closed forms."""

import dataclasses
import math

import numpy as np
import pytest

from tvc_model.hydraulics import ValveHydraulics
from tvc_model.params import load_platform
from tvc_model.seal_leakage import SealLeakage

PLATFORM = load_platform()
VALVE = ValveHydraulics(PLATFORM)
SEAL = SealLeakage(PLATFORM)


def test_override_curve_is_linear_above_the_rating():
    assert SEAL.onset == PLATFORM.actuator.max_pressure == 30e5
    assert SEAL.flow(29.9e5) == (0.0, 0.0)
    q, dq = SEAL.flow(35e5)
    assert q == pytest.approx(SEAL.conductance * 5e5) and dq == SEAL.conductance
    for flow in (1e-6, 6.9e-5, 2e-4):
        assert SEAL.flow(SEAL.pressure_for(flow))[0] == pytest.approx(flow, rel=1e-12)
    # the value chosen in platform.yaml: the annulus at 0.1 m/s passes 5 bar above the rating
    assert SEAL.pressure_for(PLATFORM.actuator.area_rod * 0.1) == pytest.approx(35e5, rel=0.02)


def test_blocked_chamber_sits_on_the_override_curve():
    """Both metering orifices shut (areas ~0): the whole piston flow leaves through the seals."""
    tiny = 1e-14
    for v in (0.02, 0.1, 0.2):
        p_a, p_b, _, dpb = VALVE.pressures_and_slopes(tiny, tiny, v)
        assert p_b == pytest.approx(SEAL.pressure_for(VALVE.area_b * v), rel=1e-6)
        assert dpb == pytest.approx(VALVE.area_b / SEAL.conductance, rel=1e-5)
        assert p_a == pytest.approx(VALVE.vapour)              # the filling side cavitates
        p_a, p_b, dpa, _ = VALVE.pressures_and_slopes(tiny, tiny, -v)
        assert p_a == pytest.approx(SEAL.pressure_for(VALVE.area_a * v), rel=1e-6)


@pytest.mark.parametrize('theta_deg,speed', [(-0.5, 0.1), (0.0, 0.08), (-1.0, 0.2), (0.3, 0.15)])
def test_chamber_flow_balance_with_the_leak(theta_deg, speed):
    """eq. 4.2-4.3 with the leak: metered inflow - metered outflow - seal leakage = piston's rate."""
    a_open, a_close = VALVE.areas(math.radians(theta_deg))
    ps, pt, k = VALVE.supply, VALVE.tank, VALVE.k
    p_a, p_b, dpa, dpb = VALVE.pressures_and_slopes(a_open, a_close, speed)
    assert p_b > SEAL.onset

    def s(x):
        return math.copysign(math.sqrt(abs(x)), x)
    # chamber B is compressed at A_c v, fed by A12 (a_close) from the supply, drained by A23 to tank
    balance = k * (a_close * s(ps - p_b) - a_open * s(p_b - pt)) - SEAL.flow(p_b)[0] + VALVE.area_b * speed
    assert balance == pytest.approx(0.0, abs=1e-12)
    # slope against central differences
    h = 1e-6
    up = VALVE.pressures_and_slopes(a_open, a_close, speed + h)[1]
    dn = VALVE.pressures_and_slopes(a_open, a_close, speed - h)[1]
    assert dpb == pytest.approx((up - dn) / (2 * h), rel=1e-4)


def test_the_bound_is_off_with_zero_conductance():
    p = dataclasses.replace(PLATFORM, actuator=dataclasses.replace(PLATFORM.actuator, seal_leakage_conductance=0.0))
    valve = ValveHydraulics(p)
    a_open, a_close = valve.areas(math.radians(-0.5))
    p_b = valve.pressures_and_slopes(a_open, a_close, 0.1)[1]
    assert p_b > VALVE.pressures_and_slopes(a_open, a_close, 0.1)[1] > SEAL.onset
    assert np.isfinite(p_b)
