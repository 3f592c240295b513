"""``ros2 run tvc_sim plant`` from the command line: what ``-p name:=[]`` and malformed lists do."""

from pathlib import Path

import pytest

from tvc_testing.fixtures import ros_env

ROS2RUN = Path(__file__).resolve().parents[4] / 'tools' / 'ros2run'


def _plant(processes, ros_domain, *params):
    args = [str(ROS2RUN), 'tvc_sim', 'plant', '--ros-args', '-p', 'duration:=0.1', '-p', 'start_timeout:=0.3']
    for p in params:
        args += ['-p', p]
    return processes.run(args, env=ros_env(ros_domain), capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize('empty', ['start_subscribers:=[]', 'start_publishers:=[]', 'start_node_subscriptions:=[]'])
def test_an_empty_topic_list_is_an_empty_list(ros_domain, empty, processes):
    # rcl leaves `name:=[]` without a type or value; for the topic lists that means "none"
    r = _plant(processes, ros_domain, empty)
    assert r.returncode == 0 and 'duration reached after 5 steps' in r.stdout + r.stderr, r.stderr[-2000:]


@pytest.mark.parametrize('param,message', [
    ('seed:=[]', 'seed: no value given'),
    ('start_node_subscriptions:=[recorder]', "start_node_subscriptions: 'recorder' is not \"node topic\""),
])
def test_a_parameter_without_a_usable_value_is_a_clear_error(ros_domain, param, message, processes):
    r = _plant(processes, ros_domain, param)
    assert r.returncode == 2 and message in r.stdout + r.stderr and 'Traceback' not in r.stderr, r.stderr[-2000:]
