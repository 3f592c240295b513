"""DAQ emulator on a real pty: frames, command execution against the planner's motion, faults."""

import os
import sys
import time

import numpy as np
import pytest
import serial
from tvc_model.params import load_platform
from tvc_model.sensor_scaling import SensorScaling
from tvc_model.stepper import StepperPlanner

from tvc_daq_bridge import protocol as p
from tvc_sim.daq_emulator import DaqEmulator, corrupt
from tvc_daq_bridge.stream import StreamDecoder
from tvc_daq_bridge.valve_wire import to_wire

PLATFORM = load_platform()
STEP = PLATFORM.valve.step_angle


@pytest.fixture
def emulator():
    made = []

    def make(**kw):
        emu = DaqEmulator(PLATFORM, **kw)
        path = emu.open()
        port = serial.Serial(path, 115200, timeout=0.05)
        made.append((emu, port))
        return emu, port

    yield make
    for emu, port in made:
        port.close()
        emu.stop()


def read_frames(port, dec=None):
    """Frames received until the line stays quiet for the port's timeout."""
    dec = dec or StreamDecoder(accept=(p.SensorFrame,))
    out = []
    while True:
        data = port.read(port.in_waiting or 1)
        if not data:
            return out
        out += dec.feed(data)


def command_for(sample: p.SensorFrame, planners, targets, seq: int, t: float) -> p.ValveFrame:
    motions = [pl.plan(t, x) for pl, x in zip(planners, targets)]
    wires = tuple(to_wire(m.start_angle, m.start_velocity, m.target_angle, m.durations,
                          m.accelerations, PLATFORM.valve) for m in motions)
    return p.ValveFrame(seq, p.FLAG_REPLY_VALID, sample.seq, sample.t_us, wires), motions


def test_streams_one_plant_sample_set_per_period(emulator):
    emu, port = emulator(clock_start_us=(1 << 32) - 50_000)
    for _ in range(5):
        emu.tick()
    frames = read_frames(port)
    assert [f.seq for f in frames] == list(range(6))
    assert [(f.t_us - frames[0].t_us) % (1 << 32) for f in frames] == [20000 * k for k in range(6)]
    assert frames[3].t_us < frames[2].t_us                 # the DAQ clock wrapped
    sc = SensorScaling(PLATFORM)
    for f in frames:
        assert f.status & p.STATUS_GIMBAL_ENCODERS and not f.status & p.STATUS_WATCHDOG
        # at rest, vertical: specific force +g along z of S (eq. 5.1), within bias and noise
        assert sc.accel.to_si(f.accel_lower[2]) == pytest.approx(9.81, abs=1.0)
        assert sc.accel.to_si(f.accel_upper[2]) == pytest.approx(9.81, abs=1.0)
        assert f.encoders == (0, 0)
        pa, pb, ps = sc.adc_to_pressures(f.adc)
        assert ps == pytest.approx(PLATFORM.hydraulics.supply_pressure, rel=0.01)


def test_executes_the_planned_spool_motion(emulator):
    """The spool follows the planner's SpoolMotion through the wire's quantisation."""
    emu, port = emulator(spool_encoders=True)
    planners = [StepperPlanner(PLATFORM.valve) for _ in range(2)]
    emu.tick()
    sample = read_frames(port)[-1]
    targets = (0.1, -0.05)
    cmd, motions = command_for(sample, planners, targets, seq=1, t=emu.t)
    port.write(p.encode_valve(cmd))
    port.flush()
    t0 = emu.t
    for _ in range(3):
        emu.tick()
    assert emu.stats.commands == 1 and emu.stats.resynchronised == 0
    for tau in np.linspace(0.0, 0.06, 61):
        for v, m in zip(emu.valves.spools, motions):
            assert v.state(t0 + tau)[0] == pytest.approx(m.state(tau)[0], abs=0.05 * STEP)
    np.testing.assert_allclose(emu.plant.state.spool, targets, atol=0.5 * STEP)
    last = read_frames(port)[-1]
    assert last.last_cmd_seq == 1 and last.status & p.STATUS_CMD_SEQ_VALID
    assert last.status & p.STATUS_SPOOL_ENCODERS and not last.status & p.STATUS_VALVES_NULL
    counts_per_rad = 4000 / (2 * np.pi)
    np.testing.assert_allclose(last.spool, np.rint(np.array(targets) * counts_per_rad))
    assert emu.plant.state.q[0] != 0.0                     # the plant moved


@pytest.mark.parametrize('late', [1, 3])
def test_stale_command_is_ignored(emulator, late):
    """A command answering a sample older than the last one comes after its period: dropped."""
    emu, port = emulator()
    for _ in range(late):
        emu.tick()
    old = read_frames(port)[0]                              # answered `late` periods late
    cmd, _ = command_for(old, [StepperPlanner(PLATFORM.valve) for _ in range(2)], (0.1, 0.1), 1, 0.0)
    port.write(p.encode_valve(cmd))
    port.flush()
    emu.tick()
    assert emu.stats.stale_commands == 1 and emu.stats.commands == 0
    assert emu.valves.spools[0].state(emu.t + 0.1)[0] == 0.0


