"""The shared node main(): exit status 2 on invalid parameters, 0 on SIGINT/SIGTERM, in a process of its own."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt32

from tvc_runtime import callback_stats
from tvc_runtime.cpu_latency import DEVICE
from tvc_runtime.runner import wait_acknowledged
from tvc_testing.fixtures import ros_env, spin_until

NODE = '''
import sys
from rclpy.node import Node
from tvc_runtime.runner import run

class Probe(Node):
    def __init__(self):
        super().__init__('probe')
        if self.declare_parameter('gain', 1.0).value < 0:
            raise ValueError('gain must be >= 0')
        print('spinning', flush=True)

sys.exit(run(Probe, 'probe'))
'''


def _start(processes, ros_domain, *ros_args):
    return processes.popen([sys.executable, '-c', NODE, '--ros-args', *ros_args], env=ros_env(ros_domain),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_invalid_parameters_exit_2_with_the_reason(ros_domain, processes):
    proc = _start(processes, ros_domain, '-p', 'gain:=-1.0')
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and 'probe: invalid parameters: gain must be >= 0' in err, (out, err)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_node_cleanly(ros_domain, sig, processes):
    proc = _start(processes, ros_domain)
    assert proc.stdout.readline().strip() == 'spinning'
    time.sleep(0.2)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err


FINISHING = '''
import sys
from rclpy.node import Node
from tvc_runtime.runner import run

class Probe(Node):
    def __init__(self):
        super().__init__('probe')
        self.ticks = 0
        self.create_timer(0.01, self.tick)
        print('spinning', flush=True)

    def tick(self):
        self.ticks += 1

def finish(node, drain):
    drain(0.1)
    print(f'finished after {node.ticks} ticks', flush=True)

sys.exit(run(Probe, 'probe', done=lambda node: node.ticks >= int(sys.argv[1]), finish=finish))
'''


def test_a_second_sigint_during_shutdown_changes_nothing(ros_domain, processes):
    # what Ctrl-C under ros2 launch gives: the terminal's SIGINT, then launch's, 30 ms apart
    # (ten processes side by side, each signalled once they spin)
    procs = [_start(processes, ros_domain, '-r', f'__node:=probe{k}') for k in range(10)]
    for proc in procs:
        assert proc.stdout.readline().strip() == 'spinning'
    for proc in procs:
        proc.send_signal(signal.SIGINT)
    time.sleep(0.03)
    for proc in procs:
        proc.send_signal(signal.SIGINT)
    for proc in procs:
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 0 and 'Traceback' not in err, err


@pytest.mark.parametrize('ticks', [5, 10_000])
def test_the_finish_hook_runs_once_whatever_ends_the_run(ros_domain, ticks, processes):
    # done() ends the run (5 ticks), or a SIGTERM does (10 000 ticks are never reached)
    proc = processes.popen([sys.executable, '-c', FINISHING, str(ticks)], env=ros_env(ros_domain),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == 'spinning'
    if ticks > 5:
        time.sleep(0.3)
        proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and 'Traceback' not in err, err
    assert out.count('finished after') == 1, out
    n = int(out.split('finished after ')[1].split()[0])
    assert (n >= 5) if ticks == 5 else (5 < n < ticks), out


def test_an_unknown_executor_exits_2_with_the_reason(ros_domain, processes):
    env = dict(ros_env(ros_domain), TVC_EXECUTOR='threads')
    proc = processes.run([sys.executable, '-c', NODE], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "probe: unknown executor 'threads'" in proc.stderr, proc.stderr


def _thread_priorities(pid: int) -> set[tuple[int, int]]:
    """(niceness, scheduling policy) of every thread of process ``pid`` (proc(5): fields 19 and 41 of its stat)."""
    out = set()
    for stat in Path(f'/proc/{pid}/task').glob('*/stat'):
        fields = stat.read_text().rsplit(')', 1)[1].split()
        out.add((int(fields[16]), int(fields[38])))
    return out


@pytest.mark.parametrize('value, expected', [('7', (min(os.nice(0) + 7, 19), os.SCHED_OTHER)),
                                             ('idle', (os.nice(0), os.SCHED_IDLE))])
def test_tvc_nice_lowers_every_thread_of_the_node(ros_domain, processes, value, expected):
    # applied before rclpy starts: the middleware's threads have it too
    proc = processes.popen([sys.executable, '-c', NODE], env=dict(ros_env(ros_domain), TVC_NICE=value),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == 'spinning'
    threads = len(list(Path(f'/proc/{proc.pid}/task').iterdir()))
    assert threads > 1 and _thread_priorities(proc.pid) == {expected}
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err


def _holds(pid: int, path: str) -> bool:
    """Whether process ``pid`` has ``path`` open."""
    fds = Path(f'/proc/{pid}/fd')
    return any(os.readlink(fd) == path for fd in fds.iterdir() if fd.is_symlink())


def test_tvc_cpu_latency_holds_the_request_from_the_node_start_to_its_end(ros_domain, processes):
    proc = processes.popen([sys.executable, '-c', NODE], env=dict(ros_env(ros_domain), TVC_CPU_LATENCY='0'),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == 'spinning'
    permitted = os.access(DEVICE, os.W_OK)
    deadline = time.monotonic() + 30
    while permitted and not _holds(proc.pid, str(DEVICE)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _holds(proc.pid, str(DEVICE)) == permitted
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    # the node says which: held, or not and why (the loop still runs)
    assert ('holding a CPU wake-up latency request of 0 us' in err) == permitted, err
    assert ('no CPU wake-up latency request' in err) != permitted, err


def test_an_invalid_cpu_latency_exits_2_with_the_reason(ros_domain, processes):
    proc = processes.run([sys.executable, '-c', NODE], env=dict(ros_env(ros_domain), TVC_CPU_LATENCY='fast'),
                         capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert "probe: TVC_CPU_LATENCY='fast': expected an integer 0 to 1000000 (us)" in proc.stderr, proc.stderr


def test_an_invalid_niceness_exits_2_with_the_reason(ros_domain, processes):
    proc = processes.run([sys.executable, '-c', NODE], env=dict(ros_env(ros_domain), TVC_NICE='-5'),
                         capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert "probe: TVC_NICE='-5': expected an integer 0 to 19 or 'idle'" in proc.stderr, proc.stderr


@pytest.mark.parametrize('kind', ['events', 'single'])
def test_callback_stats_time_every_call_on_either_executor(ros_domain, tmp_path, kind, processes):
    # TVC_CALLBACK_STATS: one CPU time per timer call, written when the node ends
    env = dict(ros_env(ros_domain), TVC_EXECUTOR=kind, TVC_CALLBACK_STATS=str(tmp_path))
    proc = processes.run([sys.executable, '-c', FINISHING, '20'], env=env, capture_output=True, text=True,
                         timeout=60)
    assert proc.returncode == 0 and 'Traceback' not in proc.stderr, proc.stderr
    ticks = int(proc.stdout.split('finished after ')[1].split()[0])
    stats = callback_stats.load(tmp_path)
    assert list(stats) == ['/probe']
    (label, times), = stats['/probe']['calls'].items()
    assert label == 'timer 0 0.01 s' and len(times) == ticks >= 20
    assert all(0.0 <= t < 1.0 for t in times)
    # the spinning thread ran the callbacks; the process holds that thread
    assert sum(times) <= stats['/probe']['thread_cpu'] <= stats['/probe']['process_cpu']


def test_wait_acknowledged_returns_once_the_reader_holds_every_sample(node_factory, executor):
    """A writer that ends after wait_acknowledged loses nothing for a reader that has not yet
    taken its samples: each acknowledged sample is in the reader's history (here KEEP_ALL, not
    spun while the writer publishes), and the reader then takes every one."""
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    writer, reader = node_factory('ack_writer'), node_factory('ack_reader')
    got = []
    reader.create_subscription(UInt32, 'acked', lambda m: got.append(m.data), qos)
    pub = writer.create_publisher(UInt32, 'acked', QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE))
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    for k in range(300):
        pub.publish(UInt32(data=k))
    assert wait_acknowledged([writer], timeout=10.0)
    writer.destroy_publisher(pub)          # what a finishing node does next
    assert spin_until(executor, lambda: len(got) == 300, timeout=10.0)
    assert got == list(range(300))
