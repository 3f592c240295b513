"""Python message classes of installed interface types, by name (``pkg/msg/Type``)."""

from __future__ import annotations

import importlib

from .msgdefs import split_type_name


def message_class(type_name: str) -> type:
    """The generated class of ``pkg/msg/Type``.

    Raises
    ------
    LookupError
        When the type's Python package is not installed (e.g. ``test_msgs``).
    """
    pkg, ns, name = split_type_name(type_name)
    try:
        cls = getattr(importlib.import_module(f'{pkg}.{ns}'), name)
    except (ImportError, AttributeError):
        raise LookupError(f'message type {type_name} is not installed') from None
    return cls
