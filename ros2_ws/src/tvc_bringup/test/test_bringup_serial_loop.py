"""The closed loop through the serial path tracks the circle like the direct simulation (issue 6, item 4).

Real time, end to end: the DAQ emulator (:class:`tvc_sim.daq_emulator.DaqEmulator`,
gimbaled platform, load 1, on a pseudo-terminal behind a stable link) stands for
the rig; the hardware graph (:func:`tvc_bringup.graph.hardware_graph`: serial
bridge, encoders, trajectory, controller, planner, recorder) runs as separate
processes on the test's private DDS domain and drives it over the pty.  The
circle of sec. 6.1.3 (theta = 10 deg, phi 0 to 2 pi at pi rad/s) runs once; from
the run's bag:

* the steady tracking error of the encoder attitude against the setpoint
  (:func:`tvc_bags.metrics.tracking_error`, without the SETTLE_TIME after the
  step to the circle, :func:`~tvc_bags.metrics.steady_mask`), over the circle and
  one second of hold after it, is compared with the same figure of the
  lock-step reference bag ``bags/circle_gimbaled`` (same platform, load,
  controller and circle, through the same nodes, plant simulator instead of
  emulator + bridge);
* the bridge's ``/diagnostics``: sample sets at the DAQ rate, intact (no CRC
  error, no resynchronisation on a clean pty), and every sequence gap is a
  sample the emulator did not send.

What made the serial loop track on a loaded machine: (1) the emulator's DAQ
clock must stay on the wall clock when the host starves it, as the firmware's
timer does (the bridge maps the DAQ clock with a running minimum and a bounded
drift: a DAQ clock that lost 0.3 s made every stamp 0.3 s old, the controller
nulled its demands as stale feedback); the second test checks that.  (2) The
controller ages the setpoint it uses against the attitude's stamp, not the node
clock (the attitude's transport delay, under load, nulled a quarter of the
circle's demands as stale setpoints; tvc_control test_control_demand_gate.py).

Tolerance: serial rms <= 2 x direct rms + 0.25 deg, serial max <= 2 x direct
max + 0.5 deg + HICCUP_DEG.  The two loops share plant model, controller,
planner and valve-controller model; in both a command answering sample k is
executed from t_k and the controller pairs an attitude with the latest
setpoint stamped at or before it.  What differs is the scheduling: in real
time the trajectory's timer has its own phase (the setpoint used is up to a
period older: 0.63 deg of the circle, sin(10 deg) x pi rad/s x 20 ms), and on a
loaded 2-core machine some commands arrive after their period and are dropped
(the spools finish the previous profile; after WATCHDOG_PERIODS periods the DAQ
watchdog nulls them).  Factor 2 and the margins absorb the first; HICCUP_DEG
(1.9 deg: the setpoint's travel over WATCHDOG_PERIODS periods) one burst of
late commands at the worst moment of the window, which sets the max, not the
rms; when the host stalled the loop longer than that -- measured in the bag:
the longest stretch of the window without a non-null command that reached the
recorder within STALL_AGE of its sample -- the setpoint's travel over that
stretch takes its place (a run stalled more than MAX_STALL is not valid).
Measured at a load of 4-6 on the 2 cores: max 0.93-1.07 deg, rms
0.57-0.60 deg against 0.91 / 0.57 deg (up to 2.9 / 0.85 deg with three busy
loops beside the test).  A loop that does not track fails
both (table at rest: 10 deg; demands nulled for part of the circle, as before
fix (2): 10-18 deg max, 4-11 deg rms).  The wall-clock limits are
generous timeouts only.  A run in which the host could not keep the loop's
deadlines (the emulator missed more than MAX_MISSED of its sample instants, or
more than MAX_LATE of the commands came after their period) says nothing about
the loop's tracking: it is repeated once, then the test checks what does not
depend on the deadlines (a clean, fully accounted link, commands reaching the
bridge) and skips the tracking comparison with the figures.
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from tvc_bags.metrics import SETTLE_TIME, period, steady_mask, tracking_error
from tvc_bags.reader import BagReader
from tvc_bags.series import Series, load_series
from tvc_sim.daq_emulator import DaqEmulator, EmulatorStats
from tvc_daq_bridge.protocol import WATCHDOG_PERIODS
from tvc_model.params import load_platform
from tvc_runtime.authentication import create_keys
from tvc_testing.fixtures import ros_env

from tvc_bringup.ament import share_directory
from tvc_bringup.graph import hardware_graph
from tvc_bringup.launcher import Graph, parse_launch_arguments

# the 50 Hz loop in real time beside the whole suite on 2 cores misses its deadlines (a third of the
# commands late): make test runs this module alone, after the parallel part
pytestmark = pytest.mark.solo

REFERENCE = Path(__file__).resolve().parents[4] / 'bags' / 'circle_gimbaled'
PLATFORM = load_platform()
RATE = PLATFORM.daq.rate                  # Hz, 50 (sec. 5.3)
CIRCLE_S = 2.0                            # s: phi from 0 to 2 pi at pi rad/s (trajectory.yaml)
HOLD_S = 1.0                              # s of the final point held, as in the reference bag
WINDOW_S = CIRCLE_S + HOLD_S              # s after the step to the circle that are compared
#: s at the vertical before the circle: longer than the reference's 2 s so that the recorder and the
#: controller, which discover the trajectory's topic after the node starts (1.5-2 s here, more under
#: load), have it before the step (the rest has no effect on how the circle is tracked)
REST_S = 5.0
FACTOR, MARGIN_DEG, RMS_MARGIN_DEG = 2.0, 0.5, 0.25   # tolerances (module docstring)
AMPLITUDE, ANGULAR_RATE = math.radians(10.0), math.pi   # rad, rad/s: the circle (trajectory.yaml)


def _setpoint_travel_deg(seconds: float) -> float:
    """deg the circle's setpoint axis travels in ``seconds`` (sin(theta) x phi rate)."""
    return math.degrees(math.sin(AMPLITUDE) * ANGULAR_RATE * seconds)


