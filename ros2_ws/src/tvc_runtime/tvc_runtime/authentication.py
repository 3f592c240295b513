"""Message authentication in the manner of MAVLink 2 message signing (ROS-free).

The messages that move the valves (``attitude``, ``valves/demand``,
``valves/command``) carry a tag (``tvc_interfaces/Auth``: sender, counter,
tag) that only the holder of the sender's key can compute, so a stranger on
the DDS domain can neither forge nor alter nor replay them.

What is signed
    HMAC-SHA256 (:mod:`hmac`, RFC 2104 / RFC 4231) under the sender's 32-byte
    key over :func:`signed_data`: a domain-separation prefix, the message
    type's name, the sender id, the counter and the message's canonical
    encoding (:func:`encode`: every field but ``auth``, header stamp and
    frame_id included, in declaration order, little-endian, lengths before
    strings and sequences, no padding).  The message's CDR serialization is
    not used: rclpy leaves its alignment padding uninitialised, so the same
    message serializes to different bytes.

Tag length
    :data:`TAG_BYTES` = 16 (128 bits), not MAVLink's 6: MAVLink truncates to
    48 bits to keep a radio frame short; here a message is a few hundred bytes
    on a local DDS domain and 10 more bytes cost nothing, while 128 bits put a
    forgery out of reach of any number of tries (NIST SP 800-107 rev. 1,
    sec. 5.3.3, recommends at least 64 bits; RFC 4231 tests the 128-bit
    truncation).

Counter (MAVLink's 48-bit timestamp in 10 us units)
    A 64-bit count of microseconds of the sender's UTC wall clock, and at
    least the previous value + 1 (:class:`Signer`): strictly increasing within a
    run, and across a restart as long as the clock does not step back (a
    sender whose clock stepped back is rejected as ``REPLAYED``/``STALE`` until
    it catches up: the valves go to null, never the other way).

Freshness rule (:class:`Verifier`)
    A receiver accepts a message only from the one sender configured for that
    topic, with a valid tag, a counter above the last one it accepted from that
    sender (``REPLAYED`` otherwise) and within ``window`` seconds of its own
    wall clock either way (``STALE``, ``FUTURE``): a genuine message withheld
    and replayed later is refused even by a receiver that restarted.  The graph
    runs on one host (one clock); across hosts, the clocks must agree within the
    window (NTP).

Keys
    One key per sender (:data:`SENDERS`), in ``<key_dir>/<sender>.key`` (64 hex
    digits), files 0600 in a 0700 directory owned by the user
    (:func:`create_keys`, :func:`load_key` refuses anything else).  A receiver
    holds the key of the sender it accepts: HMAC is symmetric, so, as with
    MAVLink's link key, whoever can read a key can sign as that sender.
"""

from __future__ import annotations

import enum
import hmac
import operator
import os
import secrets
import stat
import struct
import time
from pathlib import Path
from typing import Callable

from tvc_model.param_spec import Param

#: Bytes of the truncated HMAC-SHA256 tag (module docstring: why 16).
TAG_BYTES = 16
#: Bytes of a key (MAVLink's secret key is 32 bytes too).
KEY_BYTES = 32
#: The signing nodes of the graph: the attitude sources, the controller (demands), the planner (commands).
SENDERS = ('estimator', 'encoders', 'controller', 'planner')
#: s: default freshness window of a counter against the receiver's wall clock.
WINDOW = 5.0
#: Domain separation of the signed bytes (a tag of this scheme is valid nowhere else).
PREFIX = b'tvc-auth-1\0'


class Rejection(enum.Enum):
    """Why a receiver refused a message (counted per reason on /diagnostics)."""

    UNSIGNED = 'unsigned'            # no sender: a message without authentication
    WRONG_SENDER = 'wrong_sender'    # signed by another sender than the one configured for the topic
    BAD_TAG = 'bad_tag'              # the tag does not match the message (forged or altered)
    REPLAYED = 'replayed'            # genuine, but its counter is not above the last one accepted
    STALE = 'stale'                  # genuine, but its counter is older than the window
    FUTURE = 'future'                # genuine, but its counter is ahead of the clock by more than the window


