"""Node-level tests of `tvc_sim plant` in lock-step: one stamped sensor set per step, progress
only on command, fail-safe null on a missing command, rejection of infeasible profiles."""

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from tvc_interfaces.msg import ActuatorState, GroundTruth, SpoolProfile, ValveCommand

from tvc_model.params import load_platform
from tvc_model.rotations import quaternion_from_matrix
from tvc_model.stepper import SpoolMotion, StepperPlanner, trajectory_violations
from tvc_sim.ground_truth import GroundTruthMessages
from tvc_sim.plant_model import PlantModel
from tvc_sim.plant_node import PlantNode
from tvc_testing.fixtures import spin_until

# wall-clock (real-time) checks: one xdist worker runs them one after the other (make test)
pytestmark = pytest.mark.xdist_group('realtime')

PLATFORM = load_platform()
VALVE = PLATFORM.valve
PERIOD = PLATFORM.daq.period
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

SENSOR_TOPICS = {'imu/lower/data_raw': Imu, 'imu/upper/data_raw': Imu,
                 'gimbal/joint_states': JointState, 'actuators/state': ActuatorState}


def stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class Rig:
    """A test node standing in for estimator + controller + planner."""

    def __init__(self, node_factory, executor, **plant_params):
        self.executor = executor
        self.node = node_factory('plant_tester')
        self.cmd_pub = self.node.create_publisher(ValveCommand, 'valves/command', RELIABLE)
        self.sensors = {t: [] for t in SENSOR_TOPICS}
        for topic, mtype in SENSOR_TOPICS.items():
            self.node.create_subscription(mtype, topic, lambda m, t=topic: self.sensors[t].append(m),
                                          qos_profile_sensor_data)
        self.truth: list[GroundTruth] = []
        self.clock: list[float] = []
        self.diag: list[DiagnosticArray] = []
        self.node.create_subscription(GroundTruth, 'sim/ground_truth', self._on_truth, RELIABLE)
        self.node.create_subscription(Clock, '/clock',
                                      lambda m: self.clock.append(m.clock.sec + m.clock.nanosec * 1e-9),
                                      RELIABLE)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, RELIABLE)
        self.answer_until = -1          # answer steps 0..answer_until
        self.target = lambda k: 0.0     # spool target for the answer to step k
        self.planners = [StepperPlanner(VALVE), StepperPlanner(VALVE)]
        self.sent: list[ValveCommand] = []
        params = dict(command_timeout=5.0, seed=7)
        params.update(plant_params)
        self.plant = node_factory(PlantNode, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])

    def _on_truth(self, msg):
        self.truth.append(msg)
        # index of the set: from the stamps (wall times in realtime, where a late tick skips sets)
        k = round((_ns(msg.header.stamp) - _ns(self.truth[0].header.stamp)) / (PERIOD * 1e9))
        if k <= self.answer_until:
            self.send(msg.header.stamp, k)

    def send(self, stamp, k, motions=None):
        cmd = ValveCommand()
        cmd.header.stamp = stamp
        cmd.step = k
        t = stamp.sec + stamp.nanosec * 1e-9
        if motions is None:
            motions = [p.plan(t, self.target(k)) for p in self.planners]
        cmd.valves = [SpoolProfile(start_angle=m.start_angle, start_velocity=m.start_velocity,
                                   target_angle=m.target_angle, durations=list(m.durations),
                                   accelerations=list(m.accelerations)) for m in motions]
        self.cmd_pub.publish(cmd)
        self.sent.append(cmd)

    def spin_until(self, pred, timeout=10.0):
        return spin_until(self.executor, pred, timeout=timeout)


