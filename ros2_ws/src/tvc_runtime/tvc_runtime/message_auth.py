"""Sign and verify the ``auth`` field of ROS messages (the shell of :mod:`tvc_runtime.authentication`).

A message is signed over its canonical encoding
(:func:`tvc_runtime.authentication.encode`: every field but ``auth``) with its
type, sender id and counter.  A node builds a :class:`MessageSigner` for what it publishes and a
:class:`MessageVerifier` for what it takes, from its ``auth.*`` parameters
(:func:`tvc_runtime.authentication.auth_params`); with ``auth.key_dir`` empty
both are off (sign nothing, accept everything).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from .authentication import Rejection, Signer, Verifier, encode, load_key


def _type_name(msg_type) -> str:
    return f'{msg_type.__module__.split(".")[0]}/{msg_type.__name__}'


class MessageSigner:
    """Signs every message of one type a node publishes, as ``auth.sender``.

    Parameters
    ----------
    values : dict
        The node's parameter values (``auth.key_dir``, ``auth.sender``).
    msg_type : type
        The message type (with an ``auth`` field).

    Raises
    ------
    tvc_runtime.authentication.KeyFileError
        If the key cannot be used (a ValueError: exit status 2 through the runner).
    """

    def __init__(self, values: dict[str, Any], msg_type):
        key_dir = values['auth.key_dir']
        self.enabled = bool(key_dir)
        self._type = _type_name(msg_type)
        self._signer = Signer(values['auth.sender'], load_key(key_dir, values['auth.sender'])) \
            if self.enabled else None

    def sign(self, msg) -> None:
        """Fill ``msg.auth`` (sender, next counter, tag) just before it is published."""
        if not self.enabled:
            return
        a = msg.auth
        a.sender, a.counter, tag = self._signer.sign(self._type, encode(msg))
        a.tag = np.frombuffer(tag, dtype=np.uint8)


class MessageVerifier:
    """Accepts only ``auth.accept``'s genuine and fresh messages on one topic; counts the rest.

    Parameters
    ----------
    node : rclpy.node.Node
        For the (throttled) log of rejections.
    values : dict
        The node's parameter values (``auth.key_dir``, ``auth.accept``, ``auth.window``).
    msg_type : type
        The message type (with an ``auth`` field).
    topic : str
        The topic, as named in the log and on /diagnostics.

    Raises
    ------
    tvc_runtime.authentication.KeyFileError
        If the key cannot be used.
    """

    def __init__(self, node, values: dict[str, Any], msg_type, topic: str):
        key_dir = values['auth.key_dir']
        self.enabled = bool(key_dir)
        self._node, self._type, self.topic = node, _type_name(msg_type), topic
        self.core = Verifier(values['auth.accept'], load_key(key_dir, values['auth.accept']),
                             values['auth.window']) if self.enabled else None
        self._reported = 0

    def accept(self, msg) -> bool:
        """Whether ``msg`` may be acted on; a refused one is counted and logged (throttled)."""
        if not self.enabled:
            return True
        a = msg.auth
        why = self.core.check(a.sender, a.counter, a.tag.tobytes(), self._type, encode(msg))
        if why is None:
            return True
        self._node.get_logger().warning(
            f'rejected {self.topic} ({why.value}: sender {a.sender!r}, counter {a.counter}; accepting '
            f'{self.core.accept!r} only): treated as no message', throttle_duration_sec=1.0)
        return False

    @property
    def rejected(self) -> int:
        """Messages refused so far."""
        return sum(self.core.rejected.values()) if self.enabled else 0

    def statuses(self, node_name: str) -> list[DiagnosticStatus]:
        """The /diagnostics status of this topic's authentication (none when it is off).

        WARN when messages were refused since the last report, with the counts by reason.
        """
        if not self.enabled:
            return []
        rejected = self.rejected
        new, self._reported = rejected - self._reported, rejected
        st = DiagnosticStatus(name=f'{node_name}: {self.topic} authentication', hardware_id='tvc_auth',
                              level=DiagnosticStatus.WARN if new else DiagnosticStatus.OK,
                              message=(f'{new} {self.topic} messages rejected since the last report'
                                       if new else f'accepting {self.core.accept} only'))
        st.values = [KeyValue(key='accept', value=self.core.accept),
                     KeyValue(key='accepted', value=str(self.core.accepted)),
                     KeyValue(key='rejected', value=str(rejected))] + \
            [KeyValue(key=f'rejected.{r.value}', value=str(self.core.rejected[r])) for r in Rejection]
        return [st]
