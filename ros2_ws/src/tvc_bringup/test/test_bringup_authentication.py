"""The authenticated command chain (issue 12, item 4) against the DAQ emulator.

* The serial bridge over a real pseudo-terminal, activated by a stranger through
  its lifecycle services: the stranger's full-stroke commands (stamp copied from
  a sample, stamp "now", a forged tag, the controller's key) never reach the
  DAQ, the valves stay at the null; a genuine planner command does, its replay
  does not; every rejection is counted by reason on /diagnostics.
* The plant simulator refuses the same stranger's commands.
* The whole hardware graph (processes, keys made by ``keys create``): a
  stranger's commands, a spoofed attitude and replayed genuine messages are
  rejected and counted on /diagnostics while the chain keeps the valves where
  it puts them (null: no trajectory runs), and neither the recorded bag nor
  /parameter_events carries a byte of any key.
"""

from __future__ import annotations

import os
import stat
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from tvc_control.valve_planning import ValvePlanning
from tvc_interfaces.msg import Attitude, GroundTruth, ValveCommand, ValveDemand
from tvc_model.params import load_platform
from tvc_runtime.authentication import SENDERS, Rejection, key_path
from tvc_runtime.message_auth import MessageSigner
from tvc_testing.fixtures import ros_env, spin_for, spin_until

from tvc_bringup import keys
from tvc_bringup.ament import share_directory
from tvc_bringup.graph import hardware_graph, simulation_graph
from tvc_bringup.launcher import Graph, parse_launch_arguments
from tvc_daq_bridge.serial_node import SerialBridgeNode
from tvc_sim.daq_emulator import DaqEmulator
from tvc_sim.plant_node import PlantNode

PLATFORM = load_platform()
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
WALL = 45.0          # s: generous limit of each wait on a loaded machine


class _Log:
    def warn(self, *a, **k):
        pass


def _full_stroke(stamp) -> ValveCommand:
    """A valid command (the planner's own planning) driving both spools towards their stroke end."""
    planning = ValvePlanning(PLATFORM.valve, PLATFORM.daq.period, _Log())
    demand = ValveDemand(spool_angle=[PLATFORM.valve.stroke] * 2, output=[PLATFORM.valve.output_full_scale] * 2,
                         status=ValveDemand.STATUS_OK)
    demand.header.stamp = stamp
    cmd = planning.on_demand(demand)
    assert not cmd.null and abs(cmd.valves[0].target_angle) > 0.5 * PLATFORM.valve.stroke
    return cmd


def _signer(key_dir, sender, msg_type):
    return MessageSigner({'auth.key_dir': key_dir, 'auth.sender': sender}, msg_type)


def _values(statuses, name_part):
    for st in reversed(statuses):
        if name_part in st.name:
            return {kv.key: kv.value for kv in st.values}, st
    return None, None


@pytest.fixture
def key_dir(tmp_path):
    d = str(tmp_path / 'keys')
    assert keys.main(['create', d]) == 0
    return d


def test_keys_command_makes_private_keys_and_refuses_to_overwrite(tmp_path, capsys):
    d = tmp_path / 'k'
    assert keys.main(['create', str(d)]) == 0
    assert stat.S_IMODE(d.stat().st_mode) == 0o700
    assert all(stat.S_IMODE(key_path(d, s).stat().st_mode) == 0o600 for s in SENDERS)
    before = key_path(d, 'planner').read_text()
    assert keys.main(['create', str(d)]) == 1 and 'exists' in capsys.readouterr().err
    assert key_path(d, 'planner').read_text() == before
    assert keys.main(['check', str(d)]) == 0
    assert keys.main(['create', str(d), '--force']) == 0 and key_path(d, 'planner').read_text() != before
    os.chmod(key_path(d, 'controller'), 0o644)
    assert keys.main(['check', str(d)]) == 1 and 'controller' in capsys.readouterr().err