class KeyFileError(ValueError):
    """A key directory or key file that must not be used (missing, malformed, readable by others)."""


def wall_us() -> int:
    """Microseconds of the UTC wall clock (the counter's time base)."""
    return time.time_ns() // 1000


def signed_data(type_name: str, sender: str, counter: int, body: bytes) -> bytes:
    """The bytes the tag is computed over: prefix, type name, sender id, counter, the encoded message."""
    return b''.join((PREFIX, type_name.encode(), b'\0', sender.encode(), b'\0', _U64.pack(counter), body))


def mac(key: bytes, data: bytes) -> bytes:
    """HMAC-SHA256 (RFC 2104, FIPS 180-4) of ``data`` under ``key``, truncated to :data:`TAG_BYTES`."""
    return hmac.digest(key, data, 'sha256')[:TAG_BYTES]


def compute_tag(key: bytes, type_name: str, sender: str, counter: int, body: bytes) -> bytes:
    """The tag of a message: :func:`mac` of :func:`signed_data`."""
    return mac(key, signed_data(type_name, sender, counter, body))


# --- canonical encoding -------------------------------------------------------
_U32, _U64 = struct.Struct('<I'), struct.Struct('<Q')
#: rosidl scalar type -> struct code (little-endian, standard sizes)
_CODES = {'boolean': '?', 'octet': 'B', 'char': 'B', 'byte': 'B', 'int8': 'b', 'uint8': 'B',
          'int16': 'h', 'uint16': 'H', 'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q',
          'float': 'f', 'double': 'd'}
#: struct code -> the numpy dtype of the same little-endian bytes
_DTYPES = {'?': '?', 'B': 'u1', 'b': 'i1', 'h': '<i2', 'H': '<u2', 'i': '<i4', 'I': '<u4', 'q': '<i8',
           'Q': '<u8', 'f': '<f4', 'd': '<f8'}
_PLANS: dict[type, list[tuple[str, str, str]]] = {}


def _plan(cls) -> list[tuple[str, str, str]]:
    """(field, kind, struct code) of a rosidl message class, in declaration order (cached)."""
    plan = _PLANS.get(cls)
    if plan is None:
        plan = []
        for name, t in cls.get_fields_and_field_types().items():
            many = t.startswith('sequence<') or t.endswith(']')
            base = t[len('sequence<'):].split(',')[0].rstrip('>') if t.startswith('sequence<') else t.split('[')[0]
            if base in _CODES:
                plan.append((name, 'numbers' if many else 'number', _CODES[base]))
            elif base.startswith(('string', 'wstring')):
                plan.append((name, 'strings' if many else 'string', ''))
            else:
                plan.append((name, 'messages' if many else 'message', ''))
        _PLANS[cls] = plan
    return plan


_GROUP = 'group'
_OPS: dict[tuple[type, str | None], list] = {}


def _ops(msg, skip: str | None) -> list:
    """The encoding of ``type(msg)`` as a list of operations (cached per type).

    Nested messages are flattened into dotted paths, and consecutive numbers (across nested
    messages) are packed by one ``struct.Struct``: the same bytes as a field-by-field walk,
    several times faster (the tag is computed for every message of the chain).
    """
    key = (type(msg), skip)
    ops = _OPS.get(key)
    if ops is not None:
        return ops
    ops, paths, codes = [], [], []

    def flush() -> None:
        if paths:
            get = operator.attrgetter(*paths)
            ops.append((_GROUP, get if len(paths) > 1 else (lambda m, g=get: (g(m),)),
                        struct.Struct('<' + ''.join(codes))))
            paths.clear()
            codes.clear()

    def walk(m, prefix: str) -> None:
        for name, kind, code in _plan(type(m)):
            if not prefix and name == skip:
                continue
            path = prefix + name
            if kind == 'number':
                paths.append(path)
                codes.append(code)
            elif kind == 'message':
                walk(getattr(m, name), path + '.')
            else:
                flush()
                ops.append((kind, operator.attrgetter(path), code))

    walk(msg, '')
    flush()
    _OPS[key] = ops
    return ops


