"""DAQ bridge benchmarks: codec throughput and the bridge's frame-to-publication latency.

Figures (``NAME: VALUE UNIT``):

* ``daq_decode_rate``: sensor frames per second through the streaming decoder
  (bytes in 4 KiB chunks -> SensorFrame objects, CRC and range checks included);
  goal >= 20,000 frames/s.
* ``daq_decode_convert_rate``: the same plus the counts -> SI conversion.
* ``daq_encode_rate``: valve frames encoded per second.
* ``daq_latency_p50`` / ``daq_latency_p99`` / ``daq_latency_max``: measured
  through the real node and the emulator over a pty: from the read() that
  returned a frame's last byte to the return of the last publish() of its
  sample set (decode, clock mapping, calibration, four messages).
* ``daq_frame_rate``: sample sets the node published per second of that run (50 Hz).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _frames(n: int):
    from tvc_daq_bridge import protocol as p
    return [p.SensorFrame(k & 0xFFFF, (k * 20000) & 0xFFFFFFFF, p.STATUS_GIMBAL_ENCODERS, 0,
                          (k % 300, -k % 200, 16384), (1, 2, 3), (0, 5, 16000), (-3, -2, -1), (k, -k),
                          (0, 0), (409, 410, 411, 412, 716, 0, 0, 0), (k % 8_000_000, -7))
            for k in range(n)]


def codec_figures() -> None:
    from tvc_model.params import load_platform

    from tvc_daq_bridge import protocol as p
    from tvc_daq_bridge.calibration import FrameCalibrator
    from tvc_daq_bridge.stream import StreamDecoder
    frames = _frames(60_000)
    stream = b''.join(p.encode_sensor(f) for f in frames)
    chunks = [stream[i:i + 4096] for i in range(0, len(stream), 4096)]
    best = 0.0
    for _ in range(3):
        dec = StreamDecoder()
        t0 = time.perf_counter()
        n = 0
        for c in chunks:
            n += len(dec.feed(c))
        best = max(best, n / (time.perf_counter() - t0))
    assert n == len(frames)
    print(f'daq_decode_rate: {best:.0f} frames/s', flush=True)
    cal = FrameCalibrator(load_platform())
    dec = StreamDecoder()
    t0 = time.perf_counter()
    n = 0
    for c in chunks[:len(chunks) // 4]:
        for f in dec.feed(c):
            cal.convert(f)
            n += 1
    print(f'daq_decode_convert_rate: {n / (time.perf_counter() - t0):.0f} frames/s', flush=True)
    seg = ((2795, 20000), (5000, 0), (2795, -20000))
    cmds = [p.ValveFrame(k, p.FLAG_REPLY_VALID, k, k * 20000,
                         (p.ValveProfile(10, 0, 0, seg), p.ValveProfile(-10, 0, 0, seg)))
            for k in range(20_000)]
    t0 = time.perf_counter()
    for c in cmds:
        p.encode_valve(c)
    print(f'daq_encode_rate: {len(cmds) / (time.perf_counter() - t0):.0f} frames/s', flush=True)


def latency_figures(duration: float = 10.0) -> None:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from tvc_daq_bridge.serial_node import SerialBridgeNode
    with tempfile.TemporaryDirectory() as tmp:
        link = str(Path(tmp) / 'daq')
        # the DAQ is another device: run the emulator in its own process
        emu = subprocess.Popen([sys.executable, '-m', 'tvc_daq_bridge.emulator', '--link', link],
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        ctx = Context()
        try:
            emu.stdout.readline()                          # "DAQ emulator on /dev/pts/N (link ...)"
            rclpy.init(context=ctx, domain_id=97)
            node = SerialBridgeNode(context=ctx, parameter_overrides=[Parameter('port', value=link)])
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            node.trigger_configure()
            node.trigger_activate()
            end = time.monotonic() + 1.0                  # warm-up: discovery, first frames
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=0.01)
            node.latencies_ns.clear()
            n0, t0 = node.decoder.stats.frames, time.monotonic()
            end = t0 + duration
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=0.01)
            rate = (node.decoder.stats.frames - n0) / (time.monotonic() - t0)
            lat = np.asarray(node.latencies_ns, dtype=float) * 1e-3
            node._stop_link()
            ex.remove_node(node)
            node.destroy_node()
        finally:
            ctx.try_shutdown()
            emu.terminate()
            emu.wait(10)
    print(f'daq_latency_p50: {np.percentile(lat, 50):.0f} us', flush=True)
    print(f'daq_latency_p99: {np.percentile(lat, 99):.0f} us', flush=True)
    print(f'daq_latency_max: {lat.max():.0f} us', flush=True)
    print(f'daq_frame_rate: {rate:.1f} Hz', flush=True)


if __name__ == '__main__':
    codec_figures()
    latency_figures()
