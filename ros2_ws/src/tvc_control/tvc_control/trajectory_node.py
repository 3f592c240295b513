"""``ros2 run tvc_control trajectory``: publishes ``attitude/setpoint`` on the node clock.

A timer at ``rate`` (default ``platform.daq.rate``) on the node clock, or under
``use_sim_time`` each ``/clock`` tick, publishes the setpoint of
``now + lookahead_periods`` periods, stamped with that time (the controller pairs
an attitude with the latest setpoint stamped at or before it); the trajectory of
:mod:`tvc_control.trajectories` is evaluated at ``t = stamp - t0``, ``t0`` being
``start_time`` when it is set (>= 0; the lock-step graph sets 0, where the
plant's /clock begins, so the rest lines up with the estimator's at-rest
calibration) and the first non-zero clock reading otherwise (e.g. a bag's
/clock), so the rest at the vertical also happens in simulation.  Setpoints
outside the actuators' stroke are clipped
(``clipped = true``) or rejected (not published), by ``out_of_reach``.
Changing a trajectory parameter at run time restarts the trajectory (rest
first).
"""

from __future__ import annotations

import math

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.duration import Duration
from rclpy.time import Time
from rosgraph_msgs.msg import Clock

from tvc_interfaces.msg import AttitudeSetpoint
from tvc_model.kinematics import JOINTS, PlatformKinematics
from tvc_model.params import load_platform
from tvc_runtime.runner import run

from .parameters import declare
from .trajectories import KINDS, REACH_MODES, Reachability, Trajectory, TrajectorySpec

FRAME_ID = 'base_link'     # fixed base frame F
_SPEC_FIELDS = {'trajectory': 'kind', 'amplitude': 'amplitude', 'angular_rate': 'angular_rate',
                'period': 'period', 'rest_duration': 'rest_duration', 'cycles': 'cycles',
                'azimuth': 'azimuth'}


