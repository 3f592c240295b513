"""Streaming decoder: property-based fuzzing (never raises, recovers every intact frame), accounting."""

import pytest
from cobs import cobs
from hypothesis import given, settings
from hypothesis import strategies as st

from tvc_daq_bridge import protocol as p
from tvc_daq_bridge.protocol import MAX_WIRE
from tvc_daq_bridge.stream import StreamDecoder


def frame(seq: int, t_us: int | None = None) -> p.SensorFrame:
    return p.SensorFrame(seq % p.SEQ_MODULO, (t_us if t_us is not None else seq * 20000) % (1 << 32),
                         p.STATUS_GIMBAL_ENCODERS, 0, (seq % 100, -1, 16384), (1, 2, 3), (0, 0, 16000),
                         (-3, -2, -1), (seq, -seq), (0, 0), (409, 410, 411, 412, 716, 0, 1, 1023),
                         (seq * 7, -seq))


def valve(seq: int) -> p.ValveFrame:
    return p.ValveFrame(seq, p.FLAG_REPLY_VALID, seq, seq * 20000,
                        (p.ValveProfile(seq % 200, 0, 0, ((100, seq % 1000),)), p.NULL_PROFILE))


def feed_in_chunks(dec: StreamDecoder, data: bytes, cuts) -> list:
    out, last = [], 0
    for c in sorted(set(cuts)) + [len(data)]:
        c = min(c, len(data))
        out += dec.feed(data[last:c])
        last = max(last, c)
    return out


@settings(max_examples=400, deadline=None, database=None, derandomize=True)
@given(st.binary(max_size=3000), st.lists(st.integers(0, 3000), max_size=20))
def test_random_bytes_never_raise(data, cuts):
    dec = StreamDecoder()
    frames = feed_in_chunks(dec, data, cuts)
    assert dec.stats.frames == len(frames)
    assert dec.stats.bytes == len(data)
    assert dec.stats.bytes_discarded <= len(data)


@settings(max_examples=400, deadline=None, database=None, derandomize=True)
@given(st.binary(max_size=2000), st.integers(0, 60000), st.integers(1, 6),
       st.lists(st.integers(0, 5000), max_size=15))
def test_every_intact_frame_after_garbage_is_recovered(garbage, seq0, n, cuts):
    frames = [frame(seq0 + k) for k in range(n)]
    data = garbage + b''.join(p.encode(f) for f in frames)
    got = feed_in_chunks(StreamDecoder(), data, cuts)
    assert got[-n:] == frames


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(st.lists(st.tuples(st.booleans(), st.binary(max_size=300)), min_size=1, max_size=12),
       st.lists(st.integers(0, 5000), max_size=10))
def test_frames_interleaved_with_garbage_all_come_through(parts, cuts):
    """Garbage between frames (no matter its content) costs no intact frame."""
    data, expected = b'', []
    for k, (is_valve, garbage) in enumerate(parts):
        f = valve(k) if is_valve else frame(k)
        data += garbage + p.encode(f)
        expected.append(f)
    got = feed_in_chunks(StreamDecoder(), data, cuts)
    assert [g for g in got if g in expected] == expected


@pytest.mark.parametrize('victim', [0, 4, 9])
def test_one_corrupted_byte_costs_exactly_its_frame(victim):
    """Resynchronisation within one frame, wherever the byte is hit (delimiters included):
    every byte of the first, a middle and the last frame, with several flip patterns."""
    frames = [frame(k) for k in range(10)]
    clean = [p.encode(f) for f in frames]
    for offset in range(len(clean[victim])):
        for xor in (0x01, 0x80, 0xFF, 1 + (offset * 37) % 255):
            wires = [bytearray(w) for w in clean]
            wires[victim][offset] ^= xor
            dec = StreamDecoder()
            got = dec.feed(b''.join(wires) + b'\x00')  # the next frame's delimiter ends the stream
            assert got == frames[:victim] + frames[victim + 1:], (offset, xor)
            assert dec.stats.seq_gaps == (1 if 0 < victim < 9 else 0)
            assert dec.stats.resyncs >= 1


def test_sequence_accounting():
    dec = StreamDecoder()
    seqs = [65533, 65534, 65535, 0, 1, 4, 5, 5, 3, 6]       # wrap, a gap of 2, a duplicate, a reorder
    dec.feed(b''.join(p.encode(frame(s)) for s in seqs))
    st = dec.stats
    assert st.frames == len(seqs)
    assert (st.seq_gaps, st.gap_events) == (2 + 2, 2)       # 2..3 missing, then 3 -> 6 skips 4, 5
    assert st.seq_out_of_order == 2                         # 5 again, then 3


def test_error_counters():
    dec = StreamDecoder()
    good = p.encode(frame(1))
    packet = bytearray(p.sensor_packet(frame(1)))
    packet[20] ^= 0x10                                        # payload changed, crc kept
    bad_crc = b'\x00' + cobs.encode(bytes(packet)) + b'\x00'
    data = bad_crc + b'\x00\x05\x01\x00' + good              # a framing error in between
    assert dec.feed(data) == [frame(1)]
    assert dec.stats.crc_errors == 1
    assert dec.stats.framing_errors + dec.stats.format_errors + dec.stats.crc_errors == dec.stats.resyncs


def test_long_run_without_delimiter_is_bounded_and_recovers():
    dec = StreamDecoder()
    out = []
    for _ in range(100):
        out += dec.feed(b'\x55' * 1000)
        assert len(dec._pending) <= MAX_WIRE
    out += dec.feed(p.encode(frame(3)))
    assert out == [frame(3)]
    assert dec.stats.overflows == 1 and dec.stats.resyncs == 1
    assert dec.stats.bytes_discarded == 100_000


def test_accept_filter_counts_other_types():
    dec = StreamDecoder(accept=(p.SensorFrame,))
    assert dec.feed(p.encode(valve(1)) + p.encode(frame(2))) == [frame(2)]
    assert dec.stats.unexpected_type == 1
