"""The rig's ``visualization_msgs/MarkerArray``: built once from the rig model's primitives, then refilled.

:class:`RigMarkerArray` keeps the array's markers and updates them in place for
each set (:meth:`~RigMarkerArray.update`), and serialises the array once per
layout into a :class:`tvc_runtime.cdr_template.CdrTemplate`, so that a set is
only its numbers and texts written into the CDR bytes
(:meth:`~RigMarkerArray.serialized`).  Used by the ``rig_markers`` node
(:mod:`tvc_viz.markers_node`); no node here.
"""

from __future__ import annotations

from geometry_msgs.msg import Point
from rclpy.serialization import serialize_message
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from tvc_runtime.cdr_template import CdrTemplate

from .rig_model import CUBE, CYLINDER, LINE_LIST, SPHERE, TEXT, Primitive

MARKER_TYPES = {SPHERE: Marker.SPHERE, CYLINDER: Marker.CYLINDER, CUBE: Marker.CUBE,
                LINE_LIST: Marker.LINE_LIST, TEXT: Marker.TEXT_VIEW_FACING}
TEMPLATES_MAX = 64        # array layouts kept (texts of other lengths, the setpoint table on or off); then no more


def to_marker(p: Primitive, header: Header) -> Marker:
    """The ``visualization_msgs/Marker`` of one primitive (ADD, no lifetime: replaced by the next array)."""
    m = Marker()
    m.header = header
    m.ns = p.ns
    m.id = p.id
    m.type = MARKER_TYPES[p.kind]
    m.action = Marker.ADD
    update_marker(m, p)
    return m


def update_marker(m: Marker, p: Primitive) -> None:
    """Set the pose, scale, colour, points and text of ``m`` to those of ``p``, in place."""
    pos, o, s, c = m.pose.position, m.pose.orientation, m.scale, m.color
    pos.x, pos.y, pos.z = p.position.tolist()
    o.x, o.y, o.z, o.w = p.orientation.tolist()
    s.x, s.y, s.z = p.scale.tolist()
    c.r, c.g, c.b, c.a = (float(v) for v in p.color)
    points = p.points.tolist()
    if len(points) == len(m.points):
        for q, (x, y, z) in zip(m.points, points):
            q.x, q.y, q.z = x, y, z
    else:
        m.points = [Point(x=x, y=y, z=z) for x, y, z in points]
    if m.text != p.text:
        m.text = p.text


class RigMarkerArray:
    """The rig's ``MarkerArray``, built once and updated in place for each set.

    The static shapes' markers are made once; each moving shape keeps its marker
    (keyed by namespace and id) and only its pose, scale, colour, points and text
    are set again.  Every marker shares one header, whose stamp is the set's.  The
    array holds the static markers, then the moving ones in the model's order: the
    same content as converting every primitive afresh, at a fraction of the cost.

    Parameters
    ----------
    static : list of Primitive
        Shapes drawn in every array that never change.
    frame_id : str
        Frame of every marker.
    """

    def __init__(self, static: list[Primitive], frame_id: str):
        self.header = Header(frame_id=frame_id)
        self.array = MarkerArray()
        self._static = [to_marker(p, self.header) for p in static]
        self._moving: dict[tuple[str, int], Marker] = {}
        self._keys: tuple[tuple[str, int], ...] | None = None
        self._templates: dict[tuple, CdrTemplate] = {}

    def update(self, moving: list[Primitive], stamp) -> MarkerArray:
        """The array for one set: ``moving`` (in order) after the static markers, stamped ``stamp``."""
        self.header.stamp.sec, self.header.stamp.nanosec = stamp.sec, stamp.nanosec
        keys = []
        for p in moving:
            key = (p.ns, p.id)
            keys.append(key)
            m = self._moving.get(key)
            if m is None:
                self._moving[key] = to_marker(p, self.header)
            else:
                update_marker(m, p)
        keys = tuple(keys)
        if keys != self._keys:       # the first set, or the setpoint table appears or goes
            self._keys = keys
            self.array.markers = self._static + [self._moving[k] for k in keys]
        return self.array

    def serialized(self, moving: list[Primitive], stamp) -> bytes:
        """The CDR bytes of :meth:`update` ``(moving, stamp)``, written into a template of its layout.

        rclpy converts a ``MarkerArray`` field by field (about 0.3 ms for the rig's 14
        markers); only the numbers and texts of the moving markers change from set to
        set, so the array is serialised once per layout (the moving markers, their
        numbers of points and the UTF-8 lengths of their texts) and each set writes
        its values in place (:class:`tvc_runtime.cdr_template.CdrTemplate`, which
        checks the layout field for field when it is made).  Past
        :data:`TEMPLATES_MAX` layouts an array is serialised by rclpy.
        """
        layout = tuple((p.ns, p.id, len(p.points), len(p.text.encode())) for p in moving)
        template = self._templates.get(layout)
        if template is None:
            msg = self.update(moving, stamp)
            if len(self._templates) >= TEMPLATES_MAX:
                return serialize_message(msg)
            template = self._templates[layout] = CdrTemplate(msg, self._dynamic(moving))
        values = [stamp.sec, stamp.nanosec] * len(self._static)
        for p in moving:
            values += (stamp.sec, stamp.nanosec, *p.position.tolist(), *p.orientation.tolist(), *p.scale.tolist(),
                       *(float(v) for v in p.color), *p.points.ravel().tolist(), p.text)
        return template(*values)

    def _dynamic(self, moving: list[Primitive]) -> list[str]:
        """Paths of the fields :meth:`serialized` writes: every stamp, the moving markers' numbers and texts."""
        paths = []
        for j in range(len(self._static) + len(moving)):
            paths += [f'markers[{j}].header.stamp.sec', f'markers[{j}].header.stamp.nanosec']
            if j < len(self._static):
                continue
            m, p = f'markers[{j}].', moving[j - len(self._static)]
            paths += [m + f for f in ('pose.position.x', 'pose.position.y', 'pose.position.z', 'pose.orientation.x',
                                      'pose.orientation.y', 'pose.orientation.z', 'pose.orientation.w', 'scale.x',
                                      'scale.y', 'scale.z', 'color.r', 'color.g', 'color.b', 'color.a')]
            paths += [f'{m}points[{k}].{c}' for k in range(len(p.points)) for c in 'xyz'] + [m + 'text']
        return paths
