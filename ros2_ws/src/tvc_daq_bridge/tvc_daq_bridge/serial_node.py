"""``ros2 run tvc_daq_bridge serial``: the lifecycle node between the DAQ's serial port and ROS.

Publishes exactly the plant simulator's hardware-side topics (CONTRACTS.md)
and takes ``valves/command`` to the valve controllers:

=========================  ============================  =========================
topic                      type                          QoS
=========================  ============================  =========================
imu/lower/data_raw         sensor_msgs/Imu               sensor data (publisher)
imu/upper/data_raw         sensor_msgs/Imu               sensor data (publisher)
gimbal/joint_states        sensor_msgs/JointState        sensor data (publisher)
actuators/state            tvc_interfaces/ActuatorState  sensor data (publisher)
valves/command             tvc_interfaces/ValveCommand   reliable, depth 10 (sub.)
/diagnostics               diagnostic_msgs/DiagnosticArray  reliable (publisher)
=========================  ============================  =========================

Lifecycle: *configure* validates the parameters and builds publishers and the
codec; *activate* opens the port (a missing port is retried with backoff) and
starts the reader/writer threads of :class:`~.link.SerialLink`; *deactivate*
sends a null valve command and closes the port; *cleanup* drops the
publishers.  With ``autostart`` (default) ``main`` configures and activates at
once.  Sample sets are published from the reader thread as soon as a frame is
complete, stamped with the DAQ sampling instant: the DAQ clock is mapped onto
the host's monotonic clock (:class:`~.clock.DaqClock`), which NTP never steps,
and each stamp is moved onto the node clock with the node clock's offset from
the monotonic one at that moment.  (Mapped onto the node clock directly, a
forward step of the system time left every stamp behind by the step, the
mapping being allowed to rise only by ``clock_drift_ppm``: a CI run saw every
command dropped as 75 ms old.)  The executor only runs the command callback
and the diagnostics timer, and never touches the port.

Fail-safe of its own: armed by the first valid command (before it the valves
rest at the null sent on opening), without a valid command for
``command_watchdog_periods`` DAQ periods the bridge sends the null itself, every period until commands
return (a second line behind the firmware's own watchdog).  ``use_sim_time`` is
refused, at start-up (exit 2) and at run time.  /diagnostics is never OK while
commands are dropped (stale or disconnected): WARN with the drop rate, ERROR
when all are; a stalled DAQ clock does not latch the stamps behind
(:class:`~.clock.DaqClock`).

If the reader thread fails on anything but the port (a bug, a callback
raising), the bridge sends the null, reports ERROR and raises
:class:`ReaderThreadError` out of the executor, so the process exits non-zero
and launch's ``required``/respawn handling takes over (no zombie that no
longer reads the port).

Bytes on ``valves/command`` that are no ValveCommand (any writer may send
them) are counted (``commands_malformed``) and dropped
(:mod:`tvc_runtime.checked_input`).  With ``auth.key_dir`` set (the hardware graph's default), a command counts only
when it carries the tag of the accepted sender (``auth.accept``, the planner)
with a fresh counter (:mod:`tvc_runtime.authentication`): any other is dropped
before anything else, counted by reason and reported in its own /diagnostics
status; until the first authenticated command the valves rest at the null sent
on opening, whoever activated the node.

Every sample set passes :class:`~.plausibility.SensorPlausibility` before it
is published: a channel in fault (encoder outside the joint range or moving
faster than the platform can, spool beyond its stroke, pressure wire open or
shorted, load cell or IMU saturated) is published as NaN (a faulted IMU not
at all), logged at ERROR with its name when the fault is raised and at WARN
when it clears, counted, and holds /diagnostics at ERROR while it lasts.
"""

from __future__ import annotations

import collections
import itertools
import math
import threading
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.lifecycle import Node as LifecycleNode
from rclpy.lifecycle import State, TransitionCallbackReturn
from rclpy.qos import QoSProfile, ReliabilityPolicy
from tvc_interfaces.msg import ValveCommand
from tvc_model.param_spec import ParamSpecError
from tvc_model.params import ParameterError, load_platform
from tvc_model.sensor_scaling import SensorScaling
from tvc_runtime import checked_input
from tvc_runtime import hardware_messages as hw
from tvc_runtime.message_auth import MessageVerifier
from tvc_runtime.parameters import declare_spec
from tvc_runtime.runner import run
from tvc_runtime.stamps import from_ns, header_ns

