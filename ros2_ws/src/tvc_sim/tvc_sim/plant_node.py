"""``ros2 run tvc_sim plant``: the platform simulator behind the same topics as the DAQ bridge.

The ROS shell over ROS-free modules: :mod:`tvc_sim.plant_run` (model, valve
controllers, counters), :mod:`tvc_sim.lockstep` (lock-step stepping),
:mod:`tvc_sim.start_handshake` (when set 0 may go out), :mod:`tvc_sim.realtime`
(real-time stepping) and :mod:`tvc_runtime.hardware_messages` (the
hardware-side messages, shared with the serial bridge).

Lock-step (``mode: lockstep``, the thesis's simulation loop, sec. 5.5): the
node is the clock (``/clock``, ``use_sim_time`` false); it publishes sensor set
k stamped k * period and integrates to k + 1 when the ``valves/command`` with
that stamp comes, or with the valves to null after ``command_timeout`` wall s.
Real time (``mode: realtime``): a 1/period timer on the node clock, a watchdog
after ``watchdog_periods`` periods without a valid command.  Timers and
callbacks each advance the state machine by one step: the executor never blocks.
Bytes on ``valves/command`` that are no ValveCommand are counted
(``malformed_commands``) and dropped (:mod:`tvc_runtime.checked_input`).
``/diagnostics`` (about 1 Hz): the run's counters and compute time per step;
and a second status, the seal monitor (:mod:`tvc_sim.seal_monitor`): ERROR
once a chamber has gone above the actuators' 30 bar seal limit, with each
chamber's peak and time above.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header
from tvc_interfaces.msg import GroundTruth, ValveCommand

from tvc_model.sensor_scaling import SensorScaling
from tvc_runtime import checked_input
from tvc_runtime import hardware_messages as hw
from tvc_runtime.message_auth import MessageVerifier
from tvc_runtime.parameters import declare_platform_spec
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run, wait_acknowledged
from tvc_runtime.stamps import NS_PER_S, header_ns
from tvc_sim.ground_truth import GroundTruthMessages
from tvc_sim.lockstep import Lockstep
from tvc_sim.plant_params import plant_spec
from tvc_sim.plant_run import PlantRun
from tvc_sim.realtime import Realtime
from tvc_sim.sensors import IMU_NAMES, SensorModel
from tvc_sim.set_messages import SetMessages
from tvc_sim.start_handshake import loop_connected, node_subscription_pairs

REOFFER_PERIOD = 0.5    # wall s between offers of set 0 at the lock-step start
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class PlantNode(Node):
    """The plant simulator node.

    Parameters
    ----------
    plant_factory : callable, optional
        ``plant_factory(platform, joint, load, fluid)`` -> an object with
        ``reset(q, qd)``, ``advance(duration, spool)``, ``state`` and
        ``interval_peaks`` (the :class:`tvc_sim.plant_model.PlantModel`
        interface); PlantModel when omitted.
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...).

    Raises
    ------
    ValueError
        On an invalid parameter; the message names it.
    """

    def __init__(self, plant_factory=None, **kwargs):
        super().__init__('plant', **kwargs)
        self.platform, p = declare_platform_spec(self, plant_spec)
        self._values = p
        self.mode = p['mode']
        self.joint = p['joint']
        self.period = p['period']
        self.command_timeout = p['command_timeout']
        self._auth = MessageVerifier(self, p, ValveCommand, 'valves/command')   # KeyFileError: exit 2
        if self.mode == 'lockstep' and self.get_parameter('use_sim_time').value:
            raise ValueError('use_sim_time must be false in lockstep mode: the plant is the clock source')
        self._node_subscriptions = node_subscription_pairs(self._names('start_node_subscriptions'))
        self.run = PlantRun.create(self.platform, self.joint, p['load'], p['fluid'], p['initial_theta'],
                                   p['initial_phi'], self.period, p['duration'], p['watchdog_periods'],
                                   self.get_logger(), plant_factory)
        self.lockstep = Lockstep(self.run, p['start_timeout'])
        self.realtime = Realtime(self.run)
        self.sensors = SensorModel(self.platform, p['seed'], self.joint)
        self._messages = SetMessages(*SensorScaling(self.platform).imu_variances())
        self._truth = GroundTruthMessages(hw.BASE_FRAME)
        self.finished = False
        self._reading = None           # (stamp ns, SensorReading) of the last set published
        self._pending = None           # realtime: profiles of the command answering set `step`

        topics = {k: v for k, v in hw.TOPICS.items() if k != 'joints' or self.joint == 'gimbaled'}
        self._pubs = {k: self.create_publisher(t, name, hw.QOS) for k, (t, name) in topics.items()}
        self._pub_truth = self.create_publisher(GroundTruth, 'sim/ground_truth', RELIABLE_STREAM)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self._pub_clock = self.create_publisher(Clock, '/clock', RELIABLE_STREAM) if self.mode == 'lockstep' else None
        _, self._commands = checked_input.subscribe(self, ValveCommand, 'valves/command', self._on_command, RELIABLE)
        self._timeout_timer = None
        if self.mode == 'lockstep':
            self._start_timer = self.create_timer(0.05, self._try_start)
        else:
            self._tick_timer = self.create_timer(self.period, self._on_tick)
        self.create_timer(1.0, self.publish_diagnostics)
        duration = 'forever' if self.run.last_step is None else f'{p["duration"]} s'
        self.get_logger().info(
            f'plant: {self.mode}, joint {self.joint}, load {p["load"]}, fluid {p["fluid"]}, '
            f'period {self.period * 1e3:.3f} ms, seed {p["seed"]}, duration {duration}')

    @property
    def _awaiting(self) -> bool:
        """Lockstep: a set is published and its command not yet executed."""
        return self.lockstep.awaiting

    # ------------------------------------------------------------------ lock-step
    def _try_start(self) -> None:
        """Lockstep: publish set 0 once the loop is connected (:mod:`tvc_sim.start_handshake`)."""
        connected = loop_connected(self, self._names('start_subscribers'), self._names('start_publishers'),
                                   self._values['start_clock_subscribers'], self._node_subscriptions)
        if not self.lockstep.start(connected):
            return
        self.destroy_timer(self._start_timer)
        self._publish_set(0)
        self._await_command()
        self._reoffer_timer = self.create_timer(REOFFER_PERIOD, self._reoffer)

    def _names(self, parameter: str) -> list[str]:
        """A string-list parameter's non-empty entries."""
        return [t for t in self._values[parameter] if t]

    def _reoffer(self) -> None:
        """Offer set 0 again (same stamp, same readings) while it is unanswered.

        The plant sees the loop's subscriptions, but two other nodes may not have matched each
        other yet, and the first message between them is then lost.  Every node of the loop
        answers a repeat with its previous output (not processed twice), so the re-offer goes
        down the loop to the hop that lost it and the run is the same as without the loss.
        """
        if self.lockstep.reoffer():
            self._publish_set(0)
        else:
            self.destroy_timer(self._reoffer_timer)

    def _await_command(self) -> None:
        if self.lockstep.await_command():
            self._arm_timeout()
        else:
            self._finish()

    def _arm_timeout(self) -> None:
        """(Re)start the wall-clock wait for the current step's command."""
        if self._timeout_timer is None:
            self._timeout_timer = self.create_timer(self.command_timeout, self._on_timeout)
        else:
            self._timeout_timer.reset()

    def _disarm_timeout(self) -> None:
        if self._timeout_timer is not None:
            self._timeout_timer.cancel()

    def _on_timeout(self) -> None:
        outcome = self.lockstep.timeout(self.command_timeout)
        if outcome is not None:
            self._disarm_timeout()
            if outcome == 'starting':
                self._await_command()        # the re-offer timer keeps offering set 0
            else:
                self._advance_lockstep(None)

    def _on_command(self, msg: ValveCommand) -> None:
        if not self._auth.accept(msg):       # as if it never came: the timeout / watchdog nulls the valves
            return
        stamp = header_ns(msg.header)
        if self.mode == 'realtime':
            if self.run.answers_published(stamp):
                self._pending = msg.valves
        elif self.lockstep.take(stamp):
            self._disarm_timeout()
            self._advance_lockstep(msg.valves)

    def _advance_lockstep(self, profiles) -> None:
        start, cpu = time.perf_counter(), time.thread_time()
        self.lockstep.advance(profiles)
        self._publish_set(self.run.t_ns(self.run.step))
        self.run.record_compute(start, cpu)
        self._await_command()

    # ------------------------------------------------------------------ real time
    def _on_tick(self) -> None:
        """Realtime: advance every period due with the latest command (:mod:`tvc_sim.realtime`)."""
        start, cpu = time.perf_counter(), time.thread_time()
        now_ns = self.get_clock().now().nanoseconds
        if not self.run.started:
            self._publish_set(self.realtime.start(now_ns))
            return
        for _ in range(self.realtime.due(now_ns)):
            profiles, self._pending = self._pending, None
            self.realtime.step(profiles)
            if self.run.done:
                self._publish_set(self.realtime.stamp_ns())
                self._finish()
                break
        else:
            self._publish_set(self.realtime.stamp_ns())
        self.run.record_compute(start, cpu)

    def _finish(self) -> None:
        self.lockstep.awaiting = False
        self._disarm_timeout()
        if self.mode == 'realtime':
            self._tick_timer.cancel()
        self.finished = True
        s = self.run.stats
        self.get_logger().info(f'duration reached after {self.run.step} steps ({s["missed"]} missed, '
                               f'{s["rejected"]} rejected, {s["discarded"]} discarded, '
                               f'{s["resynchronised"]} re-synchronised commands)')

    # ------------------------------------------------------------------ messages
    def _publish_set(self, stamp_ns: int) -> None:
        """/clock (lockstep), then the sensor set and the ground truth, all stamped ``stamp_ns``."""
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        self.run.published_stamp_ns = stamp_ns
        if self._pub_clock is not None:
            self._pub_clock.publish(self._messages.clock(sec, nanosec))
        state = self.run.model.state
        # a re-offered set (same stamp: the start handshake) repeats the same readings
        if self._reading is None or self._reading[0] != stamp_ns:
            self._reading = (stamp_ns, self.sensors.read(state))
        r, msgs = self._reading[1], self._messages
        for name in IMU_NAMES:
            imu = r.imu[name]
            self._pubs[name].publish(msgs.imu(name, sec, nanosec, imu.gyro.tolist(), imu.accel.tolist()))
        if 'joints' in self._pubs:
            self._pubs['joints'].publish(msgs.joints(sec, nanosec, r.encoder_angles.tolist()))
        self._pubs['actuators'].publish(msgs.actuators(sec, nanosec, r.pressure_a.tolist(), r.pressure_b.tolist(),
                                                       r.supply_pressure, r.forces.tolist()))
        self._pub_truth.publish(self._truth(state, sec, nanosec))

    def publish_diagnostics(self) -> None:
        """Publish the run's counters and compute times on /diagnostics (about 1 Hz, and once at the end)."""
        st = DiagnosticStatus(name=f'{self.get_name()}: plant simulator', hardware_id='tvc_sim')
        s = self.run.stats
        malformed = self._commands.malformed
        trouble = s['missed'] or s['rejected'] or malformed
        st.level = DiagnosticStatus.WARN if trouble else DiagnosticStatus.OK
        st.message = f'{s["missed"]} missed, {s["rejected"]} rejected commands, {malformed} malformed' \
            if trouble else 'running'
        values = {'mode': self.mode, 'joint': self.joint, **self.run.diagnostic_values(),
                  'malformed_commands': malformed, 'finished': self.finished}
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        seals = self.run.seals.report()
        st_seals = DiagnosticStatus(name=f'{self.get_name()}: actuator seals', hardware_id='tvc_sim',
                                    level=DiagnosticStatus.ERROR if seals.exceeded else DiagnosticStatus.OK,
                                    message=seals.message)
        st_seals.values = [KeyValue(key=k, value=v) for k, v in seals.values.items()]
        self._pub_diag.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()),
                                               status=[st, st_seals] + self._auth.statuses(self.get_name())))


def _finish(node: PlantNode, drain) -> None:
    """A plant that ran its duration reports once more and waits for its readers to acknowledge
    its last reliable messages (the recorder's bag then holds the whole run)."""
    if node.finished:
        node.publish_diagnostics()
        wait_acknowledged([node])
        drain(0.2)


def main(args=None) -> int:
    """Entry point of ``ros2 run tvc_sim plant`` (the shared shutdown path of :mod:`tvc_runtime.runner`)."""
    return run(PlantNode, 'plant', args, done=lambda node: node.finished, finish=_finish)


if __name__ == '__main__':
    raise SystemExit(main())
