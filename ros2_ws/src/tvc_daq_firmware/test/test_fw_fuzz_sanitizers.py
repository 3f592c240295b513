"""The C receive path on the bridge's fuzz corpus, under AddressSanitizer and UndefinedBehaviorSanitizer.

The harness ``fuzz_rx.c`` feeds stdin byte by byte through ``tvc_rx_byte``,
prints every valve frame it delivers and applies it to a ``tvc_fw`` (the
valve rules and spool schedules run on whatever the fuzz lets through).  The
corpus (deterministic seeds): the bridge's damaged stream
(:func:`tvc_daq_bridge.fuzz_corpus.damaged_stream`: flips, lost bytes,
inserted noise, truncation, garbage), valve frames with every single bit
flipped once, random valve frames truncated at every length, plain random
bytes and over-long runs without a delimiter.  The frames the C receiver
delivers must be exactly those the bridge's :class:`StreamDecoder` returns
for the same bytes, in order, and the sanitizers must report nothing.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tvc_daq_bridge import protocol as p
from tvc_daq_bridge.fuzz_corpus import damaged_stream
from tvc_daq_bridge.stream import StreamDecoder
from tvc_daq_firmware import clib
from tvc_testing.processes import run as run_in_group

HARNESS = Path(__file__).with_name('fuzz_rx.c')
SAN_ENV = {'ASAN_OPTIONS': 'detect_leaks=0:abort_on_error=0:halt_on_error=1',
           'UBSAN_OPTIONS': 'print_stacktrace=1:halt_on_error=1'}


def random_valve_frame(rng, seq: int, within_limits: bool = False) -> p.ValveFrame:
    """Any field values; or, ``within_limits``, a profile the firmware accepts and executes on receipt
    (no REPLY_VALID), its segments anywhere within the limits (the spool may run far beyond the stroke)."""
    valves = []
    for _ in range(2):
        n = int(rng.integers(0, 13))
        if within_limits:
            segs = tuple((int(rng.integers(1, 65536)), int(rng.integers(-20057, 20058))) for _ in range(n))
            head = (int(rng.integers(-200, 201)), int(rng.integers(-200, 201)), int(rng.integers(-16712, 16713)))
        else:
            segs = tuple((int(rng.integers(0, 65536)), int(rng.integers(-32768, 32768))) for _ in range(n))
            head = tuple(int(x) for x in rng.integers(-32768, 32768, 3))
        valves.append(p.ValveProfile(*head, segs))
    flags = int(rng.integers(0, 2)) if within_limits else int(rng.integers(0, 4))
    return p.ValveFrame(seq & 0xFFFF, flags, int(rng.integers(0, 65536)), int(rng.integers(0, 1 << 32)),
                        tuple(valves))


def corpus() -> bytes:
    rng = np.random.default_rng(18)
    stream, _, _ = damaged_stream(30_000, 0.6, 18)
    parts = [stream]
    for k in range(300):                            # every single-bit flip of some valve frames
        wire = bytearray(p.encode_valve(random_valve_frame(rng, k)))
        bit = k % (8 * len(wire))
        wire[bit // 8] ^= 1 << (bit % 8)
        parts.append(bytes(wire))
    for k in range(60):                             # truncation at every length
        wire = p.encode_valve(random_valve_frame(rng, 1000 + k))
        parts += [wire[:i] for i in range(1, len(wire))]
        parts.append(wire)                          # and the intact frame after the debris
    for k in range(3000):                           # valid, wild profiles: the valve rules run on them
        parts.append(p.encode_valve(random_valve_frame(rng, 3000 + k, within_limits=True)))
    parts.append(rng.integers(0, 256, 200_000, dtype=np.uint8).tobytes())
    for n in (255, 256, 257, 300, 5000):            # over-long runs, then a frame
        parts.append(bytes(rng.integers(1, 256, n, dtype=np.uint8)))
        parts.append(p.encode_valve(random_valve_frame(rng, 2000 + n)))
    return b''.join(parts)


def line(f: p.ValveFrame) -> str:
    out = f'{f.seq} {f.flags} {f.reply_seq} {f.t_start_us}'
    for v in f.valves:
        out += f' | {v.target} {v.start} {v.start_velocity} {len(v.segments)}'
        out += ''.join(f' {d}:{a}' for d, a in v.segments)
    return out


@pytest.fixture(scope='module')
def harness():
    try:
        return clib.executable(HARNESS, 'fuzz_rx_asan', sanitize=True)
    except (OSError, subprocess.SubprocessError) as exc:
        pytest.fail(f'cannot build the sanitizer harness: {exc}')


def test_c_receiver_on_the_fuzz_corpus_matches_the_bridge_under_sanitizers(harness):
    data = corpus()
    expected = [line(f) for f in StreamDecoder(accept=(p.ValveFrame,)).feed(data)]
    proc = run_in_group([str(harness)], input=data, capture_output=True, timeout=120,
                        env={**os.environ, **SAN_ENV})
    assert proc.returncode == 0, proc.stderr.decode()[-3000:]
    assert proc.stderr == b'', proc.stderr.decode()[-3000:]
    lines = proc.stdout.decode().splitlines()
    got, stats = lines[:-1], lines[-1]
    assert len(expected) > 1000                     # the corpus carries valve frames that survive
    assert got == expected
    counts = dict(kv.split('=') for kv in stats.split()[1:])
    assert int(counts['bytes']) == len(data) and int(counts['frames']) == len(expected)
    for kind in ('framing', 'crc', 'format', 'type', 'overflows'):
        assert int(counts[kind]) > 0, stats         # every kind of rejection was exercised


def test_reference_main_loop_builds_warning_free_and_runs_its_stub_periods():
    """reference_main.c with the board stubs: -Werror, then three periods under the sanitizers."""
    main = clib.source_root() / 'reference_main.c'
    try:
        exe = clib.executable(main, 'daq_reference_asan', flags=['-Werror', '-Wconversion'], sanitize=True)
    except (OSError, subprocess.SubprocessError) as exc:
        pytest.fail(f'reference_main.c does not build: {exc}')
    proc = run_in_group([str(exe)], capture_output=True, timeout=60, env={**os.environ, **SAN_ENV})
    assert proc.returncode == 0 and proc.stderr == b'', proc.stderr.decode()[-3000:]
