"""The plant's spool execution (tvc_sim.spool_schedule) against the stepper's drive-limit checker."""

import math

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_model.stepper import StepperPlanner, trajectory_violations
from tvc_sim.spool_schedule import SpoolSchedule

VALVE = load_platform().valve
STEP = VALVE.step_angle


def test_commanded_profile_is_executed_exactly():
    planner = StepperPlanner(VALVE)
    sched = SpoolSchedule(VALVE)
    m = planner.plan(0.02, 100 * STEP)
    assert sched.is_continuous(0.02, m)
    sched.command(0.02, m)
    for t in np.linspace(0.0, 0.08, 81):
        expected = m.state(t - 0.02) if t >= 0.02 else (0.0, 0.0)
        assert sched.state(t) == pytest.approx(expected, abs=1e-15)
    # vectorised angle() for the plant integrator
    ts = np.linspace(0.02, 0.04, 7)
    np.testing.assert_allclose(sched.angle(ts), m.state(ts - 0.02)[0], atol=1e-15)
    assert sched.angle(0.03) == pytest.approx(m.state(0.01)[0])


def test_discontinuous_profile_is_detected():
    planner = StepperPlanner(VALVE)
    planner.plan(0.0, 50 * STEP)              # the planner believes the spool moved
    sched = SpoolSchedule(VALVE)             # but the spool stayed at null
    assert not sched.is_continuous(0.02, planner.plan(0.02, 60 * STEP))


@pytest.mark.parametrize('cut', [0.003, 0.008, 0.05])
def test_return_to_null_from_motion_respects_every_drive_limit(cut):
    # a fast motion towards +14 deg; the commands stop `cut` s later; the schedule
    # finishes the motion, dwells (reversal), returns to null
    planner = StepperPlanner(VALVE)
    sched = SpoolSchedule(VALVE)
    sched.command(0.0, planner.plan(0.0, 190 * STEP))
    sched.retarget(cut, 0.0)
    plans = sched.plans
    assert len(plans) == 2
    assert trajectory_violations(plans, VALVE) == []
    end = plans[1][0] + plans[1][1].duration()
    assert sched.state(end + 1e-3) == (0.0, 0.0)
    # the dwell: the return starts reversal_dwell after the first motion came to rest
    assert plans[1][0] == pytest.approx(max(cut, plans[0][1].duration() + VALVE.reversal_dwell))
    # sampled speed never exceeds the cap
    ts = np.linspace(0.0, end, 4001)
    v = np.array([sched.state(t)[1] for t in ts])
    # the vectorised angle() the integrator uses agrees with the pointwise state()
    np.testing.assert_array_equal(sched.angle(ts), [sched.state(t)[0] for t in ts])
    assert np.max(np.abs(v)) <= VALVE.max_velocity * (1 + 1e-9)


def test_same_direction_retarget_needs_no_dwell_and_null_is_idempotent():
    planner = StepperPlanner(VALVE)
    sched = SpoolSchedule(VALVE)
    sched.command(0.0, planner.plan(0.0, -40 * STEP))   # moved to negative
    sched.retarget(0.1, 0.0)                              # back to null: reversal, long rested -> at 0.1
    assert sched.plans[1][0] == pytest.approx(0.1)
    sched.retarget(0.2, 0.0)                              # already heading to null: nothing new
    assert len(sched.plans) == 2
    s3 = SpoolSchedule(VALVE)
    p3 = StepperPlanner(VALVE)
    m = p3.plan(0.0, 30 * STEP)
    s3.command(0.0, m)
    s3.retarget(0.001, 60 * STEP)                         # further on, same direction
    assert s3.plans[1][0] == pytest.approx(m.duration())  # straight after, no dwell
    assert trajectory_violations(s3.plans, VALVE) == []
    assert math.isclose(s3.target, 60 * STEP)


def test_angles_at_a_list_of_times_equal_angle_with_one_or_several_motions():
    """The list path the plant's period takes (SpoolSchedule.angles) is angle() itself, with the
    one motion of a command in force and with a return to null appended after it."""
    planner = StepperPlanner(VALVE)
    schedule = SpoolSchedule(VALVE)
    schedule.command(0.1, planner.plan(0.1, 40 * VALVE.step_angle))
    times = np.linspace(0.09, 0.2, 23)
    assert schedule.angles(times.tolist()) == [schedule.angle(float(t)) for t in times]
    schedule.retarget(0.12, 0.0)
    assert len(schedule.plans) == 2
    assert schedule.angles(times.tolist()) == schedule.angle(times).tolist()
    assert schedule.angles(times.tolist()) == [schedule.angle(float(t)) for t in times]
