"""Parameters of the ``trajectory`` node (ROS-free): the one place their defaults are written.

The trajectory's own defaults are those of :class:`tvc_control.trajectories.TrajectorySpec`
(the circle of sec. 6.1.3: theta = 10 deg, phi from 0 to 2 pi at pi rad/s, after
2 s at the vertical); the publishing rate defaults to the DAQ rate, so the
spec is built for a platform (:func:`trajectory_spec`).  Other experiments of ch. 6:

* two points (sec. 6.1.1): ``trajectory:=two_point amplitude:=0.2617993877991494 period:=2.0 cycles:=3``
* tricuspoid (sec. 6.1.2): ``trajectory:=tricuspoid period:=2.0``
* wider circle (sec. 6.4): ``amplitude:=0.2617993877991494``
* step response (fig. 5.4): ``trajectory:=step``
"""

from __future__ import annotations

import math

from tvc_model.kinematics import DEFAULT_JOINT, JOINTS
from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import PLATFORM_FILE, Platform

from .trajectories import KINDS, REACH_MODES, TrajectorySpec

#: Node parameter -> TrajectorySpec field.
SPEC_FIELDS = {'trajectory': 'kind', 'amplitude': 'amplitude', 'angular_rate': 'angular_rate',
               'period': 'period', 'rest_duration': 'rest_duration', 'cycles': 'cycles',
               'azimuth': 'azimuth'}


#: Largest amplitude a run-time change may set, rad (15 deg: 1.5 x the thesis's 10 deg circle);
#: a larger one only at start-up, where it is deliberate.
LIVE_AMPLITUDE = math.radians(15.0)


def trajectory_spec(platform: Platform) -> ParamSpec:
    """The trajectory node's parameters for ``platform``."""
    d = TrajectorySpec()
    return ParamSpec('trajectory', [
        PLATFORM_FILE,
        Param('trajectory', d.kind, 'trajectory kind (sec. 6.1)', choices=KINDS, dynamic=True),
        Param('amplitude', d.amplitude, 'tilt of step/two_point/circle, largest tilt of the tricuspoid',
              'rad', lo=0.0, hi=math.pi / 4, dynamic=True, live=(0.0, LIVE_AMPLITUDE)),
        Param('angular_rate', d.angular_rate, 'phi rate of the circle (non-zero)', 'rad/s',
              lo=-4.0 * math.pi, hi=4.0 * math.pi, dynamic=True),
        Param('period', d.period, 'full cycle of two_point and tricuspoid', 's', lo=0.1, hi=600.0,
              dynamic=True),
        Param('rest_duration', d.rest_duration, 'time at the vertical before the motion', 's',
              lo=0.0, hi=600.0, dynamic=True),
        Param('cycles', d.cycles, 'cycles before holding the final point (0 = forever)', lo=0,
              hi=100000, dynamic=True),
        Param('azimuth', d.azimuth, 'phi of the first point / rotation of the tricuspoid', 'rad',
              lo=-2.0 * math.pi, hi=2.0 * math.pi, dynamic=True),
        Param('rate', platform.daq.rate, 'publishing rate (default: the DAQ rate)', 'Hz', lo=1.0,
              hi=1000.0),
        Param('start_time', -1.0, 'time on the node clock where the trajectory starts (its rest '
              'first); < 0: the first clock reading', 's', lo=-1.0, hi=1e9),
        Param('joint', DEFAULT_JOINT, 'joint the reachability check is for', choices=JOINTS),
        Param('out_of_reach', REACH_MODES[0], 'a setpoint outside the stroke: clip it '
              '(AttitudeSetpoint.clipped = true) or reject it (not published)', choices=REACH_MODES,
              dynamic=True),
        Param('stroke_margin', 1.0e-3, 'length kept from each stroke end by the reachability check '
              '(a safety limit: read-only at run time)', 'm', lo=0.0, hi=0.02),
        Param('lookahead_periods', 1, 'publish each setpoint this many periods ahead of the clock, so '
              'it is there before the attitude it pairs with', lo=0, hi=50),
    ])
