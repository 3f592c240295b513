"""DAQ emulator: the PIC18F4550 DAQ of appendix C on a pseudo-terminal.

``ros2 run tvc_sim emulator [options]`` or ``python -m
tvc_sim.daq_emulator [options]`` creates a pseudo-terminal, prints its
path and speaks protocol v1 (``tvc_daq_bridge/docs/PROTOCOL.md``) on it as the real DAQ would:
every period (50 Hz, ``platform.daq.rate``) it

1. reads the valve frames received since the last period and hands them to
   the valve controllers (:class:`tvc_sim.valve_controller.ValveController`,
   the very model of the valve controllers the plant simulator uses, with the
   wire's continuity tolerance and the firmware's watchdog
   ``protocol.WATCHDOG_PERIODS``): a profile is executed from its
   ``t_start_us`` (the sample instant it answers), a NULL frame or the
   watchdog sends the spools to the null within the drive limits;
2. advances the plant model (:class:`tvc_sim.plant_model.PlantModel`) over the
   period with those spool motions;
3. samples the sensors (:class:`tvc_sim.sensors.SensorModel`: noise, bias,
   quantisation, raw codes) and writes one sensor frame.

``--firmware c`` runs step 1 (valve frames, valve controllers, watchdog) and
the encoding of step 3's frame through the C firmware of ``tvc_daq_firmware``
(the code for the real DAQ), with its adapter
:class:`tvc_daq_firmware.firmware.CFirmware`.

Fault injection: ``--corrupt-probability`` (per byte, XOR with a random
non-zero value), ``--drop-probability`` (per frame), ``--disconnect-after S
--reconnect-after M`` (close the pty, reopen a new one M s later; the DAQ
keeps running meanwhile, its watchdog nulls the valves).  A new pty gets a
new ``/dev/pts/N``; ``--link PATH`` keeps a stable path: a symlink replaced
atomically (``os.replace``) at every opening, which the bridge's ``port``
parameter names, and removed while the pty is closed (as udev removes a
``/dev/serial/by-id`` link on unplugging).

No ROS import: the emulator is what stands at the other end of the wire.
"""

from __future__ import annotations

import argparse
import collections
import os
import signal
import sys
import threading
import time
import tty
from dataclasses import dataclass

import numpy as np
from tvc_model.params import ParameterError, Platform, load_platform
from tvc_model.stepper import SpoolMotion
from tvc_sim.plant_model import PlantModel
from tvc_sim.plant_params import plant_spec
from tvc_sim.sensors import SensorModel
from tvc_sim.valve_controller import Tolerance, ValveController

from tvc_daq_bridge import protocol as p
from tvc_daq_bridge.calibration import FrameCalibrator
from tvc_daq_bridge.stream import StreamDecoder
from tvc_daq_bridge.valve_wire import from_wire, wire_limits

#: The DAQ firmware accepts a profile whose start disagrees with the spool's
#: own state by at most this (steps, steps/s): one step of position (the wire
#: rounds it to whole steps) and the velocity error that the rounding of a
#: period's accelerations (ACCEL_LSB / 2) accumulates over 0.1 s.
START_TOLERANCE_STEPS = 1.0
START_TOLERANCE_STEPS_PER_S = 0.05 * p.ACCEL_LSB


