"""PDHV stepper planner (sec. 4.2): limits, time optimality, continuity, fig. 4.10 envelope.

References: the drive limits of sec. 4.2 (platform.valve), closed-form
bang-bang kinematics (rest-to-rest time 2 sqrt(D/a) for a triangle, D/v + v/a
for a trapezoid) and the fig. 4.10 description (corners 11.5, 15.4, 76.9 Hz).
The limit checks of the property test sample the executed motion
independently of :meth:`SpoolMotion.violations`, and the step-rate check
models the valve controller issuing a step whenever the planned angle crosses
a half-step boundary.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from tvc_model.params import load_platform
from tvc_model.stepper import (SpoolMotion, StepperPlanner, envelope_corners, max_steps,
                               min_step_velocity, periodic_swing, quantize_target,
                               trajectory_violations, velocity_cap)

VALVE = load_platform().valve
A = VALVE.max_acceleration
V = VALVE.max_velocity
STEP = VALVE.step_angle
DWELL = VALVE.reversal_dwell


def rest_to_rest_time(distance):
    """Minimum time of a rest-to-rest move under |a| <= A, |v| <= V (closed form)."""
    if distance <= V * V / A:
        return 2.0 * math.sqrt(distance / A)
    return distance / V + V / A


# --- limits and helpers ----------------------------------------------------------------------

def test_limits_from_the_platform():
    assert velocity_cap(VALVE) == V               # 25 kHz * 0.072 deg = 31.4 rad/s > 21.0 rad/s
    assert VALVE.max_step_rate * STEP == pytest.approx(31.416, abs=1e-3)
    assert min_step_velocity(VALVE) == pytest.approx(0.12566, rel=1e-4)
    assert max_steps(VALVE) == 200                # 14.4 deg / 0.072 deg


def test_targets_clipped_and_quantized():
    assert quantize_target(VALVE, 1.0) == pytest.approx(200 * STEP)
    assert quantize_target(VALVE, -1.0) == pytest.approx(-200 * STEP)
    assert quantize_target(VALVE, 10.4 * STEP) == pytest.approx(10 * STEP)
    assert quantize_target(VALVE, -10.6 * STEP) == pytest.approx(-11 * STEP)
    with pytest.raises(ValueError):
        quantize_target(VALVE, math.nan)
    planner = StepperPlanner(VALVE)
    motion = planner.plan(0.0, 0.3)
    assert motion.target_angle == pytest.approx(VALVE.stroke)
    assert motion.state(1.0) == (motion.target_angle, 0.0)


# --- exact cases -----------------------------------------------------------------------------

def test_small_step_is_a_triangle():
    d = 10 * STEP
    motion = StepperPlanner(VALVE).plan(0.0, d)
    half = math.sqrt(d / A)
    np.testing.assert_allclose(motion.durations, [half, half], rtol=1e-12)
    np.testing.assert_allclose(motion.accelerations, [A, -A])
    assert motion.duration() == pytest.approx(rest_to_rest_time(d), rel=1e-12)
    assert motion.state(half)[1] == pytest.approx(math.sqrt(A * d))   # peak speed
    assert motion.state(motion.duration()) == (pytest.approx(d), 0.0)
    assert motion.violations(VALVE) == []


def test_long_step_cruises_at_max_velocity():
    planner = StepperPlanner(VALVE)
    planner.reset(-VALVE.stroke)
    motion = planner.plan(0.0, VALVE.stroke)
    d = 2.0 * VALVE.stroke
    np.testing.assert_allclose(motion.accelerations, [A, 0.0, -A])
    np.testing.assert_allclose(motion.durations, [V / A, d / V - V / A, V / A], rtol=1e-12)
    assert motion.duration() == pytest.approx(rest_to_rest_time(d), rel=1e-12)
    assert motion.state(0.02)[1] == pytest.approx(V)
    assert motion.violations(VALVE) == []


def test_reversal_mid_motion_brakes_dwells_and_returns():
    planner = StepperPlanner(VALVE)
    first = planner.plan(0.0, 100 * STEP)
    t = 0.005                                      # still accelerating: v = A t
    p, v = first.state(t)
    assert v == pytest.approx(A * t)
    second = planner.plan(t, -50 * STEP)
    assert (second.start_angle, second.start_velocity) == (p, v)
    stop = p + v * v / (2 * A)
    np.testing.assert_allclose(second.accelerations[:2], [-A, 0.0])
    np.testing.assert_allclose(second.durations[:2], [v / A, DWELL], rtol=1e-12)
    expected = v / A + DWELL + rest_to_rest_time(stop + 50 * STEP)
    assert second.duration() == pytest.approx(expected, rel=1e-12)
    assert trajectory_violations([(0.0, first), (t, second)], VALVE) == []


def test_reversal_after_rest_waits_out_the_dwell():
    planner = StepperPlanner(VALVE)
    first = planner.plan(0.0, 20 * STEP)
    t_rest = first.duration()
    back = planner.plan(t_rest + 0.002, 0.0)       # reversal 2 ms after coming to rest
    assert back.accelerations[0] == 0.0
    assert back.durations[0] == pytest.approx(DWELL - 0.002, rel=1e-9)
    assert back.duration() == pytest.approx(DWELL - 0.002 + rest_to_rest_time(20 * STEP), rel=1e-9)
    # the same direction after a rest needs no dwell
    planner = StepperPlanner(VALVE)
    first = planner.plan(0.0, 20 * STEP)
    on = planner.plan(first.duration() + 0.002, 40 * STEP)
    assert on.accelerations[0] == A
    # a reversal after a long rest starts at once
    planner = StepperPlanner(VALVE)
    first = planner.plan(0.0, 20 * STEP)
    assert planner.plan(1.0, 0.0).accelerations[0] == -A


def test_dwell_carried_across_plans():
    """The spool comes to rest inside one plan; the reversal is demanded by the next two."""
    planner = StepperPlanner(VALVE)
    first = planner.plan(0.0, 5 * STEP)            # ends after 2 sqrt(5 step / A) = 3.9 ms
    end = first.duration()
    same = planner.plan(end + 0.001, 5 * STEP)     # re-demand of the same target: stays at rest
    assert same.duration() == 0.0
    back = planner.plan(end + 0.003, 0.0)
    assert back.durations[0] == pytest.approx(DWELL - 0.003, rel=1e-9)
    plans = [(0.0, first), (end + 0.001, same), (end + 0.003, back)]
    assert trajectory_violations(plans, VALVE) == []


def test_continuing_in_the_same_direction_does_not_stop():
    planner = StepperPlanner(VALVE)
    first = planner.plan(0.0, 10 * STEP)
    t = 0.7 * first.duration()                     # decelerating
    p, v = first.state(t)
    more = planner.plan(t, 100 * STEP)
    assert more.accelerations[0] == A
    samples = more.state(np.linspace(0.0, more.duration() * (1 - 1e-6), 2001))[1]
    assert np.all(samples > 0.0)                  # never at rest before the target
    assert len(list(more.moving_intervals())) == 1
    assert more.duration() < rest_to_rest_time(90 * STEP + (10 * STEP - p)) + 1e-12


def test_unavoidable_overshoot_is_the_braking_distance():
    """Moving fast towards a target 1 step ahead: brake at full deceleration, dwell, come back."""
    planner = StepperPlanner(VALVE)
    planner.reset(-VALVE.stroke)
    first = planner.plan(0.0, VALVE.stroke)
    t = 0.02                                       # cruising at V
    p, v = first.state(t)
    assert v == V
    goal = quantize_target(VALVE, p) + STEP
    motion = planner.plan(t, goal)
    tt = np.linspace(0.0, motion.duration(), 20001)
    excess = motion.state(tt)[0].max() - goal
    assert excess == pytest.approx(p + V * V / (2 * A) - goal, rel=1e-6)
    assert motion.state(motion.duration()) == (pytest.approx(goal), 0.0)
    assert motion.violations(VALVE) == []


def test_state_before_start_after_end_and_vectorized():
    motion = StepperPlanner(VALVE).plan(0.0, 30 * STEP)
    assert motion.state(-1.0) == (0.0, 0.0)
    assert motion.state(10.0) == (motion.target_angle, 0.0)
    tt = np.linspace(0.0, motion.duration(), 7)
    p, v = motion.state(tt)
    for ti, pi, vi in zip(tt, p, v):
        assert motion.state(float(ti)) == (pytest.approx(pi, abs=1e-15), pytest.approx(vi, abs=1e-12))
    # speed is the derivative of the angle (central differences)
    h = 1e-7
    ts = np.array([0.001, 0.004, 0.006])
    fd = (motion.state(ts + h)[0] - motion.state(ts - h)[0]) / (2 * h)
    np.testing.assert_allclose(fd, motion.state(ts)[1], rtol=1e-6)
    rest = SpoolMotion.at_rest(2 * STEP)
    assert rest.duration() == 0.0 and rest.state(0.5) == (2 * STEP, 0.0) and rest.violations(VALVE) == []


def test_plan_rejects_time_going_back_and_non_finite_input():
    planner = StepperPlanner(VALVE)
    planner.plan(1.0, 0.1)
    with pytest.raises(ValueError):
        planner.plan(0.5, 0.1)
    with pytest.raises(ValueError):
        planner.plan(1.5, math.inf)
    with pytest.raises(ValueError):
        planner.plan(math.nan, 0.1)


def lp_min_time(p0, v0, goal, n=80):
    """Minimum time to rest at ``goal`` over motions of n equal constant-acceleration pieces.

    Independent reference: linear-programming feasibility (scipy HiGHS) of the
    speed, acceleration and stroke limits, bisected on the horizon.  No
    reversal dwell: for a motion that must reverse, the dwell comes on top.
    Every such motion is feasible, so the true optimum is never slower.
    """
    def feasible(horizon):
        dt = horizon / n
        k = np.arange(1, n + 1)[:, None]
        j = np.arange(n)[None, :]
        mv = dt * (j < k)                                   # v_k - v0 per unit acceleration
        mp = dt * dt * np.where(j < k, k - j - 0.5, 0.0)    # p_k - p0 - v0 k dt
        pv = np.full(n, v0)
        pp = p0 + v0 * dt * np.arange(1, n + 1)
        a_ub = np.vstack([mv, -mv, mp, -mp])
        b_ub = np.concatenate([V - pv, V + pv, VALVE.stroke - pp, VALVE.stroke + pp])
        res = linprog(np.zeros(n), a_ub, b_ub, np.vstack([mv[-1], mp[-1]]), [-v0, goal - pp[-1]],
                      bounds=[(-A, A)] * n, method='highs')
        return res.status == 0

    lo, hi = 0.0, 0.2
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize('start, first, t, target, reverses', [
    (0.0, None, 0.0, 0.1, False),                        # rest to rest, triangle
    (-VALVE.stroke, None, 0.0, VALVE.stroke, False),     # rest to rest, trapezoid
    (0.0, 0.25, 0.004, 0.2, False),                      # mid-motion, on in the same direction
    (0.0, 0.25, 0.005, -0.05, True),                     # mid-motion, moving away from the target
    (0.0, 0.25, 0.02, 0.0, True),                        # decelerating towards 0.25, sent back to 0
])
def test_plans_are_time_optimal(start, first, t, target, reverses):
    """The first demand (if any) at t = 0, the second at t."""
    planner = StepperPlanner(VALVE)
    planner.reset(start)
    if first is not None:
        planner.plan(0.0, first)
    p, v = planner.motion[1].state(t - planner.motion[0])
    motion = planner.plan(t, target)
    assert (len({s for _, _, s in motion.moving_intervals()}) > 1) == reverses
    reference = lp_min_time(p, v, quantize_target(VALVE, target))
    moving = motion.duration() - (DWELL if reverses else 0.0)
    assert moving <= reference * (1 + 1e-6)    # no feasible motion is faster
    assert moving == pytest.approx(reference, rel=1e-3)


# --- the violations checker catches each limit ------------------------------------------------

@pytest.mark.parametrize('motion, words', [
    (SpoolMotion(0.0, 0.0, 0.0, [0.001, 0.001], [2 * A, -2 * A]), 'acceleration'),
    (SpoolMotion(0.0, 0.0, 0.0, [V / A + 0.001, 0.1, V / A + 0.001],
                 [A, 0.0, -A]), 'speed'),
    (SpoolMotion(0.2, 0.0, 0.2, [0.01, 0.01], [A, -A]), 'stroke'),
    (SpoolMotion(0.0, 0.0, 0.0, [0.01], [A]), 'rest on the target'),
    (SpoolMotion.at_rest(0.5 * STEP), 'whole number of steps'),
    (SpoolMotion(0.0, 0.0, 0.0, [0.004, 0.008, 0.004], [A, -A, A]), 'reversal'),
    (SpoolMotion(0.0, 0.0, 0.0, [0.004, 0.004, 0.003, 0.004, 0.004], [A, -A, 0.0, -A, A]), 'reversal'),
    (SpoolMotion(0.0, 0.0, 10 * STEP, [0.05 / A, 0.1, 0.05 / A], [A, 0.0, -A]), 'minimum step rate'),
    (SpoolMotion(0.0, 0.0, 0.0, [math.nan], [0.0]), 'non-finite'),
    (SpoolMotion(0.0, 0.0, 0.0, [-0.001, 0.001], [0.0, 0.0]), 'negative segment duration'),
])
def test_violations_are_caught(motion, words):
    found = motion.violations(VALVE)
    assert any(words in message for message in found), found


def test_violations_accepts_the_dwell_exactly():
    t = 0.004
    motion = SpoolMotion(0.0, 0.0, 0.0, [t, t, DWELL, t, t], [A, -A, 0.0, -A, A])
    assert motion.violations(VALVE) == []


def test_trajectory_violations_catches_a_jump_between_commands():
    first = StepperPlanner(VALVE).plan(0.0, 50 * STEP)
    second = StepperPlanner(VALVE).plan(0.0, 50 * STEP)   # restarts from 0 at t = 0.005: a jump
    found = trajectory_violations([(0.0, first), (0.005, second)], VALVE)
    assert any('starts at' in message for message in found), found


# --- property test: random demand sequences at random times -------------------------------------

def step_crossings(motion):
    """Times the planned angle crosses half-step boundaries (the valve controller's step instants)."""
    times = []
    t0 = 0.0
    p, v = motion.start_angle, motion.start_velocity
    for d, a in zip(motion.durations, motion.accelerations):
        p1, v1 = p + v * d + 0.5 * a * d * d, v + a * d
        lo, hi = min(p, p1), max(p, p1)
        if a != 0.0:
            tv = -v / a
            if 0.0 < tv < d:
                lo, hi = min(lo, p + 0.5 * v * tv), max(hi, p + 0.5 * v * tv)
        for k in range(math.ceil(lo / STEP - 0.5), math.floor(hi / STEP - 0.5) + 1):
            b = (k + 0.5) * STEP
            roots = np.roots([0.5 * a, v, p - b]) if a != 0.0 else ([(b - p) / v] if v else [])
            times += [t0 + float(np.real(r)) for r in roots
                      if abs(np.imag(r)) < 1e-12 and 0.0 <= np.real(r) <= d]
        t0, p, v = t0 + d, p1, v1
    return np.unique(np.round(np.array(times), 12))


demands = st.lists(st.tuples(st.floats(0.0, 0.05), st.floats(-0.35, 0.35)), min_size=1, max_size=12)


@settings(max_examples=150, deadline=None, database=None)
@given(demands)
def test_random_demand_sequences_respect_the_drive(sequence):
    planner = StepperPlanner(VALVE)
    plans, t = [], 0.0
    for dt, target in sequence:
        t += dt
        p_prev, v_prev = planner.motion[1].state(t - planner.motion[0])
        motion = planner.plan(t, target)
        goal = quantize_target(VALVE, target)
        # continuity with the previous plan, end at rest on the quantized target
        assert motion.start_angle == pytest.approx(p_prev, abs=1e-12)
        assert motion.start_velocity == pytest.approx(v_prev, abs=1e-9)
        end = motion.state(motion.duration() * (1 - 1e-12) if motion.duration() else 0.0)
        assert end[0] == pytest.approx(goal, abs=1e-9) and abs(end[1]) < 1e-6
        assert abs(goal / STEP - round(goal / STEP)) < 1e-9 and abs(goal) <= VALVE.stroke + 1e-12
        # no overshoot when the start state can stop before the target
        towards = np.sign(goal - p_prev)
        stop = p_prev + v_prev * abs(v_prev) / (2 * A)
        tt = np.linspace(0.0, motion.duration(), 501)
        beyond = (motion.state(tt)[0] - goal) * towards
        if towards and (stop - goal) * towards <= 1e-12:
            assert beyond.max() <= 1e-9
        elif towards:
            assert beyond.max() <= (stop - goal) * towards + 1e-9
        assert motion.violations(VALVE) == []
        plans.append((t, motion))
    assert trajectory_violations(plans, VALVE) == []

    # Independent check of the executed motion: dense samples of angle and speed.
    spans = [t1 - t0 for (t0, _), (t1, _) in zip(plans, plans[1:])] + [plans[-1][1].duration()]
    ts, ps, vs = [], [], []
    for (t0, m), span in zip(plans, spans):
        local = np.linspace(0.0, span, max(2, int(span / 2e-5)))
        p, v = m.state(local)
        ts.append(t0 + local), ps.append(p), vs.append(v)
    ts, ps, vs = map(np.concatenate, (ts, ps, vs))
    assert np.abs(ps).max() <= VALVE.stroke + 1e-9
    assert np.abs(vs).max() <= V * (1 + 1e-9)
    dt = np.diff(ts)
    ok = dt > 1e-9
    assert np.all(np.abs(np.diff(vs)[ok] / dt[ok]) <= A * (1 + 1e-6))
    assert np.all(np.abs(np.diff(ps)[ok]) <= V * dt[ok] * (1 + 1e-6) + 1e-15)
    # reversal dwell: between the last sample moving one way and the first moving the other
    moving = np.abs(vs) > 1e-7
    signs, times = np.sign(vs[moving]), ts[moving]
    flips = np.flatnonzero(np.diff(signs) != 0)
    for i in flips:
        assert times[i + 1] - times[i] >= DWELL - 5e-5, (times[i], times[i + 1])

    # Step instants: rates within [min_step_rate, max_step_rate] while moving.
    pieces = [m.truncated(span) for (_, m), span in zip(plans, spans)]
    spliced = SpoolMotion(pieces[0].start_angle, pieces[0].start_velocity, plans[-1][1].target_angle,
                          np.concatenate([m.durations for m in pieces]),
                          np.concatenate([m.accelerations for m in pieces]))
    steps = step_crossings(spliced)
    intervals = list(spliced.moving_intervals())
    for a, b in zip(steps, steps[1:]):
        same = any(t0 <= a and b <= t1 for t0, t1, _ in intervals)
        if same:
            assert b - a >= 1.0 / VALVE.max_step_rate * (1 - 1e-6)
            assert b - a <= 1.0 / VALVE.min_step_rate


# --- fig. 4.10: the valve's amplitude-versus-frequency envelope -----------------------------------

# Closed-form corners from the limits.  A periodic swing of peak-to-peak D and
# period 1/f: each half period holds the reversal dwell and one rest-to-rest move.
F_STROKE = 0.5 / (DWELL + rest_to_rest_time(2 * VALVE.stroke))   # full stroke, trapezoid
F_VELOCITY = 0.5 / (DWELL + 2 * V / A)                            # triangle that just touches V
F_NONE = 0.5 / DWELL                                              # zero-length move
F_ONE_STEP = 0.5 / (DWELL + rest_to_rest_time(STEP))              # smallest swing: one step


def test_closed_form_corners_match_the_thesis():
    """Sec. 4.2: stroke-limited to 11.5 Hz, speed to 15.4 Hz, acceleration to 76.9 Hz (3 figures)."""
    assert F_STROKE == pytest.approx(11.5, abs=0.05)     # 11.506 Hz
    assert F_VELOCITY == pytest.approx(15.4, abs=0.05)   # 15.366 Hz
    assert F_NONE == pytest.approx(76.9, abs=0.05)       # 76.923 Hz = 1 / (2 * 6.5 ms)


@pytest.fixture(scope='module')
def corners():
    return envelope_corners(VALVE)


def test_planner_envelope_corners(corners):
    # the full stroke is a whole number of steps: the corner is exact
    assert corners['stroke'] == pytest.approx(F_STROKE, rel=1e-9)
    assert corners['stroke'] == pytest.approx(11.5, abs=0.05)
    # the cruise first appears once the swing exceeds V^2/A (217.6 steps): 218 steps
    m = math.ceil(V * V / A / STEP)
    assert corners['velocity'] == pytest.approx(0.5 / (DWELL + rest_to_rest_time(m * STEP)), rel=1e-9)
    assert F_VELOCITY - 0.02 < corners['velocity'] < F_VELOCITY
    assert corners['velocity'] == pytest.approx(15.4, abs=0.05)
    # Discrepancy with the thesis: with 0.072 deg steps the smallest swing is one
    # step, whose move takes 2 sqrt(step / A) = 1.77 ms on top of the dwell, so
    # the spool stops swinging above 60.5 Hz; 76.9 Hz is the limit of a vanishing swing.
    assert corners['motion'] == pytest.approx(F_ONE_STEP, rel=1e-9)
    assert corners['motion'] == pytest.approx(60.49, abs=0.01)


def test_planner_envelope_follows_the_limits_in_each_band():
    for f in np.linspace(1.0, 75.0, 60):
        m, motion = periodic_swing(VALVE, f)
        move = 0.5 / f - DWELL                    # time left for the move in a half period
        if f <= F_STROKE:
            expected = 2 * VALVE.stroke
        elif move <= 0.0:
            expected = 0.0
        elif move <= 2 * V / A:                   # acceleration and dwell: A move^2 / 4
            expected = A * move * move / 4
        else:                                     # speed, acceleration and dwell
            expected = V * move - V * V / A
        expected = min(expected, 2 * VALVE.stroke)
        assert m == math.floor(expected / STEP + 1e-9), f
        if m:
            assert motion.duration() <= 0.5 / f - DWELL + 1e-12
            assert motion.violations(VALVE) == []
    assert periodic_swing(VALVE, 80.0)[0] == 0


def test_acceleration_band_extrapolates_to_the_thesis_corner():
    """sqrt(D) is linear in the half period in the acceleration band; its zero is 1/(2 dwell).

    The planner's swing is the whole number of steps m with m <= D < m + 1, so
    the fit takes the middle of that interval, (m + 1/2) steps.
    """
    f = np.linspace(17.0, 55.0, 30)
    pp = np.array([(periodic_swing(VALVE, fi)[0] + 0.5) * STEP for fi in f])
    slope, intercept = np.polyfit(0.5 / f, np.sqrt(pp), 1)
    assert slope == pytest.approx(math.sqrt(A) / 2, rel=0.01)
    assert 0.5 / (-intercept / slope) == pytest.approx(76.9, rel=0.01)


def test_scalar_state_equals_the_array_state():
    """SpoolMotion.state on a float (plain-float path) gives exactly the array path's values,
    before the start, at and between the knots and after the end."""
    rng = np.random.default_rng(6)
    planner = StepperPlanner(VALVE)
    t0 = 0.0
    for _ in range(40):
        target = quantize_target(VALVE, float(rng.uniform(-0.2, 0.2)))
        m = planner.plan(t0, target)
        knots = np.concatenate([[0.0], np.cumsum(m.durations)])
        times = np.concatenate([[-1e-3], knots, rng.uniform(-0.01, m.duration() + 0.01, 50),
                                [m.duration() + 1.0]])
        pos, vel = m.state(times)
        for t, p, v in zip(times.tolist(), pos, vel):
            assert m.state(t) == (p, v)
        t0 += float(rng.uniform(0.005, 0.05))
    rest = SpoolMotion.at_rest(0.3)
    assert rest.state(1.0) == (0.3, 0.0) and rest.state(np.array([1.0]))[0][0] == 0.3


def test_angles_at_many_times_equal_the_state_at_each():
    """SpoolMotion.angles (one walk along the knots) gives state()'s angle at every time, exactly:
    before the start, on the knots, after the end, ascending or not, rest segments included."""
    rng = np.random.default_rng(2)
    planner = StepperPlanner(VALVE)
    motions = [planner.plan(0.02 * k, float(rng.uniform(-0.2, 0.2))) for k in range(40)]
    motions += [SpoolMotion(0.0, 0.0, 0.0, [0.004, 0.0, 0.003, 0.004], [A, -A, 0.0, -A]), SpoolMotion.at_rest(STEP)]
    for m in motions:
        times = np.sort(rng.uniform(-0.01, 1.2 * m.duration() + 0.01, 30)).tolist()
        times += [0.0, *np.cumsum(m.durations).tolist()] + rng.uniform(-0.01, 0.05, 8).tolist()
        assert m.angles(times) == [m.state(t)[0] for t in times]
