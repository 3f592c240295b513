"""The bridge node against the DAQ emulator over a real pseudo-terminal."""

import math
import select
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import Imu, JointState
from tvc_interfaces.msg import ActuatorState, ValveCommand
from tvc_model.params import load_platform
from tvc_model.stepper import StepperPlanner
from tvc_testing.fixtures import ros_env, spin_until

from tvc_daq_bridge import protocol as p
from tvc_sim.daq_emulator import DaqEmulator
from tvc_daq_bridge.serial_node import STAMP_MEMORY, SerialBridgeNode

# wall-clock (real-time) checks: one xdist worker runs them one after the other (make test)
pytestmark = pytest.mark.xdist_group('realtime')

PLATFORM = load_platform()
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def rig(tmp_path, node_factory, executor):
    """An emulator on a pty behind a symlink, the bridge node on it, and a probe node."""
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, seed=7)
    emu.start()
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('diagnostics_period', value=0.2),
        Parameter('reconnect_backoff_max', value=0.2)])
    probe = node_factory('probe')
    got = {k: [] for k in ('lower', 'upper', 'joints', 'actuators', 'diag')}
    probe.create_subscription(Imu, 'imu/lower/data_raw', got['lower'].append, qos_profile_sensor_data)
    probe.create_subscription(Imu, 'imu/upper/data_raw', got['upper'].append, qos_profile_sensor_data)
    probe.create_subscription(JointState, 'gimbal/joint_states', got['joints'].append,
                              qos_profile_sensor_data)
    probe.create_subscription(ActuatorState, 'actuators/state', got['actuators'].append,
                              qos_profile_sensor_data)
    probe.create_subscription(DiagnosticArray, '/diagnostics', got['diag'].append, RELIABLE)
    cmd_pub = probe.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    yield emu, bridge, probe, got, cmd_pub
    if bridge._link is not None:
        bridge._stop_link()
    emu.stop()


def fresh_sample(executor, got, cmd_pub):
    """Wait until the command publisher is matched, then return a sample set just received."""
    assert spin_until(executor, lambda: cmd_pub.get_subscription_count() >= 1, timeout=10.0)
    n = len(got['lower'])
    assert spin_until(executor, lambda: len(got['lower']) > n, timeout=5.0)
    return got['lower'][-1]


def activate(bridge):
    assert bridge.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert bridge.trigger_activate() == TransitionCallbackReturn.SUCCESS


def stamp_ns(msg) -> int:
    return Time.from_msg(msg.header.stamp).nanoseconds


def command(stamp, motions, null=False) -> ValveCommand:
    c = ValveCommand()
    c.header.stamp = stamp
    c.null = null
    for slot, m in zip(c.valves, motions):
        slot.start_angle, slot.start_velocity, slot.target_angle = (
            m.start_angle, m.start_velocity, m.target_angle)
        slot.durations = [float(x) for x in m.durations]
        slot.accelerations = [float(x) for x in m.accelerations]
    return c


