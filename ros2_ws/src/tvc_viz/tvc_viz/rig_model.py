"""The rig as a list of 3-D primitives in the base frame F, ROS-free.

:class:`RigModel` turns one state of the platform (joint coordinates, actuator
forces and chamber pressures, spool angles, the setpoint) into
:class:`Primitive` shapes: the base plate at the height of the base joints, the
joint centre O, the moving table with its axis, arms and load, both actuators
as cylinders from their base joint ``C2i`` to their ball joint ``C3i``, the
spool openings as bars beside each actuator, and the table at the setpoint
drawn translucent.  Every point comes from :class:`tvc_model.kinematics.PlatformKinematics`
on the one parameter file, so what is drawn is what the model computes; the
node (:mod:`tvc_viz.markers_node`) converts the primitives to
``visualization_msgs/Marker`` one for one.

Sizes that the platform file does not hold (the drawing's plate and disc
radii) are derived from its geometry, so the picture scales with the rig.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import Platform
from tvc_model.rotations import quaternion_from_matrix

COLOR_BY = ('force', 'pressure')
#: density used to size the load's sphere from its mass (steel), kg/m^3
LOAD_DENSITY = 7850.0
#: colours, RGBA in [0, 1]
BASE_COLOR = (0.35, 0.35, 0.38, 1.0)
JOINT_COLOR = (0.15, 0.15, 0.15, 1.0)
TABLE_COLOR = (0.75, 0.75, 0.78, 1.0)
LOAD_COLOR = (0.55, 0.45, 0.30, 1.0)
SETPOINT_COLOR = (0.10, 0.80, 0.30, 0.35)
SPOOL_COLOR = (0.95, 0.75, 0.10, 1.0)
NEUTRAL_COLOR = (0.80, 0.80, 0.80)      # actuator colour at zero force / pressure difference
PUSH_COLOR = (0.85, 0.10, 0.10)         # +1 of the scale: pushing (extending) at full scale
PULL_COLOR = (0.10, 0.25, 0.90)         # -1 of the scale: pulling (retracting) at full scale

SPHERE, CYLINDER, CUBE, LINE_LIST, TEXT = 'sphere', 'cylinder', 'cube', 'line_list', 'text'


@dataclass(frozen=True)
class Primitive:
    """One shape, the content of one ``visualization_msgs/Marker``.

    Attributes
    ----------
    ns, id : str, int
        Marker namespace and id: stable across states, so each update replaces its shape.
    kind : str
        ``sphere``, ``cylinder`` (axis along its local z), ``cube``, ``line_list`` or ``text``.
    position : ndarray, shape (3,)
        Centre in F, m (ignored by line lists, whose ``points`` are in F).
    orientation : ndarray, shape (4,)
        Quaternion ``(x, y, z, w)`` (ROS order) of the shape's frame in F.
    scale : ndarray, shape (3,)
        Marker scale, m (cylinder: diameter, diameter, length; line list: width; text: height).
    color : tuple of 4 float
        RGBA in [0, 1].
    points : ndarray, shape (n, 3)
        Line-list vertex pairs in F, m.
    text : str
        Text of a text marker.
    """

    ns: str
    id: int
    kind: str
    position: np.ndarray
    orientation: np.ndarray
    scale: np.ndarray
    color: tuple[float, float, float, float]
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    text: str = ''


@dataclass(frozen=True)
class RigState:
    """What the picture shows at one instant.

    Attributes
    ----------
    q : ndarray, shape (2,)
        Joint coordinates of the table (``(alpha, beta)`` gimbaled, the Euler vector's
        ``(u, v)`` homokinetic), rad.
    force : ndarray, shape (2,)
        Actuator forces along ``C2i -> C3i``, N (NaN when unknown).
    pressure_a, pressure_b : ndarray, shape (2,)
        Cap-side and rod-side chamber pressures, Pa gauge (NaN when unknown).
    spool_angle : ndarray, shape (2,)
        Spool angles theta_V, rad (NaN where no spool encoder is fitted).
    setpoint : tuple of float, optional
        ``(theta, phi)`` of the setpoint (fig. 6.1), rad; None draws no setpoint table.
    """

    q: np.ndarray
    force: np.ndarray
    pressure_a: np.ndarray
    pressure_b: np.ndarray
    spool_angle: np.ndarray
    setpoint: tuple[float, float] | None = None


def cylinder_between(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre, orientation ``(x, y, z, w)`` and length of a cylinder whose axis runs from ``a`` to ``b``.

    The orientation is the shortest rotation of the local z axis onto ``b - a``.
    """
    # in floats: numpy's overhead on 3-vectors is most of the cost here (four calls a set)
    (ax, ay, az), (bx, by, bz) = np.asarray(a, float).tolist(), np.asarray(b, float).tolist()
    dx, dy, dz = bx - ax, by - ay, bz - az
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    centre = np.array([0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)])
    if length == 0.0:
        return centre, np.array([0.0, 0.0, 0.0, 1.0]), 0.0
    ux, uy, uz = dx / length, dy / length, dz / length
    # the half-way rotation from z to u: q = (z x u, 1 + z.u) normalised
    w = 1.0 + uz
    if w < 1e-12:        # u = -z: half a turn about x
        return centre, np.array([1.0, 0.0, 0.0, 0.0]), length
    n = math.sqrt(uy * uy + ux * ux + w * w)
    return centre, np.array([-uy / n, ux / n, 0.0, w / n]), length


