"""Workspace boundary of the table centre (the thesis's blue circles, fig. 6.7/6.14).

A pointing direction (theta, phi) is reachable while both actuator lengths lie
within [min_length, max_length] (tvc_model.kinematics).  Along each azimuth phi
the tilt grows until one actuator reaches a stroke limit; the table centre at
that tilt, ``T(q) [0, 0, |OC|]``, is a boundary point.  No rclpy.
"""

from __future__ import annotations

import math

import numpy as np
from tvc_model.kinematics import PlatformKinematics
from tvc_model.rotations import table_axis


def workspace_boundary(kin: PlatformKinematics, n: int = 360,
                       theta_max: float = math.radians(60.0)) -> dict[str, np.ndarray]:
    """Boundary of the reachable set, one point per azimuth.

    Parameters
    ----------
    kin : PlatformKinematics
        Platform and joint.
    n : int
        Number of azimuths, evenly spaced over [0, 2 pi).
    theta_max : float
        Largest tilt searched, rad; azimuths still inside the stroke there report it.

    Returns
    -------
    dict
        ``phi``, ``theta`` (rad, shape (n,)), ``centre`` (m, shape (n, 3), table centre in F)
        and ``lengths`` (m, shape (n, 2), actuator lengths at the boundary).
    """
    phi = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    theta = np.array([kin.clip_to_stroke(theta_max, p) for p in phi])
    height = kin.platform.geometry.table_centre_height
    centre = np.array([table_axis(t, p) * height for t, p in zip(theta, phi)])
    lengths = np.array([kin.lengths_for(t, p) for t, p in zip(theta, phi)])
    return {'phi': phi, 'theta': theta, 'centre': centre, 'lengths': lengths}
