"""The lock-step graph's control loop without DDS: encoders, controller, stepper planner, plant.

At t_k the encoders (gimbal angles plus the rig's zero offsets, quantized to
the encoder resolution, as built: 500 PPR in quadrature; the offsets the
controller's platform knows taken off again, as the encoders node does) give
the attitude, the controller computes the
demand from the setpoint of t_k, the stepper planner turns it into the spool
motion over [t_k, t_k + T] and the plant (:class:`tvc_sim.plant_model.PlantModel`)
integrates that period, as the graph does in lock-step (README: lock-step).
For tests and tools that need many closed-loop runs quickly (the seal-limit
test, identification experiments); the graph remains the reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from tvc_control.actuator_targets import ActuatorTargets
from tvc_control.controllers import make_controller
from tvc_control.trajectories import Trajectory, TrajectorySpec
from tvc_model.params import Platform
from tvc_model.sensor_calibration import SensorCalibration
from tvc_model.stepper import StepperPlanner
from tvc_sim.plant_model import PlantModel


@dataclass(frozen=True)
class Period:
    """One control period of the loop.

    Attributes
    ----------
    t : float
        Period start, s.
    setpoint : object
        The trajectory's setpoint at ``t`` (theta, phi and rates).
    state : PlantState
        Plant state at ``t`` (before the period).
    output : ndarray, shape (2,)
        Controller output, units (200 = full stroke).
    desired_lengths : ndarray, shape (2,)
        Actuator lengths of the setpoint, m.
    peaks, above : ndarray, shape (4,)
        Chamber peaks (Pa) and time above the seal limit (s) over the period
        (:attr:`PlantModel.interval_peaks`).
    """

    t: float
    setpoint: object
    state: object
    output: np.ndarray
    desired_lengths: np.ndarray
    peaks: np.ndarray
    above: np.ndarray


def closed_loop(platform: Platform, spec: TrajectorySpec, end: float, *, joint: str = 'gimbaled',
                load: str = 'load1', controller: str = 'p', fluid: str = 'incompressible',
                supply: str = 'pump', quantize: bool = True, model_platform: Platform | None = None,
                encoder_offset: tuple[float, float] = (0.0, 0.0), **controller_options) -> Iterator[Period]:
    """Run the loop up to ``end`` (s) and yield each period.

    Parameters
    ----------
    platform : Platform
        Plant and controller parameters.
    spec : TrajectorySpec
        The setpoint trajectory.
    end : float
        Sim time to run to, s.
    joint, load, fluid, supply : str
        Plant options (:class:`PlantModel`); the gimbaled joint's encoders close the loop.
    controller : str
        A kind of :data:`tvc_control.controllers.KINDS` (:func:`tvc_control.controllers.make_controller`).
    quantize : bool
        Encoder counts as built (0.18 deg); False closes the loop on the true angles.
    model_platform : Platform, optional
        The parameters the controller's models (valve inverse, dynamics) are
        built from and whose encoder zero offsets are taken off the readings;
        default ``platform``.  A perturbed ``platform`` with the nominal
        ``model_platform`` is a plant the controller does not know exactly.
    encoder_offset : (float, float)
        Zero of each encoder relative to the true angle, rad, on top of
        ``platform.sensors.encoder.zero_offset`` and unknown to the controller
        (added before the quantization: the index alignment of a real encoder).
    **controller_options
        Gains (``kp``, ``ki``...) and ``output_limit`` (default the full stroke) for :func:`make_controller`.
    """
    period = platform.daq.period
    plant = PlantModel(platform, joint, load, fluid, supply=supply)
    targets = ActuatorTargets(plant.kinematics)
    options = {'output_limit': platform.valve.output_full_scale, **controller_options}
    ctl = make_controller(controller, platform=model_platform or platform, joint=joint, load=load, **options)
    trajectory = Trajectory(spec, platform.geometry.table_centre_height)
    planners = [StepperPlanner(platform.valve) for _ in range(2)]
    res = platform.sensors.encoder.resolution
    rig, known = SensorCalibration.of(platform), SensorCalibration.of(model_platform or platform)
    rpu = platform.valve.rad_per_output_unit
    for k in range(int(round(end / period))):
        t = k * period
        s = plant.state
        angles = rig.encoder_reading((s.alpha + encoder_offset[0], s.beta + encoder_offset[1])).tolist()
        reading = [round(a / res) * res for a in angles] if quantize else angles   # encoder counts
        alpha, beta = known.encoder_angles(reading).tolist()
        sp = trajectory(t)
        desired = targets.desired(sp.theta, sp.phi, sp.theta_rate, sp.phi_rate)
        actual = targets.actual_lengths(targets.measured_q(s.theta, s.phi, alpha, beta))
        u = ctl.update(desired.lengths - actual, period, desired)
        motions = [p.plan(t, ui * rpu) for p, ui in zip(planners, u)]
        plant.advance(period, lambda tau: np.array([m.state(tau)[0] for m in motions]))
        peaks, above = plant.interval_peaks
        yield Period(t, sp, s, np.asarray(u, dtype=float), desired.lengths, peaks, above)
