"""The shared node main(): exit status 2 on invalid parameters, 0 on SIGINT/SIGTERM, in a process of its own."""

import signal
import subprocess
import sys
import time

import pytest

from tvc_testing.fixtures import ros_env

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


def _start(ros_domain, *ros_args):
    return subprocess.Popen([sys.executable, '-c', NODE, '--ros-args', *ros_args], env=ros_env(ros_domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_invalid_parameters_exit_2_with_the_reason(ros_domain):
    proc = _start(ros_domain, '-p', 'gain:=-1.0')
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and 'probe: invalid parameters: gain must be >= 0' in err, (out, err)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_node_cleanly(ros_domain, sig):
    proc = _start(ros_domain)
    assert proc.stdout.readline().strip() == 'spinning'
    time.sleep(0.2)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err
