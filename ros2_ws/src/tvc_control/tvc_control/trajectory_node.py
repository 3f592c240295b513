"""``ros2 run tvc_control trajectory``: publishes ``attitude/setpoint`` on the node clock.

A timer at ``rate`` (default ``platform.daq.rate``) on the node clock, or under
``use_sim_time`` each ``/clock`` tick (the node's only /clock subscription, which
also sets its clock), publishes the setpoint of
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

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from tvc_interfaces.msg import AttitudeSetpoint
from tvc_model.kinematics import PlatformKinematics
from tvc_runtime.log_throttle import LogThrottle
from tvc_runtime.parameters import declare_platform_spec
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run
from tvc_runtime.sim_clock import ClockTicks
from tvc_runtime.stamps import from_ns

from .trajectories import Reachability, Trajectory, TrajectorySpec
from .trajectory_params import SPEC_FIELDS, trajectory_spec

FRAME_ID = 'base_link'     # fixed base frame F


class TrajectoryNode(Node):
    """Trajectory generator node; ``kwargs`` go to :class:`rclpy.node.Node`.

    Raises
    ------
    ValueError
        On invalid parameters: a value the spec refuses (an unknown trajectory,
        joint or out_of_reach mode, a value outside its range;
        :class:`tvc_model.param_spec.ParamSpecError`) or inconsistent values.
    """

    def __init__(self, **kwargs):
        super().__init__('trajectory', **kwargs)
        self._platform, p = declare_platform_spec(self, trajectory_spec, self._on_set_parameters)
        self._values = p
        rate, start_time, joint = p['rate'], p['start_time'], p['joint']
        self._kinematics = PlatformKinematics(self._platform, joint)   # ValueError on an unknown joint
        self._trajectory, self._reach = self._build({})
        self._t0_ns: int | None = int(round(start_time * 1e9)) if start_time >= 0.0 else None
        self.rejected = 0
        self._warn = LogThrottle(self.get_logger().warning)   # checked before rclpy's costly throttle
        self._pub = self.create_publisher(AttitudeSetpoint, 'attitude/setpoint', RELIABLE_STREAM)
        self._setpoint = AttitudeSetpoint()   # refilled for every setpoint (publish serialises it)
        self._setpoint.header.frame_id = FRAME_ID
        lookahead = p['lookahead_periods']
        self._lead_ns = int(round(lookahead * 1e9 / rate))
        if self.get_parameter('use_sim_time').value:
            # one setpoint per /clock tick: a sim-time timer skips ticks when the clock steps
            # by exactly its period (lock-step), which would make the setpoint lag at random.
            # The node's one /clock subscription also sets its clock (one wake a step, not two)
            self._ticks = ClockTicks(self, self._on_clock, 10)
        else:
            self._timer = self.create_timer(1.0 / rate, lambda: self._tick(self.get_clock().now().nanoseconds))
        self.get_logger().info(f'{self._trajectory.spec} on the {joint} joint at {rate:g} Hz, '
                               f'out_of_reach={self._reach.mode}')

    def _build(self, changes: dict) -> tuple[Trajectory, Reachability]:
        """Core objects from the current parameters overlaid with ``changes``; ValueError if invalid."""
        v = {**self._values, **changes}
        spec = TrajectorySpec(**{field: v[p] for p, field in SPEC_FIELDS.items()})
        trajectory = Trajectory(spec, self._platform.geometry.table_centre_height)
        reach = Reachability(self._kinematics, v['out_of_reach'], v['stroke_margin'])
        return trajectory, reach

    def _on_set_parameters(self, changes: dict) -> str | None:
        """Restart with a run-time change the spec accepted; the reason to refuse it, or None."""
        try:
            trajectory, reach = self._build(changes)
        except ValueError as exc:
            return str(exc)
        self._values.update(changes)
        self._trajectory, self._reach = trajectory, reach
        self._t0_ns = None                  # restart: rest at the vertical first
        self.get_logger().info(f'parameters changed; restarting {trajectory.spec}')
        return None

    def _on_clock(self, _msg: Clock) -> None:
        """A /clock tick under sim time (the node clock has taken it): its setpoint goes out."""
        self._tick(self._ticks.ns)

    def _tick(self, clock_ns: int) -> None:
        """Publish the setpoint for ``clock_ns`` + lookahead (a /clock of 0 is the lock-step's step 0).

        Times in integer ns (exact; rclpy's Time arithmetic costs more than the trajectory).
        """
        now = clock_ns + self._lead_ns
        if self._t0_ns is None or now < self._t0_ns:   # first reading, or time jumped back (sim reset)
            self._t0_ns = now
        t = (now - self._t0_ns) * 1e-9
        sp, why = self._reach.apply(self._trajectory(t))
        if why:
            self._warn(why)
        if sp is None:
            self.rejected += 1
            return
        msg = self._setpoint
        msg.header.stamp = from_ns(now)
        msg.theta, msg.phi = sp.theta, sp.phi
        msg.theta_rate, msg.phi_rate = sp.theta_rate, sp.phi_rate
        msg.clipped = sp.clipped
        self._pub.publish(msg)


def main(args=None) -> int:
    return run(TrajectoryNode, 'trajectory', args)
