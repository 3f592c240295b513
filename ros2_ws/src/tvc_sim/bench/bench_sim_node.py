"""Compute time of the plant node per 20 ms period, in lock-step against an in-process loop.

A responder node closes the loop the way the graph does (decentralized P on the
actuator lengths, kp = 1e5 units/m, sec. 5.2, on the ground truth; spool
motions planned by tvc_model.stepper.StepperPlanner) while the table follows
the circle theta = 10 deg, phi = pi t (sec. 6.1).  The figure is the time the
plant spends per step inside the node (apply the command, integrate one
period, sample the sensors, publish), not the round trip.

Prints ``plant_node_step_compute_p50``, ``..._p99`` (wall ms per step, what
the real-time margin depends on; sensitive to other load on the machine),
``plant_node_step_cpu_p50``, ``..._p99`` (CPU ms of the executing thread per
step, insensitive to preemption) and the lock-step real-time factor of the
whole in-process loop.  A second run times the parts of the step (thread CPU
per step, p50, in us: ``plant_node_part_<part>_cpu_p50``): the command's
validation, the valve controllers, the spool schedules, the compiled core's
call with the state it returns, the sensor frame, the set's messages, the
ground truth and the publishes; the timers wrap the parts, so that run's
total is not the figure above.
"""

import math
import os
import time
from collections import defaultdict

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from tvc_interfaces.msg import GroundTruth, SpoolProfile, ValveCommand

from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_runtime.stamps import header_seconds
from tvc_model.stepper import StepperPlanner
from tvc_sim import ground_truth, plant_model, plant_run, sensors, set_messages
from tvc_sim.plant_node import PlantNode
from tvc_testing.fixtures import next_domain_id

SIM_SECONDS = 5.0
THETA = math.radians(10.0)
KP = 1.0e5          # output units per metre (sec. 5.2)


class Responder(Node):
    def __init__(self, platform, joint, **kwargs):
        super().__init__('bench_responder', **kwargs)
        self.kin = PlatformKinematics(platform, joint)
        self.valve = platform.valve
        self.planners = [StepperPlanner(platform.valve) for _ in range(2)]
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(ValveCommand, 'valves/command', qos)
        self.create_subscription(GroundTruth, 'sim/ground_truth', self.on_truth, qos)

    def on_truth(self, gt):
        t = header_seconds(gt.header)
        desired = self.kin.lengths_for(THETA * min(1.0, t), math.pi * t)
        u = np.clip(KP * (desired - np.array(gt.actuator_length)), -self.valve.output_full_scale,
                    self.valve.output_full_scale)
        cmd = ValveCommand()
        cmd.header.stamp = gt.header.stamp
        cmd.step = round(t / 0.02)
        cmd.valves = []
        for planner, ui in zip(self.planners, u):
            m = planner.plan(t, ui * self.valve.rad_per_output_unit)
            cmd.valves.append(SpoolProfile(start_angle=m.start_angle, start_velocity=m.start_velocity,
                                           target_angle=m.target_angle, durations=list(m.durations),
                                           accelerations=list(m.accelerations)))
        self.pub.publish(cmd)


def run(joint: str, fluid: str) -> tuple[np.ndarray, np.ndarray, float, dict]:
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ctx = Context()
    rclpy.init(context=ctx, domain_id=next_domain_id())   # a domain of its own, like the tests
    try:
        platform = load_platform()
        ex = SingleThreadedExecutor(context=ctx)
        responder = Responder(platform, joint, context=ctx)
        plant = PlantNode(context=ctx, parameter_overrides=[
            Parameter('joint', value=joint), Parameter('fluid', value=fluid),
            Parameter('duration', value=SIM_SECONDS), Parameter('command_timeout', value=2.0)])
        ex.add_node(responder)
        ex.add_node(plant)
        t0 = time.monotonic()
        while not plant.finished and time.monotonic() - t0 < 50.0:
            ex.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - t0
        times = np.fromiter(plant.run.compute_times, float)
        cpu = np.fromiter(plant.run.compute_cpu_times, float)
        stats = dict(plant.run.stats)
        sim = plant.run.step * plant.period
        ex.remove_node(plant)
        ex.remove_node(responder)
        plant.destroy_node()
        responder.destroy_node()
        ex.shutdown()
        return times, cpu, sim / wall, stats
    finally:
        ctx.try_shutdown()