def test_one_stamped_set_per_step_and_progress_only_on_command(node_factory, executor):
    rig = Rig(node_factory, executor, command_timeout=5.0)
    n = 12
    rig.answer_until = n - 1
    rig.target = lambda k: (20 if k % 4 < 2 else -15) * VALVE.step_angle
    assert rig.spin_until(lambda: len(rig.truth) >= n + 1)
    # withheld: no progress past step n (the timeout is 5 s, far away)
    rig.spin_until(lambda: False, timeout=1.0)
    assert len(rig.truth) == n + 1
    assert rig.plant.run.step == n
    assert rig.plant.run.stats['missed'] == 0 and rig.plant.run.stats['rejected'] == 0
    expected = [k * PERIOD for k in range(n + 1)]
    assert [stamp_s(m) for m in rig.truth] == pytest.approx(expected, abs=1e-12)
    assert rig.clock[:n + 1] == pytest.approx(expected, abs=1e-12)
    for topic, msgs in rig.sensors.items():
        assert [stamp_s(m) for m in msgs] == pytest.approx(expected, abs=1e-12), topic
    imu = rig.sensors['imu/lower/data_raw'][0]
    assert imu.header.frame_id == 'imu_lower_link' and imu.orientation_covariance[0] == -1.0
    assert imu.linear_acceleration.z == pytest.approx(9.81, abs=0.5)   # vertical, at rest
    assert rig.sensors['imu/upper/data_raw'][0].header.frame_id == 'imu_upper_link'
    js = rig.sensors['gimbal/joint_states'][0]
    assert list(js.name) == ['gimbal_alpha_joint', 'gimbal_beta_joint'] and len(js.velocity) == 0
    assert all(math.isnan(x) for x in rig.sensors['actuators/state'][0].spool_angle)
    # the spool followed each command's profile: ground truth at t_{k+1} = profile k at one period
    for k, cmd in enumerate(rig.sent[:n]):
        v = cmd.valves[0]
        m = SpoolMotion(v.start_angle, v.start_velocity, v.target_angle, np.array(v.durations),
                        np.array(v.accelerations))
        assert rig.truth[k + 1].spool_angle[0] == pytest.approx(m.state(PERIOD)[0], abs=1e-12)
    assert rig.truth[-1].attitude.source == rig.truth[-1].attitude.SOURCE_GROUND_TRUTH
    # a command answering a stamp other than the awaited one is discarded: still no progress
    stale = rig.truth[3].header.stamp
    rig.send(stale, 3, motions=[SpoolMotion.at_rest(0.0)] * 2)
    rig.spin_until(lambda: rig.plant.run.stats['discarded'] > 0, timeout=2.0)
    assert rig.plant.run.stats['discarded'] == 1 and rig.plant.run.step == n
    # answering the awaited step resumes
    rig.answer_until = n
    rig.send(rig.truth[-1].header.stamp, n)
    assert rig.spin_until(lambda: len(rig.truth) == n + 2)


def test_missing_command_sends_the_valves_to_null_within_the_rate_limit(node_factory, executor):
    rig = Rig(node_factory, executor, command_timeout=0.15)
    rig.answer_until = 3
    rig.target = lambda k: 150 * VALVE.step_angle        # 10.8 deg, still moving at t_4
    assert rig.spin_until(lambda: rig.plant.run.stats['missed'] >= 6, timeout=10.0)
    spool = np.array([m.spool_angle[0] for m in rig.truth])
    assert np.max(spool) > 0.1                             # the valve had opened
    assert spool[-1] == 0.0 and spool[-2] == 0.0           # ... and is back at null
    assert np.max(np.abs(np.diff(spool))) <= VALVE.max_velocity * PERIOD * (1 + 1e-9)
    for s in rig.plant.run.valves.spools:
        assert trajectory_violations(s.plans, VALVE) == []
    # the run carried on, one step per timeout, and the counter shows in /diagnostics
    assert rig.plant.run.step == 4 + rig.plant.run.stats['missed']
    assert rig.spin_until(lambda: any(
        kv.key == 'missed' and int(kv.value) > 0 for d in rig.diag for kv in d.status[0].values),
        timeout=3.0)


