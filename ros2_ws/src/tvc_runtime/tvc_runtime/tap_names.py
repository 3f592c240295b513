"""Names of the nodes that hold a node's :class:`~tvc_runtime.topic_tap.TopicTap` (no ROS import).

A tap's subscriptions are its owner's in all but the node name: graph checks
that ask whether a node subscribes a topic (the lock-step plant's start
handshake, the access-policy test) count its tap's too.
"""

from __future__ import annotations


def tap_name(owner: str) -> str:
    """Name of the tap node of node ``owner``: hidden (leading ``_``), in the owner's namespace."""
    return f'_{owner}_tap'


def node_names(owner: str) -> tuple[str, str]:
    """The names under which node ``owner``'s subscriptions appear: its own and its tap's."""
    return owner, tap_name(owner)
