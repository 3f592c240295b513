"""The ROS-free authentication core: RFC 4231 vectors, tampering, replay, senders, key files."""

import os
import stat
import struct

import pytest

from geometry_msgs.msg import Vector3
from std_msgs.msg import Header
from tvc_interfaces.msg import SpoolProfile, ValveCommand, ValveDemand

from tvc_runtime.authentication import (KEY_BYTES, SENDERS, TAG_BYTES, KeyFileError, Rejection, Signer,
                                        Verifier, check_keys, compute_tag, create_keys, encode, key_path,
                                        load_key, mac, signed_data)

#: RFC 4231 sec. 4 (HMAC-SHA-256): (key, data, expected output); test case 5 gives the 128-bit truncation.
RFC4231 = [
    (b'\x0b' * 20, b'Hi There',
     'b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7'),
    (b'Jefe', b'what do ya want for nothing?',
     '5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843'),
    (b'\xaa' * 20, b'\xdd' * 50,
     '773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe'),
    (bytes(range(1, 26)), b'\xcd' * 50,
     '82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b'),
    (b'\x0c' * 20, b'Test With Truncation', 'a3b6167473100ee06e0c796c2955552b'),
    (b'\xaa' * 131, b'Test Using Larger Than Block-Size Key - Hash Key First',
     '60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54'),
    (b'\xaa' * 131, b'This is a test using a larger than block-size key and a larger than block-size data. '
     b'The key needs to be hashed before being used by the HMAC algorithm.',
     '9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2'),
]
KEY, OTHER_KEY = bytes(range(KEY_BYTES)), bytes(range(1, KEY_BYTES + 1))
TYPE, BODY = 'tvc_interfaces/ValveCommand', bytes(range(200))
NOW = 1_800_000_000_000_000     # us


class Clock:
    def __init__(self, t=NOW):
        self.t = t

    def __call__(self):
        return self.t


@pytest.mark.parametrize('key, data, expected', RFC4231)
def test_rfc4231_vectors_truncated_to_the_tag(key, data, expected):
    assert TAG_BYTES == 16
    assert mac(key, data).hex() == expected[:2 * TAG_BYTES]


def test_the_tag_covers_type_sender_counter_and_every_byte_of_the_message():
    tag = compute_tag(KEY, TYPE, 'planner', NOW, BODY)
    assert tag == mac(KEY, signed_data(TYPE, 'planner', NOW, BODY))
    assert compute_tag(KEY, 'tvc_interfaces/ValveDemand', 'planner', NOW, BODY) != tag
    assert compute_tag(KEY, TYPE, 'plannex', NOW, BODY) != tag
    assert compute_tag(KEY, TYPE, 'planner', NOW + 1, BODY) != tag
    assert compute_tag(OTHER_KEY, TYPE, 'planner', NOW, BODY) != tag
    for i in range(len(BODY)):
        tampered = bytearray(BODY)
        tampered[i] ^= 0x01
        assert compute_tag(KEY, TYPE, 'planner', NOW, bytes(tampered)) != tag, i
    assert compute_tag(KEY, TYPE, 'planner', NOW, BODY[:-1]) != tag


def test_the_canonical_encoding_is_every_field_but_auth_little_endian_without_padding():
    cmd = ValveCommand(step=7, null=True, valves=[SpoolProfile(start_angle=0.5, durations=[0.25]), SpoolProfile()])
    cmd.header = Header(frame_id='ab')
    cmd.header.stamp.sec, cmd.header.stamp.nanosec = -1, 3
    cmd.auth.sender, cmd.auth.counter = 'planner', 99
    f64 = struct.Struct('<d').pack
    profile = (f64(0.5) + f64(0.0) + f64(0.0) + struct.pack('<Id', 1, 0.25) + struct.pack('<I', 0),
               f64(0.0) * 3 + struct.pack('<II', 0, 0))
    expected = struct.pack('<iI', -1, 3) + struct.pack('<I', 2) + b'ab' + struct.pack('<Q', 7) + \
        struct.pack('<I', 2) + profile[0] + profile[1] + b'\x01'
    assert encode(cmd) == expected
    assert encode(Vector3(x=1.0, y=2.0, z=3.0), skip=None) == struct.pack('<3d', 1.0, 2.0, 3.0)
    # what CDR would pad (a 2-byte string before an 8-byte integer) does not exist here
    assert len(encode(cmd)) == len(expected)
    demand = ValveDemand(output=[1.5, -2.0], saturated=[True, False], status=3, reason='r')

    def array(code, values):
        return struct.pack(f'<I{len(values)}{code}', len(values), *values)

    assert encode(demand) == struct.pack('<iII', 0, 0, 0) + array('d', [1.5, -2.0]) + array('d', [0.0, 0.0]) * 4 + \
        array('?', [True, False]) + struct.pack('<BI', 3, 1) + b'r'


def _signed(signer, body=BODY):
    return signer.sign(TYPE, body)


def _check(verifier, sender, counter, tag, body=BODY):
    return verifier.check(sender, counter, tag, TYPE, body)