def test_infeasible_profile_is_rejected_and_treated_as_missing(node_factory, executor):
    rig = Rig(node_factory, executor, command_timeout=5.0)
    assert rig.spin_until(lambda: len(rig.truth) >= 1)
    # 0.1 rad in 2 ms: 50 rad/s and 5e4 rad/s^2, far beyond the drive
    bad = SpoolMotion(0.0, 0.0, 80 * VALVE.step_angle, np.array([1e-3, 1e-3]),
                      np.array([50 * VALVE.step_angle / 1e-6 * 1e-3, -50 * VALVE.step_angle / 1e-6 * 1e-3]))
    assert bad.violations(VALVE)
    rig.send(rig.truth[0].header.stamp, 0, motions=[bad, bad])
    assert rig.spin_until(lambda: len(rig.truth) >= 2, timeout=3.0)
    assert rig.plant.run.stats['rejected'] == 1
    assert list(rig.truth[1].spool_angle) == [0.0, 0.0]   # valves held at null
    # a profile with a NaN is rejected the same way, never a crash
    nan = SpoolMotion(0.0, 0.0, 0.0, np.array([1e-3]), np.array([math.nan]))
    rig.send(rig.truth[1].header.stamp, 1, motions=[nan, SpoolMotion.at_rest(0.0)])
    assert rig.spin_until(lambda: len(rig.truth) >= 3, timeout=3.0)
    assert rig.plant.run.stats['rejected'] == 2 and rig.plant.run.stats['missed'] == 0
    # bytes that are no ValveCommand (any writer may publish them): counted, and the set still waits
    rig.cmd_pub.publish(b'\x00\x01\x00\x00' + b'\xff' * 20)
    assert rig.spin_until(lambda: rig.plant._commands.malformed == 1)
    assert len(rig.truth) == 3 and rig.plant.run.stats['rejected'] == 2
    rig.plant.publish_diagnostics()
    assert rig.spin_until(lambda: any(kv.key == 'malformed_commands' and kv.value == '1'
                                      for d in rig.diag for st in d.status for kv in st.values))


def test_invalid_parameters_are_refused(node_factory):
    with pytest.raises(ValueError, match='joint'):
        node_factory(PlantNode, parameter_overrides=[Parameter('joint', value='spherical')])
    with pytest.raises(ValueError, match='use_sim_time'):
        node_factory(PlantNode, parameter_overrides=[Parameter('use_sim_time', value=True)])
    node = node_factory(PlantNode)
    res = node.set_parameters([Parameter('joint', value='homokinetic')])
    assert not res[0].successful                       # read-only
    # the fail-safe's timeout is a safety parameter: read-only at run time, with the reason
    res = node.set_parameters([Parameter('command_timeout', value=60.0)])[0]
    assert not res.successful and 'read-only' in res.reason
    assert node.command_timeout == 1.0


def test_realtime_watchdog_nulls_the_valves_when_the_controller_stops(node_factory, executor):
    rig = Rig(node_factory, executor, mode='realtime')
    rig.answer_until = 10
    rig.target = lambda k: 120 * VALVE.step_angle
    # answer steps 0..10, then fall silent: the controller "is killed"
    assert rig.spin_until(lambda: len(rig.truth) >= 25, timeout=10.0)
    plant = rig.plant
    spool = np.array([m.spool_angle[0] for m in rig.truth])
    assert np.max(spool) > 0.1 and spool[-1] == 0.0
    # the valves were sent to null at most two periods after the last answered set's period
    assert plant.run.valves.null_time is not None and plant.run.valves.null_time <= (10 + 2) * PERIOD + 1e-9
    assert plant.run.stats['missed'] >= 2
    for s in plant.run.valves.spools:
        assert trajectory_violations(s.plans, VALVE) == []
    # stamps: on the period grid of the node clock, one period apart but where a late tick stepped
    # several periods (counted as overrun; none on an idle machine)
    steps = np.diff([_ns(m.header.stamp) for m in rig.truth]) / round(PERIOD * 1e9)
    assert np.all(steps == np.round(steps)) and np.all(steps >= 1)
    assert np.sum(steps - 1) <= plant.run.stats['overrun']