def test_lifecycle_topics_and_stamps(rig, executor):
    emu, bridge, probe, got, _ = rig
    assert bridge.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert not bridge._link.connected                       # the port opens on activate
    assert bridge.trigger_activate() == TransitionCallbackReturn.SUCCESS
    assert bridge._link.connected
    assert spin_until(executor, lambda: len(got['joints']) >= 25 and len(got['actuators']) >= 25
                      and len(got['upper']) >= 25, timeout=10.0)
    now = bridge.get_clock().now().nanoseconds
    lower = got['lower']
    stamps = np.array([stamp_ns(m) for m in lower])
    assert np.all(np.diff(stamps) > 0)
    # one stamp per DAQ sample set, 20 ms apart to within the latency jitter of the estimate
    assert np.median(np.diff(stamps)) == pytest.approx(20e6, abs=0.5e6)
    assert 0 < now - stamps[-1] < 2e9                       # sampled before it was received
    common = {stamp_ns(m) for m in got['joints']} & {stamp_ns(m) for m in got['actuators']} & set(stamps)
    assert len(common) >= 20                                # every topic of a set carries its stamp
    m = lower[-1]
    assert m.header.frame_id == 'imu_lower_link' and got['upper'][-1].header.frame_id == 'imu_upper_link'
    assert m.orientation_covariance[0] == -1.0 and m.linear_acceleration_covariance[0] > 0.0
    assert m.linear_acceleration.z == pytest.approx(9.81, abs=1.0)       # at rest, vertical (eq. 5.1)
    assert list(got['joints'][-1].name) == ['gimbal_alpha_joint', 'gimbal_beta_joint']
    assert list(got['joints'][-1].position) == [0.0, 0.0]
    a = got['actuators'][-1]
    assert a.supply_pressure == pytest.approx(PLATFORM.hydraulics.supply_pressure, rel=0.01)
    assert all(math.isnan(x) for x in a.spool_angle) and a.header.frame_id == 'base_link'
    # the first thing the DAQ heard was a null command
    assert emu.received and emu.received[0][1].null
    assert bridge.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    assert not bridge._link.connected
    assert spin_until(executor, lambda: len(emu.received) >= 2 and emu.received[-1][1].null)
    assert bridge.trigger_cleanup() == TransitionCallbackReturn.SUCCESS


def test_command_reaches_the_daq_and_moves_the_spool(tmp_path, node_factory, executor):
    """Stepped emulator: each command is on the wire before the DAQ period that executes it.

    The emulator runs its periods when the test says, but the bridge ages commands on the wall
    clock: a loaded host may take longer than a period between the sample and its command (all in
    this process), so the age limit is the parameter's maximum, and the stale command is older still.
    """
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, seed=3)
    emu.open()                                               # no thread: the test runs the periods
    max_age = 1.0                                            # s: max_command_age's upper bound
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[   # no watchdog null between steps
        Parameter('port', value=link), Parameter('command_watchdog_periods', value=50),
        Parameter('max_command_age', value=max_age)])
    probe = node_factory('probe')
    got = []
    probe.create_subscription(Imu, 'imu/lower/data_raw', got.append, qos_profile_sensor_data)
    cmd_pub = probe.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    activate(bridge)
    wall0 = time.monotonic()

    def latest_sample():
        """Run the DAQ up to wall time (its clock stays real-time), return the last set as received."""
        emu.tick()
        while emu.t < time.monotonic() - wall0:
            emu.tick()
        seq = emu._k % p.SEQ_MODULO

        def arrived():
            with bridge._lock:
                return bool(got) and bridge._stamps.get(stamp_ns(got[-1]), (-1,))[0] == seq
        assert spin_until(executor, arrived, timeout=10.0)
        return got[-1]

    def deliver(msg) -> None:
        """Publish, wait until the bridge wrote the frame and the DAQ can read it, run one period."""
        sent, stale = bridge._link.stats.sent, bridge.counters['commands_stale']
        cmd_pub.publish(msg)
        assert spin_until(executor, lambda: bridge._link.stats.sent > sent
                          or bridge.counters['commands_stale'] > stale, timeout=10.0)
        age = (bridge.get_clock().now().nanoseconds - stamp_ns(msg)) * 1e-9
        print(f'command written {age * 1e3:.1f} ms after the stamp of the sample it answers')
        assert bridge.counters['commands_stale'] == stale, f'{age:.3f} s from the sample to its command'
        assert select.select([emu.port], [], [], 5.0)[0]
        emu.tick()

    try:
        assert spin_until(executor, lambda: cmd_pub.get_subscription_count() >= 1, timeout=10.0)
        sample = latest_sample()
        planners = [StepperPlanner(PLATFORM.valve) for _ in range(2)]
        t = stamp_ns(sample) * 1e-9
        motions = [pl.plan(t, x) for pl, x in zip(planners, (0.05, -0.05))]
        deliver(command(sample.header.stamp, motions))
        assert emu.stats.commands == 1 and emu.stats.stale_commands == 0
        frame = emu.received[-1][1]
        assert frame.flags & p.FLAG_REPLY_VALID and not frame.null
        with bridge._lock:
            answered = bridge._stamps[stamp_ns(sample)]
        assert (frame.reply_seq, frame.t_start_us) == answered    # it answers that very sample set
        step = PLATFORM.valve.step_angle
        assert [v.target for v in frame.valves] == [round(0.05 / step), round(-0.05 / step)]
        # executed over that period: 0.05 rad takes 2 sqrt(0.05 / 1613) = 11 ms
        np.testing.assert_allclose([v.state(emu.t)[0] for v in emu.valves.spools], [0.05, -0.05], atol=step)
        assert bridge.counters['commands_forwarded'] == 1
        # a command older than the limit is dropped, never sent
        sent = bridge._link.stats.sent
        old = Time(nanoseconds=stamp_ns(sample) - int(2 * max_age * 1e9)).to_msg()
        cmd_pub.publish(command(old, motions))
        assert spin_until(executor, lambda: bridge.counters['commands_stale'] == 1)
        assert bridge._link.stats.sent == sent
        # an invalid command is rejected: the DAQ gets the null instead
        bad = command(latest_sample().header.stamp, motions)
        bad.valves[0].accelerations = [math.nan] * len(bad.valves[0].accelerations)
        received = len(emu.received)
        deliver(bad)
        assert bridge.counters['commands_rejected'] == 1 and emu.stats.commands == 1
        # the null in its place (and any null of the bridge's watchdog, should the host stall 1 s)
        assert all(f.null for _, f in list(emu.received)[received:]) and len(emu.received) > received
        # bytes that are no ValveCommand (any writer may publish them) are counted, never a command
        commands = bridge.counters['commands_received']
        cmd_pub.publish(b'\x00\x01\x00\x00' + b'\xff' * 20)
        assert spin_until(executor, lambda: bridge._commands.malformed == 1)
        assert bridge.counters['commands_received'] == commands
        assert {kv.key: kv.value for kv in bridge.diagnostics().values}['commands_malformed'] == '1'
        bridge._stop_link()
    finally:
        emu.port.close()
        emu.port.remove_link()


