"""Signing and verifying the three authenticated messages: every field is covered by the tag."""

import array
import copy

import numpy as np
import pytest
import rclpy.logging
from geometry_msgs.msg import Quaternion, Vector3
from tvc_interfaces.msg import Attitude, SpoolProfile, ValveCommand, ValveDemand

from tvc_runtime.authentication import Rejection, create_keys
from tvc_runtime.message_auth import MessageSigner, MessageVerifier


class _Node:
    """What the verifier needs of a node: a logger."""

    def get_logger(self):
        return rclpy.logging.get_logger('auth_test')


def _attitude():
    m = Attitude(theta=0.1, phi=-0.2, alpha=0.05, beta=-0.07, spin_rate=0.01, source=Attitude.SOURCE_ENCODERS,
                 status=Attitude.STATUS_CALIBRATED, orientation=Quaternion(x=0.01, y=0.02, z=0.03, w=0.999),
                 angular_velocity=Vector3(x=0.1, y=0.2, z=0.3))
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 12, 340_000_000, 'base_link'
    return m


def _demand():
    m = ValveDemand(output=[10.0, -20.0], spool_angle=[0.01, -0.02], length_desired=[0.3, 0.31],
                    length_actual=[0.29, 0.32], length_error=[0.01, -0.01], saturated=[False, True],
                    status=ValveDemand.STATUS_OK, reason='ok')
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 12, 340_000_000, 'f'
    return m


def _command():
    m = ValveCommand(step=617, null=False, valves=[
        SpoolProfile(start_angle=0.01 * i, start_velocity=0.1, target_angle=0.2, durations=[0.01, 0.005],
                     accelerations=[3.0, -3.0]) for i in (1, 2)])
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 12, 340_000_000, 'f'
    return m


def _leaves(msg, path=()):
    """Paths (attribute names and list indices) of every scalar or array field of ``msg``."""
    for name in msg.get_fields_and_field_types():
        v = getattr(msg, name)
        if hasattr(v, 'get_fields_and_field_types'):
            yield from _leaves(v, path + (name,))
        elif isinstance(v, list) and v and hasattr(v[0], 'get_fields_and_field_types'):
            for i, e in enumerate(v):
                yield from _leaves(e, path + (name, i))
        else:
            yield path + (name,)


def _tampered(msg, path):
    m = copy.deepcopy(msg)
    parent = m
    for p in path[:-1]:
        parent = parent[p] if isinstance(p, int) else getattr(parent, p)
    v = getattr(parent, path[-1])
    if isinstance(v, bool):
        v = not v
    elif isinstance(v, int):
        v ^= 1
    elif isinstance(v, float):
        v += 1e-9
    elif isinstance(v, str):
        v += 'x'
    elif isinstance(v, (np.ndarray, array.array, list)):
        v = copy.copy(v)
        if isinstance(v[0], (bool, np.bool_)):
            v[0] = not v[0]
        elif isinstance(v[0], (int, np.integer)):
            v[0] ^= 1
        else:
            v[0] += 1e-9
    else:
        raise AssertionError(f'{path}: no tampering for {type(v)}')
    setattr(parent, path[-1], v)
    return m


@pytest.fixture
def keys(tmp_path):
    create_keys(tmp_path / 'keys')
    return str(tmp_path / 'keys')


def _values(keys, sender, accept):
    return {'auth.key_dir': keys, 'auth.sender': sender, 'auth.accept': accept, 'auth.window': 5.0}


@pytest.mark.parametrize('make, sender', [(_attitude, 'encoders'), (_demand, 'controller'),
                                           (_command, 'planner')])
def test_every_field_is_covered_and_a_replay_is_refused(keys, make, sender):
    signer = MessageSigner(_values(keys, sender, sender), type(make()))
    verifier = MessageVerifier(_Node(), _values(keys, sender, sender), type(make()), 'topic')
    msg = make()
    signer.sign(msg)
    assert msg.auth.sender == sender and msg.auth.tag.any()
    paths = list(_leaves(msg))
    assert ('header', 'stamp', 'sec') in paths and ('header', 'frame_id') in paths and ('auth', 'counter') in paths
    for path in paths:
        assert not verifier.accept(_tampered(msg, path)), path
    assert verifier.core.rejected[Rejection.WRONG_SENDER] == 1       # auth.sender altered
    assert verifier.core.rejected[Rejection.BAD_TAG] == len(paths) - 1
    original = copy.deepcopy(msg)
    assert verifier.accept(msg)
    assert msg == original                                            # verifying leaves the message as it was
    assert not verifier.accept(msg) and verifier.core.rejected[Rejection.REPLAYED] == 1
    signer.sign(msg)                                                  # republished: a new counter
    assert verifier.accept(msg)


def test_unsigned_and_other_senders_messages_are_refused_and_reported(keys):
    verifier = MessageVerifier(_Node(), _values(keys, 'planner', 'planner'), ValveCommand, 'valves/command')
    assert not verifier.accept(_command())                            # a stranger's, unsigned
    controller = MessageSigner(_values(keys, 'controller', 'planner'), ValveCommand)
    msg = _command()
    controller.sign(msg)                                              # genuine, but not the planner's
    assert not verifier.accept(msg)
    forged = _command()
    forged.auth.sender, forged.auth.counter = 'planner', msg.auth.counter + 1
    forged.auth.tag = msg.auth.tag                                    # a copied tag on another counter
    assert not verifier.accept(forged)
    (status,) = verifier.statuses('bridge')
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == status.WARN and values['rejected'] == '3'
    assert (values['rejected.unsigned'], values['rejected.wrong_sender'], values['rejected.bad_tag']) == ('1', '1', '1')
    (status,) = verifier.statuses('bridge')
    assert status.level == status.OK                                  # nothing new since the last report


def test_off_signs_nothing_and_accepts_everything():
    off = {'auth.key_dir': '', 'auth.sender': 'planner', 'auth.accept': 'planner', 'auth.window': 5.0}
    msg = _command()
    MessageSigner(off, ValveCommand).sign(msg)
    assert msg == _command()
    verifier = MessageVerifier(_Node(), off, ValveCommand, 'valves/command')
    assert verifier.accept(msg) and verifier.statuses('x') == []
