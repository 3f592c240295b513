"""A lock-step run is a function of its parameters, not of how the processes were scheduled.

Two runs of the same experiment (the homokinetic circle with the IMU filter in
the loop, sec. 6.2: plant, estimator, trajectory, controller, planner and
recorder, each its own process) run at the same time on two DDS domains, so
they compete for the CPU and every hop is delayed differently.  Their
recorded ground truth, attitudes, setpoints, demands and commands must be
identical, field for field (floats exactly), message for message (of those
both recorders kept: a starved recorder may lose a few, counted); and so
must a run of the composed graph (``tvc_bringup composed``: the same nodes in
one process and one executor) against a run of the processes.  Before the controller waited
for each attitude's setpoint (``await_setpoint``), a setpoint one period late
paired the attitude with the previous one and the runs drifted apart by up to
0.7 deg.
"""

from __future__ import annotations

import subprocess
import threading

import pytest


from tvc_bags.reader import BagReader
from tvc_bringup.graph import simulation_graph
from tvc_bringup.launcher import Graph, parse_launch_arguments
from tvc_bringup.ament import find_executable, share_directory
from tvc_testing.fixtures import next_domain_id, ros_env
from tvc_testing.processes import run as run_in_group

# wall-clock (real-time) checks: one xdist worker runs them one after the other (make test)
pytestmark = pytest.mark.xdist_group('realtime')

NS = 'determinism'
ARGS = ('joint:=homokinetic', 'attitude_source:=estimator', 'load:=load1', 'trajectory:=circle',
        'controller:=p', 'duration:=3.5', f'namespace:={NS}', 'mode:=lockstep', 'record:=true')
TOPICS = ['sim/ground_truth', 'attitude', 'attitude/setpoint', 'valves/demand', 'valves/command']
MIN_COMMON = 125           # stamps of each topic in both bags: at least 2.5 s
MAX_LOST = 18              # stamps of a topic in one bag only: a tenth of the 176 sets
WALL = 240.0       # s: generous, two graphs share a loaded machine


def _run(bag, domain: int, codes: dict) -> None:
    opts = parse_launch_arguments([*ARGS, f'bag:={bag}'])
    graph = Graph(simulation_graph(opts, share_directory), opts.namespace, env=ros_env(domain),
                  echo=lambda line: None)
    graph.start()
    try:
        codes[domain] = graph.wait(timeout=WALL)
    finally:
        graph.shutdown()


def _messages(bag) -> dict[str, dict[int, set[str]]]:
    """Per topic: header stamp (ns) -> the messages recorded with it, each as the repr of every field.

    Not the raw CDR: its alignment padding is whatever was in the publisher's buffer.
    """
    reader = BagReader(bag)
    out = {}
    for topic in TOPICS:
        name = f'/{NS}/{topic}'
        decode = reader.decoder(name)
        by_stamp = out[topic] = {}
        for m in reader.messages(topics=[name]):
            msg = decode(m.data)
            stamp = msg.header.stamp
            by_stamp.setdefault(stamp.sec * 1_000_000_000 + stamp.nanosec, set()).add(repr(msg))
    return out


def _run_composed(bag, domain: int, codes: dict) -> None:
    cmd = [str(find_executable('tvc_bringup', 'composed')), *ARGS, f'bag:={bag}']
    codes[domain] = run_in_group(cmd, env=ros_env(domain), stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL, timeout=WALL).returncode


def _assert_identical(a: dict, b: dict) -> None:
    # 3.5 s at 50 Hz: sets 0 to 175 of ground truth in both
    assert sorted(a['sim/ground_truth']) == sorted(b['sim/ground_truth']) == [k * 20_000_000 for k in range(176)]
    for topic in TOPICS:
        common = sorted(set(a[topic]) & set(b[topic]))
        # the ground truth, checked first, is identical field for field: the loops ran the same.  A
        # stamp in one bag only is then a message its recorder lost (a loaded host starves it while
        # the loop runs on; seen: 1-6 of 176 in the composed run), a few and counted
        missing = sorted(set(a[topic]) ^ set(b[topic]))
        if missing:
            print(f'{topic}: {len(missing)} stamps in one bag only, {missing[0] * 1e-9:.2f}-{missing[-1] * 1e-9:.2f} s')
        assert len(common) >= MIN_COMMON and len(missing) <= MAX_LOST, (topic, len(common), missing)
        diff = [k for k in common if a[topic][k] != b[topic][k]]
        assert not diff, f'{topic}: {len(diff)} of {len(common)} stamps differ, the first at {diff[0] * 1e-9:.2f} s'


@pytest.mark.parametrize('second', ['processes', 'composed'])
def test_two_concurrent_lock_step_runs_are_identical(tmp_path, second):
    """Two graphs of processes at once; then a graph of processes and the composed graph."""
    codes: dict[int, int | None] = {}
    domains = [next_domain_id(), next_domain_id()]
    runners = [_run, _run if second == 'processes' else _run_composed]
    threads = [threading.Thread(target=r, args=(tmp_path / f'run{i}', d, codes))
               for i, (r, d) in enumerate(zip(runners, domains))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [codes.get(d) for d in domains] == [0, 0]
    _assert_identical(_messages(tmp_path / 'run0'), _messages(tmp_path / 'run1'))
