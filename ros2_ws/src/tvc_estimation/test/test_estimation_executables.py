"""The console entry points, run as `ros2 run` would: IMU in, attitude out; clean exit; bad parameters."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
from ament_index_python.packages import get_package_prefix
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu
from tvc_interfaces.msg import Attitude
from tvc_testing.fixtures import ros_env, spin_until


def executable(name: str) -> str:
    return str(Path(get_package_prefix('tvc_estimation')) / 'lib' / 'tvc_estimation' / name)


def test_complementary_executable_runs_and_stops_cleanly(node_factory, executor, ros_domain, processes):
    proc = processes.popen([sys.executable, executable('complementary'), '--ros-args',
                            '-p', 'joint:=gimbaled', '-r', '__ns:=/tvc'],
                           env=ros_env(ros_domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
    try:
        rig = node_factory('exe_rig', namespace='tvc')
        pub = rig.create_publisher(Imu, 'imu/lower/data_raw', qos_profile_sensor_data)
        got: list[Attitude] = []
        rig.create_subscription(Attitude, 'attitude', got.append, 10)
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0
                          and rig.count_publishers('attitude') > 0, timeout=15.0)
        msg = Imu()
        msg.linear_acceleration.z = 9.81
        for k in range(3):
            msg.header.stamp.sec, msg.header.stamp.nanosec = 5, k * 20_000_000
            # best effort: until the process has matched our writer a sample may be lost;
            # a repeat of a sample that did arrive is answered with the same attitude again
            # (not processed twice), so resending is safe
            for _ in range(50):
                pub.publish(msg)
                if spin_until(executor, lambda: got and got[-1].header.stamp == msg.header.stamp, timeout=0.2):
                    break
        stamps = [(a.header.stamp.sec, a.header.stamp.nanosec) for a in got]
        assert sorted(set(stamps)) == [(5, 0), (5, 20_000_000), (5, 40_000_000)] and stamps == sorted(stamps)
        assert all(a.status & Attitude.STATUS_INITIALISING for a in got)
        assert np.isclose(got[-1].orientation.w, 1.0)
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, out


def test_executables_reject_bad_parameters(ros_domain, processes):
    for name, args in (('complementary', ['-p', 'filter:=kalman']),
                       ('complementary', ['-p', 'weight:=1.5']),
                       ('encoders', ['-p', 'joint:=homokinetic'])):
        proc = processes.run([sys.executable, executable(name), '--ros-args', *args],
                             env=ros_env(ros_domain), capture_output=True, text=True, timeout=30)
        assert proc.returncode != 0
        assert 'invalid parameters' in proc.stderr or 'weight' in proc.stderr