class PtyPort:
    """Master side of a pseudo-terminal, optionally behind a stable symlink.

    The emulator keeps its own descriptor of the slave open, so the pty exists
    (and the master can be written) before the bridge opens it; the slave is
    put in raw mode so the line discipline passes every byte unchanged.
    """

    def __init__(self, link: str | None = None):
        self.link = link
        self.path: str | None = None
        self._master: int | None = None
        self._slave: int | None = None

    @property
    def is_open(self) -> bool:
        return self._master is not None

    def fileno(self) -> int:
        """Descriptor of the master side (for select); raises ValueError when closed."""
        if self._master is None:
            raise ValueError('pty closed')
        return self._master

    def open(self) -> str:
        master, slave = os.openpty()
        tty.setraw(slave)
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self.path = os.ttyname(slave)
        if self.link:
            tmp = f'{self.link}.{os.getpid()}.tmp'
            if os.path.lexists(tmp):
                os.unlink(tmp)
            os.symlink(self.path, tmp)
            os.replace(tmp, self.link)
        return self.path

    def close(self) -> None:
        for fd in (self._master, self._slave):
            if fd is not None:
                os.close(fd)
        self._master = self._slave = None

    def remove_link(self) -> None:
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)

    def read(self) -> bytes:
        """Everything received so far (non-blocking)."""
        if self._master is None:
            return b''
        chunks = []
        while True:
            try:
                data = os.read(self._master, 4096)
            except (BlockingIOError, OSError):
                break
            if not data:
                break
            chunks.append(data)
        return b''.join(chunks)

    def write(self, data: bytes) -> bool:
        """Write without blocking; False when dropped (closed, or nobody reads and the buffer is full)."""
        if self._master is None:
            return False
        try:
            return os.write(self._master, data) == len(data)
        except (BlockingIOError, OSError):
            return False


@dataclass
class EmulatorStats:
    """Counters of a :class:`DaqEmulator`."""

    ticks: int = 0
    frames_written: int = 0
    frames_dropped: int = 0          # by fault injection
    frames_unsent: int = 0           # pty closed or full
    bytes_corrupted: int = 0
    commands: int = 0                # valid valve frames executed
    null_commands: int = 0
    stale_commands: int = 0          # t_start older than one period: ignored
    rejected_commands: int = 0       # beyond the drive limits: ignored
    resynchronised: int = 0          # start disagreed with the spool: target reached from the real state
    watchdog_nulls: int = 0
    overruns: int = 0                # periods computed late (real-time mode)
    samples_skipped: int = 0         # sample instants passed while late: integrated, not sent
    connections: int = 0


