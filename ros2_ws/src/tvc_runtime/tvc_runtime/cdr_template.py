"""A message serialised once and refilled in place: the CDR bytes of a fixed-shape message.

``Publisher.publish`` converts a Python message into its C struct and
serialises it on every call (about 6 us for an ``Imu``, 13 us for the ground
truth), while publishing bytes hands them to the middleware as they are
(about 2 us).  For a message whose sequence lengths and string lengths never
change (frame ids, joint names, covariances), only its numbers (and the
characters of its strings) move from one sample to the next, each at a fixed
place of the serialised form.
:class:`CdrTemplate` serialises such a message once, finds where each field
lies by the CDR rules (XCDR1, the encoding ROS 2 uses: every primitive
aligned to its size from the start of the payload, after the 4-byte
encapsulation header; strings and sequences a uint32 length, then the
elements; arrays and nested messages inline), and writes the numbers of each
new sample there with ``struct``; a dynamic string keeps the template's length
(in UTF-8 bytes), and a value of another length is refused (ValueError): the
caller needs another template for it.  The layout is checked once at
construction: a test pattern written this way must deserialise field for
field to itself and leave every other field as it was.
"""

from __future__ import annotations

import struct
from typing import Sequence

from rclpy.serialization import deserialize_message, serialize_message

#: struct code of each primitive type (sizes are the CDR ones, all aligned to their size)
_CODES = {'double': 'd', 'float': 'f', 'int8': 'b', 'uint8': 'B', 'octet': 'B', 'char': 'B',
          'boolean': '?', 'int16': 'h', 'uint16': 'H', 'int32': 'i', 'uint32': 'I', 'int64': 'q',
          'uint64': 'Q'}
_HEADER = 4                 # encapsulation header before the payload
_FLOAT32 = struct.Struct('<f')
_LITTLE_ENDIAN_CDR = b'\x00\x01'


def _align(pos: int, size: int) -> int:
    return (pos + size - 1) // size * size


class _Layout:
    """Offsets (from the payload's start) of a message instance's primitive fields, in CDR order."""

    def __init__(self, msg):
        self.leaves: dict[str, tuple[int, str]] = {}    # path -> (offset, struct code)
        self.spans: list[tuple[int, int]] = []          # (offset, size) of every byte with content
        self.end = self._message(msg, '', 0)

    def _message(self, msg, prefix: str, pos: int) -> int:
        for name, typ in msg.get_fields_and_field_types().items():
            pos = self._field(typ, getattr(msg, name), prefix + name, pos)
        return pos

    def _field(self, typ: str, value, path: str, pos: int) -> int:
        if typ in _CODES:
            code = _CODES[typ]
            size = struct.calcsize(code)
            pos = _align(pos, size)
            self.leaves[path] = (pos, code)
            self.spans.append((pos, size))
            return pos + size
        if typ == 'string' or typ.startswith('string<='):
            pos = _align(pos, 4)
            n = len(value.encode())
            self.spans.append((pos, 4))                       # the length, fixed
            self.leaves[path] = (pos + 4, f'{n}s')            # the characters, after it
            self.spans.append((pos + 4, n + 1))               # (and the NUL)
            return pos + 4 + n + 1
        if typ.startswith('sequence<'):
            element = typ[len('sequence<'):-1].split(',')[0].strip()
            pos = _align(pos, 4)
            self.spans.append((pos, 4))
            pos += 4
        elif typ.endswith(']'):
            element = typ[:typ.rindex('[')]
        else:
            return self._message(value, path + '.', pos)
        for i, item in enumerate(value):
            pos = self._field(element, item, f'{path}[{i}]', pos)
        return pos