def test_authentication_is_on_in_the_hardware_graph_and_off_in_sim_by_default(tmp_path):
    hw = {n.name: n for n in hardware_graph(parse_launch_arguments(
        ['joint:=gimbaled', 'attitude_source:=encoders', f'key_dir:={tmp_path}'], 'hardware'), share_directory)}
    signing = {'encoders', 'controller', 'planner', 'daq_bridge'}
    assert {n for n, s in hw.items() if s.parameters.get('auth.key_dir') == str(tmp_path)} == signing
    assert hw['controller'].parameters['auth.accept'] == 'encoders'
    assert all(f'auth.key_dir:={tmp_path}' in ' '.join(hw[n].ros_arguments('tvc')) for n in signing)
    sim = simulation_graph(parse_launch_arguments([], 'sim'), share_directory)
    assert not any('auth.key_dir' in n.parameters for n in sim)
    on = {n.name: n for n in simulation_graph(parse_launch_arguments(['auth:=on', f'key_dir:={tmp_path}'], 'sim'),
                                              share_directory)}
    assert {n for n, s in on.items() if 'auth.key_dir' in s.parameters} == {'estimator', 'controller', 'planner',
                                                                            'plant'}
    assert on['controller'].parameters['auth.accept'] == 'estimator'
    off = hardware_graph(parse_launch_arguments(['auth:=off'], 'hardware'), share_directory)
    assert not any('auth.key_dir' in n.parameters for n in off)


def test_a_node_refuses_a_key_readable_by_others(key_dir, node_factory):
    os.chmod(key_path(key_dir, 'planner'), 0o640)
    with pytest.raises(ValueError, match='group or others'):
        node_factory(PlantNode, parameter_overrides=[Parameter('mode', value='realtime'),
                                                     Parameter('auth.key_dir', value=key_dir)])


@pytest.fixture
def bridge_rig(tmp_path, key_dir, node_factory):
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, seed=5)
    emu.start()
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('diagnostics_period', value=0.25),
        Parameter('auth.key_dir', value=key_dir)])
    stranger = node_factory('stranger')
    diag = []
    stranger.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diag.extend(m.status), RELIABLE)
    yield emu, bridge, stranger, diag
    bridge._stop_link()
    emu.stop()


def _transition(executor, node, transition_id):
    client = node.create_client(ChangeState, '/daq_bridge/change_state')
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(ChangeState.Request(transition=Transition(id=transition_id)))
    assert spin_until(executor, future.done, timeout=WALL) and future.result().success


