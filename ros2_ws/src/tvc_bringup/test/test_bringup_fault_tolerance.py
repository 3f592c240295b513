"""Fault tolerance of the running graph (issue 8, item 4).

The simulation graph runs as separate processes (:class:`tvc_bringup.launcher.Graph`)
on the test's private DDS domain; an in-process observer node subscribes the
plant's ground truth, the demands, the commands and ``/rosout``.  A node of
the control chain (lock-step: the controller, then the planner, then the
encoders; real time: the controller) is killed (SIGKILL) while the circle is
being tracked, and

* the ground-truth spool angles of both valves are at the null (theta_V = 0)
  within two periods of sim time after the last valid command stopped
  applying: the last valid command answers set k-1 and governs the spool over
  [t_{k-1}, t_k]; the spools must rest at null from t_k + 2 T on, for every
  set until the node is back (the plant's fail-safe: lock-step command
  timeout, real-time watchdog).  t_k is the set the plant reports unanswered
  (its /rosout warning), cross-checked against the last command observed;
* after a restart, control resumes: OK demands and non-null commands answer
  new sets, and the spools leave the null;
* the run's bag records the event: the plant's ``missed`` counter on
  ``/diagnostics``, its warning on ``/rosout`` and the null spools in
  ``sim/ground_truth``.

Every assertion is in sim time (message stamps); wall-clock limits are only
generous timeouts for a loaded 2-core machine.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from tvc_bags.reader import BagReader
from tvc_bags.series import load_series
from tvc_bringup.ament import share_directory
from tvc_bringup.graph import simulation_graph
from tvc_bringup.launcher import Graph, parse_launch_arguments
from tvc_interfaces.msg import GroundTruth, ValveCommand, ValveDemand
from tvc_model.params import load_platform
from tvc_testing.fixtures import ros_env, spin_for, spin_until

# wall-clock (real-time) checks: one xdist worker runs them one after the other (make test)
pytestmark = pytest.mark.xdist_group('realtime')

PERIOD = load_platform().daq.period          # s, 20 ms (sec. 5.3)
PERIOD_NS = int(round(PERIOD * 1e9))
NS = 'fault'
AT_NULL = 1e-9                               # rad: the fail-safe target is exactly theta_V = 0
WALL = 90.0                                  # s: generous wall limit of each wait (loaded machine)
#: the circle (sec. 6.1.3) starts after trajectory.rest_duration = 2 s; repeated (cycles 0) so that
#: it is still running when a node comes back
CIRCLE = ('joint:=gimbaled', 'attitude_source:=encoders', 'load:=load1', 'trajectory:=circle',
          'controller:=p', 'trajectory.cycles:=0', f'namespace:={NS}', 'duration:=0',
          # the lock-step plant holds set 0 (here up to 60 wall s) until the whole loop is connected
          'plant.start_timeout:=60.0')
MISSED = re.compile(r'no valid valves/command for step (\d+) ')
DEPTH = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class Observer:
    """Ground-truth spools, demands and commands as they arrive, keyed by stamp (ns)."""

    def __init__(self, node):
        self.spool: dict[int, tuple[float, float]] = {}
        self.commands: dict[int, ValveCommand] = {}
        self.demands: dict[int, int] = {}      # stamp -> status
        node.create_subscription(GroundTruth, 'sim/ground_truth', self._on_truth, DEPTH)
        node.create_subscription(ValveCommand, 'valves/command', self._on_command, DEPTH)
        node.create_subscription(ValveDemand, 'valves/demand', self._on_demand, DEPTH)
        self.missed_steps: list[int] = []      # sets the plant reported unanswered (/rosout)
        self.missed_wall = -math.inf           # monotonic time of the last such report
        node.create_subscription(Log, '/rosout', self._on_log, DEPTH)

    def _on_truth(self, msg: GroundTruth) -> None:
        self.spool[_ns(msg.header.stamp)] = (msg.spool_angle[0], msg.spool_angle[1])

    def _on_command(self, msg: ValveCommand) -> None:
        self.commands[_ns(msg.header.stamp)] = msg

    def _on_demand(self, msg: ValveDemand) -> None:
        self.demands[_ns(msg.header.stamp)] = msg.status

    def _on_log(self, msg: Log) -> None:
        # the plant's fail-safe warning names the set it gave up on (throttled to 1 s of wall time)
        m = MISSED.match(msg.msg)
        if msg.name == f'{NS}.plant' and m:
            self.missed_steps.append(int(m.group(1)))
            self.missed_wall = time.monotonic()

    def latest(self) -> int:
        """Stamp of the latest ground truth, ns (-1 before the first)."""
        return max(self.spool, default=-1)

    def last_command(self) -> int:
        return max(self.commands, default=-1)

    def null_from(self, start_ns: int, end_ns: int) -> list[tuple[float, float]]:
        """Spool angles of every set stamped in [start_ns, end_ns] that is NOT at null."""
        return [v for k, v in sorted(self.spool.items())
                if start_ns <= k <= end_ns and max(abs(v[0]), abs(v[1])) > AT_NULL]

    def report_after(self, start_ns: int) -> str:
        """What the observer saw after ``start_ns``: demands by status, commands, sets, missed sets."""
        statuses = [s for k, s in self.demands.items() if k > start_ns]
        commands = [c for k, c in self.commands.items() if k > start_ns]
        sets = [k for k in self.spool if k > start_ns]
        return (f'after {start_ns * 1e-9:.2f} s: {len(sets)} sets, demands by status '
                f'{ {s: statuses.count(s) for s in sorted(set(statuses))} }, {len(commands)} commands '
                f'({sum(c.null for c in commands)} null), plant reported missed sets '
                f'{[k for k in self.missed_steps if k * PERIOD_NS > start_ns][:5]}...')

    def moving_after(self, start_ns: int) -> bool:
        return any(max(abs(v[0]), abs(v[1])) > AT_NULL for k, v in self.spool.items() if k > start_ns)


@pytest.fixture(autouse=True)
def udp_transport(monkeypatch):
    """Every participant of these tests (the graph's and the observer's) on Fast DDS's UDPv4 only.

    Fast DDS 2.14's shared-memory transport does not reliably survive a SIGKILLed peer: survivors
    or the restarted node can stay deaf (eProsima/Fast-DDS#5469 and #5053, both open).  One CI run
    saw a restarted planner publish ~85 commands that the plant never applied; 130 local kill and
    restart cycles on shared memory did not reproduce it.  What these tests check is the nodes'
    fail-safe and resumption, so they run on the transport that survives kills; one hop costs the
    same on it (``rclpy_hop_udp_*`` and ``rclpy_hop_*`` in ``make bench``: p50 0.21-0.24 ms on
    both).  README: "Fault tolerance".
    """
    monkeypatch.setenv('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')


@pytest.fixture
def graph_factory(ros_domain):
    graphs: list[Graph] = []
    lines: list[str] = []

    def make(arguments) -> Graph:
        opts = parse_launch_arguments(list(arguments))
        g = Graph(simulation_graph(opts, share_directory), opts.namespace, env=ros_env(ros_domain),
                  echo=lines.append)
        graphs.append(g)
        g.start()
        return g

    yield make
    for g in graphs:
        g.shutdown()
    # shown when the test fails: each node's last lines (the plant's repeated warning would hide the rest)
    by_node: dict[str, list[str]] = {}
    for line in lines:
        by_node.setdefault(line.split(']', 1)[0], []).append(line)
    print('\n'.join(line for node_lines in by_node.values() for line in node_lines[-15:]))


def _kill_and_restart(graph: Graph, executor, obs: Observer, name: str, kill_at_ns: int) -> dict:
    """Kill ``name`` once the sim reaches ``kill_at_ns``, check the null, restart it, check recovery.

    Returns the stamps of the event (ns): last valid command, first set without one, recovery.
    """
    assert spin_until(executor, lambda: obs.latest() >= kill_at_ns, timeout=WALL), \
        f'the sim did not reach {kill_at_ns * 1e-9:.2f} s before killing {name}'
    assert obs.moving_after(kill_at_ns - 20 * PERIOD_NS), 'the valves were not moving before the kill'
    # the plant's fail-safe warning is throttled: the previous one must be over a second old
    assert spin_until(executor, lambda: time.monotonic() - obs.missed_wall > 1.5, timeout=WALL)
    reported = len(obs.missed_steps)
    graph.kill(name)
    killed_at = obs.latest()
    # the plant carries on without commands; wait for its report and many sets past the kill
    assert spin_until(executor, lambda: len(obs.missed_steps) > reported
                      and obs.latest() >= killed_at + 8 * PERIOD_NS, timeout=WALL), \
        f'the plant did not step on (or did not report the missing commands) after {name} was killed'
    first_missed = obs.missed_steps[reported] * PERIOD_NS   # t_k: the first set without a command

    def last_seen() -> int:
        return max(k for k in obs.commands if k < first_missed)
    # The last valid command answered set k-1.  The observer gets the commands up to there, but for
    # the one a SIGKILLed planner had in flight (the plant may have got it, this reader not); on UDP
    # under load a lost datagram reaches it only at the writer's next heartbeat (seconds), after
    # later ground truth, so it is waited for.
    assert spin_until(executor, lambda: last_seen() >= first_missed - 2 * PERIOD_NS, timeout=WALL), \
        (last_seen(), first_missed)
    last = last_seen()
    # the plant may report the first missed set before the observer has the sets after it
    assert spin_until(executor, lambda: obs.latest() >= first_missed + 2 * PERIOD_NS, timeout=WALL)
    now = obs.latest()
    not_null = obs.null_from(first_missed + 2 * PERIOD_NS, now)
    assert not not_null, (f'{name} killed: spools not at null within two periods after the last valid '
                          f'command (first set without one: {first_missed * 1e-9:.3f} s): {not_null[:5]}')
    # Nothing but null commands (the controller's stale-feedback watchdog) answered a set after the
    # kill.  Set k itself may have been answered: a SIGKILLed planner can die between its sends to
    # the readers, so this reader got the command for set k and the plant did not (a CI run saw it).
    assert not [k for k, c in obs.commands.items() if k > first_missed and not c.null]

    graph.restart(name)
    restarted_at = obs.latest()
    # every set between the kill and the restart stayed at null
    assert not obs.null_from(first_missed + 2 * PERIOD_NS, restarted_at)

    def resumed() -> bool:
        ok = [k for k, s in obs.demands.items() if k > restarted_at and s == ValveDemand.STATUS_OK]
        live = [k for k, c in obs.commands.items() if k > restarted_at and not c.null]
        return bool(ok) and bool(live) and obs.moving_after(restarted_at)

    assert spin_until(executor, resumed, timeout=WALL), \
        f'control did not resume after restarting {name}: {obs.report_after(restarted_at)}'
    # the first set whose spools left the null: control is back (the plant applied a command)
    recovered = min(k for k, v in obs.spool.items()
                    if k >= first_missed + 2 * PERIOD_NS and max(abs(v[0]), abs(v[1])) > AT_NULL)
    assert recovered > restarted_at, (
        f'the spools left the null before {name} was restarted: last command {last}, restart at '
        f'{restarted_at}, off null at {recovered}: '
        f'{[(k, obs.spool[k]) for k in sorted(obs.spool) if last - 2 * PERIOD_NS <= k <= recovered][:30]}')
    for k, c in obs.commands.items():
        if k > restarted_at:   # CONTRACTS.md: a command answers the set of its stamp
            assert c.step == round(k / PERIOD_NS)
    return {'last': last, 'first_missed': first_missed, 'restarted': restarted_at, 'recovered': recovered}


def _bag_events(bag) -> tuple[list[int], list[str]]:
    """The plant's ``missed`` counts on /diagnostics and its warnings on /rosout, from the bag."""
    reader = BagReader(bag)
    missed, warnings = [], []
    topics = [t for t in reader.topics if t in ('/diagnostics', '/rosout')]
    for m in reader.messages(topics=topics):
        if m.topic == '/diagnostics':
            for st in deserialize_message(m.data, DiagnosticArray).status:
                if st.hardware_id == 'tvc_sim':
                    missed += [int(kv.value) for kv in st.values if kv.key == 'missed']
        else:
            log = deserialize_message(m.data, Log)
            if log.name.endswith('plant') and log.level >= Log.WARN:
                warnings.append(log.msg)
    return missed, warnings


def test_lockstep_controller_planner_and_encoders_killed_and_restarted(graph_factory, node_factory, executor,
                                                                     tmp_path):
    bag = tmp_path / 'fault_bag'
    graph = graph_factory([*CIRCLE, 'mode:=lockstep', 'plant.command_timeout:=0.2',
                           'record:=true', f'bag:={bag}'])
    obs = Observer(node_factory('fault_observer', namespace=NS))
    circle_ns = int(2.0e9)                 # trajectory.rest_duration: the circle starts at 2 s

    events = {}
    events['controller'] = _kill_and_restart(graph, executor, obs, 'controller', circle_ns + 30 * PERIOD_NS)
    events['planner'] = _kill_and_restart(graph, executor, obs, 'planner',
                                          events['controller']['recovered'] + 25 * PERIOD_NS)
    # the attitude source: the controller's watchdog answers with null demands after stale_periods
    events['encoders'] = _kill_and_restart(graph, executor, obs, 'encoders',
                                           events['planner']['recovered'] + 25 * PERIOD_NS)
    # run on a little, so that the recorder has the recovery before it is stopped
    assert spin_until(executor, lambda: obs.latest() >= events['encoders']['recovered'] + 25 * PERIOD_NS,
                      timeout=WALL)
    end = obs.latest()
    spin_for(executor, 1.0)
    graph.shutdown()

    missed, warnings = _bag_events(bag)
    # each kill costs one missed step per set until the node answers again
    for name, ev in events.items():
        assert ev['recovered'] - ev['first_missed'] >= 3 * PERIOD_NS, name
    assert missed and max(missed) >= 6, f'plant missed counter in the bag: {missed[-3:]}'
    assert any('valves to null' in w for w in warnings), warnings[:5]

    s = load_series(bag, NS)
    t = np.round((s.t['sim/ground_truth'] + s.t0) * 1e9).astype(np.int64)
    spool = s.data['sim/ground_truth']['spool']
    moving = np.max(np.abs(spool), axis=1) > AT_NULL
    for name, ev in events.items():
        # The bag's own first moving set after the fail-safe took over: the spools stayed at null
        # until after the restart.  (The observer's 'recovered' can be later: a set lost on the way to
        # it on a loaded machine comes again only at the plant's next heartbeat, seconds later.)
        after_null = t >= ev['first_missed'] + 2 * PERIOD_NS
        recovered = t[after_null & moving][0]
        assert recovered > ev['restarted'], (name, ev, recovered)
        window = after_null & (t < recovered)
        assert window.sum() >= 3, name
        before = (t > ev['first_missed'] - 10 * PERIOD_NS) & (t < ev['first_missed'])
        after = (t >= ev['recovered']) & (t <= end)
        assert np.any(np.abs(spool[before]) > AT_NULL), f'{name}: the bag shows no motion before the kill'
        assert np.any(np.abs(spool[after]) > AT_NULL), \
            f'{name}: the bag shows no motion after the restart ({after.sum()} sets)'


def test_realtime_watchdog_nulls_the_valves(graph_factory, node_factory, executor):
    watchdog = 2     # one late command is tolerated (real-time latency can exceed a period)
    # the controller's stale-feedback limit is relaxed: on a loaded machine the plant's timer lags and
    # its nominal stamps fall behind the wall clock; the plant's watchdog is under test here
    graph = graph_factory([*CIRCLE, 'mode:=realtime', f'plant.watchdog_periods:={watchdog}',
                           'controller.stale_periods:=1000'])
    obs = Observer(node_factory('fault_observer', namespace=NS))
    assert spin_until(executor, lambda: len(obs.commands) >= 50 and obs.moving_after(0), timeout=WALL), \
        'the real-time loop did not run'
    t0 = time.monotonic()
    graph.kill('controller')
    assert spin_until(executor, lambda: obs.latest() >= obs.last_command() + 10 * PERIOD_NS
                      and time.monotonic() - t0 > 0.5, timeout=WALL)
    last = obs.last_command()
    # The last command governs [t_c, t_c + T]; the watchdog gives up at the second period without
    # one and sends the valves to null from there; from full stroke the spool needs up to 25 ms
    # plus the 6.5 ms reversal dwell (1.6 periods) to reach null: at null three periods after the
    # first period without a command (lock-step, which nulls at the first missed set: two).
    # (The planner is alive: the observer has its last command.)
    first_missed = last + PERIOD_NS
    null_by = first_missed + (watchdog + 1) * PERIOD_NS
    not_null = obs.null_from(null_by, obs.latest())
    assert not not_null, f'spools off null after the watchdog: {not_null[:5]}'
    graph.restart('controller')
    restarted_at = obs.latest()
    assert spin_until(executor, lambda: any(k > restarted_at and not c.null for k, c in obs.commands.items())
                      and obs.moving_after(restarted_at + 5 * PERIOD_NS), timeout=WALL), \
        'control did not resume after the restart'