class DaqEmulator:
    """The DAQ and its valve controllers, driving a plant model.

    Parameters
    ----------
    platform : Platform
        Parameters (DAQ rate, valve limits, sensors).
    joint, load, fluid : str
        Plant configuration (``gimbaled``/``homokinetic``; ``none``/``load1``/``load2``;
        ``incompressible``/``compressible``).
    link : str, optional
        Stable symlink to the pty (replaced at every reopening).
    seed : int
        Seeds the sensor noise and the fault injection.
    corrupt_probability : float
        Probability that each written byte is corrupted.
    drop_probability : float
        Probability that a sensor frame is not sent.
    disconnect_after, reconnect_after : float, optional
        Close the pty ``disconnect_after`` s after starting, reopen ``reconnect_after`` s later.
    clock_start_us : int
        DAQ clock at the first frame (set near 2^32 to exercise the wrap).
    spool_encoders : bool
        Report the spools' angles on the spool-encoder channels (test-bench DAQ).
    firmware : {'python', 'c'}
        Who runs the DAQ firmware's logic: the Python model of this module, or
        the C library of ``tvc_daq_firmware`` (receiver, valve rules, valve
        controllers, watchdog and sensor-frame encoder, through
        :class:`tvc_daq_firmware.firmware.CFirmware`).
    """

    def __init__(self, platform: Platform, joint: str = 'gimbaled', load: str = 'none',
                 fluid: str = 'incompressible', link: str | None = None, seed: int = 0,
                 corrupt_probability: float = 0.0, drop_probability: float = 0.0,
                 disconnect_after: float | None = None, reconnect_after: float = 1.0,
                 clock_start_us: int = 0, spool_encoders: bool = False, firmware: str = 'python'):
        for name, prob in (('corrupt_probability', corrupt_probability),
                           ('drop_probability', drop_probability)):
            if not 0.0 <= prob <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {prob}')
        if reconnect_after < 0 or (disconnect_after is not None and disconnect_after < 0):
            raise ValueError('disconnect_after and reconnect_after must be >= 0')
        self.platform = platform
        self.valve = platform.valve
        self.period = platform.daq.period
        self.period_us = round(self.period * 1e6)
        self.joint = joint
        self.plant = PlantModel(platform, joint, load, fluid)
        self.sensors = SensorModel(platform, seed, joint)
        self._spool_counts = FrameCalibrator(platform).spool_counts
        self._spool_encoders = spool_encoders
        self.port = PtyPort(link)
        self.stats = EmulatorStats()
        self._rng = np.random.default_rng(seed + 1)
        self._corrupt_p, self._drop_p = corrupt_probability, drop_probability
        self._disconnect_after, self._reconnect_after = disconnect_after, reconnect_after
        self._decoder = StreamDecoder(accept=(p.ValveFrame,))
        step = self.valve.step_angle
        self.valves = ValveController(
            self.valve, Tolerance(START_TOLERANCE_STEPS * step, START_TOLERANCE_STEPS_PER_S * step),
            p.WATCHDOG_PERIODS, p.VALVES)
        self._limits = wire_limits(self.valve)
        self._k = 0
        self._clock0 = clock_start_us % p.DAQ_CLOCK_MODULO
        self._last_cmd_seq: int | None = None
        # (connection number, frame) of the last valve frames received, for tests and tools
        self.received: collections.deque = collections.deque(maxlen=10_000)
        # seq of the last sensor frames written without injected corruption
        self.written_intact: collections.deque = collections.deque(maxlen=10_000)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._requests: list[float] = []    # reconnect delays of requested disconnections
        self._lock = threading.Lock()
        self._firmware = None if firmware == 'python' else self._c_firmware(firmware)

    def _c_firmware(self, firmware: str):
        """The C library in place of the firmware model: it replaces ``valves`` (receiver, rules, watchdog)."""
        if firmware != 'c':
            raise ValueError(f"firmware must be 'python' or 'c', got {firmware!r}")
        # imported here: tvc_daq_firmware test-depends on this package (its cross-tests use the
        # codec), so this package cannot declare it; in the workspace it is always built
        try:
            from tvc_daq_firmware.firmware import CFirmware, firmware_config
        except ImportError as exc:
            raise ValueError(f"firmware 'c' needs the tvc_daq_firmware package: {exc}") from None
        # the emulator reads at the period boundaries: a frame answering the previous sample is one
        # period old there, which counts as stale (see _execute), hence a limit of one period less 1 us
        cfg = firmware_config(self.valve, self.period_us, self._limits, p.WATCHDOG_PERIODS, self.period_us - 1,
                              START_TOLERANCE_STEPS, START_TOLERANCE_STEPS_PER_S)
        fw = CFirmware(self.valve, cfg, self._clock0)
        self.valves = fw
        return fw

    # --- time --------------------------------------------------------------
    @property
    def t(self) -> float:
        """Plant time of the last sample, s."""
        return self._k * self.period

    @property
    def t_us(self) -> int:
        """DAQ clock of the last sample, u32 us."""
        return (self._clock0 + self._k * self.period_us) % p.DAQ_CLOCK_MODULO

    # --- one period ----------------------------------------------------------
    def open(self) -> str:
        """Open the pty (and replace the link); returns its path.

        ``stats.connections`` counts the opening once the pty and its link exist, so a
        client that sees it go up can open the link and reach the new pty.
        """
        self._decoder.reset()
        path = self.port.open()
        self.stats.connections += 1
        return path

    def tick(self, send: bool = True) -> None:
        """One DAQ period: execute the commands received, advance the plant, send the sample set.

        With ``send`` false the sample set is not sent (a sample instant the
        real-time loop was too late for; its sequence number is skipped).
        """
        if self._k == 0 and self.stats.ticks == 0:
            self._send()                     # the sample at t = 0
        if self._firmware is not None:
            self._firmware_period()
        elif not self._receive():
            self._watch()
        t0 = self.t
        self.plant.advance(self.period, self.valves.angles(t0))
        self._k += 1
        self.stats.ticks += 1
        if send:
            self._send()

    def _read(self) -> tuple[bytes, list]:
        """The bytes received since the last period and the valve frames they completed (recorded)."""
        data = self.port.read()
        frames = self._decoder.feed(data)
        with self._lock:
            self.received.extend((self.stats.connections, f) for f in frames)
        return data, frames

    def _receive(self) -> bool:
        """Execute the valve frames received since the last period; whether one was valid."""
        valid = False
        for f in self._read()[1]:
            valid |= self._execute(f)
        return valid

    def _firmware_period(self) -> None:
        """The C firmware's period: the bytes received, then its watchdog; its state into the emulator's."""
        fw = self._firmware
        fw.receive(self._read()[0], self.t)
        fw.period(self.t)
        self._last_cmd_seq = fw.status()[1]
        for name, value in fw.stats().items():
            setattr(self.stats, name, value)

    def _execute(self, f: p.ValveFrame) -> bool:
        now = self.t
        if f.null:
            self.valves.execute_null(now)
            self.stats.null_commands += 1
            self._accepted(f)
            return True
        start = now
        if f.flags & p.FLAG_REPLY_VALID:
            # Frames are read at the period boundaries, so one that arrived during the
            # period after the last sample counts as received just after that sample:
            # its age at receipt exceeds one period iff it answers an earlier sample
            # (whose period the plant has already integrated) -- or one from the future.
            age_us = (self.t_us - f.t_start_us) % p.DAQ_CLOCK_MODULO
            if age_us >= self.period_us:
                self.stats.stale_commands += 1
                return False
            start = now - age_us * 1e-6
        p_max, v_max, a_max = self._limits
        if any(abs(w.target) > p_max or abs(w.start_velocity) > v_max
               or any(abs(a) > a_max for _, a in w.segments) for w in f.valves):
            self.stats.rejected_commands += 1
            return False
        motions = [SpoolMotion(*from_wire(wire, self.valve)) for wire in f.valves]
        self.stats.resynchronised += self._consistent(start, motions)
        self.stats.commands += 1
        self._accepted(f)
        return True

    def _consistent(self, start: float, motions: list[SpoolMotion]) -> int:
        """Execute profiles that continue the spools' motion, re-synchronise the others; returns how many.

        The continuity rule is the valve controller's (docs/PROTOCOL.md 4.1):
        the wire's start within a step of the spool's own state, the segments
        run from that state ending at rest on the target.
        """
        return self.valves.execute(start, motions)

    def _accepted(self, f: p.ValveFrame) -> None:
        self._last_cmd_seq = f.seq

    def _watch(self) -> None:
        """Firmware watchdog, after a period without a valid valve frame (the valve controller's rule).

        Armed by the first valve frame (the valves rest at the null before it);
        the valves go to null at the ``protocol.WATCHDOG_PERIODS``-th period in a row.
        """
        if self.valves.missed(self.t):
            self.stats.watchdog_nulls += 1

    def _frame(self) -> p.SensorFrame:
        st = self.plant.state
        r = self.sensors.read(st)
        status = 0
        if self.joint == 'gimbaled':
            status |= p.STATUS_GIMBAL_ENCODERS
        spool = (0, 0)
        if self._spool_encoders:
            status |= p.STATUS_SPOOL_ENCODERS
            spool = tuple(int(c) for c in self._spool_counts([v.angle(self.t) for v in self.valves.spools]))
        if self._last_cmd_seq is not None:
            status |= p.STATUS_CMD_SEQ_VALID
        if self.valves.holding_null:
            status |= p.STATUS_VALVES_NULL
        if self.valves.watchdog_active:
            status |= p.STATUS_WATCHDOG
        ints = lambda a: tuple(int(x) for x in a)  # noqa: E731
        lo, up = r.imu['lower'], r.imu['upper']
        return p.SensorFrame(self._k % p.SEQ_MODULO, self.t_us, status, self._last_cmd_seq or 0,
                             ints(lo.accel_counts), ints(lo.gyro_counts), ints(up.accel_counts),
                             ints(up.gyro_counts), ints(r.encoder_counts), spool,
                             ints(r.adc_counts), ints(r.load_cell_counts))

    def _send(self) -> None:
        frame = self._frame()
        if self._drop_p and self._rng.random() < self._drop_p:
            self.stats.frames_dropped += 1
            return
        if self._firmware is None:
            data = p.encode_sensor(frame)
        else:
            data = self._firmware.encode_sensor({k: getattr(frame, k) for k in p.SensorFrame.__slots__})
        n = 0
        if self._corrupt_p:
            data, n = corrupt(data, self._corrupt_p, self._rng)
            self.stats.bytes_corrupted += n
        if self.port.write(data):
            self.stats.frames_written += 1
            if n == 0:
                with self._lock:
                    self.written_intact.append(frame.seq)
        else:
            self.stats.frames_unsent += 1

    # --- real time ---------------------------------------------------------
    def start(self) -> str:
        """Open the pty and run the DAQ at its rate on a thread; returns the pty path."""
        path = self.open()
        self._stop.clear()
        self._thread = threading.Thread(target=self.run, name='daq-emulator', daemon=True)
        self._thread.start()
        return path

    def interrupt(self) -> None:
        """Make run() return after the current period (thread- and signal-safe)."""
        self._stop.set()

    def stop(self) -> None:
        """Stop the thread of start(), close the pty and remove the link."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        self.port.close()
        self.port.remove_link()

    def request_disconnect(self, reconnect_after: float) -> None:
        """Close the pty at the next period and reopen it ``reconnect_after`` s later (thread-safe)."""
        with self._lock:
            self._requests.append(reconnect_after)

    def run(self, duration: float | None = None, on_open=None) -> None:
        """Run in real time until stop() (or ``duration`` s); ``on_open(path)`` after each reopening."""
        begin = time.monotonic()
        deadline = begin
        reopen_at: float | None = None
        scheduled = None if self._disconnect_after is None else begin + self._disconnect_after
        while not self._stop.is_set():
            now = time.monotonic()
            if duration is not None and now - begin >= duration:
                break
            with self._lock:
                req = self._requests.pop(0) if self._requests else None
            if req is None and scheduled is not None and now >= scheduled:
                req, scheduled = self._reconnect_after, None
            if req is not None and self.port.is_open:
                # unplugged: the link goes too, as udev removes /dev/serial/by-id links, so that no
                # client opens through it the pty number the kernel gives the next pty (another one)
                self.port.close()
                self.port.remove_link()
                reopen_at = now + req
            if reopen_at is not None and now >= reopen_at:
                reopen_at = None
                path = self.open()
                if on_open is not None:
                    on_open(path)
            self.tick()
            deadline += self.period
            slack = deadline - time.monotonic()
            if slack > 0:
                self._stop.wait(slack)
            else:
                self.stats.overruns += 1
                # The DAQ's sampling timer does not wait for a late period: the sample
                # instants that passed meanwhile are integrated but not sent (a gap in
                # seq, no burst), so the DAQ clock stays on the wall clock, as the
                # firmware's timer keeps it (the bridge maps it with a bounded drift).
                while time.monotonic() - deadline >= self.period:
                    self.tick(send=False)
                    self.stats.samples_skipped += 1
                    deadline += self.period


def corrupt(data: bytes, probability: float, rng: np.random.Generator) -> tuple[bytes, int]:
    """XOR each byte with a random non-zero value with ``probability``; returns (data, bytes hit)."""
    buf = np.frombuffer(data, dtype=np.uint8).copy()
    hit = rng.random(buf.size) < probability
    n = int(hit.sum())
    if n:
        buf[hit] ^= rng.integers(1, 256, n, dtype=np.uint8)
    return buf.tobytes(), n


_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _Stopped(Exception):
    """Raised in the main thread by SIGINT or SIGTERM: ``main`` closes the pty and exits 0."""


def _ignore_stop_signals() -> None:
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)


def _stop_on_signal(signum, frame) -> None:
    # Raised, as KeyboardInterrupt is, rather than setting the run loop's Event: the handler runs in
    # the main thread, which may hold that Event's lock in its wait.  Later signals (launch's second
    # SIGINT) are ignored, so they cannot interrupt the clean-up.
    _ignore_stop_signals()
    raise _Stopped


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='emulator', description=__doc__.split('\n\n')[0])
    ap.add_argument('--link', default=None, help='stable symlink to the pty, e.g. /tmp/tvc_daq')
    ap.add_argument('--platform-file', default='', help='platform YAML (default: the packaged one)')
    plant = plant_spec(load_platform())      # the plant node's defaults and choices
    ap.add_argument('--joint', default=plant['joint'].default, choices=plant['joint'].choices)
    ap.add_argument('--load', default=plant['load'].default, help='load name of platform.yaml ('
                    + ', '.join(plant['load'].choices) + ')')
    ap.add_argument('--fluid', default=plant['fluid'].default, choices=plant['fluid'].choices,
                    help='plant fluid model')
    ap.add_argument('--seed', type=int, default=plant['seed'].default, help='sensor noise and fault injection seed')
    ap.add_argument('--corrupt-probability', type=float, default=0.0, help='per written byte')
    ap.add_argument('--drop-probability', type=float, default=0.0, help='per sensor frame')
    ap.add_argument('--disconnect-after', type=float, default=None, help='s after start')
    ap.add_argument('--reconnect-after', type=float, default=1.0, help='s after the disconnection')
    ap.add_argument('--clock-start-us', type=int, default=0, help='DAQ clock at the first frame')
    ap.add_argument('--spool-encoders', action='store_true', help='report spool encoder counts')
    ap.add_argument('--duration', type=float, default=None, help='stop after this many s')
    ap.add_argument('--firmware', default='python', choices=('python', 'c'),
                    help="valve logic: the Python model or the C library of tvc_daq_firmware")
    return ap


def main(args=None) -> int:
    """Console entry point ``emulator``; returns the exit status."""
    ns = _parser().parse_args(sys.argv[1:] if args is None else args)
    try:
        platform = load_platform(ns.platform_file or None)
        platform.load(ns.load)
        emu = DaqEmulator(platform, ns.joint, ns.load, ns.fluid, ns.link, ns.seed, ns.corrupt_probability,
                          ns.drop_probability, ns.disconnect_after, ns.reconnect_after,
                          ns.clock_start_us, ns.spool_encoders, ns.firmware)
    except (ParameterError, ValueError, OSError) as exc:     # OSError: the C firmware does not build
        print(f'emulator: {exc}', file=sys.stderr)
        return 2

    def announce(path: str) -> None:
        link = f' (link {ns.link})' if ns.link else ''
        print(f'DAQ emulator on {path}{link}', flush=True)

    for sig in _STOP_SIGNALS:
        signal.signal(sig, _stop_on_signal)
    try:
        announce(emu.open())
        emu.run(ns.duration, on_open=announce)
    except _Stopped:
        pass
    finally:
        _ignore_stop_signals()
        emu.port.close()
        emu.port.remove_link()
        s = emu.stats
        print(f'emulator: {s.ticks} periods, {s.frames_written} frames sent, {s.commands} commands '
              f'({s.null_commands} null, {s.stale_commands} stale), {s.overruns} overruns, '
              f'{s.samples_skipped} samples skipped',
              file=sys.stderr, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
