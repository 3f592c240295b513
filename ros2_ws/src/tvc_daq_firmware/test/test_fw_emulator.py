"""The DAQ emulator with the C firmware (``firmware='c'``) on a real pseudo-terminal.

The same checks as the emulator's own tests, now through the C library: the
planner's profiles, sent over the pty, are executed as the planner computed
them (within 0.05 step, PROTOCOL.md 4 quantisation plus the C evaluation at
whole microseconds), the sensor frames (encoded by the C encoder) carry the
firmware's status, the watchdog nulls the valves, and the command line
selects the firmware.
"""

import sys

import numpy as np
import pytest
import serial
from tvc_model.params import load_platform
from tvc_model.stepper import StepperPlanner
from tvc_testing.processes import run as run_in_group

from tvc_daq_bridge import protocol as p
from tvc_sim.daq_emulator import DaqEmulator
from tvc_daq_bridge.stream import StreamDecoder
from tvc_daq_bridge.valve_wire import to_wire

PLATFORM = load_platform()
STEP = PLATFORM.valve.step_angle


@pytest.fixture
def emulator():
    emu = DaqEmulator(PLATFORM, spool_encoders=True, firmware='c', clock_start_us=(1 << 32) - 30_000)
    port = serial.Serial(emu.open(), 115200, timeout=0.05)
    yield emu, port
    port.close()
    emu.stop()


def read_frames(port):
    dec = StreamDecoder(accept=(p.SensorFrame,))
    out = []
    while True:
        data = port.read(port.in_waiting or 1)
        if not data:
            return out
        out += dec.feed(data)


def test_c_firmware_executes_the_planned_motion_and_its_watchdog_nulls(emulator):
    emu, port = emulator
    planners = [StepperPlanner(PLATFORM.valve) for _ in range(2)]
    emu.tick()
    sample = read_frames(port)[-1]
    assert sample.status & p.STATUS_VALVES_NULL and not sample.status & p.STATUS_CMD_SEQ_VALID
    targets = (0.1, -0.05)
    motions = [pl.plan(emu.t, x) for pl, x in zip(planners, targets)]
    wires = tuple(to_wire(m.start_angle, m.start_velocity, m.target_angle, m.durations, m.accelerations,
                          PLATFORM.valve) for m in motions)
    port.write(p.encode_valve(p.ValveFrame(9, p.FLAG_REPLY_VALID, sample.seq, sample.t_us, wires)))
    port.flush()
    t0 = emu.t
    emu.tick()                                              # the DAQ clock wraps in this period
    assert emu.stats.commands == 1 and emu.stats.resynchronised == 0
    for tau in np.linspace(0.0, 0.06, 61):
        for v, m in zip(emu.valves.spools, motions):
            assert v.state(t0 + tau)[0] == pytest.approx(m.state(tau)[0], abs=0.05 * STEP)
    emu.tick()
    last = read_frames(port)[-1]
    assert last.t_us < sample.t_us                          # wrapped
    assert last.last_cmd_seq == 9 and last.status & p.STATUS_CMD_SEQ_VALID
    assert not last.status & (p.STATUS_VALVES_NULL | p.STATUS_WATCHDOG)
    np.testing.assert_allclose(last.spool, np.rint(np.array(targets) * 4000 / (2 * np.pi)))
    for _ in range(p.WATCHDOG_PERIODS):
        emu.tick()
    frames = read_frames(port)
    assert emu.stats.watchdog_nulls == 1
    assert frames[-1].status & p.STATUS_WATCHDOG and frames[-1].status & p.STATUS_VALVES_NULL
    assert [v.target for v in emu.valves.spools] == [0.0, 0.0]
    for _ in range(5):
        emu.tick()
    assert emu.valves.spools[0].state(emu.t) == (0.0, 0.0)


def test_command_line_selects_the_c_firmware(tmp_path):
    link = tmp_path / 'daq'
    proc = run_in_group([sys.executable, '-m', 'tvc_sim.daq_emulator', '--firmware', 'c', '--link',
                         str(link), '--duration', '0.3'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith('DAQ emulator on /dev/pts/') and '0 commands' in proc.stderr
    bad = run_in_group([sys.executable, '-m', 'tvc_sim.daq_emulator', '--firmware', 'rust'],
                       capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'firmware' in bad.stderr
    with pytest.raises(ValueError, match='firmware'):
        DaqEmulator(PLATFORM, firmware='rust')
