"""`make demo`: the thesis's circle on the homokinetic platform through the whole graph.

Lock-step simulation (plant, complementary filter on the lower IMU, circle
trajectory, P controller, stepper planner), recorded to an MCAP bag, then
reported: figures and a summary table of tracking and estimation errors.  The
chain is authenticated (``auth:=on``) with keys made for the run in a
temporary directory, removed when the graph ends.

``--live`` (``make demo LIVE=1``) also serves the run read-only to Foxglove:
the live server (``tvc_viz live``, the node ``live:=true`` adds to a graph) is
started before the graph and prints its address; on a terminal the demo then
waits for Enter (time to connect Foxglove and import ``docs/foxglove_layout.json``)
before the run, and again before it stops serving; ``--live-wait S`` waits S
seconds instead.
"""
import argparse
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / 'out' / 'demo'
BAG = OUT / 'circle_homokinetic'
DURATION = 5.0    # s of sim time: 2 s at rest (bias calibration), 2 s circle, 1 s hold
NEEDED = [('tvc_sim', 'plant'), ('tvc_estimation', 'complementary'), ('tvc_control', 'trajectory'),
          ('tvc_control', 'controller'), ('tvc_control', 'planner'), ('tvc_bags', 'record'),
          ('tvc_bags', 'report'), ('tvc_bringup', 'graph'), ('tvc_viz', 'markers')]
LIVE_URL = 'ws://127.0.0.1:8765'      # the live server's default host and port (tvc_viz.specs.LIVE)


def missing_pieces() -> list[str]:
    from tvc_bringup.ament import executables
    return [f'{pkg} {exe}' for pkg, exe in NEEDED if exe not in executables(pkg)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='make demo', description=__doc__.split('\n\n')[0])
    parser.add_argument('--live', action='store_true',
                        help='serve the run read-only to Foxglove on ws://127.0.0.1:8765 and print the address')
    parser.add_argument('--live-wait', type=float, default=0.0, metavar='S',
                        help='with --live: wall seconds to wait before the run starts (to connect Foxglove)')
    args = parser.parse_args(argv)
    if args.live_wait < 0:
        parser.error('--live-wait must be >= 0')
    missing = missing_pieces()
    if missing:
        print('make demo: not built yet — the demo needs these executables, which the workspace does '
              'not provide yet:\n  ' + '\n  '.join(missing) + '\nNothing was simulated.', file=sys.stderr)
        return 1
    import os
    domain = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0) or 42
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    if BAG.exists():
        shutil.rmtree(BAG)
    OUT.mkdir(parents=True, exist_ok=True)
    log = (OUT / 'graph.log').open('w')
    server = start_live_server(env, args.live_wait) if args.live else None
    t0 = time.monotonic()
    print(f'demo: circle (theta = 10 deg, phi at pi rad/s) on the homokinetic platform, load 1, '
          f'P controller, complementary filter, lock-step; {DURATION:.0f} s of sim time', flush=True)
    from tqdm import tqdm

    from tvc_bringup.clock_watch_node import ClockWatch
    watch = ClockWatch(domain)          # progress from the plant's /clock
    bar = tqdm(total=DURATION, unit='sim s', mininterval=0.5,
               bar_format='{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}]')
    from tvc_runtime.authentication import create_keys
    keys = tempfile.TemporaryDirectory(prefix='tvc-demo-keys-')    # the authenticated chain, keys for this run
    create_keys(os.path.join(keys.name, 'keys'))
    graph = subprocess.Popen(
        [sys.executable, '-m', 'tvc_bringup.launcher', 'sim', 'joint:=homokinetic', 'load:=load1',
         'trajectory:=circle', 'controller:=p', 'attitude_source:=estimator', 'mode:=lockstep',
         f'duration:={DURATION}', 'record:=true', f'bag:={BAG}', 'auth:=on',
         f'key_dir:={os.path.join(keys.name, "keys")}'],
        env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        while graph.poll() is None:
            bar.update(min(DURATION, watch.sim_time) - bar.n)
            time.sleep(0.2)
        bar.update(min(DURATION, watch.sim_time) - bar.n)
    finally:
        bar.close()
        watch.close()
        keys.cleanup()
    print(f'demo: graph finished in {time.monotonic() - t0:.1f} s wall (log: {OUT / "graph.log"})')
    if graph.returncode != 0:
        print(f'demo: the graph failed (exit {graph.returncode}); see {OUT / "graph.log"}', file=sys.stderr)
        return graph.returncode
    report = subprocess.run([sys.executable, '-m', 'tvc_bags.report', str(BAG), '-o', str(OUT / 'report')],
                            env=env)
    if server is not None:
        wait_for_user('demo: press Enter to stop serving the live view ', args.live_wait)
        server.send_signal(signal.SIGINT)
        server.wait(timeout=10)
    return report.returncode


def wait_for_user(prompt: str, seconds: float) -> None:
    """Wait ``seconds``, or for Enter on a terminal when none are given (no wait without a terminal)."""
    if seconds > 0:
        time.sleep(seconds)
    elif sys.stdin.isatty():
        input(prompt)


def start_live_server(env: dict, wait: float) -> subprocess.Popen:
    """The read-only Foxglove server on the demo's namespace, started before the run; prints its address."""
    from tvc_bringup.ament import find_executable
    server = subprocess.Popen([str(find_executable('tvc_viz', 'live')), '--ros-args', '-r', '__ns:=/tvc',
                               '-p', 'use_sim_time:=true'],
                              env=env, stdout=(OUT / 'live.log').open('w'), stderr=subprocess.STDOUT)
    print(f'demo: serving the run live (read-only) on {LIVE_URL}: in Foxglove, Open connection -> '
          f'Foxglove WebSocket -> {LIVE_URL}, then Import layout {ROOT / "docs" / "foxglove_layout.json"} '
          f'(log: {OUT / "live.log"})', flush=True)
    wait_for_user('demo: press Enter to start the run ', wait)
    return server


if __name__ == '__main__':
    sys.exit(main())
