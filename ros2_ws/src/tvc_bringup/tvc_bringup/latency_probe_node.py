"""A passive observer of the graph's timing: /clock progress and sensor-to-command latency.

It subscribes the sensor set's first topic and ``valves/command`` and pairs
them by header stamp (every node forwards the stamp of the input that
triggered it), recording the wall-clock (monotonic) arrival of each.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from tvc_interfaces.msg import ValveCommand
from tvc_runtime.stamps import to_ns, to_seconds


class LatencyProbe(Node):
    """Records arrival times; see :meth:`latencies`, :meth:`sensor_intervals`, :meth:`step_time`."""

    def __init__(self, namespace: str = 'tvc', sensor_topic: str = 'imu/lower/data_raw', **kwargs):
        super().__init__('latency_probe', namespace=namespace, **kwargs)
        self.sensor_arrival: dict[int, float] = {}
        self.command_arrival: dict[int, float] = {}
        self.clock_first: tuple[float, float] | None = None   # (sim s, wall s)
        self.clock_last: tuple[float, float] | None = None
        self.clock_count = 0      # /clock messages after clock_first
        self.create_subscription(Imu, sensor_topic, self._on_sensor, qos_profile_sensor_data)
        self.create_subscription(ValveCommand, 'valves/command', self._on_command, 10)
        self.create_subscription(Clock, '/clock', self._on_clock, 10)

    def _on_sensor(self, msg: Imu) -> None:
        self.sensor_arrival.setdefault(to_ns(msg.header.stamp), time.monotonic())

    def _on_command(self, msg: ValveCommand) -> None:
        self.command_arrival.setdefault(to_ns(msg.header.stamp), time.monotonic())

    def _on_clock(self, msg: Clock) -> None:
        sample = (to_seconds(msg.clock), time.monotonic())
        if self.clock_first is None or sample[0] <= self.clock_first[0]:
            self.clock_first, self.clock_count = sample, 0     # set 0 offered again: the run starts later
        else:
            self.clock_count += 1
        self.clock_last = sample

    def latencies(self) -> np.ndarray:
        """Sensor-to-command latency of every stamp seen on both topics, s."""
        common = sorted(set(self.sensor_arrival) & set(self.command_arrival))
        return np.array([self.command_arrival[k] - self.sensor_arrival[k] for k in common])

    def sensor_intervals(self) -> np.ndarray:
        """Wall-clock intervals between consecutive sensor sets, s."""
        return np.diff(np.array(sorted(self.sensor_arrival.values())))

    def step_time(self) -> float:
        """Mean wall seconds from one /clock to the next (a lock-step step), s; NaN before two."""
        if self.clock_count < 1 or self.clock_last[1] <= self.clock_first[1]:
            return float('nan')
        return (self.clock_last[1] - self.clock_first[1]) / self.clock_count

    def real_time_factor(self) -> float:
        """Sim seconds per wall second between the first and the last /clock seen."""
        if self.clock_first is None or self.clock_last is None or self.clock_last[1] <= self.clock_first[1]:
            return float('nan')
        return (self.clock_last[0] - self.clock_first[0]) / (self.clock_last[1] - self.clock_first[1])
