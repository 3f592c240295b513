"""Envelope checks of the chain's valve path (issue 12, item 2), on the three receivers' ROS-free cores.

The planner (tvc_control.valve_planning) turns any demand, hostile ones included, into a command
inside the stroke and the drive limits (or the null); the plant (tvc_sim.plant_run) and the serial
bridge (tvc_daq_bridge.valve_wire) refuse any profile beyond the stroke or the drive limits, or with
a non-finite value (the plant then runs the null, the bridge sends it).  The limits are the
platform's (``valve`` of platform.yaml, sec. 4.2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tvc_control.valve_planning import ValvePlanning
from tvc_daq_bridge.valve_wire import ProfileError, to_wire
from tvc_interfaces.msg import SpoolProfile, ValveDemand
from tvc_model.params import load_platform
from tvc_model.stepper import SpoolMotion
from tvc_runtime.core_log import RecordingLog
from tvc_sim.plant_run import PlantRun

PLATFORM = load_platform()
VALVE = PLATFORM.valve
PERIOD = PLATFORM.daq.period


def _profile(start=0.0, velocity=0.0, target=0.0, durations=(1e-3,), accelerations=(0.0,)) -> SpoolProfile:
    return SpoolProfile(start_angle=float(start), start_velocity=float(velocity), target_angle=float(target),
                        durations=[float(d) for d in durations], accelerations=[float(a) for a in accelerations])


def _demand(k: int, angles) -> ValveDemand:
    msg = ValveDemand()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(k * PERIOD * 1e9), 10 ** 9)
    msg.spool_angle = [float(a) for a in angles]
    return msg


def _feasible_rest(angle: float) -> SpoolProfile:
    m = SpoolMotion.at_rest(angle)
    return _profile(m.start_angle, m.start_velocity, m.target_angle, m.durations, m.accelerations)


HOSTILE = {
    'beyond the stroke, at rest': _feasible_rest(VALVE.stroke + 20 * VALVE.step_angle),
    'a start beyond the stroke': _profile(start=-2.0 * VALVE.stroke, target=-2.0 * VALVE.stroke),
    'infinite speed': _profile(velocity=math.inf),
    'NaN duration': _profile(durations=(math.nan,)),
    'infinite target': _profile(target=-math.inf),
    'beyond the acceleration': _profile(target=0.0, durations=(1e-3, 1e-3),
                                        accelerations=(10 * VALVE.max_acceleration, -10 * VALVE.max_acceleration)),
}


@pytest.fixture
def plant() -> PlantRun:
    return PlantRun.create(PLATFORM, 'gimbaled', 'load1', 'incompressible', 0.0, 0.0, PERIOD, 0.0, 2,
                           RecordingLog())


@pytest.mark.parametrize('name', sorted(HOSTILE))
def test_the_plant_and_the_bridge_refuse_a_profile_beyond_the_limits(plant, name):
    bad = HOSTILE[name]
    assert plant.motions([bad, _feasible_rest(0.0)]) is None            # the plant runs the null instead
    assert plant.stats['rejected'] == 1
    with pytest.raises(ProfileError):                                    # the bridge sends the null instead
        to_wire(bad.start_angle, bad.start_velocity, bad.target_angle, bad.durations, bad.accelerations, VALVE)


@pytest.mark.parametrize('angles', [(math.inf, 0.0), (0.0, -math.inf), (math.nan, 0.1), (1.0e9, -1.0e9),
                                    (10.0, -10.0)])
def test_whatever_the_planner_is_given_its_command_is_inside_the_limits(plant, angles):
    core = ValvePlanning(VALVE, PERIOD, RecordingLog())
    commands = [core.on_demand(_demand(k, angles if k == 1 else (0.05, -0.05))) for k in range(4)]
    finite = all(math.isfinite(a) for a in angles)
    assert commands[1].null != finite                                    # non-finite: the null
    for cmd in commands:
        assert plant.motions(list(cmd.valves)) is not None, cmd          # the plant accepts it
        for v in cmd.valves:
            to_wire(v.start_angle, v.start_velocity, v.target_angle, v.durations, v.accelerations, VALVE)
            assert abs(v.target_angle) <= VALVE.stroke * (1 + 1e-9)
    if finite:                                                           # clipped to the stroke
        assert np.allclose([abs(v.target_angle) for v in commands[1].valves], VALVE.stroke, atol=VALVE.step_angle)
    assert plant.stats['rejected'] == 0
