"""Plain-loop fuzz: >= 100,000 corrupted frames through the streaming decoder, in CI.

A long stream of sensor and valve frames is damaged frame by frame (byte
flips, deletions, insertions inside the frame, truncation, garbage between
frames); the decoder must return exactly the frames whose encoding survived intact
between two delimiters (found by a plain split of the stream, no COBS or
CRC involved), in order, and nothing else.  Damage that only removes a
delimiter (a deleted or truncated 0x00) leaves the frame intact: every frame
brings its own leading delimiter and the previous one's trailing one.
"""

import numpy as np

from tvc_daq_bridge import protocol as p
from tvc_daq_bridge.stream import StreamDecoder

N_FRAMES = 180_000
P_DAMAGE = 0.6          # ~108,000 damaged frames


def make_frame(k: int):
    if k % 10 == 9:
        return p.ValveFrame(k & 0xFFFF, p.FLAG_REPLY_VALID, (k - 1) & 0xFFFF, (k * 20000) & 0xFFFFFFFF,
                            (p.ValveProfile(k % 200, 0, 0, ((1000, k % 5000), (1000, -(k % 5000)))),
                             p.NULL_PROFILE))
    return p.SensorFrame(k & 0xFFFF, (k * 20000) & 0xFFFFFFFF, p.STATUS_GIMBAL_ENCODERS, 0,
                         (k % 30000, -1, 16384), (1, 2, 3), (0, 0, 16000), (-3, -2, -1), (k, -k), (0, 0),
                         (409, 410, 411, 412, 716, 0, 0, k % 1024), (k % 8_000_000, -7))


def test_fuzz_100k_corrupted_frames():
    rng = np.random.default_rng(20261213)
    damage = rng.random(N_FRAMES) < P_DAMAGE
    kind = rng.integers(0, 4, N_FRAMES)
    garbage_between = rng.random(N_FRAMES) < 0.05
    noise = rng.integers(0, 256, 64 * N_FRAMES, dtype=np.uint8).tobytes()
    positions = rng.random((N_FRAMES, 3))
    xors = rng.integers(1, 256, (N_FRAMES, 3))
    chunks, cores = [], {}
    for k in range(N_FRAMES):
        f = make_frame(k)
        wire = p.encode(f)
        cores[wire[1:-1]] = f
        if garbage_between[k]:
            chunks.append(noise[64 * k:64 * k + 1 + k % 60])
        if not damage[k]:
            chunks.append(wire)
            continue
        b = bytearray(wire)
        n = len(b)
        i = int(positions[k, 0] * n)
        if kind[k] == 0:                     # one to three flipped bytes, delimiters included
            for j in range(1 + k % 3):
                b[int(positions[k, j] * n)] ^= int(xors[k, j])
        elif kind[k] == 1:                   # a lost byte (UART overrun)
            del b[i]
        elif kind[k] == 2:                   # inserted line noise inside the frame
            b[max(i, 1):max(i, 1)] = noise[64 * k:64 * k + 1 + k % 8]
        else:                                # truncated (sender reset mid-frame)
            b = b[:max(i, 2)]
        chunks.append(bytes(b))
    stream = b''.join(chunks)
    intact = [cores[piece] for piece in stream.split(b'\x00') if piece in cores]
    dec = StreamDecoder()
    cuts = np.sort(rng.integers(0, len(stream), 2000))
    got, last = [], 0
    for c in list(cuts) + [len(stream)]:
        got += dec.feed(stream[last:c])
        last = c
    assert int(damage.sum()) >= 100_000
    assert got == intact
    st = dec.stats
    assert st.frames == len(intact)
    assert N_FRAMES - len(intact) >= 100_000 - 2000     # nearly all damage destroys its frame
    assert st.resyncs >= N_FRAMES - len(intact)         # every lost frame was discarded somewhere
    assert st.crc_errors > 0 and st.framing_errors > 0
