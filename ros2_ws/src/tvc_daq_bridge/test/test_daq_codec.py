"""Codec of protocol v1: round trips, the CRC against an independent library, the documented example."""

import os
import struct
from pathlib import Path

import pytest
from cobs import cobs
from crc import Calculator
from hypothesis import given, settings
from hypothesis import strategies as st

from tvc_daq_bridge import protocol as p

DOC = Path(__file__).resolve().parents[1] / 'docs' / 'PROTOCOL.md'

i16 = st.integers(-(1 << 15), (1 << 15) - 1)
i32 = st.integers(-(1 << 31), (1 << 31) - 1)
u16 = st.integers(0, (1 << 16) - 1)
u32 = st.integers(0, (1 << 32) - 1)
vec3 = st.tuples(i16, i16, i16)

sensor_frames = st.builds(
    p.SensorFrame, u16, u32, st.integers(0, p.STATUS_KNOWN), u16, vec3, vec3, vec3, vec3,
    st.tuples(i32, i32), st.tuples(i32, i32), st.tuples(*[st.integers(0, p.ADC_MAX)] * 8),
    st.tuples(*[st.integers(p.LOAD_CELL_MIN, p.LOAD_CELL_MAX)] * 2))
profiles = st.builds(p.ValveProfile, i16, i16, i16,
                     st.lists(st.tuples(u16, i16), max_size=p.MAX_SEGMENTS).map(tuple))
valve_frames = st.builds(p.ValveFrame, u16, st.integers(0, p.FLAGS_KNOWN), u16, u32,
                         st.tuples(profiles, profiles))


def example_sensor_frame():
    """The worked example of docs/PROTOCOL.md."""
    return p.SensorFrame(seq=0x0102, t_us=1_000_000,
                         status=p.STATUS_GIMBAL_ENCODERS | p.STATUS_CMD_SEQ_VALID, last_cmd_seq=0x0101,
                         accel_lower=(0, 0, 16384), gyro_lower=(131, -131, 0),
                         accel_upper=(0, 0, 16384), gyro_upper=(0, 0, 0), encoders=(28, -14),
                         spool=(0, 0), adc=(409, 409, 409, 409, 716, 0, 0, 0),
                         load_cells=(1000, -1000))


def example_valve_frame():
    return p.ValveFrame(seq=0x0101, flags=p.FLAG_REPLY_VALID, reply_seq=0x0101, t_start_us=980_000,
                        valves=(p.ValveProfile(10, 0, 0, ((2795, 20000), (2795, -20000))),
                                p.NULL_PROFILE))


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(sensor_frames)
def test_sensor_frame_round_trip(f):
    wire = p.encode(f)
    assert p.decode(wire) == f
    assert len(wire) == p.SENSOR_PACKET_SIZE + 3          # COBS overhead 1 + two delimiters
    assert wire[0] == 0 and wire[-1] == 0 and 0 not in wire[1:-1]


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(valve_frames)
def test_valve_frame_round_trip(f):
    wire = p.encode(f)
    assert p.decode(wire) == f
    assert len(wire) - 2 <= p.MAX_WIRE
    assert 0 not in wire[1:-1]


def test_largest_valve_packet_fits_one_cobs_block():
    seg = tuple((1, 1) for _ in range(p.MAX_SEGMENTS))
    f = p.ValveFrame(1, 0, 0, 0, (p.ValveProfile(1, 1, 1, seg),) * 2)
    packet = p.valve_packet(f)
    assert len(packet) <= p.MAX_PACKET
    assert len(cobs.encode(packet)) == len(packet) + 1


def test_crc_is_crc32_iso_hdlc_per_the_crc_library():
    calc = Calculator(p.CRC_CONFIGURATION)
    cfg = p.CRC_CONFIGURATION.value
    assert (cfg.width, cfg.polynomial, cfg.init_value, cfg.final_xor_value,
            cfg.reverse_input, cfg.reverse_output) == (32, 0x04C11DB7, 0xFFFFFFFF, 0xFFFFFFFF,
                                                       True, True)
    assert p.crc32(b'123456789') == 0xCBF43926 == calc.checksum(b'123456789')
    for n in (0, 1, 7, 80, 254):
        data = os.urandom(n)
        assert p.crc32(data) == calc.checksum(data)


