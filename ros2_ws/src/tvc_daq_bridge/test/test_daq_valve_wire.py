"""Spool profiles SI <-> wire units: the planner's motions survive the quantisation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tvc_model.params import load_platform
from tvc_model.stepper import SpoolMotion, StepperPlanner

from tvc_daq_bridge import protocol as p
from tvc_daq_bridge.valve_wire import ProfileError, from_wire, to_wire, wire_limits

VALVE = load_platform().valve
STEP = VALVE.step_angle


def wire_of(m: SpoolMotion) -> p.ValveProfile:
    return to_wire(m.start_angle, m.start_velocity, m.target_angle, m.durations, m.accelerations, VALVE)


def test_limits_in_wire_units():
    # 14.4 deg / 0.072 deg = 200 steps; 21 rad/s = 16711.3 steps/s; 1613 rad/s^2 / 64 = 20056.3 units
    assert wire_limits(VALVE) == (200, 16712, 20057)


@settings(max_examples=150, deadline=None, database=None, derandomize=True)
@given(st.lists(st.floats(-0.3, 0.3), min_size=1, max_size=12))
def test_planner_motions_survive_the_round_trip(targets):
    """Consecutive plans of the real planner (period 20 ms): the executed profile, rebuilt from
    the wire and run from the spool's state, stays within 0.05 step of the planned one."""
    planner = StepperPlanner(VALVE)
    for k, x in enumerate(targets):
        m = planner.plan(0.02 * k, x)
        w = wire_of(m)
        frame = p.ValveFrame(k, p.FLAG_REPLY_VALID, k, 20000 * k, (w, p.NULL_PROFILE))
        back = p.decode(p.encode(frame)).valves[0]
        assert back == w
        start, v0, target, d, a = from_wire(back, VALVE)
        assert abs(start - m.start_angle) <= 0.5 * STEP + 1e-12
        assert abs(v0 - m.start_velocity) <= 0.5 * STEP + 1e-12
        assert target == pytest.approx(m.target_angle, abs=1e-12)   # the planner rests on whole steps
        assert d.sum() == pytest.approx(m.duration(), abs=0.5e-6)
        executed = SpoolMotion(m.start_angle, m.start_velocity, target, d, a)
        tau = np.linspace(0.0, m.duration() + 0.005, 200)
        np.testing.assert_allclose(executed.state(tau)[0], m.state(tau)[0], atol=0.05 * STEP)


def test_cumulative_rounding_drops_empty_and_splits_long_segments():
    w = to_wire(0.0, 0.0, 0.0, [0.2e-6, 0.2e-6, 0.2e-6, 0.1], [0.0, 10.0, 0.0, 0.0], VALVE)
    # ends at 0.2, 0.4, 0.6, 100000.6 us round to 0, 0, 1, 100001 us: the first two segments
    # vanish, the third lasts 1 us, the last 100000 us is split at 65535 us
    assert w.segments == ((1, 0), (65535, 0), (34465, 0))
    assert sum(d for d, _ in w.segments) == 100001


@pytest.mark.parametrize('kw, message', [
    (dict(target_angle=0.3), 'stroke'),
    (dict(start_velocity=25.0), 'velocity'),
    (dict(accelerations=[2000.0]), 'acceleration'),
    (dict(durations=[float('nan')]), 'non-finite'),
    (dict(durations=[-1e-3]), 'negative'),
    (dict(durations=[1e-3, 1e-3]), 'durations'),
    (dict(durations=[1e-3] * 13, accelerations=[0.0] * 13), 'segments'),
])
def test_rejects_what_the_drive_cannot_do(kw, message):
    args = dict(start_angle=0.0, start_velocity=0.0, target_angle=0.0, durations=[1e-3],
                accelerations=[100.0])
    args.update(kw)
    with pytest.raises(ProfileError, match=message):
        to_wire(valve=VALVE, **args)
