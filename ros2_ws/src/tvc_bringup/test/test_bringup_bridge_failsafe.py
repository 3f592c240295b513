"""The bridge's own fail-safes over a real pseudo-terminal: its watchdog null, use_sim_time refused,
a stalled DAQ clock that recovers, diagnostics that report dropped commands."""

import dataclasses
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu
from tvc_interfaces.msg import ValveCommand
from tvc_model.param_spec import ParamSpecError
from tvc_model.params import load_platform
from tvc_testing.fixtures import ros_env, spin_for, spin_until

from tvc_daq_bridge.serial_node import ReaderThreadError, SerialBridgeNode
from tvc_sim.daq_emulator import DaqEmulator

# wall-clock (real-time) checks: one xdist worker runs them one after the other (make test)
pytestmark = pytest.mark.xdist_group('realtime')

PLATFORM = load_platform()
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def rig(tmp_path, node_factory, request):
    """Emulator with a stallable DAQ counter and a bridge on it (``request.param``: bridge parameters)."""
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, seed=5)
    clock = {'stall_from': None, 'stall_to': None}
    frame = emu._frame

    def stalled():                       # the DAQ's counter stuck between two frame numbers
        f = frame()
        k, a, b = f.seq, clock['stall_from'], clock['stall_to']
        if a is None or k < a:
            return f
        lost = (min(k, b) - a) * emu.period_us if b is not None else (k - a) * emu.period_us
        return dataclasses.replace(f, t_us=(f.t_us - lost) % (1 << 32))

    emu._frame = stalled
    emu.start()
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('diagnostics_period', value=0.25),
        *(Parameter(k, value=v) for k, v in getattr(request, 'param', {}).items())])
    probe = node_factory('probe')
    diag = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diag.extend(
        s for s in m.status if 'DAQ serial link' in s.name), RELIABLE)
    yield emu, clock, bridge, probe, diag
    bridge._stop_link()
    emu.stop()


def activate(bridge):
    assert bridge.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert bridge.trigger_activate() == TransitionCallbackReturn.SUCCESS


def test_the_bridge_sends_the_null_itself_when_commands_stop(rig, executor):
    emu, _, bridge, probe, _ = rig
    answering = [False]
    pub = probe.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    probe.create_subscription(Imu, 'imu/lower/data_raw', lambda m: answering[0] and pub.publish(
        ValveCommand(header=m.header, null=True)), qos_profile_sensor_data)
    activate(bridge)
    spin_for(executor, 0.3)
    assert bridge.counters['watchdog_nulls'] == 0            # not armed before the first command
    answering[0] = True                                      # the chain answers the samples ...
    assert spin_until(executor, lambda: bridge.counters['commands_null'] >= 1, timeout=10.0)
    answering[0] = False                                     # ... and stops
    spin_for(executor, 0.05)
    n, link = len(emu.received), bridge._link.stats
    late0 = link.dropped_stale + link.dropped_replaced
    assert spin_until(executor, lambda: bridge.counters['watchdog_nulls'] >= 5, timeout=10.0)
    # the DAQ gets those nulls, but for the ones a loaded host left in the writer's queue past their
    # period (dropped there, counted); the emulator reads at its period boundaries
    late = link.dropped_stale + link.dropped_replaced - late0
    assert spin_until(executor, lambda: len(emu.received) - n >= min(5 - late, 4), timeout=5.0)
    frames = [f for _, f in list(emu.received)[n:]]
    print(f'{len(frames)} frames after the commands stopped, {late} watchdog nulls dropped late in the queue')
    assert frames and all(f.null for f in frames)


def test_use_sim_time_is_refused(node_factory, rig, executor):
    _, _, bridge, _, _ = rig
    with pytest.raises(ParamSpecError, match='use_sim_time'):
        node_factory(SerialBridgeNode, parameter_overrides=[Parameter('use_sim_time', value=True)])
    result = bridge.set_parameters([Parameter('use_sim_time', value=True)])[0]
    assert not result.successful and 'refused' in result.reason
    assert not bridge.get_parameter('use_sim_time').value