def test_documented_example_frames_match_the_codec():
    doc = DOC.read_text()
    for frame in (example_sensor_frame(), example_valve_frame(), p.null_valve_frame(7)):
        packet = p.valve_packet(frame) if isinstance(frame, p.ValveFrame) else p.sensor_packet(frame)
        assert packet.hex(' ') in doc.replace('\n', ' ').replace('  ', ' ')
        assert p.encode(frame).hex(' ') in doc.replace('\n', ' ').replace('  ', ' ')


def test_sensor_layout_offsets():
    """The body layout table of the document: field offsets within the packet."""
    f = example_sensor_frame()
    pk = p.sensor_packet(f)
    assert pk[:4] == bytes([1, 1, 0x02, 0x01])
    assert struct.unpack_from('<I', pk, 4)[0] == 1_000_000
    assert struct.unpack_from('<3h', pk, 12) == (0, 0, 16384)
    assert struct.unpack_from('<2i', pk, 36) == (28, -14)
    assert struct.unpack_from('<8H', pk, 52) == (409, 409, 409, 409, 716, 0, 0, 0)
    assert struct.unpack_from('<2i', pk, 68) == (1000, -1000)
    assert struct.unpack_from('<I', pk, 76)[0] == p.crc32(pk[:76])


@pytest.mark.parametrize('field, value', [
    ('adc', (1024, 0, 0, 0, 0, 0, 0, 0)), ('load_cells', (1 << 23, 0)),
    ('accel_lower', (1 << 15, 0, 0)), ('t_us', -1), ('seq', 1 << 16)])
def test_encoder_refuses_out_of_range_fields(field, value):
    kw = {**{k: getattr(example_sensor_frame(), k) for k in p.SensorFrame.__slots__}, field: value}
    with pytest.raises(p.FrameError):
        p.encode(p.SensorFrame(**kw))


def test_encoder_refuses_bad_valve_frames():
    seg = tuple((1, 1) for _ in range(p.MAX_SEGMENTS + 1))
    with pytest.raises(p.FrameError):
        p.encode(p.ValveFrame(1, 0, 0, 0, (p.ValveProfile(0, 0, 0, seg), p.NULL_PROFILE)))
    with pytest.raises(p.FrameError):
        p.encode(p.ValveFrame(1, 0x80, 0, 0, (p.NULL_PROFILE, p.NULL_PROFILE)))
    with pytest.raises(p.FrameError):
        p.encode(p.ValveFrame(1, 0, 0, 0, (p.NULL_PROFILE,)))


def _reframe(packet: bytes, fix_crc: bool = True) -> bytes:
    if fix_crc:
        packet = packet[:-4] + struct.pack('<I', p.crc32(packet[:-4]))
    return b'\0' + cobs.encode(packet) + b'\0'


@pytest.mark.parametrize('mutate, kind', [
    (lambda pk: pk[:-1] + bytes([pk[-1] ^ 1]), 'crc'),
    (lambda pk: bytes([2]) + pk[1:], 'version'),
    (lambda pk: pk[:1] + bytes([9]) + pk[2:], 'type'),
    (lambda pk: pk[:-4] + b'\x00' + pk[-4:], 'length'),
    (lambda pk: pk[:52] + struct.pack('<H', 1024) + pk[54:], 'range'),
    (lambda pk: pk[:2], 'length'),
])
def test_decoder_names_what_is_wrong(mutate, kind):
    pk = mutate(p.sensor_packet(example_sensor_frame()))
    wire = _reframe(pk, fix_crc=kind != 'crc' and len(pk) >= 8)
    with pytest.raises(p.FrameError) as err:
        p.decode(wire)
    assert err.value.kind == kind


def test_valve_decoder_rejects_inconsistent_segment_counts():
    pk = bytearray(p.valve_packet(example_valve_frame()))
    pk[4 + 8 + 6] = 3                      # first valve claims 3 segments, carries 2
    with pytest.raises(p.FrameError) as err:
        p.decode(_reframe(bytes(pk)))
    assert err.value.kind == 'length'
    pk[4 + 8 + 6] = p.MAX_SEGMENTS + 1
    with pytest.raises(p.FrameError):
        p.decode(_reframe(bytes(pk)))