def test_genuine_fresh_messages_are_accepted_and_counters_increase():
    clock = Clock()
    signer, verifier = Signer('planner', KEY, clock), Verifier('planner', KEY, 5.0, clock)
    counters = []
    for _ in range(3):                   # the clock stands still: the counter still increases
        msg = _signed(signer)
        counters.append(msg[1])
        assert _check(verifier, *msg) is None
    assert counters == [NOW, NOW + 1, NOW + 2]
    clock.t += 1_000_000
    assert signer.next_counter() == NOW + 1_000_000
    assert verifier.accepted == 3 and not any(verifier.rejected.values())


def test_tampered_replayed_wrong_sender_and_unsigned_are_rejected_by_reason():
    clock = Clock()
    signer, verifier = Signer('planner', KEY, clock), Verifier('planner', KEY, 5.0, clock)
    sender, counter, tag = _signed(signer)
    tampered = bytearray(BODY)
    tampered[17] ^= 0x80
    assert _check(verifier, sender, counter, tag, bytes(tampered)) is Rejection.BAD_TAG
    assert _check(verifier, sender, counter + 1, tag) is Rejection.BAD_TAG       # counter altered
    assert _check(verifier, sender, counter, bytes(TAG_BYTES)) is Rejection.BAD_TAG
    assert _check(verifier, sender, counter, tag) is None
    assert _check(verifier, sender, counter, tag) is Rejection.REPLAYED          # the same message again
    older = Signer('planner', KEY, Clock(NOW - 10))      # genuine, but older than the last accepted
    assert _check(verifier, *_signed(older)) is Rejection.REPLAYED
    stranger = Signer('controller', KEY, clock)          # even with the right key, another id
    assert _check(verifier, *_signed(stranger)) is Rejection.WRONG_SENDER
    impostor = Signer('planner', OTHER_KEY, clock)        # the right id, another key
    assert _check(verifier, *_signed(impostor)) is Rejection.BAD_TAG
    assert _check(verifier, '', 0, bytes(TAG_BYTES)) is Rejection.UNSIGNED
    assert verifier.accepted == 1
    assert verifier.rejected == {Rejection.BAD_TAG: 4, Rejection.REPLAYED: 2, Rejection.WRONG_SENDER: 1,
                                 Rejection.UNSIGNED: 1, Rejection.STALE: 0, Rejection.FUTURE: 0}


def test_freshness_window_refuses_withheld_and_future_messages_even_after_a_restart():
    clock = Clock()
    signer = Signer('estimator', KEY, clock)
    withheld = _signed(signer)
    clock.t += 6_000_000                                 # 6 s later, a receiver that never saw it
    verifier = Verifier('estimator', KEY, 5.0, clock)
    assert _check(verifier, *withheld) is Rejection.STALE
    ahead = Signer('estimator', KEY, Clock(clock.t + 6_000_000))
    assert _check(verifier, *_signed(ahead)) is Rejection.FUTURE
    assert verifier.last_counter is None                 # refused messages do not move the state
    assert _check(verifier, *_signed(signer)) is None


def test_invalid_configuration_is_refused():
    with pytest.raises(ValueError):
        Signer('', KEY)
    with pytest.raises(ValueError):
        Verifier('', KEY)
    with pytest.raises(ValueError):
        Verifier('planner', KEY, 0.0)


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


def test_create_keys_writes_private_files_and_refuses_to_overwrite(tmp_path):
    d = tmp_path / 'keys'
    paths = create_keys(d)
    assert _mode(d) == 0o700 and sorted(p.name for p in d.iterdir()) == sorted(f'{s}.key' for s in SENDERS)
    keys = {s: load_key(d, s) for s in SENDERS}
    assert all(_mode(p) == 0o600 for p in paths)
    assert all(len(k) == KEY_BYTES for k in keys.values()) and len(set(keys.values())) == len(SENDERS)
    with pytest.raises(FileExistsError):
        create_keys(d)
    assert {s: load_key(d, s) for s in SENDERS} == keys
    create_keys(d, force=True)
    assert all(load_key(d, s) != keys[s] for s in SENDERS)
    assert check_keys(d) == []


@pytest.mark.parametrize('mode', [0o640, 0o604, 0o660, 0o644])
def test_key_files_readable_by_group_or_others_are_refused(tmp_path, mode):
    create_keys(tmp_path / 'k')
    os.chmod(key_path(tmp_path / 'k', 'planner'), mode)
    with pytest.raises(KeyFileError, match='group or others'):
        load_key(tmp_path / 'k', 'planner')
    assert len(check_keys(tmp_path / 'k')) == 1


def test_open_directory_missing_and_malformed_keys_are_refused(tmp_path):
    d = tmp_path / 'k'
    with pytest.raises(KeyFileError, match='does not exist'):
        load_key(d, 'planner')
    create_keys(d, senders=('planner',))
    with pytest.raises(KeyFileError, match='no key'):
        load_key(d, 'controller')
    os.chmod(d, 0o755)
    with pytest.raises(KeyFileError, match='group or others'):
        load_key(d, 'planner')
    os.chmod(d, 0o700)
    key_path(d, 'planner').write_text('abcd\n')
    with pytest.raises(KeyFileError, match='hex digits'):
        load_key(d, 'planner')