#: part -> (class, method) timed in the breakdown run
PARTS = {
    'validate': (plant_run.PlantRun, 'motions'),
    'valves': (plant_run.PlantRun, 'execute'),
    'spool_schedule': (plant_model.PlantModel, '_spool_angles'),
    'core_call': (plant_model.PlantModel, '_advance_compiled'),
    'sensors': (sensors.SensorModel, 'read'),
    'set_messages': (set_messages.SetMessages, ('clock', 'imu', 'joints', 'actuators')),
    'ground_truth': (ground_truth.GroundTruthMessages, '__call__'),
}


def breakdown(joint: str, fluid: str) -> dict:
    """Thread CPU us per step of each part (:data:`PARTS`, and the plant's publishes), p50 over the run."""
    spent = defaultdict(int)
    originals = []

    def timed(cls, name, part):
        raw = cls.__dict__[name]
        f = raw.__func__ if isinstance(raw, staticmethod) else raw

        def wrapper(*args, **kwargs):
            t = time.thread_time_ns()
            try:
                return f(*args, **kwargs)
            finally:
                spent[part] += time.thread_time_ns() - t
        originals.append((cls, name, raw))
        setattr(cls, name, staticmethod(wrapper) if isinstance(raw, staticmethod) else wrapper)

    for part, (cls, names) in PARTS.items():
        for name in (names,) if isinstance(names, str) else names:
            timed(cls, name, part)
    per_step = defaultdict(list)
    step = PlantNode._advance_lockstep
    publish_set = PlantNode._publish_set

    def advance(self, profiles):
        spent.clear()
        step(self, profiles)
        for part in [*PARTS, 'publish']:
            per_step[part].append(spent[part] * 1e-3)

    def publish_all(self, stamp_ns):       # the set's publishes: what _publish_set spends outside the parts
        t = time.thread_time_ns()
        before = spent['sensors'] + spent['set_messages'] + spent['ground_truth']
        publish_set(self, stamp_ns)
        inside = spent['sensors'] + spent['set_messages'] + spent['ground_truth'] - before
        spent['publish'] += time.thread_time_ns() - t - inside
    PlantNode._advance_lockstep, PlantNode._publish_set = advance, publish_all
    try:
        run(joint, fluid)
    finally:
        PlantNode._advance_lockstep, PlantNode._publish_set = step, publish_set
        for cls, name, raw in originals:
            setattr(cls, name, raw)
    return {part: float(np.percentile(v, 50)) for part, v in per_step.items()}


def main():
    times, cpu, rtf, stats = run('gimbaled', 'incompressible')
    if stats['missed'] or stats['rejected'] or stats['resynchronised']:
        print(f'# warning: {stats}')
    print(f'plant_node_step_compute_p50: {np.percentile(times, 50) * 1e3:.3f} ms')
    print(f'plant_node_step_compute_p99: {np.percentile(times, 99) * 1e3:.3f} ms')
    print(f'plant_node_step_cpu_p50: {np.percentile(cpu, 50) * 1e3:.3f} ms')
    print(f'plant_node_step_cpu_p99: {np.percentile(cpu, 99) * 1e3:.3f} ms')
    print(f'plant_node_lockstep_loop_rtf: {rtf:.2f} x')
    for part, us in breakdown('gimbaled', 'incompressible').items():
        print(f'plant_node_part_{part}_cpu_p50: {us:.1f} us')


if __name__ == '__main__':
    main()