#: deg the setpoint's axis travels while one host hiccup leaves the spools on stale profiles: the
#: DAQ watchdog takes over after WATCHDOG_PERIODS periods without a command
HICCUP_DEG = _setpoint_travel_deg(WATCHDOG_PERIODS / RATE)
WALL = 45.0                               # s: generous limit of each wait on a loaded machine
CHAIN_UP = 25                             # valve frames the emulator receives before the circle starts
NAMESPACE = 'tvc'
#: A run is valid when the host kept the loop's real-time deadlines: the emulator (the test's DAQ, in
#: this process) kept 98 % of its sample instants during the trajectory, and at most a quarter of the
#: valve commands missed their period (one DAQ period from sample to command through four Python
#: processes: 1-10 % are late at the usual load of this 2-core machine, up to 35 % with busy loops
#: beside the test; the loop still tracks at that, not at 40 % and more).  Runs that are not valid are
#: repeated, then the test is skipped.
MAX_MISSED, MAX_LATE, ATTEMPTS = 0.02, 0.25, 2
#: a command is in time when the recorder got it within this much of its sample (the bridge drops
#: those older than one period when it takes them; the recorder sees them a little earlier)
STALL_AGE = 0.75 / RATE
MAX_STALL = 10 / RATE                     # s: a longer stall of the loop makes the run not valid


def _longest_stall(bag: Path, series: Series, begin: float, end: float) -> float:
    """Longest stretch of [begin, end] (s of ``series``) without a command in time, s."""
    reader = BagReader(bag)
    topic = f'/{NAMESPACE}/valves/command'
    decode = reader.decoder(topic)
    stamps = [begin]
    for m in reader.messages(topics=[topic]):
        cmd = decode(m.data)
        stamp = cmd.header.stamp.sec + cmd.header.stamp.nanosec * 1e-9
        if not cmd.null and (m.log_time * 1e-9 - stamp) <= STALL_AGE and begin <= stamp - series.t0 <= end:
            stamps.append(stamp - series.t0)
    stamps.append(end)
    return float(np.max(np.diff(stamps)))


