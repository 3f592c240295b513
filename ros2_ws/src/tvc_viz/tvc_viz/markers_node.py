"""``rig_markers``: the rig as a ``visualization_msgs/MarkerArray`` in the base frame, one per sensor set.

Subscribes ``sim/ground_truth`` (``source:=ground_truth``, the simulator) or
``attitude`` plus ``actuators/state`` (``source:=attitude``, the real rig), and
``attitude/setpoint``; publishes ``rig/markers`` (reliable), each array stamped
with its set's stamp and framed in ``frame_id`` (the fixed base frame F), and
``/diagnostics`` once a second.  The parts of a set are joined by stamp
(:mod:`tvc_viz.stamp_join`): in lock-step (``await_setpoint``) a picture waits
for the setpoint of its own stamp, so a bag holds the same markers whatever
the scheduling; a re-offered set is answered with the previous picture.
The setpoints are read through a :class:`tvc_runtime.topic_tap.TopicTap`
rather than a subscription of their own: taken when a set's trigger (ground
truth, or attitude) arrives and, while a set waits for its setpoint, every
:data:`tvc_runtime.topic_tap.HOLD_POLL` s for at most :data:`HOLD_POLL_LIMIT` s (then the next set
releases it, drawn with the newest setpoint, counted incomplete): a lock-step
step costs the node two executor wakes (its trigger and /clock), not three.
In real time the inputs are taken as they come but drawn ``draw_delay`` later
(a one-shot timer): deserialising and drawing a set is about a millisecond of
CPU, which, beside the control loop's answer to the same set on two cores,
delayed that answer (the real-time graph's sensor-to-command p99 was 1.6 ms
higher with the markers drawing on arrival than without the markers; drawn
later, 1.0 ms of it is gone).  The inputs are subscribed raw, so that their
arrival costs no deserialisation either.
Messages with a non-finite attitude, and bytes that are not a message of the
topic's type (:mod:`tvc_runtime.checked_input`), are counted and dropped.  The array is
built once (:class:`tvc_viz.marker_array.RigMarkerArray`) and serialised into a
:class:`tvc_runtime.cdr_template.CdrTemplate`: each set writes only the
numbers and texts of the moving markers into the CDR bytes, which are
published as they are, and every array still holds the whole rig, so a bag
opened at any instant draws all of it.

With a full ROS installation one would rather broadcast ``base_link ->
table_link`` on ``/tf`` (tf2_ros) and draw the table in ``table_link``; the
wheels on PyPI have no tf2_msgs, so every marker here is in F and the table's
pose is in the markers themselves.
"""

from __future__ import annotations

import collections
import functools
import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from visualization_msgs.msg import MarkerArray

from tvc_interfaces.msg import ActuatorState, Attitude, AttitudeSetpoint, GroundTruth
from tvc_model.params import load_platform
from tvc_model.rotations import matrix_from_quaternion
from tvc_runtime.checked_input import CheckedDecoder
from tvc_runtime.parameters import declare_spec
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run
from tvc_runtime.topic_tap import HOLD_POLL, TopicTap

from .marker_array import RigMarkerArray
from .rig_model import RigModel, RigState
from .specs import MARKERS, MARKERS_TOPIC
from .stamp_join import StampJoin

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# the inputs keep every set until it is drawn: a lock-step plant does not wait for the picture and
# turns faster than a MarkerArray is built, so the node falls behind during a run and catches up
# after it instead of losing sets from the bag
RELIABLE_INPUT = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
SENSOR_INPUT = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.BEST_EFFORT)
NAN2 = np.full(2, math.nan)
SETPOINT = 'attitude/setpoint'
HOLD_POLL_LIMIT = 0.25    # s (wall): how long a set looks for its setpoint before waiting for the next trigger