def test_disconnect_reconnect_sends_null_first_and_never_replays(rig, executor):
    emu, bridge, probe, got, cmd_pub = rig
    activate(bridge)
    fresh_sample(executor, got, cmd_pub)
    emu.request_disconnect(reconnect_after=0.5)
    assert spin_until(executor, lambda: not bridge._link.connected, timeout=5.0)
    # a command published while the port is away is dropped, not kept for later
    last = got['lower'][-1]
    cmd_pub.publish(command(last.header.stamp, [StepperPlanner(PLATFORM.valve).plan(0.0, 0.1)] * 2))
    assert spin_until(executor, lambda: bridge.counters['commands_disconnected'] >= 1
                      or bridge.counters['commands_stale'] >= 1)
    n = len(got['lower'])
    assert spin_until(executor, lambda: bridge._link.connected and len(got['lower']) > n + 5,
                      timeout=10.0)
    def second() -> list:
        """Valve frames the emulator read on the second connection (at its periods: a starved
        emulator thread reads the bridge's first frame some periods after the bridge wrote it)."""
        with emu._lock:
            return [f for conn, f in emu.received if conn == 2]
    assert spin_until(executor, lambda: second(), timeout=5.0)
    assert all(f.null for f in second())                     # the null first, nothing replayed
    assert bridge._link.stats.opens == 2 and bridge._link.stats.disconnects == 1
    stamps = [stamp_ns(m) for m in got['lower']]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))   # monotonic across the reconnection
    assert spin_until(executor, lambda: any(_diag(d).get('reconnects') == '1' for d in got['diag']))
    d = _diag(got['diag'][-1])
    for key in ('frame_rate_hz', 'crc_errors', 'resyncs', 'seq_gaps', 'latency_p50_us',
                'latency_p99_us', 'connected'):
        assert key in d


def _diag(arr: DiagnosticArray) -> dict:
    return {kv.key: kv.value for kv in arr.status[0].values}