def _window(s: Series) -> tuple[np.ndarray, np.ndarray, float]:
    """(t, error rad) within WINDOW_S of the step to the circle, less its SETTLE_TIME; and the step time.

    Only the step to the circle is left out: in real time a trajectory timer
    that runs late publishes consecutive setpoints more than SETPOINT_JUMP apart,
    which :func:`~tvc_bags.metrics.steady_mask` would also take for steps.  On
    the lock-step reference the two masks agree (checked).
    """
    sp, ts = s.data['attitude/setpoint'], s.t['attitude/setpoint']
    assert abs(sp['theta'][0]) < 1e-9, 'the bag lacks the rest at the vertical before the circle'
    moving = np.flatnonzero(sp['theta'] > 1e-6)
    assert len(moving), 'the circle never started'
    t_step = float(ts[moving[0]])
    t, err = tracking_error(s)
    keep = (t >= t_step + SETTLE_TIME) & (t <= t_step + WINDOW_S)
    return t[keep], err[keep], t_step


def _bridge_diagnostics(bag: Path) -> list[dict[str, str]]:
    """The bridge's /diagnostics reports in the bag, in order."""
    reports = []
    for m in BagReader(bag).messages(topics=['/diagnostics']):
        for st in deserialize_message(m.data, DiagnosticArray).status:
            if st.name.endswith('DAQ serial link'):
                reports.append({kv.key: kv.value for kv in st.values})
    return reports


def _late(report: dict[str, str]) -> int:
    """Valve commands the bridge dropped for arriving after their period (on receipt or in its queue)."""
    return int(report.get('commands_stale', 0)) + int(report['commands_dropped_stale_in_queue'])


