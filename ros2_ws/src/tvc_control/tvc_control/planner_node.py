"""``ros2 run tvc_control planner``: PDHV stepper planner, ``valves/demand`` -> ``valves/command``.

The ROS shell of :class:`tvc_control.valve_planning.ValvePlanning` (what a
command is, and how bad or repeated demands are answered, is documented
there).  Counts on ``/diagnostics`` at about 1 Hz.  With ``auth.key_dir`` set,
only the controller's authenticated demands are planned and every command is
signed (:mod:`tvc_runtime.message_auth`).
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from tvc_interfaces.msg import ValveCommand, ValveDemand
from tvc_runtime.message_auth import MessageSigner, MessageVerifier
from tvc_runtime.parameters import declare_platform_spec
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run

from .planner_params import planner_spec
from .valve_planning import ValvePlanning


class PlannerNode(Node):
    """Stepper planner node; ``kwargs`` go to :class:`rclpy.node.Node`.

    Attributes
    ----------
    counts : dict of str to int
        demands received, commands published, null commands, demands rejected
        (non-finite, out of order) and valve targets clipped to the stroke.

    Raises
    ------
    ValueError
        On an unreadable or invalid ``platform_file``
        (:class:`tvc_model.params.ParameterError`) or a ``period`` outside its
        range (:class:`tvc_model.param_spec.ParamSpecError`).
    """

    def __init__(self, **kwargs):
        super().__init__('planner', **kwargs)
        platform, p = declare_platform_spec(self, planner_spec)
        self._valve = platform.valve
        self._period = p['period']
        self._auth = MessageVerifier(self, p, ValveDemand, 'valves/demand')   # KeyFileError: exit 2
        self._signer = MessageSigner(p, ValveCommand)
        self.core = ValvePlanning(self._valve, self._period, self.get_logger())
        self.counts = self.core.counts
        self._reported = dict(self.counts)
        self._pub = self.create_publisher(ValveCommand, 'valves/command', RELIABLE_STREAM)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(ValveDemand, 'valves/demand', self._on_demand, 10)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(f'PDHV stepper planner, period {self._period:g} s, '
                               f'{math.degrees(self._valve.step_angle):g} deg steps')

    def _on_demand(self, msg: ValveDemand) -> None:
        if not self._auth.accept(msg):       # as if it never came: the plant's and the bridge's watchdogs null
            return
        cmd = self.core.on_demand(msg)
        if cmd is not None:
            self._signer.sign(cmd)
            self._pub.publish(cmd)

    def _publish_diagnostics(self) -> None:
        rejected = sum(self.counts[k] - self._reported[k] for k in ('rejected_non_finite',
                                                                     'rejected_out_of_order'))
        self._reported = dict(self.counts)
        status = DiagnosticStatus()
        status.name = f'{self.get_name()}: PDHV stepper planner'
        status.hardware_id = 'tvc_control'
        status.level = DiagnosticStatus.WARN if rejected else DiagnosticStatus.OK
        status.message = f'{rejected} demands rejected in the last second' if rejected else 'ok'
        status.values = [KeyValue(key='period', value=f'{self._period:g}')] + \
            [KeyValue(key=k, value=str(v)) for k, v in self.counts.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [status] + self._auth.statuses(self.get_name())
        self._diag_pub.publish(arr)


def main(args=None) -> int:
    return run(PlannerNode, 'planner', args)