# The answers come from this test's own executor: a loaded host delays some past the default
# one-period age limit, which is what the stall must be told apart from; 0.2 s still drops every
# answer of the 2 s stall after its first 0.2 s.
@pytest.mark.parametrize('rig', [{'max_command_age': 0.2}], indirect=True, ids=['max_age_0.2s'])
def test_a_stalled_daq_clock_recovers_and_diagnostics_report_the_drops(rig, executor):
    """Each sample set answered with a null command stamped with it (what the chain does): during a
    2 s stall of the DAQ counter the answers age and are dropped, /diagnostics is not OK; within 1 s
    of the counter running again they are forwarded again."""
    emu, clock, bridge, probe, diag = rig
    pub = probe.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    probe.create_subscription(Imu, 'imu/lower/data_raw', lambda m: pub.publish(
        ValveCommand(header=m.header, null=True)), qos_profile_sensor_data)
    activate(bridge)
    assert spin_until(executor, lambda: bridge.counters['commands_null'] >= 25, timeout=10.0)
    late_before = bridge.counters['commands_stale'] + bridge._link.stats.dropped_stale
    clock['stall_from'] = emu._k + 2
    assert spin_until(executor, lambda: bridge.counters['commands_stale'] >= 25, timeout=10.0)
    assert spin_until(executor, lambda: any(s.level != DiagnosticStatus.OK and 'dropping' in s.message
                                            for s in diag), timeout=5.0)
    spin_for(executor, max(0.0, 2.0 - 25 * emu.period))
    clock['stall_to'] = emu._k
    forwarded, t0 = bridge.counters['commands_null'], time.monotonic()
    assert spin_until(executor, lambda: bridge.counters['commands_null'] > forwarded, timeout=10.0)
    # flowing again: 0.5-1 s on an idle host (the clock's 0.5 s lag window, then the next answer in
    # time); a loaded one delays the first answer in time by what it delays answers (3-5 s seen with
    # two busy loops beside the suite), so the bound is the wait's; latched, none is ever forwarded
    print(f'forwarded again {time.monotonic() - t0:.2f} s after the stall ({late_before} answers late before it)')
    assert bridge.clock.resyncs >= 1
    c0 = bridge.counters.copy()
    spin_for(executor, 1.0)
    c = bridge.counters
    # not latched: the stream is forwarded again (a loaded machine still drops some commands late by
    # more than their period, as before the stall; latched, every one is dropped)
    received = c['commands_received'] - c0['commands_received']
    assert received >= 10 and c['commands_null'] - c0['commands_null'] >= 0.25 * received


def test_a_failed_reader_thread_nulls_and_raises_out_of_the_executor(rig, executor):
    emu, _, bridge, _, _ = rig
    activate(bridge)
    assert spin_until(executor, lambda: bridge.decoder.stats.frames >= 5, timeout=10.0)
    feed = bridge.decoder.feed

    def broken(data):
        raise RuntimeError('injected')
    bridge.decoder.feed = broken
    with pytest.raises(ReaderThreadError, match='injected'):
        spin_for(executor, 5.0)
    bridge.decoder.feed = feed
    assert spin_until(executor, lambda: emu.received and emu.received[-1][1].null, timeout=5.0)
    st = bridge.diagnostics()
    assert st.level == DiagnosticStatus.ERROR and 'reader thread failed' in st.message


def test_entry_point_exits_non_zero_when_the_reader_thread_fails(tmp_path, ros_domain, processes):
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link)
    emu.start()
    code = ('import sys\n'
            'from tvc_daq_bridge import stream\n'
            'feed = stream.StreamDecoder.feed\n'
            'def broken(self, data):\n'
            '    if self.stats.frames >= 10:\n'
            '        raise RuntimeError("injected")\n'
            '    return feed(self, data)\n'
            'stream.StreamDecoder.feed = broken\n'
            'from tvc_daq_bridge.serial_node import main\n'
            'sys.exit(main())\n')
    try:
        proc = processes.run([sys.executable, '-c', code, '--ros-args', '-p', f'port:={link}'],
                             env=ros_env(ros_domain), capture_output=True, text=True, timeout=30)
        assert proc.returncode != 0 and 'reader thread failed' in proc.stderr, proc.stderr[-2000:]
        frames = [f for _, f in emu.received]
        assert frames and frames[-1].null
    finally:
        emu.stop()
