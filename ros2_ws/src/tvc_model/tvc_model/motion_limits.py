"""How fast the platform can move: the bounds the chain checks its inputs against (no ROS import).

Both come from the valve's hydraulics and the kinematics of ``platform.yaml``:
the bridge's plausibility check bounds the encoder rates with them, and the
controller bounds the rate of change of the setpoint it acts on
(:mod:`tvc_control.setpoint_rate_limit`), so a setpoint can never ask the
actuators for more than the hydraulics can give.
"""

from __future__ import annotations

import numpy as np

from .hydraulics import ValveHydraulics
from .kinematics import PlatformKinematics
from .params import Platform


def max_rod_speed(platform: Platform) -> float:
    """Rod speed at full valve stroke with the load cell's design load pushing along, m/s (eq. 4.1).

    An upper bound of any actuator's speed on the platform: the full port
    open at the supply pressure, and the largest load the load cell is made
    for helping the motion.
    """
    h, stroke, load = ValveHydraulics(platform), platform.valve.stroke, platform.sensors.load_cell.range
    return max(abs(h.steady_speed(stroke, -load)), abs(h.steady_speed(-stroke, load)))


def max_joint_rate(platform: Platform, kinematics: PlatformKinematics) -> float:
    """Upper bound of |alpha_dot|, |beta_dot| from :func:`max_rod_speed` at the vertical, rad/s.

    ``q_dot = J_l^-1 l_dot`` (eq. 3.15) with every rod at the bound.
    """
    jinv = np.linalg.inv(kinematics.actuators(np.zeros(2)).jacobian)
    return float(np.abs(jinv).sum(axis=1).max() * max_rod_speed(platform))