class CdrTemplate:
    """The serialised form of ``msg`` with the fields ``dynamic`` written anew for each sample.

    Parameters
    ----------
    msg
        A message instance with every constant field set (frame ids, names,
        covariances); its strings and sequence lengths are the template's.
    dynamic : sequence of str
        Paths of the primitive or string fields that change (``'header.stamp.sec'``,
        ``'position[1]'``, ``'markers[3].text'``), in the message's field order.

    Raises
    ------
    ValueError
        A path that is not a primitive or string field of ``msg``, or paths out of order.
    RuntimeError
        The serialised form is not little-endian CDR, or the layout check fails.
    """

    def __init__(self, msg, dynamic: Sequence[str]):
        self._type = type(msg)
        self._msg = msg
        data = serialize_message(msg)
        layout = _Layout(msg)
        if data[:2] != _LITTLE_ENDIAN_CDR or len(data) < _HEADER + layout.end:
            raise RuntimeError(f'{self._type.__name__}: serialised form is not the expected little-endian CDR')
        missing = [p for p in dynamic if p not in layout.leaves]
        if missing:
            raise ValueError(f'{self._type.__name__}: not primitive or string fields: {missing}')
        offsets = [layout.leaves[p][0] for p in dynamic]
        if offsets != sorted(offsets) or len(set(offsets)) != len(offsets):
            raise ValueError(f'{self._type.__name__}: dynamic fields not in the message order')
        # the payload only: rclpy's buffer can run past it (bytes that a publisher of the message
        # would not send, and that a reader checking the length, such as rosbags, refuses)
        self._buffer = bytearray(data[:_HEADER + layout.end])
        self._runs = self._group(dynamic, layout)
        # (index among the values, UTF-8 length) of each dynamic string
        self._strings = [(k, int(layout.leaves[p][1][:-1])) for k, p in enumerate(dynamic)
                         if layout.leaves[p][1].endswith('s')]
        self._check(dynamic, layout)

    @staticmethod
    def _group(dynamic, layout) -> list[tuple[struct.Struct, int, int, int]]:
        """Runs of dynamic fields with only padding between them: (Struct, buffer offset, first, end index)."""
        moving = {layout.leaves[p][0] for p in dynamic}
        fixed = [off for off, _ in layout.spans if off not in moving]
        runs, start = [], 0
        for i in range(1, len(dynamic) + 1):
            if i < len(dynamic):
                prev_off, prev_code = layout.leaves[dynamic[i - 1]]
                prev_end = prev_off + struct.calcsize(prev_code)
                off = layout.leaves[dynamic[i]][0]
                if not any(prev_end <= o < off for o in fixed):
                    continue
            fmt, pos = '<', layout.leaves[dynamic[start]][0]
            for path in dynamic[start:i]:
                off, code = layout.leaves[path]
                fmt += 'x' * (off - pos) + code
                pos = off + struct.calcsize(code)
            runs.append((struct.Struct(fmt), _HEADER + layout.leaves[dynamic[start]][0], start, i))
            start = i
        return runs

    def __call__(self, *values) -> bytes:
        """The serialised message with ``values`` (one per dynamic field, in order) written in.

        Raises
        ------
        ValueError
            A string value whose UTF-8 length is not the template's.
        """
        if self._strings:
            values = list(values)
            for k, n in self._strings:
                text = values[k].encode()
                if len(text) != n:
                    raise ValueError(f'{self._type.__name__}: string {values[k]!r} is not {n} bytes long')
                values[k] = text
        buf = self._buffer
        for st, offset, first, end in self._runs:
            st.pack_into(buf, offset, *values[first:end])
        return bytes(buf)

    def _check(self, dynamic, layout) -> None:
        """Write a test pattern, deserialise, compare every field; then restore the template's values."""
        pattern = []
        for k, path in enumerate(dynamic):
            code = layout.leaves[path][1]
            pattern.append(k % 2 == 0 if code == '?' else 1000.25 + k if code in 'df' else
                           chr(ord('a') + k % 26) * int(code[:-1]) if code.endswith('s') else k + 1)
        back = deserialize_message(self(*pattern), self._type)
        index = {path: k for k, path in enumerate(dynamic)}
        for path, (_, code) in layout.leaves.items():
            want = pattern[index[path]] if path in index else _get(self._msg, path)
            if code == 'f':                 # a Python float held for a float32 field goes out rounded
                want = _FLOAT32.unpack(_FLOAT32.pack(want))[0]
            got = _get(back, path)
            if got != want and not (want != want and got != got):      # NaN equals NaN here
                raise RuntimeError(f'{self._type.__name__}: CDR layout check failed at {path}: '
                                   f'{got!r} != {want!r}')
        self(*(_get(self._msg, p) for p in dynamic))


def _get(msg, path: str):
    """The value at ``path`` (``'a.b[1].c'``) of a message."""
    value = msg
    for part in path.split('.'):
        name, _, index = part.partition('[')
        value = getattr(value, name)
        if index:
            value = value[int(index[:-1])]
    if hasattr(value, 'item'):
        value = value.item()
    return value
