"""tvc_testing.processes: a test's children and everything they started end with the test."""

import os
import signal
import subprocess
import sys
import time

import pytest

from tvc_testing.processes import Processes, end_group, run

# A leader that starts a grandchild in its group, prints the grandchild's pid, then sleeps.
_PARENT = (
    'import signal, subprocess, sys, time\n'
    'if sys.argv[1] == "stubborn": signal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
    'child = subprocess.Popen([sys.executable, "-c", "import signal, time\\n'
    'signal.signal(signal.SIGTERM, signal.SIG_IGN)\\ntime.sleep(600)"])\n'
    'print(child.pid, flush=True)\n'
    'if sys.argv[1] != "orphan": time.sleep(600)\n'
)


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie child of init counts as gone)."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except FileNotFoundError:
        return False


def _gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.02)
    return not _alive(pid)


@pytest.mark.parametrize('mode', ['polite', 'stubborn', 'orphan'])
def test_end_all_ends_the_whole_group(mode):
    """SIGTERM reaches the grandchild too; SIGKILL follows the grace; a leader gone first leaves none."""
    started = Processes()
    try:
        proc = started.popen([sys.executable, '-c', _PARENT, mode], stdout=subprocess.PIPE, text=True)
        grandchild = int(proc.stdout.readline())
        assert os.getpgid(grandchild) == proc.pid != os.getpgid(0)
        if mode == 'orphan':
            proc.wait(timeout=10)
        t0 = time.monotonic()
        started.end_all(grace=0.5)
        took = time.monotonic() - t0
    finally:
        started.end_all(grace=0.0)
    assert proc.returncode is not None
    assert _gone(grandchild), 'the grandchild outlived the group'
    # the grandchild ignores SIGTERM, so it took the SIGKILL after the grace
    assert took >= 0.5
    proc.stdout.close()


def test_run_kills_the_group_on_timeout():
    with pytest.raises(subprocess.TimeoutExpired) as info:
        run([sys.executable, '-c', _PARENT, 'polite'], timeout=5.0, capture_output=True, text=True)
    grandchild = int(info.value.stdout.split()[0])       # what it printed before the kill, as subprocess.run
    assert _gone(grandchild)


def test_run_returns_like_subprocess_run():
    r = run([sys.executable, '-c', 'import sys; print(sys.stdin.read().upper()); sys.exit(3)'],
            timeout=30.0, input='abc', capture_output=True, text=True)
    assert (r.returncode, r.stdout, r.stderr) == (3, 'ABC\n', '')


def test_end_group_of_an_ended_process_returns_at_once():
    proc = subprocess.Popen([sys.executable, '-c', 'pass'], start_new_session=True)
    proc.wait(timeout=30)
    t0 = time.monotonic()
    end_group(proc, grace=5.0, sig=signal.SIGKILL)
    assert time.monotonic() - t0 < 1.0