def test_a_strangers_activation_and_commands_do_not_move_a_valve(bridge_rig, key_dir, executor):
    emu, bridge, stranger, diag = bridge_rig
    pub = stranger.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    samples = []
    stranger.create_subscription(Imu, 'imu/lower/data_raw', lambda m: samples.append(m.header.stamp),
                                 qos_profile_sensor_data)
    controller = _signer(key_dir, 'controller', ValveCommand)     # a genuine key, not the planner's
    _transition(executor, stranger, Transition.TRANSITION_CONFIGURE)
    _transition(executor, stranger, Transition.TRANSITION_ACTIVATE)
    assert spin_until(executor, lambda: len(samples) >= 3, timeout=WALL)
    sent = 0
    deadline = time.monotonic() + 1.5
    while time.monotonic() < deadline:                           # every sample answered, four ways
        stamp = samples[-1]
        copied, now = _full_stroke(stamp), _full_stroke(stranger.get_clock().now().to_msg())
        forged = _full_stroke(stamp)
        forged.auth.sender, forged.auth.counter = 'planner', time.time_ns() // 1000
        forged.auth.tag = list(range(16))
        wrong = _full_stroke(stamp)
        controller.sign(wrong)
        for m in (copied, now, forged, wrong):
            pub.publish(m)
            sent += 1
        # the next round once this one has reached the bridge (or after WALL): on a loaded machine
        # a burst that outruns the bridge loses commands from its reliable depth-10 queue
        spin_until(executor, lambda: bridge._auth.rejected >= sent, timeout=WALL)
        spin_for(executor, PLATFORM.daq.period)
    # (a command may still be lost on the way: count what came)
    spin_for(executor, 0.5)
    received = bridge._auth.rejected
    assert received >= sent // 2 and bridge.counters['commands_received'] == 0
    frames = [f for _, f in emu.received]          # since the port opened: the bridge's null only
    assert frames and all(f.null for f in frames), 'a stranger\'s command reached the DAQ'
    assert bridge.counters['commands_forwarded'] == 0 and bridge._auth.core.accepted == 0
    r = bridge._auth.core.rejected
    assert r[Rejection.UNSIGNED] > 0 and r[Rejection.BAD_TAG] > 0 and r[Rejection.WRONG_SENDER] > 0
    assert r[Rejection.UNSIGNED] + r[Rejection.BAD_TAG] + r[Rejection.WRONG_SENDER] == received

    def reported():
        values, _ = _values(diag, 'valves/command authentication')
        return values is not None and int(values['rejected']) == received

    assert spin_until(executor, reported, timeout=WALL)
    values, _ = _values(diag, 'valves/command authentication')
    assert [int(values[f'rejected.{k.value}']) for k in (Rejection.UNSIGNED, Rejection.BAD_TAG,
                                                          Rejection.WRONG_SENDER)] == \
        [r[Rejection.UNSIGNED], r[Rejection.BAD_TAG], r[Rejection.WRONG_SENDER]]
    assert any(s.level == s.WARN for s in diag if 'valves/command authentication' in s.name)

    # the planner's genuine commands, answering the samples, go through; one of them again does not
    planner = _signer(key_dir, 'planner', ValveCommand)
    answering, last = [True], []

    def answer(m):
        if answering[0]:
            cmd = _full_stroke(m.header.stamp)
            planner.sign(cmd)
            pub.publish(cmd)
            last[:] = [cmd]

    stranger.create_subscription(Imu, 'imu/lower/data_raw', answer, qos_profile_sensor_data)
    assert spin_until(executor, lambda: bridge.counters['commands_forwarded'] >= 3, timeout=WALL)
    assert spin_until(executor, lambda: any(not f.null for _, f in emu.received), timeout=WALL)
    answering[0] = False
    spin_for(executor, 0.2)
    forwarded, replayed = bridge.counters['commands_forwarded'], r[Rejection.REPLAYED]
    pub.publish(last[0])
    assert spin_until(executor, lambda: r[Rejection.REPLAYED] == replayed + 1, timeout=WALL)
    spin_for(executor, 0.1)
    assert bridge.counters['commands_forwarded'] == forwarded


def test_the_plant_refuses_a_strangers_commands_and_takes_the_planners(key_dir, node_factory, executor):
    plant = node_factory(PlantNode, parameter_overrides=[Parameter('mode', value='realtime'),
                                                         Parameter('auth.key_dir', value=key_dir)])
    stranger = node_factory('stranger')
    pub = stranger.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    spools, planner, genuine = [], _signer(key_dir, 'planner', ValveCommand), [False]

    def answer(m):                         # every set answered with a full-stroke command stamped with it
        cmd = _full_stroke(m.header.stamp)
        if genuine[0]:
            planner.sign(cmd)
        pub.publish(cmd)

    stranger.create_subscription(GroundTruth, 'sim/ground_truth', lambda m: (spools.append(max(
        abs(a) for a in m.spool_angle)), answer(m)), RELIABLE)
    assert spin_until(executor, lambda: plant._auth.rejected >= 25, timeout=WALL)
    assert max(spools) < 1e-3 and plant._auth.core.accepted == 0    # the spools rest at the null
    genuine[0] = True
    assert spin_until(executor, lambda: max(spools[-5:]) > 0.2 * PLATFORM.valve.stroke, timeout=WALL)
    assert plant._auth.core.accepted > 0


def _result(executor, future):
    assert spin_until(executor, future.done, timeout=WALL)
    return future.result()


def _ints(statuses, part, key):
    values, _ = _values(statuses, part)
    return int(values[key]) if values else 0