def axis_of(orientation: np.ndarray) -> np.ndarray:
    """Local z axis, in F, of a shape with quaternion ``(x, y, z, w)``."""
    x, y, z, w = orientation
    return np.array([2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)])


def diverging_color(value: float) -> tuple[float, float, float, float]:
    """Colour of ``value`` in [-1, 1] (clipped): pull blue, neutral grey, push red; NaN grey."""
    if not math.isfinite(value):
        return (*NEUTRAL_COLOR, 1.0)
    s = max(-1.0, min(1.0, value))
    end = PUSH_COLOR if s >= 0 else PULL_COLOR
    a = abs(s)
    return tuple((1.0 - a) * n + a * e for n, e in zip(NEUTRAL_COLOR, end)) + (1.0,)


class RigModel:
    """The primitives of the rig on one joint.

    Parameters
    ----------
    platform : Platform
        Validated platform parameters.
    joint : str
        ``gimbaled`` or ``homokinetic``.
    load : str
        Load on the table (``none``, ``load1``, ``load2``).
    color_by : str
        ``force``: each actuator coloured by its force over the largest hydraulic push
        (supply pressure on the cap area); ``pressure``: by its chamber pressure difference
        ``p_A - p_B`` over the supply pressure.
    """

    def __init__(self, platform: Platform, joint: str, load: str = 'load1', color_by: str = 'force'):
        if color_by not in COLOR_BY:
            raise ValueError(f'color_by={color_by!r}: expected one of {COLOR_BY}')
        self.kinematics = PlatformKinematics(platform, joint)
        self.joint = self.kinematics.joint
        self.color_by = color_by
        g = platform.geometry
        self._c2 = g.r_c2_f
        self._c3_s = g.r_c3_s
        self._height = g.table_centre_height
        self._load = platform.load(load)
        act = platform.actuator
        self._bore = act.bore
        self._rod = act.rod
        hyd = platform.hydraulics
        self._force_scale = hyd.supply_pressure * act.area_cap     # N: largest hydraulic push
        self._pressure_scale = hyd.supply_pressure                  # Pa
        self._valve_stroke = platform.valve.stroke
        # drawing sizes from the geometry: the base plate reaches past the base joints,
        # the table disc past the ball joints
        self._base_radius = 1.25 * float(np.max(np.linalg.norm(self._c2[:, :2], axis=1)))
        self._base_z = float(np.min(self._c2[:, 2]))
        self._table_radius = 1.5 * float(np.max(np.linalg.norm(self._c3_s[:, :2], axis=1)))
        self._plate = 0.01                                          # m, plate and disc thickness
        self._gauge = 0.5 * (self._base_radius - float(np.min(np.linalg.norm(self._c2[:, :2], axis=1))))
        # each spool bar stands on the base plate's rim, radially out from its base joint
        radial = self._c2[:, :2] / np.linalg.norm(self._c2[:, :2], axis=1)[:, None]
        self._spool_feet = [np.array([*(r * (self._base_radius - self._gauge / 2)), self._base_z]) for r in radial]

    # ------------------------------------------------------------------ pieces
    def actuator_scale(self, state: RigState) -> np.ndarray:
        """Colour-scale value of each actuator in [-1, 1] before clipping (NaN when unknown)."""
        if self.color_by == 'force':
            return np.asarray(state.force, float) / self._force_scale
        return (np.asarray(state.pressure_a, float) - np.asarray(state.pressure_b, float)) / self._pressure_scale

    def actuator_endpoints(self, q: np.ndarray) -> np.ndarray:
        """``[[C21, C31], [C22, C32]]`` in F, m (eq. 3.13-3.14's vectors)."""
        return self._endpoints(self.joint.rotation(np.asarray(q, float)))

    def _endpoints(self, r: np.ndarray) -> np.ndarray:
        """:meth:`actuator_endpoints` at the table attitude ``r`` (F <- S)."""
        return np.stack([self._c2, self.kinematics.ball_joints(r)], axis=1)

    def _table(self, ns: str, r: np.ndarray, color, first_id: int) -> list[Primitive]:
        """Disc at the table centre and the axis from O to it, at attitude ``r`` (F <- S)."""
        quat = quaternion_from_matrix(r)
        z = r[:, 2]
        centre = z * self._height
        disc = Primitive(ns, first_id, CYLINDER, centre, quat,
                         np.array([2 * self._table_radius, 2 * self._table_radius, self._plate]), color)
        c, o, length = cylinder_between(np.zeros(3), centre)
        axis = Primitive(ns, first_id + 1, CYLINDER, c, o, np.array([self._rod, self._rod, length]), color)
        return [disc, axis]

    def static_primitives(self) -> list[Primitive]:
        """The shapes no state moves: the base plate at the base joints' height and the joint centre O."""
        ident = np.array([0.0, 0.0, 0.0, 1.0])
        return [
            Primitive('base', 0, CYLINDER, np.array([0.0, 0.0, self._base_z - self._plate / 2]), ident,
                      np.array([2 * self._base_radius, 2 * self._base_radius, self._plate]), BASE_COLOR),
            Primitive('joint', 0, SPHERE, np.zeros(3), ident, np.full(3, self._bore), JOINT_COLOR),
        ]

    def moving_primitives(self, state: RigState) -> list[Primitive]:
        """The shapes that follow ``state`` (table, load, actuators, spools, setpoint table), in F."""
        q = np.asarray(state.q, float)
        r = self.joint.rotation(q)
        ident = np.array([0.0, 0.0, 0.0, 1.0])
        out = self._table('table', r, TABLE_COLOR, 0)
        # arms: from the axis at each ball joint's height out to the ball joint
        ends = self._endpoints(r)
        arm_pts = []
        for i in range(2):
            arm_pts += [r[:, 2] * self._c3_s[i, 2], ends[i, 1]]
        out.append(Primitive('table', 2, LINE_LIST, np.zeros(3), ident, np.array([self._rod / 2, 0.0, 0.0]),
                             TABLE_COLOR, points=np.array(arm_pts)))
        if self._load.mass > 0.0:
            radius = (3.0 * self._load.mass / (4.0 * math.pi * LOAD_DENSITY)) ** (1.0 / 3.0)
            out.append(Primitive('load', 0, SPHERE, r[:, 2] * self._load.com_height, ident,
                                 np.full(3, 2 * radius), LOAD_COLOR))
        scale = self.actuator_scale(state)
        for i in range(2):
            c, o, length = cylinder_between(ends[i, 0], ends[i, 1])
            out.append(Primitive('actuators', i, CYLINDER, c, o, np.array([self._bore, self._bore, length]),
                                 diverging_color(float(scale[i]))))
            out += self._spool(i, float(state.spool_angle[i]))
        if state.setpoint is not None:
            rs = self.joint.rotation(self.joint.from_theta_phi(*state.setpoint))
            out += self._table('setpoint', rs, SETPOINT_COLOR, 0)
        return out

    def primitives(self, state: RigState) -> list[Primitive]:
        """Every shape of the rig in ``state``, in F: the static ones, then the moving ones."""
        return self.static_primitives() + self.moving_primitives(state)

    def spool_opening(self, angle: float) -> float:
        """Spool angle over the valve stroke, in [-1, 1] (NaN when not measured)."""
        return max(-1.0, min(1.0, angle / self._valve_stroke)) if math.isfinite(angle) else math.nan

    def _spool(self, i: int, angle: float) -> list[Primitive]:
        """A vertical bar beside base joint ``i``: up for an opening that extends, down for one that retracts."""
        ident = np.array([0.0, 0.0, 0.0, 1.0])
        foot = self._spool_feet[i]
        s = self.spool_opening(angle)
        length = 0.0 if math.isnan(s) else s * 2 * self._gauge
        bar = Primitive('spools', i, CUBE, foot + np.array([0.0, 0.0, length / 2]), ident,
                        np.array([self._gauge / 2, self._gauge / 2, max(abs(length), 1e-4)]), SPOOL_COLOR)
        label = 'n/a' if math.isnan(s) else f'{math.degrees(angle):+.1f} deg'
        text = Primitive('spools', 2 + i, TEXT, foot + np.array([0.0, 0.0, 2.5 * self._gauge]), ident,
                         np.array([0.0, 0.0, self._gauge / 2]), SPOOL_COLOR, text=f'HA{i + 1} spool {label}')
        return [bar, text]
