"""Exact CDR bytes of a message, as the middleware puts them on the wire, without rclpy.

Why not ``rclpy.serialization.serialize_message``: with the Jazzy wheels (Fast
CDR 2.2) it returns a buffer longer than the CDR payload (up to 16 trailing
bytes seen here, uninitialized), while a publisher sends only the payload.  A
bag written offline from those buffers decodes with rclpy and mcap-ros2-support
(they ignore what follows the last field) but not with rosbags, which checks the
length.  This encoder, mcap-ros2-support's CDR writer driven by the installed
definition (:mod:`tvc_bags.msgdefs`), gives the payload byte for byte (the
recorder tests compare it with what the middleware delivered).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable

from mcap_ros2._dynamic import serialize_dynamic

from .msgdefs import message_definition, normalize_type_name


@lru_cache(maxsize=None)
def _encoder(type_name: str) -> Callable[[Any], bytes]:
    d = message_definition(type_name)
    if d.encoding != 'ros2msg':
        raise ValueError(f'{type_name}: only .msg definitions can be encoded, not {d.encoding}')
    return serialize_dynamic(type_name, d.text)[type_name]


def to_plain(value: Any) -> Any:
    """Nested dicts and lists of a generated message (numpy / array.array fields -> lists)."""
    fields = getattr(value, 'get_fields_and_field_types', None)
    if fields is not None:
        return {name: to_plain(getattr(value, name)) for name in fields()}
    if hasattr(value, 'tolist'):          # numpy.ndarray (fixed-size arrays), array.array
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    return value


def encode(type_name: str, message: Any) -> bytes:
    """CDR (little-endian, with the 4-byte encapsulation header) of ``message``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.
    message : object
        An rclpy message, or any object / dict with the type's fields.
    """
    return bytes(_encoder(normalize_type_name(type_name))(to_plain(message)))