def test_corrupted_stream_is_resynchronised(tmp_path, node_factory, executor):
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, corrupt_probability=0.003, drop_probability=0.05, seed=11)
    emu.start()
    try:
        bridge = node_factory(SerialBridgeNode, parameter_overrides=[Parameter('port', value=link)])
        activate(bridge)
        assert spin_until(executor, lambda: bridge.decoder.stats.frames >= 100, timeout=15.0)
        bridge._stop_link()
        st = bridge.decoder.stats
        assert st.crc_errors + st.framing_errors + st.format_errors > 0 and st.resyncs > 0
        assert st.seq_gaps > 0
        # every frame the emulator wrote intact came through: a corrupted one costs only itself
        with bridge._lock:
            received = {seq for seq, _ in bridge._stamps.values()}
        # the emulator's thread records a frame as intact just after writing it: a starved thread may
        # not have recorded the last one the bridge already read
        def recorded() -> bool:
            with emu._lock:
                return max(received) in emu.written_intact
        deadline = time.monotonic() + 5.0
        while not recorded() and time.monotonic() < deadline:
            time.sleep(0.01)
        with emu._lock:
            intact = {s for s in emu.written_intact if min(received) <= s <= max(received)}
        assert len(received) == STAMP_MEMORY and received == intact
    finally:
        emu.stop()


def test_missing_port_then_appearing(tmp_path, node_factory, executor):
    link = str(tmp_path / 'daq')
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('reconnect_backoff_max', value=0.1)])
    activate(bridge)                                        # activation succeeds; the link retries
    assert not bridge._link.connected
    emu = DaqEmulator(PLATFORM, link=link)
    emu.start()
    try:
        assert spin_until(executor, lambda: bridge.decoder.stats.frames >= 3, timeout=10.0)
        assert bridge._link.stats.open_failures >= 1
        assert emu.received[0][1].null
        bridge._stop_link()
    finally:
        emu.stop()


def test_bad_parameters_fail_configuration(node_factory):
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('calibration.encoder_sign', value=[1, 3])])
    assert bridge.trigger_configure() == TransitionCallbackReturn.FAILURE
    assert 'encoder_sign' in bridge.configure_error


def test_entry_point_streams_and_nulls_the_valves_on_sigint(tmp_path, ros_domain, processes):
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link)
    emu.start()
    try:
        proc = processes.popen([sys.executable, '-m', 'tvc_daq_bridge.serial_node', '--ros-args',
                                '-p', f'port:={link}'], env=ros_env(ros_domain),
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 15.0
        while not emu.received and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=15)
        assert proc.returncode == 0, out
        deadline = time.monotonic() + 2.0
        while len(emu.received) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        frames = [f for _, f in emu.received]
        assert len(frames) >= 2 and frames[0].null and frames[-1].null   # null on open and on exit
    finally:
        emu.stop()


def test_entry_point_exits_2_on_bad_parameters(ros_domain, processes):
    proc = processes.run([sys.executable, '-m', 'tvc_daq_bridge.serial_node', '--ros-args',
                          '-p', 'baud:=5'], env=ros_env(ros_domain), capture_output=True, text=True,
                         timeout=30)
    assert proc.returncode == 2 and 'baud' in proc.stderr


def test_stamps_continue_across_the_daq_clock_wrap(tmp_path, node_factory, executor):
    link = str(tmp_path / 'daq')
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('reconnect_backoff_max', value=0.05)])
    probe = node_factory('probe')
    got = []
    probe.create_subscription(Imu, 'imu/lower/data_raw', got.append, qos_profile_sensor_data)
    activate(bridge)                                        # waits for the port
    emu = DaqEmulator(PLATFORM, link=link, clock_start_us=(1 << 32) - 600_000)   # wraps at frame 30
    emu.start()
    try:
        assert spin_until(executor, lambda: bridge.decoder.stats.frames >= 55 and len(got) >= 40,
                          timeout=15.0)
        bridge._stop_link()
        with bridge._lock:
            t_us = [t for _, t in bridge._stamps.values()]
        assert any(b < a for a, b in zip(t_us, t_us[1:]))  # the DAQ clock wrapped meanwhile
        stamps = np.array([stamp_ns(m) for m in got])
        assert np.all(np.diff(stamps) > 0)
        # no jump of 71.6 min at the wrap: every step one period, or a whole number of periods where
        # a loaded host lost a best-effort sample; the first samples, read in a burst by a starved
        # bridge, are left out while its clock mapping settles (they are only kept monotonic)
        steps = np.diff(stamps[5:])
        periods = np.round(steps / 20e6)
        assert np.all(periods >= 1) and np.all(np.abs(steps - 20e6 * periods) < 15e6), steps
        assert periods.sum() <= 2 * len(steps), steps                 # most samples arrived
        assert bridge.clock.resets == 0
    finally:
        emu.stop()