def test_null_and_watchdog_send_the_spools_to_null(emulator):
    emu, port = emulator()
    emu.tick()
    sample = read_frames(port)[-1]
    cmd, _ = command_for(sample, [StepperPlanner(PLATFORM.valve) for _ in range(2)], (0.2, -0.2), 5, emu.t)
    port.write(p.encode_valve(cmd))
    port.flush()
    emu.tick()
    assert emu.valves.spools[0].target == pytest.approx(round(0.2 / STEP) * STEP)
    for _ in range(p.WATCHDOG_PERIODS + 1):
        emu.tick()
    frames = read_frames(port)
    assert emu.stats.watchdog_nulls == 1
    assert frames[-1].status & p.STATUS_WATCHDOG and frames[-1].status & p.STATUS_VALVES_NULL
    assert [v.target for v in emu.valves.spools] == [0.0, 0.0]
    for _ in range(10):
        emu.tick()
    assert emu.valves.spools[0].state(emu.t) == (0.0, 0.0)        # back at rest on the null
    port.write(p.encode_valve(p.null_valve_frame(6)))
    port.flush()
    emu.tick()
    f = read_frames(port)[-1]
    assert emu.stats.null_commands == 1
    assert f.last_cmd_seq == 6 and f.status & p.STATUS_VALVES_NULL and not f.status & p.STATUS_WATCHDOG


def test_profile_not_continuing_the_spool_is_resynchronised(emulator):
    emu, port = emulator()
    emu.tick()
    sample = read_frames(port)[-1]
    planner = StepperPlanner(PLATFORM.valve)
    planner.reset(0.1)                                      # believes the spool rests at 0.1 rad
    cmd, _ = command_for(sample, [planner, StepperPlanner(PLATFORM.valve)], (0.15, 0.0), 1, emu.t)
    port.write(p.encode_valve(cmd))
    port.flush()
    for _ in range(p.WATCHDOG_PERIODS):                     # before the watchdog takes over
        emu.tick()
    assert emu.stats.resynchronised == 1
    assert emu.valves.spools[0].state(emu.t) == pytest.approx((round(0.15 / STEP) * STEP, 0.0))


def test_profile_that_would_make_the_spool_jump_is_resynchronised(emulator):
    """n = 0 with a target away from the spool: executing it literally would jump 50 steps."""
    emu, port = emulator()
    emu.tick()
    sample = read_frames(port)[-1]
    jump = p.ValveFrame(1, p.FLAG_REPLY_VALID, sample.seq, sample.t_us,
                        (p.ValveProfile(50, 0, 0, ()), p.NULL_PROFILE))
    port.write(p.encode_valve(jump))
    port.flush()
    t0 = emu.t
    emu.tick()
    assert emu.stats.resynchronised == 1
    assert emu.valves.spools[0].state(t0 + 1e-3)[0] < 5 * STEP        # moving there, within the limits
    assert emu.valves.spools[0].state(t0 + 0.1) == pytest.approx((50 * STEP, 0.0))


def test_drop_and_corruption_faults_are_seen_by_the_decoder(emulator):
    emu, port = emulator(drop_probability=0.1, corrupt_probability=0.002, seed=3)
    dec = StreamDecoder(accept=(p.SensorFrame,))
    frames = []
    for k in range(300):
        emu.tick()
        if k % 20 == 19:
            frames += read_frames(port, dec)
    s = emu.stats
    assert s.frames_dropped > 10 and s.bytes_corrupted > 10
    lost = s.frames_written - len(frames)                   # frames written but destroyed
    assert 0 < lost <= s.bytes_corrupted
    assert dec.stats.resyncs >= lost
    assert s.frames_written + s.frames_dropped == 301 == len(frames) + lost + s.frames_dropped
    assert dec.stats.seq_gaps == frames[-1].seq - frames[0].seq + 1 - len(frames)


def test_corrupt_flips_bytes_with_the_given_probability():
    rng = np.random.default_rng(0)
    data = bytes(100_000)
    out, n = corrupt(data, 0.01, rng)
    diff = np.frombuffer(out, np.uint8) != 0
    assert int(diff.sum()) == n
    assert 800 < n < 1200


def test_disconnect_and_reconnect_keep_the_link_path(tmp_path):
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link)
    first = emu.start()
    try:
        assert os.readlink(link) == first
        port = serial.Serial(link, timeout=0.2)
        assert read_frames_until(port, 3)
        emu.request_disconnect(reconnect_after=0.3)
        with pytest.raises(serial.SerialException):
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline:
                port.read(100)
        port.close()
        deadline = time.monotonic() + 3.0
        while emu.stats.connections < 2 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert emu.stats.connections == 2
        port = serial.Serial(link, timeout=0.2)
        assert read_frames_until(port, 3)
        port.close()
    finally:
        emu.stop()
    assert not os.path.lexists(link)


def read_frames_until(port, n, timeout=3.0):
    dec, got = StreamDecoder(), []
    deadline = time.monotonic() + timeout
    while len(got) < n and time.monotonic() < deadline:
        got += dec.feed(port.read(port.in_waiting or 1))
    return len(got) >= n


def test_command_line_prints_the_path_and_rejects_bad_arguments(tmp_path, processes):
    link = str(tmp_path / 'daq')
    proc = processes.run([sys.executable, '-m', 'tvc_sim.daq_emulator', '--link', link,
                          '--duration', '0.3'], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith('DAQ emulator on /dev/pts/') and f'(link {link})' in proc.stdout
    bad = processes.run([sys.executable, '-m', 'tvc_sim.daq_emulator', '--drop-probability', '2'],
                        capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and 'drop_probability' in bad.stderr