def test_realtime_late_tick_steps_every_period_due(node_factory, executor):
    # An overloaded machine: the executor does not run for ten periods.  The next tick steps all of
    # them, so the sensor stamps keep up with the node clock instead of falling behind it for good.
    # Each tick is recorded with the node-clock time the node read, so what a loaded host adds after
    # the tick (delivering the set to this test, waking the test up) is not counted against it.
    rig = Rig(node_factory, executor, mode='realtime')
    plant = rig.plant
    ticks = []                                   # per tick: node time (ns), periods stepped, stamp (ns)
    due = plant.realtime.due

    def recorded_due(now_ns: int) -> int:
        d = due(now_ns)
        ticks.append((now_ns, d, plant.realtime.origin_ns + plant.run.t_ns(plant.run.step + d)))
        return d

    plant.realtime.due = recorded_due
    assert rig.spin_until(lambda: len(ticks) >= 5, timeout=10.0)
    before, overrun = len(ticks), plant.run.stats['overrun']
    time.sleep(10 * PERIOD)
    assert rig.spin_until(lambda: len(ticks) > before, timeout=5.0)
    now_ns, stepped, stamp = ticks[before]
    print(f'the late tick stepped {stepped} periods, {now_ns - stamp} ns after its set\'s stamp')
    # ten periods asleep: at least nine due (the tick before the sleep may have stepped early)
    assert stepped >= 9 and plant.run.stats['overrun'] - overrun >= 8
    assert 0 <= now_ns - stamp < PERIOD * 1e9            # the stamp caught up with the node clock
    # that set went out with that stamp, right after the last set before the sleep
    assert rig.spin_until(lambda: stamp in {_ns(m.header.stamp) for m in rig.truth}, timeout=5.0)
    stamps = [_ns(m.header.stamp) for m in rig.truth]
    assert stamps[stamps.index(stamp) - 1] == ticks[before - 1][2] == stamp - stepped * plant.run.period_ns


def _ns(stamp) -> int:
    return stamp.sec * 10 ** 9 + stamp.nanosec


def test_homokinetic_ground_truth_is_complete_and_consistent(node_factory, executor):
    from tvc_model.rotations import matrix_from_quaternion, table_axis
    rig = Rig(node_factory, executor, joint='homokinetic', load='load1', initial_theta=0.1,
              initial_phi=0.5)
    rig.answer_until = 3
    assert rig.spin_until(lambda: len(rig.truth) >= 5)
    rig.spin_until(lambda: len(rig.sensors['actuators/state']) >= 5, timeout=2.0)
    assert rig.sensors['gimbal/joint_states'] == []      # no encoders on the CV joint
    g0 = rig.truth[0]
    assert (g0.attitude.theta, g0.attitude.phi) == pytest.approx((0.1, 0.5), abs=1e-12)
    for g in rig.truth:
        a = g.attitude
        q = a.orientation
        z = matrix_from_quaternion(np.array([q.x, q.y, q.z, q.w]))[:, 2]
        np.testing.assert_allclose(z, table_axis(a.theta, a.phi), atol=1e-9)
        # rotation vector theta p, p = [cos phi, sin phi, 0] (eq. 3.38)
        assert [g.rotation_vector.x, g.rotation_vector.y, g.rotation_vector.z] == pytest.approx(
            [a.theta * math.cos(a.phi), a.theta * math.sin(a.phi), 0.0], abs=1e-9)
        c = np.array([g.table_centre.x, g.table_centre.y, g.table_centre.z])
        np.testing.assert_allclose(c, PLATFORM.geometry.table_centre_height * z, atol=1e-9)
        assert all(0.0 < x < 1.0 for x in g.actuator_length)
        assert g.potential_energy != 0.0 and g.kinetic_energy >= 0.0
        assert all(math.isfinite(x) for x in list(g.pressure_a) + list(g.pressure_b)
                   + list(g.actuator_force) + [g.base_moment_z])
    # the load's weight shows in the load cells (holding the tilted table against gravity)
    forces = np.array([list(m.force) for m in rig.sensors['actuators/state']])
    assert np.all(np.isfinite(forces)) and np.max(np.abs(forces)) > 1.0


def test_duration_ends_the_run_after_its_last_set(node_factory, executor):
    rig = Rig(node_factory, executor, duration=0.1, period=0.01)
    rig.answer_until = 100
    assert rig.spin_until(lambda: rig.plant.finished, timeout=10.0)
    rig.spin_until(lambda: False, timeout=0.5)
    # sets 0..10 at the requested 10 ms period, then nothing more
    assert [stamp_s(m) for m in rig.truth] == pytest.approx([0.01 * k for k in range(11)], abs=1e-12)
    assert rig.plant.run.step == 10 and rig.plant.run.stats['missed'] == 0


