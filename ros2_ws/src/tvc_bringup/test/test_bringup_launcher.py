"""The commands a user types first: ``graph sim`` and ``composed`` without recording run to their end."""


import pytest

from tvc_bringup.ament import find_executable
from tvc_testing.fixtures import ros_env


@pytest.mark.parametrize('runner', [('graph', 'sim'), ('composed',)])
def test_a_short_lock_step_run_without_a_bag_completes(ros_domain, runner, processes):
    cmd = [str(find_executable('tvc_bringup', runner[0])), *runner[1:], 'duration:=1.0', 'namespace:=smoke']
    r = processes.run(cmd, env=ros_env(ros_domain), capture_output=True, text=True, timeout=180)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    assert 'duration reached after 50 steps (0 missed' in out and 'Traceback' not in out, out[-3000:]
    # set 0 went out when the whole loop was connected, not when the start handshake gave up
    assert 'starting anyway' not in out, out[-3000:]
