"""Every executable ends with status 0 and no traceback on the signals a terminal and ``ros2 launch`` send.

Ctrl-C in a terminal sends SIGINT to the whole foreground process group: ``ros2
launch`` and every node.  launch then shuts its processes down: SIGINT to each
one (ros2/launch ``ExecuteLocal._shutdown_process``; it does so after a Ctrl-C
when non-interactive, and a second Ctrl-C gives the same), SIGTERM after
``sigterm_timeout`` (5 s) and SIGKILL 5 s later.  So a node must survive a
second SIGINT arriving while it shuts down, and end before the SIGTERM.

* Each node executable, started on its own, gets two SIGINTs 30 ms apart (and
  once SIGTERM then SIGINT) while it runs, :data:`ROUNDS` times; all the
  executables of a round run side by side on one domain.
* The whole simulation and hardware graphs (the processes ``graph sim|hardware``
  starts, the nodes of the launch files): SIGINT to every process group, then
  SIGINT to each node again, as launch does.
* The two launchers, ``graph sim`` and ``composed``, get the same two SIGINTs
  in their process group (what a terminal's Ctrl-C, pressed twice, gives).
* The serial bridge taken through the lifecycle ``shutdown`` transition ends its
  process (status 0), after the null valve command reached the DAQ.

A process counts as running once its node is in the ROS graph (the signal then
reaches the runner's handler, :mod:`tvc_runtime.runner`); a signal during the
interpreter's imports, before any TVC code runs, is Python's default
KeyboardInterrupt and outside what is tested here.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState

from tvc_bringup.ament import find_executable, share_directory
from tvc_bringup.graph import NodeSpec, hardware_graph, simulation_graph
from tvc_bringup.launcher import GRACE_STOP, Graph, parse_launch_arguments
from tvc_runtime.authentication import create_keys
from tvc_testing.fixtures import ros_env, spin_until

# wall-clock (real-time) checks: one xdist worker runs them one after the other (make test)
pytestmark = pytest.mark.xdist_group('realtime')

ROUNDS = int(os.environ.get('TVC_SHUTDOWN_ROUNDS', '1'))   # the acceptance run: TVC_SHUTDOWN_ROUNDS=10
SECOND_SIGNAL = 0.03          # s between the group's SIGINT and launch's
START_WALL = 90.0             # s: generous limit for every node to come up on a loaded machine
EXIT_WALL = 4.5               # s: launch escalates to SIGTERM after 5 s
BAG = os.path.join(os.path.dirname(__file__), '..', '..', '..', '..', 'bags', 'circle_gimbaled')

#: executable -> (package, arguments, node name in the graph)
EXECUTABLES = {
    'plant': ('tvc_sim', ['--ros-args', '-p', 'mode:=realtime'], 'plant'),
    'trajectory': ('tvc_control', [], 'trajectory'),
    'controller': ('tvc_control', [], 'controller'),
    'planner': ('tvc_control', [], 'planner'),
    'complementary': ('tvc_estimation', [], 'estimator'),
    'encoders': ('tvc_estimation', [], 'encoders'),
    'serial': ('tvc_daq_bridge', ['--ros-args', '-p', 'port:={tmp}/no_daq'], 'daq_bridge'),
    'record': ('tvc_bags', ['-a', '-o', '{tmp}/bag{round}'], 'recorder'),
    'play': ('tvc_bags', [BAG, '--loop'], 'player'),
}


def _probe(domain: int):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('shutdown_probe', context=ctx)
    executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    return ctx, node, executor


def _wait_for_nodes(node, executor, names: set[str]) -> None:
    def up() -> bool:
        return names <= {n for n, _ in node.get_node_names_and_namespaces()}
    assert spin_until(executor, up, timeout=START_WALL), \
        f'not up: {names - {n for n, _ in node.get_node_names_and_namespaces()}}'


def _collect(proc: subprocess.Popen, sink: list[str]) -> threading.Thread:
    t = threading.Thread(target=lambda: sink.extend(proc.stdout), daemon=True)
    t.start()
    return t


def _signal_groups(procs, signals) -> None:
    for k, sig in enumerate(signals):
        if k:
            time.sleep(SECOND_SIGNAL)
        for p in procs:
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass


def _assert_clean(name: str, proc: subprocess.Popen, output: list[str], start: float,
                  wall: float = EXIT_WALL) -> None:
    try:
        proc.wait(timeout=max(wall - (time.monotonic() - start), 0.1))
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        pytest.fail(f'{name} still ran {wall} s after the signals')
    text = ''.join(output)
    assert proc.returncode == 0 and 'Traceback' not in text, f'{name}: exit {proc.returncode}\n{text[-3000:]}'


@pytest.mark.parametrize('signals', [(signal.SIGINT, signal.SIGINT)] * ROUNDS + [(signal.SIGTERM, signal.SIGINT)],
                         ids=[f'sigint-sigint-{k}' for k in range(ROUNDS)] + ['sigterm-sigint'])
def test_every_executable_ends_cleanly_on_a_repeated_signal(ros_domain, tmp_path, signals, processes):
    env = ros_env(ros_domain)
    ctx, probe, executor = _probe(ros_domain)
    procs, outputs, threads = {}, {}, []
    try:
        for exe, (pkg, args, _) in EXECUTABLES.items():
            args = [a.format(tmp=tmp_path, round=0) for a in args]
            procs[exe] = processes.popen([str(find_executable(pkg, exe)), *args], env=env,
                                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            outputs[exe] = []
            threads.append(_collect(procs[exe], outputs[exe]))
        _wait_for_nodes(probe, executor, {n for _, _, n in EXECUTABLES.values()})
        start = time.monotonic()
        _signal_groups(procs.values(), signals)
        for exe, proc in procs.items():
            _assert_clean(exe, proc, outputs[exe], start)
    finally:
        executor.shutdown()
        probe.destroy_node()
        ctx.try_shutdown()


def _hardware_port(processes, tmp_path, env):
    link = str(tmp_path / 'daq')
    emu = processes.popen([str(find_executable('tvc_sim', 'emulator')), '--link', link], env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert 'DAQ emulator on' in emu.stdout.readline()
    return emu, link


@pytest.mark.parametrize('kind', ['sim', 'hardware'])
def test_the_graph_ends_cleanly_under_launch_semantics(ros_domain, tmp_path, kind, processes):
    env = ros_env(ros_domain)
    extra, emu = [], None
    if kind == 'hardware':
        emu, link = _hardware_port(processes, tmp_path, env)
        create_keys(tmp_path / 'keys')                      # the hardware graph authenticates by default
        extra = [f'port:={link}', f'key_dir:={tmp_path / "keys"}']
    else:
        extra = ['mode:=realtime', 'duration:=0']
    opts = parse_launch_arguments([*extra, 'record:=true', f'bag:={tmp_path / "bag"}', 'namespace:=shut'])
    specs = (simulation_graph if kind == 'sim' else hardware_graph)(opts, share_directory)
    lines: list[str] = []
    graph = Graph(specs, opts.namespace, env=env, echo=lines.append)
    ctx, probe, executor = _probe(ros_domain)
    try:
        graph.start()
        names = {s.name for s in specs}
        _wait_for_nodes(probe, executor, names)
        start = time.monotonic()
        procs = [*graph.procs.values(), *([emu] if emu else [])]
        # the terminal's Ctrl-C reaches every process; then launch signals each node again
        _signal_groups(procs, (signal.SIGINT, signal.SIGINT))
        for name, proc in [*graph.procs.items(), *([('emulator', emu)] if emu else [])]:
            output = [line + '\n' for line in lines if line.startswith(f'[{name}]')]
            if proc is emu:
                output = list(emu.stdout)
            _assert_clean(name, proc, output, start)
        time.sleep(0.2)   # the output pumps
        text = '\n'.join(lines)
        assert 'Traceback' not in text, text[-3000:]
    finally:
        graph.shutdown()
        executor.shutdown()
        probe.destroy_node()
        ctx.try_shutdown()


def test_the_launchers_end_cleanly_on_a_repeated_signal(ros_domain, tmp_path, processes):
    env = ros_env(ros_domain)
    ctx, probe, executor = _probe(ros_domain)
    procs, outputs = {}, {}
    try:
        for exe in ('graph', 'composed'):
            args = (['sim'] if exe == 'graph' else []) + \
                ['mode:=realtime', 'duration:=0', f'namespace:={exe}', 'record:=true', f'bag:={tmp_path / exe}']
            procs[exe] = processes.popen([str(find_executable('tvc_bringup', exe)), *args], env=env,
                                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            outputs[exe] = []
            _collect(procs[exe], outputs[exe])

        def up() -> bool:
            seen = set(probe.get_node_names_and_namespaces())
            return {('plant', '/graph'), ('plant', '/composed'), ('recorder', '/graph'),
                    ('recorder', '/composed')} <= seen
        assert spin_until(executor, up, timeout=START_WALL), probe.get_node_names_and_namespaces()
        start = time.monotonic()
        _signal_groups(procs.values(), (signal.SIGINT, signal.SIGINT))
        for exe, proc in procs.items():
            # the launchers give their nodes up to GRACE_STOP s after the SIGTERM they send on a SIGINT
            _assert_clean(exe, proc, outputs[exe], start, wall=EXIT_WALL + GRACE_STOP)
            assert (tmp_path / exe / 'metadata.yaml').exists(), f'{exe}: the bag was not finalized'
    finally:
        executor.shutdown()
        probe.destroy_node()
        ctx.try_shutdown()


def test_the_lifecycle_shutdown_transition_ends_the_bridge_process(ros_domain, tmp_path, processes):
    env = ros_env(ros_domain)
    emu, link = _hardware_port(processes, tmp_path, env)
    bridge = processes.popen([str(find_executable('tvc_daq_bridge', 'serial')), '--ros-args', '-p', f'port:={link}'],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out: list[str] = []
    _collect(bridge, out)
    ctx, probe, executor = _probe(ros_domain)
    try:
        client = probe.create_client(ChangeState, '/daq_bridge/change_state')
        assert spin_until(executor, client.service_is_ready, timeout=START_WALL)
        future = client.call_async(ChangeState.Request(transition=Transition(id=Transition.TRANSITION_ACTIVE_SHUTDOWN)))
        # The reply is the bridge's last message (it serves 1 s more for it), but a reply sent before
        # the service's reply writer matched this client's reader is lost (DDS discovery, seen on a
        # loaded machine): the process ending is the transition's outcome, a reply must be a success.
        assert spin_until(executor, lambda: future.done() or bridge.poll() is not None, timeout=30.0)
        spin_until(executor, future.done, timeout=2.0)      # a reply comes within the bridge's 1 s drain
        assert not future.done() or future.result().success
        bridge.wait(timeout=10.0)
        assert bridge.returncode == 0 and 'Traceback' not in ''.join(out), ''.join(out)[-3000:]
        emu.send_signal(signal.SIGINT)
        report = emu.communicate(timeout=10.0)[0]
        # the emulator counts the valve frames it got; the bridge's last one is the null
        assert ' null' in report and 'Traceback' not in report, report
        nulls = int(report.split(' null')[0].rsplit('(', 1)[1])
        assert nulls >= 2, report       # one when the port opened, one at the shutdown (no planner runs)
    finally:
        executor.shutdown()
        probe.destroy_node()
        ctx.try_shutdown()


if __name__ == '__main__':
    sys.exit(pytest.main([__file__, '-q']))


@pytest.mark.parametrize('after', [0.05, 0.3])
def test_a_node_stopped_while_it_still_starts_ends_without_a_traceback(ros_domain, after):
    # the launchers' stop comes while the child is still importing its modules (Python raises a
    # KeyboardInterrupt there on SIGINT, wherever the import is): it must end quietly
    lines: list[str] = []
    graph = Graph([NodeSpec('tvc_viz', 'markers', 'rig_markers')], 'early', env=ros_env(ros_domain),
                  echo=lines.append)
    graph.start()
    time.sleep(after)
    start = time.monotonic()
    graph.shutdown()
    assert graph.procs['rig_markers'].poll() is not None and time.monotonic() - start < GRACE_STOP
    text = '\n'.join(lines)
    assert 'Traceback' not in text and 'KeyboardInterrupt' not in text, text