def encode(msg, skip: str | None = 'auth') -> bytes:
    """The canonical encoding of a ROS message object: every field but the top-level ``skip``.

    Duck-typed on the rosidl Python message interface (``get_fields_and_field_types``), so it
    needs no rclpy: fields in declaration order, numbers little-endian at their standard size,
    strings as UTF-8 and every string, sequence or array after its length (uint32), nested
    messages inline.  Two messages encode alike exactly when every field is equal.
    """
    out = []
    for kind, get, x in _ops(msg, skip):
        v = get(msg)
        if kind is _GROUP:
            out.append(x.pack(*v))
        elif kind == 'string':
            b = v.encode()
            out.append(_U32.pack(len(b)) + b)
        elif kind == 'numbers':      # fixed-size arrays are numpy arrays: their bytes at once
            out.append(_U32.pack(len(v)) + (v.astype(_DTYPES[x], copy=False).tobytes() if hasattr(v, 'astype')
                                            else struct.pack(f'<{len(v)}{x}', *v)))
        elif kind == 'strings':
            out.append(_U32.pack(len(v)) + b''.join(_U32.pack(len(b)) + b for b in (t.encode() for t in v)))
        else:
            out.append(_U32.pack(len(v)) + b''.join(encode(m, None) for m in v))
    return b''.join(out)


class Signer:
    """Counters and tags of one sender.

    Parameters
    ----------
    sender : str
        The sender id written into every message (:data:`SENDERS`).
    key : bytes
        The sender's key.
    clock : callable, optional
        Wall clock in us (:func:`wall_us`); tests inject one.
    """

    def __init__(self, sender: str, key: bytes, clock: Callable[[], int] = wall_us):
        if not sender:
            raise ValueError('a signer needs a sender id')
        self.sender, self._key, self._clock, self._last = sender, key, clock, 0

    def next_counter(self) -> int:
        """The counter of the next message: the wall clock in us, and above the last one."""
        self._last = max(self._last + 1, self._clock())
        return self._last

    def sign(self, type_name: str, body: bytes) -> tuple[str, int, bytes]:
        """(sender, counter, tag) of a message encoded as ``body`` (:func:`encode`)."""
        counter = self.next_counter()
        return self.sender, counter, compute_tag(self._key, type_name, self.sender, counter, body)


class Verifier:
    """The freshness rule of one receiving topic: accept ``accept``'s genuine, fresh messages only.

    Parameters
    ----------
    accept : str
        The only sender accepted.
    key : bytes
        That sender's key.
    window : float
        s: largest distance of a counter from the receiver's wall clock.
    clock : callable, optional
        Wall clock in us (:func:`wall_us`).

    Attributes
    ----------
    accepted : int
        Messages accepted so far.
    rejected : dict of Rejection to int
        Messages refused so far, by reason.
    """

    def __init__(self, accept: str, key: bytes, window: float = WINDOW, clock: Callable[[], int] = wall_us):
        if not accept:
            raise ValueError('a verifier needs the sender it accepts')
        if not window > 0:
            raise ValueError(f'window {window}: must be > 0 s')
        self.accept, self._key, self._window_us, self._clock = accept, key, int(window * 1e6), clock
        self.last_counter: int | None = None
        self.accepted = 0
        self.rejected = {r: 0 for r in Rejection}

    def check(self, sender: str, counter: int, tag: bytes, type_name: str, body: bytes) -> Rejection | None:
        """None if the message is accepted (and its counter becomes the last one), else the reason.

        ``body`` is the message's :func:`encode`.  The tag is checked before the counter, so a
        message that is not genuine never moves the receiver's state.
        """
        why = self._why(sender, counter, tag, type_name, body)
        if why is None:
            self.last_counter = counter
            self.accepted += 1
        else:
            self.rejected[why] += 1
        return why

    def _why(self, sender, counter, tag, type_name, body) -> Rejection | None:
        if not sender:
            return Rejection.UNSIGNED
        if sender != self.accept:
            return Rejection.WRONG_SENDER
        if not hmac.compare_digest(tag, compute_tag(self._key, type_name, sender, counter, body)):
            return Rejection.BAD_TAG
        if self.last_counter is not None and counter <= self.last_counter:
            return Rejection.REPLAYED
        now = self._clock()
        if now - counter > self._window_us:
            return Rejection.STALE
        if counter - now > self._window_us:
            return Rejection.FUTURE
        return None