def test_hardware_graph_rejects_strangers_spoofs_and_replays_and_leaks_no_key(
        tmp_path, key_dir, ros_domain, node_factory, executor):
    link, bag = str(tmp_path / 'daq'), tmp_path / 'bag'
    platform = load_platform()
    emu = DaqEmulator(platform, 'gimbaled', link=link, seed=3)
    opts = parse_launch_arguments(['joint:=gimbaled', 'attitude_source:=encoders', f'port:={link}',
                                   f'key_dir:={key_dir}', 'record:=true', f'bag:={bag}'])
    graph = Graph(hardware_graph(opts, share_directory), opts.namespace, env=ros_env(ros_domain))
    secrets = [key_path(key_dir, s).read_text().strip() for s in SENDERS]
    secrets += [bytes.fromhex(k) for k in secrets]
    stranger = node_factory('stranger', namespace=opts.namespace)
    diag, events, genuine = [], [], {'attitude': [], 'command': []}
    stranger.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diag.extend(m.status), RELIABLE)
    stranger.create_subscription(ParameterEvent, '/parameter_events', events.append, RELIABLE)
    joints = []
    stranger.create_subscription(JointState, 'gimbal/joint_states', lambda m: joints.append(m.header.stamp),
                                 qos_profile_sensor_data)
    stranger.create_subscription(Attitude, 'attitude', genuine['attitude'].append, RELIABLE)
    stranger.create_subscription(ValveCommand, 'valves/command', lambda m: m.auth.sender == 'planner' and
                                 genuine['command'].append(m), RELIABLE)
    commands = stranger.create_publisher(ValveCommand, 'valves/command', RELIABLE)
    attitudes = stranger.create_publisher(Attitude, 'attitude', RELIABLE)
    try:
        emu.start()
        graph.start(only=[n.name for n in graph.nodes if n.name != 'trajectory'])
        assert spin_until(executor, lambda: len(emu.received) >= 25 and genuine['command'] and
                          genuine['attitude'], timeout=2 * WALL), \
            f'the authenticated chain did not come up (exit codes: { {n: p.poll() for n, p in graph.procs.items()} })'
        n0 = len(emu.received)
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            stamp = joints[-1]
            for cmd in (_full_stroke(stamp), _full_stroke(stranger.get_clock().now().to_msg()),
                        genuine['command'][0]):                    # copied stamp, stamp now, a replay
                commands.publish(cmd)
            spoof = Attitude(theta=0.3, alpha=0.3, beta=-0.2, source=Attitude.SOURCE_ENCODERS)
            spoof.header.stamp, spoof.header.frame_id = stamp, genuine['attitude'][0].header.frame_id
            spoof.orientation.w = 1.0
            attitudes.publish(spoof)
            attitudes.publish(genuine['attitude'][0])
            spin_for(executor, platform.daq.period)

        def counted():
            return all(_ints(diag, part, key) > 0 for part, key in (
                ('valves/command authentication', 'rejected.unsigned'),
                ('valves/command authentication', 'rejected.replayed'),
                ('attitude authentication', 'rejected.unsigned'),
                ('attitude authentication', 'rejected.replayed'),
                ('valves/command authentication', 'accepted'),      # the genuine chain goes on
                ('attitude authentication', 'accepted'),
                ('valves/demand authentication', 'accepted')))

        assert spin_until(executor, counted, timeout=WALL), [s for s in diag if 'authentication' in s.name][-3:]
        assert _ints(diag, 'valves/demand authentication', 'rejected') == 0   # nobody spoofed demands
        frames = [f for _, f in list(emu.received)[n0:]]
        assert len(frames) >= 25 and all(f.null for f in frames), 'a valve left the null the chain holds'
        assert all(p.poll() is None for p in graph.procs.values())
        assert not any(s.encode() in ' '.join(graph.command(n)).encode() for n in graph.nodes
                       for s in secrets[:4])
        for node in ('daq_bridge', 'planner', 'controller', 'encoders'):     # every parameter value, asked
            client = AsyncParameterClient(stranger, f'/{opts.namespace}/{node}')
            assert client.wait_for_services(timeout_sec=WALL)
            names = _result(executor, client.list_parameters()).result.names
            values = _result(executor, client.get_parameters(names)).values
            assert 'auth.key_dir' in names and not any(
                s in repr(values).encode() for s in (k if isinstance(k, bytes) else k.encode() for k in secrets))
    finally:
        try:
            graph.shutdown()
        finally:
            emu.stop()
    recorded = b''.join(p.read_bytes() for p in Path(bag).rglob('*') if p.is_file())
    assert len(recorded) > 10_000 and b'valves/command' in recorded
    for s in secrets:
        needle = s if isinstance(s, bytes) else s.encode()
        assert needle not in recorded, 'a key is in the bag'
        assert not any(needle in repr(e).encode() for e in events), 'a key is on /parameter_events'