def _wait(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def _run(directory: Path, domain: int, firmware: str) -> tuple[Path, EmulatorStats, float]:
    """One real-time run of the circle; returns the bag, the emulator's counters and the fraction
    of its sample instants the emulator missed from the trajectory's start on."""
    directory.mkdir()
    link, bag = directory / 'daq', directory / 'bag'
    platform = load_platform()
    platform.load('load1')
    emu = DaqEmulator(platform, 'gimbaled', 'load1', link=str(link), firmware=firmware)
    create_keys(directory / 'keys')                  # the hardware graph's authenticated chain
    opts = parse_launch_arguments([f'key_dir:={directory / "keys"}', 'joint:=gimbaled', 'load:=load1',
                                   'attitude_source:=encoders',
                                   f'port:={link}', 'trajectory:=circle', 'controller:=p',
                                   f'trajectory.rest_duration:={REST_S}', 'record:=true', f'bag:={bag}',
                                   f'namespace:={NAMESPACE}'])
    lines: list[str] = []
    started = threading.Event()            # the trajectory node is up: its clock starts the rest
    recorded = threading.Event()           # the recorder subscribed to the setpoints

    def echo(line: str) -> None:
        lines.append(line)
        if line.startswith('[trajectory]') and 'TrajectorySpec' in line:
            started.set()
        if line.startswith('[recorder]') and 'subscribed to' in line and 'attitude/setpoint' in line:
            recorded.set()

    graph = Graph(hardware_graph(opts, share_directory), opts.namespace, env=ros_env(domain), echo=echo)
    try:
        emu.start()
        # everything but the trajectory: the loop closes (null commands answer the samples) first,
        # so the whole trajectory, rest included, runs through a running loop
        graph.start(only=[n.name for n in graph.nodes if n.name != 'trajectory'])
        assert _wait(lambda: len(emu.received) >= CHAIN_UP, WALL), \
            ('the bridge -> encoders -> controller -> planner -> bridge chain did not come up '
             f'(exit codes: { {n: p.poll() for n, p in graph.procs.items()} })')
        graph.start(only=['trajectory'])
        assert started.wait(WALL), 'the trajectory node did not start'
        t_start, ticks0, skipped0 = time.monotonic(), emu.stats.ticks, emu.stats.samples_skipped
        assert recorded.wait(WALL), 'the recorder did not subscribe to the setpoints'
        assert time.monotonic() - t_start < REST_S - 0.5, 'the recorder subscribed after the rest'
        time.sleep(max(t_start + REST_S + WINDOW_S + 0.5 - time.monotonic(), 0.0))
        missed = (emu.stats.samples_skipped - skipped0) / max(emu.stats.ticks - ticks0, 1)
        assert all(p.poll() is None for p in graph.procs.values()), \
            f'a node exited: { {n: p.poll() for n, p in graph.procs.items()} }'
    finally:
        try:
            graph.shutdown()
        finally:
            emu.stop()
            print('\n'.join(lines[-60:]))           # shown when the test fails
    return bag, emu.stats, missed


def _assert_link_accounted(last: dict[str, str], stats: EmulatorStats) -> None:
    """A clean pty: no corruption; a gap only where the emulator, starved, skipped a sample instant."""
    assert int(last['crc_errors']) == 0 and int(last['resyncs']) == 0, last
    assert int(last['seq_gaps']) <= stats.samples_skipped + stats.frames_unsent, (last, stats)


@pytest.mark.parametrize('firmware', ['python', 'c'])
def test_serial_loop_tracks_the_circle_like_the_direct_simulation(tmp_path, ros_domain, firmware):
    """With the emulator's Python firmware model, and with the C firmware library (tvc_daq_firmware)."""
    for attempt in range(ATTEMPTS):
        bag, stats, missed = _run(tmp_path / f'run{attempt}', ros_domain, firmware)
        reports = _bridge_diagnostics(bag)
        assert len(reports) >= 3, f'{len(reports)} bridge diagnostics in the bag'
        late_fraction = _late(reports[-1]) / max(_late(reports[-1]) + int(reports[-1].get('commands_forwarded', 0)), 1)
        serial = load_series(bag, NAMESPACE)
        t_s, e_s, step_s = _window(serial)
        stall = _longest_stall(bag, serial, step_s + SETTLE_TIME, step_s + WINDOW_S)
        print(f'run {attempt}: the emulator missed {100 * missed:.1f} % of its sample instants, '
              f'{100 * late_fraction:.0f} % of the commands came after their period, the longest stall '
              f'without a command in time {stall * 1e3:.0f} ms')
        if missed <= MAX_MISSED and late_fraction <= MAX_LATE and stall <= MAX_STALL:
            break
    else:
        # what holds whatever the host's timing: the link is clean and every gap accounted for, and
        # the chain closed (the bridge got valve commands, if late: at load 20 every one may miss its
        # 20 ms); only the tracking comparison needs the deadlines
        _assert_link_accounted(reports[-1], stats)
        assert int(reports[-1].get('commands_received', 0)) > 0, (reports[-1], stats)
        pytest.skip(f'the host could not run the 50 Hz loop in real time in {ATTEMPTS} runs: the emulator missed '
                    f'{100 * missed:.1f} % (limit {100 * MAX_MISSED:.0f} %) of its sample instants, '
                    f'{100 * late_fraction:.0f} % (limit {100 * MAX_LATE:.0f} %) of the commands came late, '
                    f'the loop stalled {stall * 1e3:.0f} ms (limit {MAX_STALL * 1e3:.0f} ms)')

    direct = load_series(REFERENCE)
    hiccup_deg = max(HICCUP_DEG, _setpoint_travel_deg(stall))
    t_d, e_d, step_d = _window(direct)
    t_ref, e_ref = tracking_error(direct)
    in_ref = (t_ref >= step_d) & (t_ref <= step_d + WINDOW_S)
    assert np.array_equal(np.sort(e_d), np.sort(e_ref[in_ref & steady_mask(direct, t_ref)]))
    deg = math.degrees(1.0)
    max_s, max_d = float(np.max(e_s)) * deg, float(np.max(e_d)) * deg
    rms_s, rms_d = (float(np.sqrt(np.mean(e * e))) * deg for e in (e_s, e_d))
    sweeps = {}                            # azimuth swept during the circle, rad
    for topic in ('attitude/setpoint', 'attitude'):
        t = serial.t[topic]
        in_circle = (t >= step_s + SETTLE_TIME) & (t <= step_s + WINDOW_S)   # theta ~ 10 deg: phi defined
        sweeps[topic] = float(np.ptp(np.unwrap(serial.data[topic]['phi'][in_circle])))
    last = reports[-1]
    rates = [float(r['frame_rate_hz']) for r in reports[1:]]       # the first one spans the opening
    gaps = int(last['seq_gaps'])
    late = _late(last)
    forwarded = int(last.get('commands_forwarded', 0))
    print(f'serial loop: steady max {max_s:.3f} deg, rms {rms_s:.3f} deg ({len(t_s)} samples); '
          f'direct (lock-step reference): max {max_d:.3f} deg, rms {rms_d:.3f} deg ({len(t_d)} samples)\n'
          f'bridge: frame rate median {np.median(rates):.2f} Hz (min {min(rates):.2f}), frames '
          f'{last["frames"]}, seq gaps {gaps}, crc errors {last["crc_errors"]}, resyncs {last["resyncs"]}, '
          f'latency p50/p99 {last["latency_p50_us"]}/{last["latency_p99_us"]} us, commands forwarded '
          f'{forwarded}, dropped late {late} (bridge {last.get("commands_stale", 0)}, queue '
          f'{last["commands_dropped_stale_in_queue"]}), emulator {stats}')

    # the window covers the circle and its hold at 50 Hz, less the samples a starved emulator skipped
    # (counted below; a tenth of them when two busy loops share the 2 cores with the test)
    assert t_s[-1] >= step_s + WINDOW_S - 2 / RATE, 'the run stopped before the end of the circle'
    assert len(t_s) >= 0.75 * len(t_d), f'{len(t_s)} attitude samples in the window, {len(t_d)} in the reference'
    # the setpoint went round the circle (270 deg after the settling time), and so did the table
    for topic, sweep in sweeps.items():
        assert sweep > 1.25 * math.pi, f'{topic}: azimuth swept {math.degrees(sweep):.0f} deg of the circle'
    assert rms_s <= FACTOR * rms_d + RMS_MARGIN_DEG, \
        f'serial loop steady rms error {rms_s:.3f} deg > {FACTOR} x {rms_d:.3f} + {RMS_MARGIN_DEG} deg'
    assert max_s <= FACTOR * max_d + MARGIN_DEG + hiccup_deg, \
        (f'serial loop steady max error {max_s:.3f} deg > {FACTOR} x {max_d:.3f} + {MARGIN_DEG} + {hiccup_deg:.2f} deg '
         f'(longest stall {stall * 1e3:.0f} ms)')
    # 50 Hz sample sets: the stamps (DAQ clock mapped to ROS time) step by one period, and the bridge
    # decodes them at that rate (median over its 1 s reports: one starved second does not count)
    assert abs(period(serial.t['attitude']) - 1.0 / RATE) < 1e-4
    assert abs(np.median(rates) - RATE) <= 0.1 * RATE, f'bridge frame rates {rates}'
    _assert_link_accounted(last, stats)
    assert gaps <= 0.05 * int(last['frames']), f'{gaps} sequence gaps in {last["frames"]} frames'
    # the commands reached the DAQ: executed as profiles, few dropped for arriving after their period
    assert stats.commands >= 0.8 * RATE * WINDOW_S, stats
    # (late ones are a property of the host's scheduling, not of the loop: 0-20 % here, reported above;
    # the tracking bound is what they must not break)
    assert late < forwarded, f'{late} late commands dropped, {forwarded} forwarded'
    assert stats.rejected_commands == 0, stats


def test_starved_emulator_skips_samples_and_keeps_its_clock_on_the_wall_clock(tmp_path):
    """A period computed 5 periods late: the instants missed are skipped (a seq gap), not shifted."""
    emu = DaqEmulator(PLATFORM, link=str(tmp_path / 'daq'))
    advance, stall = emu.plant.advance, 5.0 / RATE

    def slow_once(duration, spool):
        if emu.stats.ticks == 3:
            time.sleep(stall)              # the host did not run the emulator for 5 periods
        return advance(duration, spool)

    emu.plant.advance = slow_once
    emu.open()
    begin = time.monotonic()
    try:
        emu.run(duration=0.4)
    finally:
        emu.port.close()
        emu.port.remove_link()
    elapsed = time.monotonic() - begin
    assert emu.stats.samples_skipped >= 4, emu.stats
    # the DAQ clock (t = k T) is within a period of the wall time since the start, never behind it by
    # the stall (the bound holds by construction however loaded the machine is)
    assert emu.t >= elapsed - 2.0 / RATE, (emu.t, elapsed)
    seqs = np.array(emu.written_intact)
    steps = np.diff(seqs)
    assert steps.min() >= 1 and int(np.sum(steps - 1)) == emu.stats.samples_skipped, steps
    assert emu.stats.frames_written + emu.stats.samples_skipped == emu.stats.ticks + 1   # + the sample at t = 0