# --- keys -------------------------------------------------------------------
def key_path(key_dir: str | os.PathLike, sender: str) -> Path:
    """The key file of ``sender`` in ``key_dir``."""
    return Path(key_dir).expanduser() / f'{sender}.key'


def create_keys(key_dir: str | os.PathLike, senders=SENDERS, force: bool = False) -> list[Path]:
    """Write a new random key for each sender: files 0600 in a directory 0700.

    Raises
    ------
    FileExistsError
        If a key exists already and ``force`` is false (nothing is written then).
    """
    d = Path(key_dir).expanduser()
    paths = [key_path(d, s) for s in senders]
    existing = [p for p in paths if p.exists()]
    if existing and not force:
        raise FileExistsError(f'{existing[0]} exists: --force replaces the keys (every node must then '
                              'restart with the new ones)')
    d.mkdir(mode=0o700, parents=True, exist_ok=True)
    os.chmod(d, 0o700)
    for path in paths:
        tmp = path.with_suffix('.key.new')
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        try:
            os.fchmod(fd, 0o600)
            os.write(fd, secrets.token_bytes(KEY_BYTES).hex().encode() + b'\n')
        finally:
            os.close(fd)
        os.replace(tmp, path)
    return paths


def _private(path: Path, what: str) -> None:
    st = path.stat()
    if st.st_uid != os.getuid():
        raise KeyFileError(f'{what} {path} is not owned by this user')
    if stat.S_IMODE(st.st_mode) & 0o077:
        raise KeyFileError(f'{what} {path} is accessible to group or others '
                           f'(mode {stat.S_IMODE(st.st_mode):04o}): chmod go-rwx, or make new keys')


def load_key(key_dir: str | os.PathLike, sender: str) -> bytes:
    """The key of ``sender`` from ``key_dir``, after checking that only the user can read it.

    Raises
    ------
    KeyFileError
        If the directory or the file is missing, not private to the user, or the file does not
        hold :data:`KEY_BYTES` bytes in hex.
    """
    d = Path(key_dir).expanduser()
    path = key_path(d, sender)
    hint = f'(tools/ros2run tvc_bringup keys create {key_dir})'
    if not d.is_dir():
        raise KeyFileError(f'key directory {d} does not exist {hint}')
    if not path.is_file():
        raise KeyFileError(f'no key for {sender!r}: {path} does not exist {hint}')
    _private(d, 'key directory')
    _private(path, 'key file')
    text = path.read_text().strip()
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b''
    if len(key) != KEY_BYTES:
        raise KeyFileError(f'{path}: expected {2 * KEY_BYTES} hex digits')
    return key


def check_keys(key_dir: str | os.PathLike, senders=SENDERS) -> list[str]:
    """What is wrong with the keys of ``senders`` in ``key_dir`` (empty: all usable)."""
    problems = []
    for s in senders:
        try:
            load_key(key_dir, s)
        except (KeyFileError, OSError) as exc:
            problems.append(str(exc))
    return problems


# --- node parameters --------------------------------------------------------
def auth_params(sender: str = '', accept: str = '') -> list[Param]:
    """The authentication parameters of a node that signs as ``sender`` and/or accepts ``accept``.

    ``auth.key_dir`` is a path: the keys themselves never pass through a parameter, a command
    line or a bag.
    """
    params = [Param('auth.key_dir', '', "directory of the graph's keys (tools/ros2run tvc_bringup keys "
                    "create DIR); '' = authentication off")]
    if sender:
        params.append(Param('auth.sender', sender, 'sender id this node signs with (its key: '
                            '<auth.key_dir>/<id>.key)', choices=SENDERS))
    if accept:
        params += [Param('auth.accept', accept, 'the only sender accepted on the authenticated input',
                         choices=SENDERS),
                   Param('auth.window', WINDOW, "largest distance of a message's counter from this "
                         "node's wall clock", 's', lo=0.01, hi=60.0)]
    return params
