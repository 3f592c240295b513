"""Bags of offline runs: the plant, its sensor models and the stepper planner, written as the graph records.

For identification tests and benches: a run whose valve targets are a
function of time (:mod:`tvc_control.excitation`) is planned frame by frame
(drive limits), integrated by :class:`tvc_sim.plant_model.PlantModel`, read
by :class:`tvc_sim.sensors.SensorModel` (noise, bias, quantization, DLPF) and
written with the project's bag writer on the graph's topics and stamps
(``/tvc/valves/command`` answering each sensor set, ``/tvc/gimbal/joint_states``
on the gimbal, ``/tvc/imu/lower/data_raw`` and ``/tvc/imu/upper/data_raw``,
``/tvc/actuators/state``, ``/tvc/sim/ground_truth``), so the identification
reads them through the same path as a bag from the graph or the rig.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState
from tvc_interfaces.msg import ActuatorState, GroundTruth, SpoolProfile, ValveCommand

from tvc_bags.cdr import encode
from tvc_bags.writer import BagWriter
from tvc_model.params import Platform
from tvc_model.sensor_scaling import SensorScaling
from tvc_model.stepper import StepperPlanner
from tvc_runtime.hardware_messages import TOPICS, HardwareMessages
from tvc_sim.plant_model import PlantModel
from tvc_sim.sensors import SensorModel

NS = '/tvc'


def _stamp(msg, ns: int):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 10 ** 9)
    return msg


def record_run(path: str | Path, platform: Platform, target: Callable[[float], np.ndarray],
               duration: float, load: str = 'load1', fluid: str = 'incompressible', seed: int = 0,
               supply: str = 'pump', joint: str = 'gimbaled', imus: bool = True) -> Path:
    """Simulate ``duration`` s of open-loop valve targets ``target(t)`` (rad, shape (2,)) into a bag.

    Parameters
    ----------
    path : str or Path
        Bag directory (must not exist).
    platform : Platform
        The plant's parameters (the "rig" being recorded).
    target : callable
        Spool targets of both valves at each frame, rad.
    duration : float
        s.
    load, fluid, supply, joint : str
        Plant options; encoders are recorded on the gimbaled joint only.
    seed : int
        Sensor noise and bias seed.
    imus : bool
        Record both IMUs' ``data_raw`` (a homokinetic run always does: it has no encoders).
    """
    period = platform.daq.period
    period_ns = int(round(period * 1e9))
    plant = PlantModel(platform, joint, load, fluid, supply=supply)
    sensors = SensorModel(platform, seed, joint)
    planners = [StepperPlanner(platform.valve) for _ in range(2)]
    gimbaled = joint == 'gimbaled'
    imu_msgs = HardwareMessages(*SensorScaling(platform).imu_variances())
    path = Path(path)
    with BagWriter(path) as w:
        topics = [('valves/command', 'tvc_interfaces/msg/ValveCommand'),
                  ('actuators/state', 'tvc_interfaces/msg/ActuatorState'),
                  ('sim/ground_truth', 'tvc_interfaces/msg/GroundTruth')]
        imus = imus or not gimbaled
        if imus:
            topics += [(TOPICS[key][1], 'sensor_msgs/msg/Imu') for key in ('lower', 'upper')]
        if gimbaled:
            topics.append(('gimbal/joint_states', 'sensor_msgs/msg/JointState'))
        for topic, ty in topics:
            w.add_topic(f'{NS}/{topic}', ty)
        for k in range(int(round(duration / period)) + 1):
            ns = k * period_ns
            s = plant.state
            r = sensors.read(s)
            if gimbaled:
                js = _stamp(JointState(name=['gimbal_alpha_joint', 'gimbal_beta_joint'],
                                       position=[float(x) for x in r.encoder_angles]), ns)
                w.write(f'{NS}/gimbal/joint_states', encode('sensor_msgs/msg/JointState', js), ns)
            for key, reading in (r.imu.items() if imus else ()):
                m = imu_msgs.imu(key, Time(sec=ns // 10 ** 9, nanosec=ns % 10 ** 9), reading.gyro, reading.accel)
                w.write(f'{NS}/{TOPICS[key][1]}', encode('sensor_msgs/msg/Imu', m), ns)
            st = _stamp(ActuatorState(pressure_a=[float(x) for x in r.pressure_a],
                                      pressure_b=[float(x) for x in r.pressure_b],
                                      supply_pressure=float(r.supply_pressure),
                                      force=[float(x) for x in r.forces], spool_angle=[np.nan, np.nan]), ns)
            w.write(f'{NS}/actuators/state', encode('tvc_interfaces/msg/ActuatorState', st), ns + 1)
            g = _stamp(GroundTruth(), ns)
            g.attitude.alpha, g.attitude.beta, g.attitude.theta, g.attitude.phi = s.alpha, s.beta, s.theta, s.phi
            g.actuator_length = [float(x) for x in s.lengths]
            g.actuator_velocity = [float(x) for x in s.velocities]
            g.spool_angle = [float(x) for x in s.spool]
            g.pressure_a = [float(x) for x in s.pressure_a]
            g.pressure_b = [float(x) for x in s.pressure_b]
            w.write(f'{NS}/sim/ground_truth', encode('tvc_interfaces/msg/GroundTruth', g), ns + 2)
            t = k * period
            motions = [p.plan(t, float(x)) for p, x in zip(planners, target(t))]
            cmd = _stamp(ValveCommand(step=k, valves=[
                SpoolProfile(start_angle=m.start_angle, start_velocity=m.start_velocity,
                             target_angle=m.target_angle, durations=[float(d) for d in m.durations],
                             accelerations=[float(a) for a in m.accelerations]) for m in motions]), ns)
            w.write(f'{NS}/valves/command', encode('tvc_interfaces/msg/ValveCommand', cmd), ns + 3)
            plant.advance(period, lambda tau, m=motions: np.array([m[0].state(tau)[0], m[1].state(tau)[0]]))
    return path
