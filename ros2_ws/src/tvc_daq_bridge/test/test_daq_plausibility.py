"""Sensor plausibility at the bridge: the hostile and broken-sensor frames of the safety probe."""

import math

import numpy as np
import pytest
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_model.sensor_scaling import SensorScaling

from tvc_daq_bridge import protocol as p
from tvc_daq_bridge.calibration import FrameCalibrator
from tvc_daq_bridge.plausibility import JOINT_MARGIN, SensorPlausibility, joint_range
from tvc_model.motion_limits import max_joint_rate, max_rod_speed

PLATFORM = load_platform()
CAL = FrameCalibrator(PLATFORM)
SC = SensorScaling(PLATFORM)
INT32_MAX = (1 << 31) - 1
PERIOD_US = 20000


def frame(seq=0, **kw):
    base = dict(seq=seq, t_us=seq * PERIOD_US, status=p.STATUS_GIMBAL_ENCODERS | p.STATUS_SPOOL_ENCODERS,
                last_cmd_seq=0, accel_lower=(0, 0, 16384), gyro_lower=(10, 0, -2),
                accel_upper=(0, 0, 16384), gyro_upper=(0, 3, 0), encoders=(10, -5), spool=(20, -10),
                adc=(430, 300, 430, 300, 818, 0, 0, 0), load_cells=(1 << 12, -(1 << 12)))
    base.update(kw)
    return p.SensorFrame(**base)


def run(checker, frames):
    out = []
    for f in frames:
        out.append(checker.check(f, CAL.convert(f)))
    return out


def test_joint_range_bounds_every_attitude_inside_the_stroke():
    """Against random sampling of the joint space: the samples inside the stroke reach the range to
    within half a degree either way (the sweep's resolution, well inside JOINT_MARGIN)."""
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    q_max = joint_range(kin)
    rng = np.random.default_rng(1)
    inside = [q for q in rng.uniform(-0.8, 0.8, (20000, 2)) if kin.within_stroke(kin.lengths(q))]
    reached = max(np.abs(q).max() for q in inside)
    assert abs(reached - q_max) < math.radians(0.5)
    assert q_max + JOINT_MARGIN > reached


def test_joint_rate_bound_against_a_finite_difference():
    """The bound is the finite-difference length Jacobian's inverse (eq. 3.15) times the rod speed."""
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    h = 1e-6
    j = np.column_stack([(kin.lengths(np.eye(2)[k] * h) - kin.lengths(-np.eye(2)[k] * h)) / (2 * h)
                         for k in range(2)])
    v = max_rod_speed(PLATFORM)
    assert 0.1 < v < 1.0                                  # m/s: hydraulic, not free flow
    assert max_joint_rate(PLATFORM, kin) == pytest.approx(np.abs(np.linalg.inv(j)).sum(axis=1).max() * v,
                                                          rel=1e-6)


def test_nominal_stream_has_no_fault():
    checker = SensorPlausibility(PLATFORM)
    for m, events in run(checker, [frame(k, encoders=(10 + k, -5 - k)) for k in range(50)]):
        assert events == []
        assert np.all(np.isfinite(m.gimbal)) and m.accel_lower is not None
    assert checker.active == {} and checker.faulted_frames == 0


@pytest.mark.parametrize('counts', [INT32_MAX, 500, -500])      # int32 max; 90 deg (500 counts of 0.18 deg)
def test_encoder_outside_the_joint_range_is_masked_and_named(counts):
    checker = SensorPlausibility(PLATFORM)
    (m, events), = run(checker, [frame(encoders=(counts, 0))])
    assert math.isnan(m.gimbal[0]) and m.gimbal[1] == pytest.approx(0.0)
    assert [(e.channel, e.raised) for e in events] == [('gimbal_alpha', True)]
    assert 'joint range' in events[0].reason
    assert checker.faults['gimbal_alpha'] == 1


def test_encoder_jump_faster_than_the_platform_is_a_fault():
    checker = SensorPlausibility(PLATFORM)
    limit_counts = int(checker.joint_limit / SC.encoder.lsb) - 1        # inside the range, but a jump
    (_, e0), (m, e1) = run(checker, [frame(0, encoders=(0, 0)), frame(1, encoders=(0, limit_counts))])
    assert e0 == [] and math.isnan(m.gimbal[1])
    assert e1[0].channel == 'gimbal_beta' and 'faster' in e1[0].reason


def test_recovery_needs_half_a_second_of_plausible_frames():
    checker = SensorPlausibility(PLATFORM)
    frames = [frame(0, encoders=(INT32_MAX, 0))] + [frame(k, encoders=(3, 0)) for k in range(1, 40)]
    results = run(checker, frames)
    cleared = [k for k, (_, ev) in enumerate(results) if any(not e.raised for e in ev)]
    assert cleared == [checker.recovery_frames] == [25]
    assert all(math.isnan(results[k][0].gimbal[0]) for k in range(1, 25))
    assert np.isfinite(results[25][0].gimbal[0])
    assert checker.active == {} and checker.faults['gimbal_alpha'] == 1


def test_spool_counts_at_int32_max_are_masked():
    checker = SensorPlausibility(PLATFORM)
    (m, events), = run(checker, [frame(spool=(INT32_MAX, 0))])
    assert math.isnan(m.spool_angle[0]) and np.isfinite(m.spool_angle[1])
    assert events[0].channel == 'spool_ha1' and 'stroke' in events[0].reason


def test_all_zero_adc_codes_fault_every_pressure():
    """A broken transducer wire reads code 0: no -2.15 bar published, every used channel named."""
    checker = SensorPlausibility(PLATFORM)
    (m, events), = run(checker, [frame(adc=(0,) * 8)])
    assert sorted(e.channel for e in events) == sorted(['pressure_ha1_a', 'pressure_ha1_b', 'pressure_ha2_a',
                                                        'pressure_ha2_b', 'pressure_supply'])
    assert all('rail' in e.reason for e in events)
    assert np.all(np.isnan(m.pressure_a)) and np.all(np.isnan(m.pressure_b)) and math.isnan(m.supply_pressure)


def test_pressure_codes_at_the_transducer_ends_are_plausible_beyond_not():
    """0.5..4.5 V is 0..250 psi (codes 102..921); code 60 (0.29 V) is below the range, 1023 is the rail."""
    checker = SensorPlausibility(PLATFORM)
    (m, ev), = run(checker, [frame(adc=(102, 921, 102, 921, 102, 0, 0, 0))])
    assert ev == [] and np.all(np.isfinite(m.pressure_a))
    (m, ev), = run(checker, [frame(1, adc=(60, 1023, 430, 430, 818, 0, 0, 0))])
    assert {e.channel: e.reason.split()[-1] for e in ev} == {'pressure_ha1_a': 'bar',
                                                             'pressure_ha1_b': 'shorted)'}
    assert math.isnan(m.pressure_a[0]) and math.isnan(m.pressure_b[0]) and np.isfinite(m.pressure_a[1])


def test_load_cell_and_imu_saturation():
    checker = SensorPlausibility(PLATFORM)
    (m, ev), = run(checker, [frame(load_cells=((1 << 23) - 1, 0), gyro_upper=(0, -32768, 0))])
    assert {e.channel for e in ev} == {'load_cell_ha1', 'imu_upper'}
    assert math.isnan(m.force[0]) and np.isfinite(m.force[1])
    assert m.accel_upper is None and m.gyro_upper is None and m.accel_lower is not None

