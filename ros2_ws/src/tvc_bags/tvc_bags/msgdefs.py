"""Complete message definitions of installed ROS 2 types, in rosbag2's layout.

rosbag2 stores, as the MCAP schema of every topic type, the "complete message
definition": the type's own ``.msg`` text first, then every type it depends
on, recursively, each preceded by a line of 80 ``=`` and a line
``MSG: pkg/Type`` (rosbag2 docs/message_definition_encoding.md; the
implementation is rosbag2_cpp's LocalMessageDefinitionSource).  Types that
ship only an ``.idl`` fall back to the ``ros2idl`` encoding with
``IDL: pkg/msg/Type`` delimiters.

This module reproduces that algorithm from the files installed under each
prefix's ``share/<pkg>/msg/`` (found through the ament index on
``AMENT_PREFIX_PATH``), so bags written here carry the same schema text as bags
``ros2 bag record`` writes on the same installation.  No rclpy.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

DELIMITER = '=' * 80 + '\n'

# A field type at the start of a line ("foo_msgs/Bar" in "foo_msgs/Bar[] bar"), as
# rosbag2's MSG_FIELD_TYPE_REGEX matches it.
_MSG_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
# A dependency of an .idl file: #include <foo_msgs/msg/Bar.idl>.
_IDL_INCLUDE = re.compile(r'(?:^|\n)#include\s+(?:"|<)([a-zA-Z0-9_/]+)\.idl(?:"|>)')
# rosbag2's list of primitives, plus wstring (rosbag2 would look for a type
# "pkg/wstring", fail, and fall back to IDL; treating it as the primitive it is
# keeps the readable .msg form).
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})
_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'^({_NAME})/(?:({_NAME})/)?({_NAME})$')
_MAX_DEPTH = 50


class DefinitionNotFoundError(LookupError):
    """No installed ``.msg`` or ``.idl`` file for a type."""


@dataclass(frozen=True)
class MessageDefinition:
    """A complete message definition as stored in an MCAP schema record.

    Attributes
    ----------
    type_name : str
        ``pkg/msg/Type``, the schema name.
    encoding : str
        ``ros2msg`` or ``ros2idl``.
    text : str
        The concatenated definition.
    """

    type_name: str
    encoding: str
    text: str


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, namespace, Type); namespace defaults to ``msg``."""
    m = _TYPE_NAME.match(type_name)
    if not m:
        raise ValueError(f'not a ROS interface type name: {type_name!r}')
    return m.group(1), m.group(2) or 'msg', m.group(3)


def normalize_type_name(type_name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` -> ``pkg/msg/Type``."""
    pkg, ns, name = split_type_name(type_name)
    return f'{pkg}/{ns}/{name}'


def _read_definition(type_name: str, ext: str) -> tuple[str, str]:
    """Text of the installed ``share/<pkg>/<ns>/<Type><ext>`` and the package name."""
    pkg, ns, name = split_type_name(type_name)
    try:
        share = Path(get_package_share_directory(pkg))
    except (PackageNotFoundError, ValueError):
        raise DefinitionNotFoundError(type_name) from None
    path = share / ns / f'{name}{ext}'
    try:
        return path.read_text(), pkg
    except OSError:
        raise DefinitionNotFoundError(type_name) from None


def _msg_dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVE_TYPES:
            continue
        deps.add(t if '/' in t else f'{package}/{t}')
    return sorted(deps)  # rosbag2 keeps them in a std::set: lexicographic order


def _idl_dependencies(text: str) -> list[str]:
    return sorted({m.group(1) for m in _IDL_INCLUDE.finditer(text)})


def _concatenate(root: str, ext: str, header: str) -> str:
    seen: set[str] = set()

    def append(type_name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f'definition of {root} nests deeper than {_MAX_DEPTH} levels')
        text, pkg = _read_definition(type_name, ext)
        deps = _msg_dependencies(text, pkg) if ext == '.msg' else _idl_dependencies(text)
        out = text
        for dep in deps:
            if dep not in seen:
                seen.add(dep)
                out += '\n' + DELIMITER + f'{header}: {dep}\n' + append(dep, depth - 1)
        return out

    if ext == '.msg':
        return append(root, _MAX_DEPTH)
    return DELIMITER + f'{header}: {root}\n' + append(root, _MAX_DEPTH)


def message_definition(type_name: str) -> MessageDefinition:
    """The complete definition of an installed type, exactly as rosbag2 builds it.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` (or ``pkg/Type``).

    Returns
    -------
    MessageDefinition
        ``ros2msg`` when the type has a ``.msg`` file, else ``ros2idl``.

    Raises
    ------
    DefinitionNotFoundError
        When neither file is installed for the type or one of its dependencies.
    """
    full = normalize_type_name(type_name)
    try:
        return MessageDefinition(full, 'ros2msg', _concatenate(full, '.msg', 'MSG'))
    except DefinitionNotFoundError:
        return MessageDefinition(full, 'ros2idl', _concatenate(full, '.idl', 'IDL'))


def type_hash(type_name: str) -> str:
    """The installed type's ``RIHS01_...`` description hash (``share/<pkg>/<ns>/<Type>.json``).

    The same hash a publisher of the type advertises (``topic_type_hash``); ``''`` when
    the type ships no type description.
    """
    pkg, ns, name = split_type_name(type_name)
    try:
        d = json.loads((Path(get_package_share_directory(pkg)) / ns / f'{name}.json').read_text())
    except (PackageNotFoundError, ValueError, OSError):
        return ''
    full = f'{pkg}/{ns}/{name}'
    for entry in d.get('type_hashes', []):
        if entry.get('type_name') == full:
            return str(entry.get('hash_string', ''))
    return ''


def split_definition(text: str) -> dict[str, str]:
    """Inverse of the concatenation: ``{type name: its own text}``; the root is keyed ``''``."""
    parts = text.split('\n' + DELIMITER)
    out = {'': parts[0]}
    for part in parts[1:]:
        head, _, body = part.partition('\n')
        kind, _, name = head.partition(': ')
        if kind not in ('MSG', 'IDL') or not name:
            raise ValueError(f'malformed definition delimiter line {head!r}')
        out[name] = body
    return out
