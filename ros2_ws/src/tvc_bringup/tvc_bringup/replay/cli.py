"""``ros2 run tvc_bringup replay``: the command line of the offline replay (no rclpy)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from tvc_control.controllers import KINDS
from tvc_estimation.estimator import IMUS
from tvc_estimation.filters import FILTERS
from tvc_model.kinematics import JOINTS

from .bag import Bag, ReplayError
from .controller import CLOCKS, replay_controller
from .estimator import replay_estimator
from .outputs import (format_controller, format_estimator, format_planner, write_controller_outputs,
                      write_estimator_outputs, write_planner_outputs)
from .planner import replay_planner


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='ros2 run tvc_bringup replay',
                                description='Replay a bag through the estimator, controller or planner core and '
                                            'compare with what the bag recorded (thesis sec. 5.4.1, offline).')
    p.add_argument('bag', help='bag directory or .mcap file')
    p.add_argument('--what', choices=('estimator', 'controller', 'planner'), required=True)
    p.add_argument('--filter', choices=FILTERS, help='estimator filter (default: the run\'s, else config)')
    p.add_argument('--joint', choices=JOINTS, help='platform joint (default: the run\'s, else inferred)')
    p.add_argument('--imu', choices=IMUS, help='estimator IMU (default: the run\'s, else config)')
    p.add_argument('--platform', default=None,
                   help='estimator: platform file or overlay (e.g. identify\'s platform_overlay.yaml) whose '
                        'sensor calibrations are taken off the readings (default: the run\'s platform_file, '
                        'else the packaged platform.yaml)')
    p.add_argument('--namespace', default=None, help='topics under this namespace (default: any)')
    p.add_argument('--attitude-topic', default=None,
                   help='relative topic of the recorded estimate (estimator; default attitude, or '
                        'attitude/estimate when attitude is not a filter\'s) or of the controller\'s input '
                        '(controller; default attitude)')
    p.add_argument('--controller', choices=KINDS, help='controller kind (default: the run\'s, else config)')
    for gain in ('kp', 'ki', 'kv'):
        p.add_argument(f'--{gain}', type=float, help=f'controller gain {gain} (default: config)')
    p.add_argument('--windup-limit', type=float, help='units (pi, model_based)')
    p.add_argument('--output-limit', type=float, help='units')
    p.add_argument('--load', default=None, help='payload (model_based gravity compensation)')
    p.add_argument('--stale-periods', type=int, default=None)
    p.add_argument('--setpoint-stale-periods', type=int, default=None)
    p.add_argument('--clock', choices=CLOCKS, default='stamp',
                   help='controller clock for the stale checks: the attitude stamp (lock-step, default) '
                        'or the bag log time (real-time runs)')
    p.add_argument('--period', type=float, default=None, help='planner period, s (default: the run\'s)')
    p.add_argument('-o', '--output', default=None, help='directory for the CSV, JSON and PNG')
    return p


def main(args: list[str] | None = None) -> int:
    a = parser().parse_args(sys.argv[1:] if args is None else args)
    try:
        bag = Bag(a.bag, a.namespace)
        if a.what == 'estimator':
            result = replay_estimator(bag, a.filter, a.joint, a.imu, a.attitude_topic, platform_file=a.platform)
            text = format_estimator(result)
            write = write_estimator_outputs
        elif a.what == 'planner':
            result = replay_planner(bag, a.period)
            text = format_planner(result)
            write = write_planner_outputs
        else:
            gains = {g: v for g, v in (('kp', a.kp), ('ki', a.ki), ('kv', a.kv),
                                       ('windup_limit', a.windup_limit)) if v is not None}
            result = replay_controller(bag, a.controller, a.joint, a.load, gains, a.output_limit,
                                       a.stale_periods, a.attitude_topic, a.clock,
                                       setpoint_stale_periods=a.setpoint_stale_periods)
            text = format_controller(result)
            write = write_controller_outputs
        print(text)
        if a.output:
            paths = write(result, Path(a.output))
            print(f'wrote {", ".join(p.name for p in paths)} to {a.output}')
    except BrokenPipeError:            # the reader of stdout went away (| head): not an error
        sys.stdout = open(os.devnull, 'w')
    except (ReplayError, OSError) as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