class RigMarkersNode(Node):
    """Markers node; ``kwargs`` go to :class:`rclpy.node.Node`.

    Attributes
    ----------
    counts : dict of str to int
        arrays published, inputs rejected (non-finite), and the join's counts
        (released, incomplete, repeated, dropped_old).

    Raises
    ------
    tvc_model.param_spec.ParamSpecError, tvc_model.params.ParameterError
        On an invalid parameter or platform file (exit status 2 through the runner).
    """

    def __init__(self, **kwargs):
        super().__init__(MARKERS.node, **kwargs)
        v = declare_spec(self, MARKERS, on_change=self._on_change)
        platform = load_platform(v['platform_file'] or None)
        self._platform, self._joint, self._load = platform, v['joint'], v['load']
        self.model = RigModel(platform, v['joint'], v['load'], v['color_by'])
        self._frame = v['frame_id']
        self._markers = RigMarkerArray(self.model.static_primitives(), self._frame)
        self.source = v['source']
        parts = ['truth'] if self.source == 'ground_truth' else ['attitude', 'actuators']
        needed = parts[1:] + (['setpoint'] if v['await_setpoint'] else [])
        self._join = StampJoin(parts + ['setpoint'], needed)
        self._last: bytes | None = None       # the last array published, serialised
        self._last_ns: int | None = None
        self._period_ns = round(platform.daq.period * 1e9)
        self.counts = {'published': 0, 'rejected_non_finite': 0, 'skipped_sets': 0}
        self._reported: dict[str, int] = {}
        self._pub = self.create_publisher(MarkerArray, MARKERS_TOPIC, RELIABLE_STREAM)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        if self.source == 'ground_truth':
            inputs = [('sim/ground_truth', GroundTruth, self._on_truth, RELIABLE_INPUT)]
        else:
            inputs = [('attitude', Attitude, self._on_attitude, RELIABLE_INPUT),
                      ('actuators/state', ActuatorState, lambda m: self._add('actuators', m), SENSOR_INPUT)]
        self._pending: collections.deque = collections.deque()   # (handler, decoder, CDR bytes) to draw
        self._decoders = []
        for topic, mtype, handler, qos in inputs:
            decoder = CheckedDecoder(self, mtype, topic)
            self._decoders.append(decoder)
            self.create_subscription(mtype, topic, functools.partial(self._on_input, handler, decoder), qos,
                                     raw=True)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._draw_timer = self.create_timer(v['draw_delay'], self._draw_pending, autostart=False, clock=steady) \
            if v['draw_delay'] > 0 else None
        self._setpoint_tap = TopicTap(self, RELIABLE_INPUT)
        self._setpoint_tap.subscribe(SETPOINT, AttitudeSetpoint)
        self._polls_left = 0
        self._poll_timer = self.create_timer(HOLD_POLL, self._poll, autostart=False, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(f'rig markers on {self.resolve_topic_name(MARKERS_TOPIC)} from {self.source}, '
                               f'{self._joint} joint, {self._load}, in {self._frame}')

    def _on_change(self, changes: dict) -> str | None:
        if 'color_by' in changes:
            self.model = RigModel(self._platform, self._joint, self._load, changes['color_by'])
        return None

    # ------------------------------------------------------------------ inputs
    @property
    def malformed(self) -> int:
        """Inputs that were no message of their topic's type (counted and dropped)."""
        return sum(d.malformed for d in self._decoders)

    def _on_input(self, handler, decoder: CheckedDecoder, data: bytes) -> None:
        """One input's CDR bytes: handled now (no ``draw_delay``) or queued for the draw timer."""
        if self._draw_timer is None:
            self._handle(handler, decoder, data)
            return
        self._pending.append((handler, decoder, data))
        if self._draw_timer.is_canceled():
            self._draw_timer.reset()

    def _draw_pending(self) -> None:
        """``draw_delay`` after the first input queued: every queued input, in arrival order."""
        self._draw_timer.cancel()
        while self._pending:
            self._handle(*self._pending.popleft())

    @staticmethod
    def _handle(handler, decoder: CheckedDecoder, data: bytes) -> None:
        msg = decoder(data)
        if msg is not None:
            handler(msg)

    def _on_truth(self, msg: GroundTruth) -> None:
        rv = msg.rotation_vector
        if not all(math.isfinite(x) for x in (rv.x, rv.y)):
            self._reject('sim/ground_truth', msg)
            return
        self._take_setpoints()
        self._add('truth', msg)
        self._poll_if_waiting()

    def _on_attitude(self, msg: Attitude) -> None:
        o = msg.orientation
        if not (all(math.isfinite(x) for x in (o.x, o.y, o.z, o.w)) and (o.x, o.y, o.z, o.w) != (0, 0, 0, 0)):
            self._reject('attitude', msg)
            return
        self._take_setpoints()
        self._add('attitude', msg)
        self._poll_if_waiting()

    def _take_setpoints(self) -> None:
        """Every setpoint arrived since the last take into the join (which may release sets)."""
        for msg, _info in self._setpoint_tap.take(SETPOINT):
            self._add('setpoint', msg)

    def _poll_if_waiting(self) -> None:
        """Look for the setpoint of a set still waiting for it (for at most HOLD_POLL_LIMIT s)."""
        if self._join.waiting:
            self._polls_left = round(HOLD_POLL_LIMIT / HOLD_POLL)
            self._poll_timer.reset()

    def _poll(self) -> None:
        self._take_setpoints()
        self._polls_left -= 1
        if not self._join.waiting or self._polls_left <= 0:
            self._poll_timer.cancel()

    def _reject(self, topic: str, msg) -> None:
        self.counts['rejected_non_finite'] += 1
        self.get_logger().warn(f'{topic} stamped {Time.from_msg(msg.header.stamp).nanoseconds * 1e-9:.3f} s '
                               'has a non-finite attitude: not drawn', throttle_duration_sec=1.0)

    def _add(self, part: str, msg) -> None:
        released = self._join.add(part, Time.from_msg(msg.header.stamp).nanoseconds, msg)
        if released is None:            # a re-offered set: the same picture again
            if self._last is not None:
                self._pub.publish(self._last)
            return
        for s in released:
            if self._last_ns is not None:      # sets never drawn (lost before they reached this node)
                self.counts['skipped_sets'] += max(0, round((s.stamp_ns - self._last_ns) / self._period_ns) - 1)
            self._last_ns = s.stamp_ns
            self._publish(s.parts)

    # ------------------------------------------------------------------ output
    def state(self, parts: dict) -> tuple[RigState, object]:
        """The drawn state and the header stamp of one joined set."""
        sp = parts['setpoint']
        setpoint = (sp.theta, sp.phi) if sp is not None and math.isfinite(sp.theta) and \
            math.isfinite(sp.phi) else None
        if self.source == 'ground_truth':
            g = parts['truth']
            return RigState(np.array([g.rotation_vector.x, g.rotation_vector.y]), np.array(g.actuator_force),
                            np.array(g.pressure_a), np.array(g.pressure_b), np.array(g.spool_angle),
                            setpoint), g.header.stamp
        a, s = parts['attitude'], parts['actuators']
        o = a.orientation
        q = self.model.joint.from_rotation(matrix_from_quaternion(np.array([o.x, o.y, o.z, o.w])))
        if s is None:
            return RigState(q, NAN2, NAN2, NAN2, NAN2, setpoint), a.header.stamp
        return RigState(q, np.array(s.force), np.array(s.pressure_a), np.array(s.pressure_b),
                        np.array(s.spool_angle), setpoint), a.header.stamp

    def _publish(self, parts: dict) -> None:
        state, stamp = self.state(parts)
        self._last = self._markers.serialized(self.model.moving_primitives(state), stamp)
        self._pub.publish(self._last)
        self.counts['published'] += 1

    def _publish_diagnostics(self) -> None:
        """Counts since start; WARN when inputs were rejected or sets drawn incomplete or skipped in the last period."""
        self._take_setpoints()       # a stream of setpoints without sets is not kept in the reader
        counts = {**self.counts, 'rejected_malformed': self.malformed, **self._join.counts}
        new = {k: counts[k] - self._reported.get(k, 0)
               for k in ('rejected_non_finite', 'rejected_malformed', 'incomplete', 'skipped_sets')}
        self._reported = counts
        rejected = new['rejected_non_finite'] + new['rejected_malformed']
        status = DiagnosticStatus()
        status.name = f'{self.get_name()}: rig markers'
        status.hardware_id = 'tvc_viz'
        status.level = DiagnosticStatus.WARN if any(new.values()) else DiagnosticStatus.OK
        status.message = (f'last period: {rejected} inputs rejected, {new["incomplete"]} sets '
                          f'drawn with a part missing, {new["skipped_sets"]} sets not drawn'
                          if any(new.values()) else 'ok')
        status.values = [KeyValue(key='source', value=self.source)] + \
            [KeyValue(key=k, value=str(v)) for k, v in counts.items()]
        d = DiagnosticArray()
        d.header.stamp = self.get_clock().now().to_msg()
        d.status = [status]
        self._diag_pub.publish(d)

    def destroy_node(self) -> None:
        self._setpoint_tap.destroy()
        super().destroy_node()


def main(args=None) -> int:
    return run(RigMarkersNode, 'rig_markers', args)