from . import protocol as p
from .calibration import Calibration, CalibrationError, FrameCalibrator
from .clock import DaqClock
from .link import SerialLink
from .link_health import link_health
from .plausibility import SensorPlausibility
from .serial_params import SERIAL_SPEC
from .stream import StreamDecoder
from .valve_wire import ProfileError, to_wire

_LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}


class ReaderThreadError(RuntimeError):
    """The reader thread failed: raised on the executor so that the process exits non-zero."""


#: How many published sample sets are remembered to match a command's stamp.
STAMP_MEMORY = 64
LATENCY_MEMORY = 2000


def _quantiles_us(samples_ns) -> tuple[float, float, float]:
    if not samples_ns:
        return math.nan, math.nan, math.nan
    a = np.asarray(samples_ns, dtype=float) * 1e-3
    return float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max())


class SerialBridgeNode(LifecycleNode):
    """Lifecycle node ``daq_bridge``: DAQ frames -> sensor topics, valve commands -> DAQ frames."""

    def __init__(self, **kwargs):
        super().__init__('daq_bridge', **kwargs)
        self._declare()
        if self.get_parameter('use_sim_time').value:
            raise ParamSpecError('use_sim_time: refused on the serial bridge, whose stamps are the DAQ\'s '
                                 'sampling instants on the host clock')
        self._link: SerialLink | None = None
        self._timer = None
        self._watchdog = None
        self._last_valid_ns: int | None = None   # monotonic time of the last valid command submitted
        self._reader_failure: BaseException | None = None
        self._pubs: dict = {}
        self._sub = None
        self._diag_pub = None
        self._auth: MessageVerifier | None = None
        self._lock = threading.Lock()          # guards the stamp memory and the counters below
        self._stamps: collections.OrderedDict[int, tuple[int, int]] = collections.OrderedDict()
        self.latencies_ns: collections.deque = collections.deque(maxlen=LATENCY_MEMORY)
        self._tx_seq = itertools.count()
        self.counters = collections.Counter()
        self._daq_status = 0
        self._rate_mark = (time.monotonic(), 0)
        self.finalized = False                # set by the shutdown transition
        self._drop_mark = (0, 0)               # (commands received, dropped) at the last diagnostics

    # --- parameters --------------------------------------------------------
    def _declare(self) -> None:
        self._values = declare_spec(self, SERIAL_SPEC)

    def _param(self, name):
        return self._values[name]

    def _calibration(self) -> Calibration:
        c = 'calibration.'
        tree = {imu: {k: list(self._param(f'{c}{imu}.{k}')) for k in
                      ('axes', 'accel_offset', 'accel_gain', 'gyro_offset', 'gyro_gain')}
                for imu in ('imu_lower', 'imu_upper')}
        for k in ('encoder_zero', 'encoder_sign', 'pressure_offset', 'pressure_gain',
                  'load_cell_offset', 'load_cell_gain', 'spool_zero'):
            tree[k] = list(self._param(c + k))
        tree['spool_counts_per_rev'] = int(self._param(c + 'spool_counts_per_rev'))
        return Calibration.from_dict(tree)

    # --- lifecycle ---------------------------------------------------------
    def on_configure(self, state: State) -> TransitionCallbackReturn:
        try:
            self.platform = load_platform(self._param('platform_file') or None)
            self.calibrator = FrameCalibrator(self.platform, self._calibration())
            self.plausibility = SensorPlausibility(self.platform)
            lo, hi = self._param('reconnect_backoff_min'), self._param('reconnect_backoff_max')
            if lo > hi:
                raise ValueError(f'reconnect_backoff_min {lo} > reconnect_backoff_max {hi}')
            self.clock = DaqClock(drift_ppm=self._param('clock_drift_ppm'))
            if self._auth is None:   # kept across re-configurations: its last counter bars replays
                self._auth = MessageVerifier(self, self._values, ValveCommand, 'valves/command')
        except (ParameterError, CalibrationError, ValueError) as exc:   # KeyFileError is a ValueError
            self.get_logger().error(f'bad parameters: {exc}')
            self.configure_error = str(exc)
            return TransitionCallbackReturn.FAILURE
        self.max_age_ns = int(round((self._param('max_command_age') or self.platform.daq.period) * 1e9))
        self._msgs = self._messages()
        self.decoder = StreamDecoder(accept=(p.SensorFrame,))
        self._link = SerialLink(self._param('port'), self._param('baud'), self.decoder,
                                self._on_frames, self._first_frame, self._on_link_state,
                                backoff_min=lo, backoff_max=hi, on_failure=self._on_reader_failure)
        self._pubs = {key: self.create_lifecycle_publisher(mtype, topic, hw.QOS)
                      for key, (mtype, topic) in hw.TOPICS.items()}
        self._diag_pub = self.create_publisher(
            DiagnosticArray, '/diagnostics', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._sub, self._commands = checked_input.subscribe(
            self, ValveCommand, 'valves/command', self._on_command,
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.get_logger().info(f'configured for {self._param("port")} at {self._param("baud")} baud')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        ret = super().on_activate(state)      # publishers live before the first frame arrives
        if ret != TransitionCallbackReturn.SUCCESS:
            return ret
        if not self._link.start(open_now=True):
            self.get_logger().warning(f'{self._param("port")} not available yet; retrying with backoff')
        self._rate_mark = (time.monotonic(), self.decoder.stats.frames)
        self._timer = self.create_timer(self._param('diagnostics_period'), self._publish_diagnostics)
        self._last_valid_ns = None            # armed by the first command, as the firmware's
        self._watchdog = self.create_timer(self.platform.daq.period, self._command_watchdog)
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        self._stop_link()
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        self._stop_link()
        for pub in self._pubs.values():
            self.destroy_lifecycle_publisher(pub)
        self._pubs = {}
        if self._sub is not None:
            self.destroy_subscription(self._sub)
            self._sub = None
        if self._diag_pub is not None:
            self.destroy_publisher(self._diag_pub)
            self._diag_pub = None
        self._link = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        self._stop_link()
        self.finalized = True                 # main() ends the process: a finalized node does nothing
        return TransitionCallbackReturn.SUCCESS

    def _stop_link(self) -> None:
        """Null the valves, stop the threads, close the port (idempotent)."""
        for timer in (self._timer, self._watchdog):
            if timer is not None:
                self.destroy_timer(timer)
        self._timer = self._watchdog = None
        if self._link is not None and self._link.running:
            self._link.stop(last_frame=self._null_bytes())

    # --- DAQ -> ROS (reader thread) -----------------------------------------
    def _on_link_state(self, connected: bool, reason: str) -> None:
        if connected:
            self.clock.restart()              # a new session: re-estimate the DAQ clock offset
        if not self.context.ok():             # shutting down: the logger has no /rosout any more
            return
        if connected:
            self.get_logger().info(f'DAQ link up: {reason} (null valve command sent first)')
        else:
            self.get_logger().warning(f'DAQ link down: {reason}')

    def _on_reader_failure(self, exc: BaseException) -> None:
        """Reader thread: null the valves now; the executor's next watchdog tick raises."""
        self._reader_failure = exc
        self._link.submit(self._null_bytes(), time.monotonic_ns() + int(self.platform.daq.period * 1e9))
        self.get_logger().error(f'reader thread failed ({type(exc).__name__}: {exc}): null sent, exiting')

    def _node_minus_monotonic_ns(self) -> int:
        """Node clock minus the monotonic clock, ns (now; a step of the system time changes it)."""
        return self.get_clock().now().nanoseconds - time.monotonic_ns()

    def _on_frames(self, frames: list, read_ns: int) -> None:
        to_node = self._node_minus_monotonic_ns()
        for f in frames:
            stamp_ns = self.clock.stamp(f.t_us, read_ns) + to_node
            self._publish(f, stamp_ns)
            self.latencies_ns.append(time.monotonic_ns() - read_ns)
            with self._lock:
                self._stamps[stamp_ns] = (f.seq, f.t_us)
                while len(self._stamps) > STAMP_MEMORY:
                    self._stamps.popitem(last=False)
                self._daq_status = f.status

    def _messages(self) -> hw.HardwareMessages:
        """The messages the reader thread refills and publishes for every sample set (its own)."""
        return hw.HardwareMessages(*SensorScaling(self.platform).imu_variances(),
                                   {k: self._param(f'imu_{k}_frame') for k in ('lower', 'upper')})

    def _publish(self, f: p.SensorFrame, stamp_ns: int) -> None:
        with self._lock:
            m, events = self.plausibility.check(f, self.calibrator.convert(f))
        for e in events:
            if e.raised:
                self.get_logger().error(f'sensor fault on {e.channel}: {e.reason}; published as NaN')
            else:
                self.get_logger().warning(f'sensor {e.channel} recovered: {e.reason}')
        stamp = from_ns(stamp_ns)
        msgs = self._msgs
        for key, accel, gyro in (('lower', m.accel_lower, m.gyro_lower),
                                 ('upper', m.accel_upper, m.gyro_upper)):
            if accel is None:
                self.counters['imu_faults'] += 1
                continue
            self._pubs[key].publish(msgs.imu(key, stamp, gyro, accel))
        if m.gimbal is not None:
            self._pubs['joints'].publish(msgs.joints(stamp, m.gimbal))
        self._pubs['actuators'].publish(msgs.actuators(stamp, m.pressure_a, m.pressure_b,
                                                       m.supply_pressure, m.force, m.spool_angle))

    # --- ROS -> DAQ (executor thread) ---------------------------------------
    def _null_bytes(self) -> bytes:
        return p.encode_valve(p.null_valve_frame(next(self._tx_seq)))

    def _first_frame(self) -> bytes:
        self.counters['null_on_open'] += 1
        return self._null_bytes()

    def _command_watchdog(self) -> None:
        """Send the null when no valid command came for ``command_watchdog_periods`` (executor thread).

        Also where a failed reader thread ends the node: /diagnostics at ERROR, then
        :class:`ReaderThreadError` out of the executor (``main`` nulls and closes on the way out).
        """
        if self._reader_failure is not None:
            self._publish_diagnostics()
            raise ReaderThreadError(f'DAQ reader thread failed: {self._reader_failure!r}') \
                from self._reader_failure
        limit_ns = int(self._param('command_watchdog_periods') * self.platform.daq.period * 1e9)
        if self._link is None or not self._link.connected or self._last_valid_ns is None or \
                time.monotonic_ns() - self._last_valid_ns <= limit_ns:
            return
        if self._link.submit(self._null_bytes(), time.monotonic_ns() + int(self.platform.daq.period * 1e9)):
            self.counters['watchdog_nulls'] += 1
            self.get_logger().warning(f'no valid valves/command for {self._param("command_watchdog_periods")} '
                                      'periods: null sent by the bridge', throttle_duration_sec=1.0)

    def _on_command(self, cmd: ValveCommand) -> None:
        # a rejected one is as if it never came (the valves stay at null, or the watchdog nulls) and
        # is left out of the drop rate, which a stranger's flood would otherwise dilute
        if not self._auth.accept(cmd):
            return
        self.counters['commands_received'] += 1
        if self._link is None or not self._link.connected:
            self.counters['commands_disconnected'] += 1
            return
        stamp_ns = header_ns(cmd.header)
        age_ns = self.get_clock().now().nanoseconds - stamp_ns
        if age_ns > self.max_age_ns:
            self.counters['commands_stale'] += 1
            self.get_logger().warning(f'dropped a valve command {age_ns * 1e-6:.1f} ms old '
                                      f'(limit {self.max_age_ns * 1e-6:.1f} ms)', throttle_duration_sec=1.0)
            return
        with self._lock:
            answered = self._stamps.get(stamp_ns)
        frame = self._frame_for(cmd, stamp_ns, answered)
        deadline = time.monotonic_ns() + self.max_age_ns - max(age_ns, 0)
        if self._link.submit(p.encode_valve(frame), deadline):
            self.counters['commands_null' if frame.null else 'commands_forwarded'] += 1
            self._last_valid_ns = time.monotonic_ns()

    def _frame_for(self, cmd: ValveCommand, stamp_ns: int, answered) -> p.ValveFrame:
        seq = next(self._tx_seq)
        if cmd.null:
            return p.null_valve_frame(seq)
        try:
            valves = tuple(to_wire(v.start_angle, v.start_velocity, v.target_angle, v.durations,
                                   v.accelerations, self.platform.valve) for v in cmd.valves)
        except ProfileError as exc:
            self.counters['commands_rejected'] += 1
            self.get_logger().error(f'rejected valve command ({exc}); sending the null instead',
                                    throttle_duration_sec=1.0)
            return p.null_valve_frame(seq)
        if answered is None:
            self.counters['commands_unmatched'] += 1
            return p.ValveFrame(seq, 0, 0, self.clock.to_daq(stamp_ns - self._node_minus_monotonic_ns()),
                                valves)
        reply_seq, t_us = answered
        return p.ValveFrame(seq, p.FLAG_REPLY_VALID, reply_seq, t_us, valves)

    # --- diagnostics --------------------------------------------------------
    def diagnostics(self) -> DiagnosticStatus:
        """The link's health as one DiagnosticStatus (also published on /diagnostics)."""
        now = time.monotonic()
        dec, link = self.decoder.stats, self._link.stats
        t0, n0 = self._rate_mark
        rate = (dec.frames - n0) / (now - t0) if now > t0 else 0.0
        self._rate_mark = (now, dec.frames)
        p50, p99, pmax = _quantiles_us(list(self.latencies_ns))
        with self._lock:
            daq_status = self._daq_status
        values = {'connected': self._link.connected, 'port': self._link.port_name,
                  'frame_rate_hz': round(rate, 2), **dec.as_dict(),
                  'latency_p50_us': round(p50, 1), 'latency_p99_us': round(p99, 1),
                  'latency_max_us': round(pmax, 1), 'reconnects': max(link.opens - 1, 0),
                  'open_failures': link.open_failures, 'disconnects': link.disconnects,
                  'frames_sent': link.sent, 'write_errors': link.write_errors,
                  'commands_dropped_stale_in_queue': link.dropped_stale,
                  'commands_replaced_in_queue': link.dropped_replaced,
                  'clock_offset_ns': self.clock.offset_ns, 'clock_resets': self.clock.resets,
                  'clock_resyncs': self.clock.resyncs,
                  'daq_status': f'0x{daq_status:04x}',
                  'daq_watchdog': bool(daq_status & p.STATUS_WATCHDOG), **self.counters,
                  'commands_malformed': self._commands.malformed}
        received = self.counters['commands_received']
        dropped = self.counters['commands_stale'] + self.counters['commands_disconnected'] + link.dropped_stale
        (r0, d0), self._drop_mark = self._drop_mark, (received, dropped)
        drop_rate = (dropped - d0) / (received - r0) if received > r0 else 0.0
        values['command_drop_rate'] = round(drop_rate, 4)
        with self._lock:
            faulted = dict(self.plausibility.active)
            values.update({f'faults.{ch}': n for ch, n in self.plausibility.faults.items()},
                          frames_with_sensor_faults=self.plausibility.faulted_frames)
        level, message = link_health(
            reader_failure=self._reader_failure, connected=self._link.connected, faulted=faulted,
            dropped=dropped - d0, received=received - r0, rate=rate, expected_rate=self.platform.daq.rate,
            daq_watchdog=bool(daq_status & p.STATUS_WATCHDOG))
        st = DiagnosticStatus(name=f'{self.get_name()}: DAQ serial link', hardware_id=self._link.port_name,
                              level=_LEVELS[level], message=message)
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return st

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [self.diagnostics()] + self._auth.statuses(self.get_name())
        self._diag_pub.publish(arr)


def _start() -> SerialBridgeNode:
    """The bridge, configured and activated when ``autostart`` (ValueError if configuring fails)."""
    node = SerialBridgeNode()
    if node.get_parameter('autostart').value:
        if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
            error = getattr(node, 'configure_error', 'see log')
            node.destroy_node()
            raise ValueError(f'configuration failed: {error}')
        node.trigger_activate()
    return node


def main(args=None) -> int:
    """Console entry point ``serial``; exits 2 on bad parameters.

    SIGINT, SIGTERM and the lifecycle ``shutdown`` transition all end the process
    (status 0) through :func:`tvc_runtime.runner.run`, after the null valve command.
    """
    return run(_start, 'serial', args, done=lambda node: node.finalized, finish=_finish)


#: s (wall): how long the process still serves after a lifecycle ``shutdown``, so that the
#: transition's reply, sent as the transition ends, reaches its caller (a reliable writer resends
#: only while it exists)
SHUTDOWN_REPLY_DRAIN = 1.0


def _finish(node: SerialBridgeNode, drain) -> None:
    """Null the valves and close the port; after a lifecycle shutdown, let its reply go out first."""
    node._stop_link()
    if node.finalized:
        drain(SHUTDOWN_REPLY_DRAIN)


if __name__ == '__main__':
    raise SystemExit(main())
