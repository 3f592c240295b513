"""`make demo`: the thesis's circle on the homokinetic platform through the whole graph.

Lock-step simulation (plant, complementary filter on the lower IMU, circle
trajectory, P controller, stepper planner), recorded to an MCAP bag, then
reported: figures and a summary table of tracking and estimation errors.
"""
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / 'out' / 'demo'
BAG = OUT / 'circle_homokinetic'
DURATION = 5.0    # s of sim time: 2 s at rest (bias calibration), 2 s circle, 1 s hold
NEEDED = [('tvc_sim', 'plant'), ('tvc_estimation', 'complementary'), ('tvc_control', 'trajectory'),
          ('tvc_control', 'controller'), ('tvc_control', 'planner'), ('tvc_bags', 'record'),
          ('tvc_bags', 'report'), ('tvc_bringup', 'graph')]


def missing_pieces() -> list[str]:
    from tvc_bringup.ament import executables
    return [f'{pkg} {exe}' for pkg, exe in NEEDED if exe not in executables(pkg)]


def main() -> int:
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
    t0 = time.monotonic()
    print(f'demo: circle (theta = 10 deg, phi at pi rad/s) on the homokinetic platform, load 1, '
          f'P controller, complementary filter, lock-step; {DURATION:.0f} s of sim time', flush=True)
    from tqdm import tqdm

    from tvc_bringup.clock_watch_node import ClockWatch
    watch = ClockWatch(domain)          # progress from the plant's /clock
    bar = tqdm(total=DURATION, unit='sim s', mininterval=0.5,
               bar_format='{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}]')
    graph = subprocess.Popen(
        [sys.executable, '-m', 'tvc_bringup.launcher', 'sim', 'joint:=homokinetic', 'load:=load1',
         'trajectory:=circle', 'controller:=p', 'attitude_source:=estimator', 'mode:=lockstep',
         f'duration:={DURATION}', 'record:=true', f'bag:={BAG}'],
        env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        while graph.poll() is None:
            bar.update(min(DURATION, watch.sim_time) - bar.n)
            time.sleep(0.2)
        bar.update(min(DURATION, watch.sim_time) - bar.n)
    finally:
        bar.close()
        watch.close()
    print(f'demo: graph finished in {time.monotonic() - t0:.1f} s wall (log: {OUT / "graph.log"})')
    if graph.returncode != 0:
        print(f'demo: the graph failed (exit {graph.returncode}); see {OUT / "graph.log"}', file=sys.stderr)
        return graph.returncode
    report = subprocess.run([sys.executable, '-m', 'tvc_bags.report', str(BAG), '-o', str(OUT / 'report')],
                            env=env)
    return report.returncode


if __name__ == '__main__':
    sys.exit(main())
