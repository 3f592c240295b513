"""CPU time of the rig markers node per MarkerArray: one ground-truth set in, one array published.

The node (``source:=ground_truth``, homokinetic, load 1) runs in this process
on a private DDS domain with no subscriber, and its ground-truth callback is
called directly with sets along a 10 deg circle (a setpoint first, so the
translucent setpoint table is drawn too).  The thread CPU time of each call
(``time.thread_time_ns``: the join, the primitives from the kinematics, the
markers' update and ``publish``, whose conversion and CDR serialization are
done before it returns) is taken over ``N`` sets after a warm-up.

Figures: ``viz_markers_cpu_per_array`` (median, us), ``viz_markers_cpu_per_array_p90``
and ``viz_markers_cpu_at_50hz`` (median x 50 Hz, % of a core).
"""

import math
import time

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from tvc_interfaces.msg import AttitudeSetpoint, GroundTruth
from tvc_viz.markers_node import RigMarkersNode

DOMAIN = 83
N = 3000
WARM_UP = 200
RATE = 50.0          # Hz, the DAQ rate the node draws at


def sets(n: int) -> list[GroundTruth]:
    """``n`` ground-truth sets 20 ms apart on a 10 deg circle with varying forces, pressures and spools."""
    out = []
    for k in range(n):
        g = GroundTruth()
        g.header.stamp.sec, g.header.stamp.nanosec = divmod((k + 1) * 20_000_000, 10**9)
        a = 2.0 * math.pi * k / 100.0
        g.rotation_vector.x, g.rotation_vector.y = math.radians(10.0) * math.cos(a), math.radians(10.0) * math.sin(a)
        g.actuator_force = [300.0 * math.sin(a), -200.0 * math.cos(a)]
        g.pressure_a = [8e5 + 2e5 * math.sin(a), 7e5]
        g.pressure_b = [6e5, 6e5 + 1e5 * math.cos(a)]
        g.spool_angle = [0.1 * math.sin(a), -0.05 * math.cos(a)]
        out.append(g)
    return out


def main() -> None:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    try:
        node = RigMarkersNode(context=ctx, namespace='tvc',
                              parameter_overrides=[Parameter('joint', value='homokinetic')])
        node._add('setpoint', AttitudeSetpoint(theta=math.radians(10.0), phi=0.5))
        cpu = []
        for k, g in enumerate(sets(WARM_UP + N)):
            t0 = time.thread_time_ns()
            node._on_truth(g)
            if k >= WARM_UP:
                cpu.append(time.thread_time_ns() - t0)
        assert node.counts['published'] == WARM_UP + N
        node.destroy_node()
    finally:
        ctx.try_shutdown()
    median = float(np.median(cpu)) * 1e-3
    print(f'viz_markers_cpu_per_array: {median:.1f} us', flush=True)
    print(f'viz_markers_cpu_per_array_p90: {np.percentile(cpu, 90) * 1e-3:.1f} us', flush=True)
    print(f'viz_markers_cpu_at_50hz: {median * 1e-6 * RATE * 100:.2f} %', flush=True)


if __name__ == '__main__':
    main()