class TrajectoryNode(Node):
    """Trajectory generator node; ``kwargs`` go to :class:`rclpy.node.Node`.

    Raises
    ------
    ValueError
        On invalid parameters (unknown trajectory, joint or out_of_reach mode,
        inconsistent values); rclpy raises a ParameterException for a value
        outside a declared range.
    """

    def __init__(self, **kwargs):
        super().__init__('trajectory', **kwargs)
        platform_file = declare(self, 'platform_file', '', 'platform parameter YAML ("" = packaged)',
                                read_only=True)
        self._platform = load_platform(platform_file)
        d = TrajectorySpec()
        declare(self, 'trajectory', d.kind, 'trajectory kind (sec. 6.1)', choices=KINDS)
        declare(self, 'amplitude', d.amplitude,
                'rad: tilt of step/two_point/circle, largest tilt of the tricuspoid', lo=0.0, hi=math.pi / 4)
        declare(self, 'angular_rate', d.angular_rate, 'rad/s: phi rate of the circle (non-zero)',
                lo=-4.0 * math.pi, hi=4.0 * math.pi)
        declare(self, 'period', d.period, 's: full cycle of two_point and tricuspoid', lo=0.1, hi=600.0)
        declare(self, 'rest_duration', d.rest_duration, 's at the vertical before the motion',
                lo=0.0, hi=600.0)
        declare(self, 'cycles', d.cycles, 'cycles before holding the final point (0 = forever)',
                lo=0, hi=100000)
        declare(self, 'azimuth', d.azimuth, 'rad: phi of the first point / rotation of the tricuspoid',
                lo=-2.0 * math.pi, hi=2.0 * math.pi)
        rate = declare(self, 'rate', self._platform.daq.rate, 'Hz: publishing rate (default: DAQ rate)',
                       lo=1.0, hi=1000.0, read_only=True)
        start_time = declare(self, 'start_time', -1.0, 's on the node clock where the trajectory '
                             'starts (its rest first); < 0: the first clock reading',
                             lo=-1.0, hi=1e9, read_only=True)
        joint = declare(self, 'joint', 'gimbaled', 'joint the reachability check is for',
                        choices=JOINTS, read_only=True)
        declare(self, 'out_of_reach', 'clip', 'setpoint outside the stroke: clip or reject',
                choices=REACH_MODES)
        declare(self, 'stroke_margin', 1.0e-3, 'm kept from each stroke end by the reachability check',
                lo=0.0, hi=0.02)

        self._kinematics = PlatformKinematics(self._platform, joint)   # ValueError on an unknown joint
        self._trajectory, self._reach = self._build({})
        self._t0: Time | None = (Time(nanoseconds=int(round(start_time * 1e9)),
                                      clock_type=self.get_clock().clock_type)
                                 if start_time >= 0.0 else None)
        self.rejected = 0
        self._pub = self.create_publisher(AttitudeSetpoint, 'attitude/setpoint', 10)
        lookahead = declare(self, 'lookahead_periods', 1, 'publish each setpoint this many periods '
                            'ahead of the clock, so it is there before the attitude it pairs with',
                            lo=0, hi=50, read_only=True)
        self._lead = Duration(nanoseconds=int(round(lookahead * 1e9 / rate)))
        if self.get_parameter('use_sim_time').value:
            # one setpoint per /clock tick: a sim-time timer skips ticks when the clock steps
            # by exactly its period (lock-step), which would make the setpoint lag at random
            # (the message's time: the node clock may not have taken it yet)
            self.create_subscription(Clock, '/clock', lambda m: self._tick(
                Time.from_msg(m.clock, clock_type=self.get_clock().clock_type)), 10)
        else:
            self._timer = self.create_timer(1.0 / rate, lambda: self._tick(self.get_clock().now()))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(f'{self._trajectory.spec} on the {joint} joint at {rate:g} Hz, '
                               f'out_of_reach={self._reach.mode}')

    def _build(self, changes: dict) -> tuple[Trajectory, Reachability]:
        """Core objects from the current parameters overlaid with ``changes``; ValueError if invalid."""
        def value(name):
            return changes[name] if name in changes else self.get_parameter(name).value
        spec = TrajectorySpec(**{field: value(p) for p, field in _SPEC_FIELDS.items()})
        trajectory = Trajectory(spec, self._platform.geometry.table_centre_height)
        reach = Reachability(self._kinematics, value('out_of_reach'), value('stroke_margin'))
        return trajectory, reach

    def _on_set_parameters(self, params) -> SetParametersResult:
        changes = {p.name: p.value for p in params}
        try:
            trajectory, reach = self._build(changes)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._trajectory, self._reach = trajectory, reach
        self._t0 = None                     # restart: rest at the vertical first
        self.get_logger().info(f'parameters changed; restarting {trajectory.spec}')
        return SetParametersResult(successful=True)

    def _tick(self, clock: Time) -> None:
        """Publish the setpoint for ``clock`` + lookahead (a /clock of 0 is the lock-step's step 0)."""
        now = clock + self._lead
        if self._t0 is None or now < self._t0:   # first reading, or time jumped back (sim reset)
            self._t0 = now
        t = (now - self._t0).nanoseconds * 1e-9
        sp, why = self._reach.apply(self._trajectory(t))
        if why:
            self.get_logger().warning(why, throttle_duration_sec=1.0)
        if sp is None:
            self.rejected += 1
            return
        msg = AttitudeSetpoint()
        msg.header.stamp = now.to_msg()
        msg.header.frame_id = FRAME_ID
        msg.theta, msg.phi = sp.theta, sp.phi
        msg.theta_rate, msg.phi_rate = sp.theta_rate, sp.phi_rate
        msg.clipped = sp.clipped
        self._pub.publish(msg)


def main(args=None) -> int:
    return run(TrajectoryNode, 'trajectory', args)
