"""Parameters of the ``plant`` node (ROS-free): the one place their defaults are written.

The step period defaults to the DAQ's, so the spec is built for a platform
(:func:`plant_spec`); the platform constants themselves live in ``tvc_model``
platform.yaml only.
"""

from __future__ import annotations

import math

from tvc_model.kinematics import DEFAULT_JOINT, JOINTS
from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import DEFAULT_LOAD, PLATFORM_FILE, Platform
from tvc_runtime.authentication import auth_params

from .plant_model import FLUIDS

MODES = ('lockstep', 'realtime')


def plant_spec(platform: Platform) -> ParamSpec:
    """The plant node's parameters for ``platform``."""
    return ParamSpec('plant', [
        Param('joint', DEFAULT_JOINT, 'joint of the table', choices=JOINTS),
        Param('load', DEFAULT_LOAD, 'load on the table (platform.yaml loads)', choices=tuple(platform.loads)),
        Param('fluid', FLUIDS[0], 'fluid model: incompressible (the thesis\'s) or compressible',
              choices=FLUIDS),
        Param('seed', 0, 'seed of the sensor noise and biases', lo=0, hi=2 ** 31 - 1),
        Param('mode', MODES[0], 'lockstep: waits for each command, publishes /clock; realtime: '
              '1/period wall-clock timer', choices=MODES),
        Param('period', platform.daq.period, 'step period (default: 1 / platform daq.rate)', 's',
              lo=1e-3, hi=1.0),
        Param('command_timeout', 1.0, 'lockstep: wall time to wait for a step\'s command before sending '
              'the valves to null (a safety limit: read-only at run time)', 's', lo=0.001, hi=60.0),
        Param('start_timeout', 10.0, 'lockstep: wall time to wait for the loop before the first step, '
              'and for the first command (set 0 is re-published until it is answered)', 's',
              lo=0.0, hi=600.0),
        Param('start_subscribers', [''], 'lockstep: topics that must each have a subscriber before set 0 '
              '(e.g. sim/ground_truth for a recorder); empty = any sensor topic'),
        Param('start_publishers', ['valves/command'], 'lockstep: topics that must each have a publisher '
              'before set 0 (e.g. attitude/setpoint for the trajectory)'),
        Param('start_node_subscriptions', [''], 'lockstep: "node topic" pairs: that node (in this '
              'namespace) must subscribe that topic before set 0 (e.g. "recorder attitude": the bag '
              'has it from the start)'),
        Param('start_clock_subscribers', 0, 'lockstep: /clock subscribers (the sim-time nodes) there '
              'must be before set 0, so that none misses its /clock', lo=0, hi=1000),
        Param('watchdog_periods', 2, 'realtime: periods without a valid command before the valves go '
              'to null (tolerates one late command)', lo=1, hi=1000),
        Param('duration', 0.0, 'sim time to run, then exit; 0 = forever', 's', lo=0.0, hi=1e6),
        Param('initial_theta', 0.0, 'initial tilt of the table axis (fig. 6.1)', 'rad', lo=0.0, hi=0.6),
        Param('initial_phi', 0.0, 'initial azimuth of the tilt (fig. 6.1)', 'rad', lo=-math.pi, hi=math.pi),
        PLATFORM_FILE,
        *auth_params(accept='planner'),   # checks valves/command
    ])