def test_unanswered_set_0_is_offered_again_with_the_same_readings(node_factory, executor):
    # Start handshake: until the loop answers set 0, the plant re-publishes it (same stamp, same
    # noise draw), so which copy a subscriber takes does not change the run.
    rig = Rig(node_factory, executor, command_timeout=0.1, start_timeout=30.0)
    assert rig.spin_until(lambda: len(rig.sensors['imu/lower/data_raw']) >= 3, timeout=15.0)
    assert rig.plant.run.step == 0 and rig.plant.run.stats['missed'] == 0
    assert rig.plant.run.stats['start_retries'] >= 2
    copies = rig.sensors['imu/lower/data_raw'][:3]
    assert {stamp_s(m) for m in copies} == {0.0}
    for m in copies[1:]:
        assert m.linear_acceleration == copies[0].linear_acceleration
        assert m.angular_velocity == copies[0].angular_velocity
    # answering it starts the run
    rig.answer_until = 3
    rig.send(rig.truth[-1].header.stamp, 0)
    assert rig.spin_until(lambda: rig.plant.run.step >= 3)



def test_seal_limit_exceedance_is_an_error_on_diagnostics(node_factory, executor):
    """Full-stroke valve reversals with load 2: the rod side brakes the load far above 30 bar (app. B)."""
    rig = Rig(node_factory, executor, load='load2')
    rig.answer_until = 9
    rig.target = lambda k: (200 if k % 8 < 4 else -200) * VALVE.step_angle

    def seal_status():
        for d in reversed(rig.diag):
            for st in d.status:
                if st.name.endswith('actuator seals'):
                    return st
        return None

    assert rig.spin_until(lambda: len(rig.truth) >= 10)
    assert rig.spin_until(lambda: seal_status() is not None and seal_status().level == DiagnosticStatus.ERROR,
                          timeout=5.0)
    st = seal_status()
    values = {kv.key: kv.value for kv in st.values}
    assert st.message.startswith('seal limit 30 bar exceeded: ')
    peak = max(float(values[f'HA{i}_{c}_peak_bar']) for i in (1, 2) for c in 'AB')
    assert peak > 30.0
    # the peak is the integration steps' maximum: above every 50 Hz ground-truth sample
    sampled = max(max(*m.pressure_a, *m.pressure_b) for m in rig.truth) / 1e5
    assert peak >= sampled
    assert any(float(values[f'HA{i}_{c}_above_s']) > 0.0 for i in (1, 2) for c in 'AB')


def test_ground_truth_message_refilled_from_each_state():
    """The one serialised GroundTruth the plant refills carries each new state's values (the
    quaternion is the rotation's), nothing left over from the previous one."""
    plant = PlantModel(load_platform(), 'homokinetic', 'load1')
    build = GroundTruthMessages('base_link')
    for k in range(3):
        s = plant.advance(0.02, lambda t, k=k: np.full((2, np.size(t)), 0.1 * (k + 1)))
        g = deserialize_message(build(s, k, 5), GroundTruth)
        assert (g.header.stamp.sec, g.header.stamp.nanosec) == (k, 5) and g.header.frame_id == 'base_link'
        assert g.attitude.header.stamp.sec == k and g.attitude.source == g.attitude.SOURCE_GROUND_TRUTH
        q = g.attitude.orientation
        assert [q.x, q.y, q.z, q.w] == pytest.approx(quaternion_from_matrix(s.rotation).tolist(), abs=1e-15)
        assert (g.attitude.theta, g.attitude.phi, g.attitude.alpha, g.attitude.beta) == (
            s.theta, s.phi, s.alpha, s.beta)
        assert list(g.actuator_length) == s.lengths.tolist() and list(g.spool_angle) == s.spool.tolist()
        assert list(g.pressure_a) == s.pressure_a.tolist() and list(g.pressure_b) == s.pressure_b.tolist()
        assert (g.rotation_vector.x, g.rotation_vector.y) == tuple(s.q.tolist())
        assert g.table_centre.z == s.table_centre[2] and g.kinetic_energy == s.kinetic_energy