class _SteppedClock:
    """The node's clock as NTP steps it: ``now()`` of the real one plus ``step[0]`` ns."""

    def __init__(self, clock, step):
        self._clock, self._step = clock, step

    def now(self) -> Time:
        return Time(nanoseconds=self._clock.now().nanoseconds + self._step[0], clock_type=self._clock.clock_type)


def test_stamps_follow_a_step_of_the_node_clock(tmp_path, node_factory, executor):
    # NTP may step the system time under a running bridge.  Here the clock the node reads steps
    # STEP forward (use_sim_time is refused on the bridge): the stamps must follow it at once, and
    # a command answering a fresh sample must not look STEP old (mapped on the node clock, the
    # offset could rise by drift_ppm only).  What a loaded host adds -- the delivery of the samples
    # and of the command -- is measured before the step (the ages of ten samples) and bounded by
    # half the step after it; the bridge drops commands older than half the step, not one period,
    # for the same reason.  A 2 s step: beside two busy loops and the rest of the suite, deliveries
    # of 0.25 s were seen.
    step_ns = 2_000_000_000
    half = step_ns * 1e-9 / 2
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, seed=5)
    emu.start()
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('max_command_age', value=half)])
    step = [0]
    stepped = _SteppedClock(bridge.get_clock(), step)
    bridge.get_clock = lambda: stepped
    probe = node_factory('probe')
    got = []
    probe.create_subscription(Imu, 'imu/lower/data_raw', got.append, qos_profile_sensor_data)
    cmd_pub = probe.create_publisher(ValveCommand, 'valves/command', RELIABLE)

    def age_of_last_sample() -> float:
        n = len(got)
        assert spin_until(executor, lambda: len(got) > n, timeout=5.0)
        return (bridge.get_clock().now().nanoseconds - stamp_ns(got[-1])) * 1e-9

    try:
        activate(bridge)
        assert spin_until(executor, lambda: len(got) >= 25, timeout=10.0)
        before = [age_of_last_sample() for _ in range(10)]
        delivery = float(np.median(before))       # what this host adds (tens of ms when loaded)
        assert all(-half < a < half for a in before), before
        step[0] = step_ns
        last_before_step = stepped.now().nanoseconds - step_ns    # the step's instant on the old timeline
        # a sample stamped before the step and still on its way (a loaded host was seen to hold one
        # for 2.3 s) is no age after it; one stamped after it, on either timeline, is
        assert spin_until(executor, lambda: stamp_ns(got[-1]) > last_before_step, timeout=10.0)
        ages = [age_of_last_sample() for _ in range(10)]
        print(f'sample ages before the step {np.round(before, 4)}, after {np.round(ages, 4)} s')
        # without the fix every age is STEP larger: 0.5 s
        assert all(abs(a - delivery) < half for a in ages), (before, ages)
        assert spin_until(executor, lambda: cmd_pub.get_subscription_count() >= 1, timeout=10.0)
        cmd_pub.publish(command(got[-1].header.stamp, [], null=True))
        assert spin_until(executor, lambda: bridge.counters['commands_null'] >= 1, timeout=5.0)
        assert bridge.counters['commands_stale'] == 0
        bridge._stop_link()
    finally:
        emu.stop()
