"""``ros2 run tvc_control controller``: decentralized actuator-length control (fig. 5.3).

Subscribes ``attitude`` (tvc_interfaces/Attitude) and ``attitude/setpoint``;
on each attitude message computes the desired actuator lengths from the latest
setpoint (inverse kinematics) and the actual ones from the measured attitude
(gimbaled: the message's alpha/beta, i.e. the encoders; homokinetic: its
theta/phi), runs the controller of :mod:`tvc_control.controllers` and
publishes ``valves/demand`` stamped with the attitude's stamp.

The setpoint used for an attitude is the latest one stamped at or before the
attitude's stamp (the trajectory node publishes each setpoint a period ahead).
In lock-step (``await_setpoint``, set by the bring-up graph) an attitude that
arrives before its setpoint is held until the setpoint comes, at most
``setpoint_wait`` wall seconds, so a run does not depend on how the processes
are scheduled (:mod:`tvc_control.demand_gate`).

The setpoints are read through a :class:`tvc_runtime.topic_tap.TopicTap`, not
a subscription of their own: they are taken when an attitude arrives, at each
watchdog check, and every :data:`tvc_runtime.topic_tap.HOLD_POLL` s while an attitude is held, so a
step costs the node two executor wakes (the attitude and the /clock tick) in
lock-step, not three.

Fail-safe: a null demand (output 0, the valve at its null) with a status and a
reason when the attitude is older than ``stale_periods`` periods (message
stamp vs the node clock) or the setpoint used lags the attitude by more than
``setpoint_stale_periods`` (stamp vs stamp: a dead trajectory node nulls the
valves within two periods), when no
setpoint has arrived yet,
or when an input carries NaN/inf (rejected and counted).  A watchdog on the
node clock publishes the null demand (stamped now) when attitudes stop
arriving: a timer of one period, or under sim time a check once a period as
the clock advances (on the node's one /clock subscription, the one that sets its
clock: no executor wake of its own).  The desired actuator lengths move at most
at the platform's largest rod speed (a setpoint jump is followed at the rig's
own top speed; counted as ``setpoint_rate_limited``).  Health on ``/diagnostics`` at about 1 Hz.

With ``auth.key_dir`` set, only attitudes authenticated by ``auth.accept`` (the
attitude source) are acted on, others count as not received, and every demand
is signed (:mod:`tvc_runtime.message_auth`).
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_model.kinematics import PlatformKinematics
from tvc_runtime.log_throttle import LogThrottle
from tvc_runtime.message_auth import MessageSigner, MessageVerifier
from tvc_runtime.parameters import declare_platform_spec, parameter_changes
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run
from tvc_runtime.sim_clock import ClockTicks
from tvc_runtime.stamps import header_seconds
from tvc_runtime.topic_tap import HOLD_POLL, TopicTap

from .actuator_targets import ActuatorTargets
from .demand_gate import STAMP_TOLERANCE, Demand, DemandGate
from .controller_params import controller_spec
from .controllers import GAIN_NAMES, make_controller

_REBUILD = {'load'} | {f'{k}.{g}' for k, gs in GAIN_NAMES.items() for g in gs}
SETPOINT = 'attitude/setpoint'



class ControllerNode(Node):
    """Controller node; ``kwargs`` go to :class:`rclpy.node.Node`.

    Raises
    ------
    ValueError
        On invalid parameters (unknown controller, joint or load; negative or
        non-finite gains; non-positive limits).
    """

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self._platform, p = declare_platform_spec(self, controller_spec, self._on_set_parameters)
        self._values = p
        joint, stale, setpoint_stale = p['joint'], p['stale_periods'], p['setpoint_stale_periods']
        await_setpoint, wait, rate = p['await_setpoint'], p['setpoint_wait'], p['rate']
        self._period = 1.0 / rate
        self._auth = MessageVerifier(self, p, Attitude, 'attitude')   # KeyFileError (exit 2) on an unusable key
        self._signer = MessageSigner(p, ValveDemand)

        self._targets = ActuatorTargets(PlatformKinematics(self._platform, joint))
        self._gate = DemandGate(self._build({}), self._targets, self._period,
                                stale, setpoint_stale, await_setpoint)
        self._started: float | None = None   # first clock reading, s
        self.counts = {'demands': 0, 'null_demands': 0, 'rejected_attitude': 0, 'rejected_setpoint': 0,
                       'saturated': 0, 'setpoint_waits_expired': 0}
        self._last_status, self._last_reason = ValveDemand.STATUS_NOT_READY, 'waiting for attitude and setpoint'
        self._limited_reported = 0     # setpoint_rate_limited at the last /diagnostics

        # throttled before the logger (rclpy's throttle costs ~0.2 ms a call even when it drops)
        self._warn_null = LogThrottle(self.get_logger().warning)
        self._warn_setpoint = LogThrottle(self.get_logger().warning)
        self._pub = self.create_publisher(ValveDemand, 'valves/demand', RELIABLE_STREAM)
        self._demand = ValveDemand()     # refilled for every demand (publish serialises it)
        self._rad_per_unit = self._platform.valve.rad_per_output_unit
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Attitude, 'attitude', self._on_attitude, 10)
        self._setpoint_tap = TopicTap(self, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._setpoint_tap.subscribe(SETPOINT, AttitudeSetpoint)
        if self.get_parameter('use_sim_time').value:
            # sim time (lock-step): checked on the node's one /clock subscription (that also sets
            # its clock), once a period, rather than by a timer of its own (one executor wake less
            # per step); the time source's QoS
            self._watchdog_due = 0.0
            self._ticks = ClockTicks(self, self._on_clock,
                                     QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        else:
            self._ticks = None
            self.create_timer(self._period, self._watchdog)
        # wall clock: in lock-step sim time stands still while an attitude is held
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._wait_timer = self.create_timer(wait, self._on_wait_expired, autostart=False, clock=steady)
        self._poll_timer = self.create_timer(HOLD_POLL, self._take_setpoints, autostart=False, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(f'{self._gate.controller.kind} controller on the {joint} joint, '
                               f'stale after {stale} (attitude) / {setpoint_stale} (setpoint) periods '
                               f'of {self._period:g} s')

    # --- configuration --------------------------------------------------
    def _build(self, changes: dict):
        """Controller from the current parameters overlaid with ``changes``; ValueError if invalid."""
        v = {**self._values, **changes}
        kind = v['controller']
        gains = {g: v[f'{kind}.{g}'] for g in GAIN_NAMES[kind]}
        return make_controller(kind, output_limit=v['output_limit'], platform=self._platform,
                               joint=self._targets.joint.name, load=v['load'], **gains)

    def _on_set_parameters(self, changes: dict) -> str | None:
        """Apply a run-time change the spec accepted; the reason to refuse it, or None."""
        if _REBUILD & set(changes):
            try:
                controller = self._build(changes)
            except ValueError as exc:
                return str(exc)
            self._gate.controller = controller   # a new controller starts with zero integrals
            self.get_logger().info(f'parameters changed: {sorted(changes)}; {controller.kind} controller rebuilt')
        self._values.update(changes)
        return None

    # --- inputs ------------------------------------------------------------
    def _take_setpoints(self) -> None:
        """Every setpoint arrived since the last take, oldest first."""
        for msg, _info in self._setpoint_tap.take(SETPOINT):
            self._on_setpoint(msg)

    def _on_setpoint(self, msg: AttitudeSetpoint) -> None:
        """One setpoint: kept or counted as rejected; releases a held attitude it answers."""
        why = self._gate.on_setpoint(msg)
        if why:
            self.counts['rejected_setpoint'] += 1
            self._warn_setpoint(why)
        if self._gate.held_ready():
            self._release()

    def _on_attitude(self, msg: Attitude) -> None:
        if not self._auth.accept(msg):       # as if it never came: the watchdog nulls without genuine ones
            return
        self._take_setpoints()
        values = (msg.theta, msg.phi, msg.alpha, msg.beta)
        if not all(map(math.isfinite, values)):
            self.counts['rejected_attitude'] += 1
        if self._gate.holds(msg):            # set 0 re-offered: its setpoint comes again, wait anew
            self._wait_timer.reset()
            return
        if self._gate.held is not None:      # a newer attitude: act on the held one with what is there
            self._release(timed_out=True)
        if self._gate.hold(msg):
            self._wait_timer.reset()
            self._poll_timer.reset()
            return
        self._publish(msg.header.stamp, self._gate.on_attitude(msg, self._now()))

    def _release(self, timed_out: bool = False) -> None:
        self._wait_timer.cancel()
        self._poll_timer.cancel()
        held, demand = self._gate.release(self._now(), timed_out)
        self._publish(held.header.stamp, demand)

    def _on_wait_expired(self) -> None:
        if self._gate.held is not None:
            self.counts['setpoint_waits_expired'] += 1
            self.get_logger().warning(f'no setpoint for the attitude stamped '
                                      f'{header_seconds(self._gate.held.header):.3f} s within setpoint_wait; '
                                      'acting on the latest one', throttle_duration_sec=1.0)
            self._release(timed_out=True)
        else:
            self._wait_timer.cancel()
            self._poll_timer.cancel()

    # --- outputs -----------------------------------------------------------
    def _now(self) -> float | None:
        """Node clock, s; None before the first /clock under sim time (then the last tick's time)."""
        ns = self._ticks.ns if self._ticks is not None else self.get_clock().now().nanoseconds
        return ns * 1e-9 if ns else None

    def _publish(self, stamp, d: Demand) -> None:
        """Publish one demand (a null one is logged, throttled)."""
        if d.status != ValveDemand.STATUS_OK:
            self._warn_null(f'null demand: {d.reason}')
        limit = self._gate.controller.output_limit
        msg = self._demand
        msg.header.stamp = stamp
        # the float64 arrays as they are (the fields take them without a list in between);
        # elementwise products and differences of float64 arrays are those of the floats
        msg.output = d.output
        msg.spool_angle = d.output * self._rad_per_unit
        msg.length_desired = d.desired
        msg.length_actual = d.actual
        msg.length_error = d.desired - d.actual
        saturated = [abs(u) >= limit for u in d.output.tolist()]
        msg.saturated = saturated
        msg.status, msg.reason = d.status, d.reason
        self._signer.sign(msg)
        self._pub.publish(msg)
        self.counts['demands'] += 1
        self.counts['null_demands'] += d.status != ValveDemand.STATUS_OK
        self.counts['saturated'] += any(saturated)
        self._last_status, self._last_reason = d.status, d.reason

    def _on_clock(self, _msg) -> None:
        """A /clock tick under sim time (the node clock has taken it): the watchdog once a period."""
        now = self._now()
        if now is not None and now >= self._watchdog_due - STAMP_TOLERANCE:
            self._watchdog_due = now + self._period
            self._watchdog()

    def _watchdog(self) -> None:
        self._take_setpoints()          # a setpoint stream that stops is seen without attitudes too
        now = self._now()
        if now is None:
            return
        if self._started is None:
            self._started = now
        heard = self._gate.last_attitude
        last = heard if heard is not None else self._started
        limit = self._gate.limit
        if now - last > limit + STAMP_TOLERANCE:
            what = 'no attitude received' if heard is None else 'no attitude'
            self._publish(self.get_clock().now().to_msg(), self._gate.null(
                ValveDemand.STATUS_STALE_FEEDBACK, f'{what} for {now - last:.3f} s (limit {limit:.3f} s)'))

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus()
        status.name = f'{self.get_name()}: actuator-length controller'
        status.hardware_id = 'tvc_control'
        status.level = DiagnosticStatus.OK if self._last_status == ValveDemand.STATUS_OK else DiagnosticStatus.WARN
        status.message = self._last_reason or 'ok'
        limit = self._gate.rate_limit
        if limit.limited > self._limited_reported:       # limited since the last report: say why
            status.message = f'{status.message}; {limit.reason}'
            self._limited_reported = limit.limited
        status.values = [KeyValue(key='controller', value=self._gate.controller.kind)] + \
            [KeyValue(key=k, value=str(v)) for k, v in self.counts.items()] + \
            [KeyValue(key='repeated_attitudes', value=str(self._gate.repeats)),
             KeyValue(key='parameter_changes', value=str(parameter_changes(self))),
             KeyValue(key='setpoint_rate_limited', value=str(limit.limited)),
             KeyValue(key='setpoint_rate_limit', value=f'{limit.speed:.4f} m/s')]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [status] + self._auth.statuses(self.get_name())
        self._diag_pub.publish(arr)

    def destroy_node(self) -> None:
        self._setpoint_tap.destroy()
        super().destroy_node()


def main(args=None) -> int:
    return run(ControllerNode, 'controller', args)
