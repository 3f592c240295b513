"""Domain reservation across processes: concurrent test runs never share a domain."""

import subprocess
import sys

from tvc_testing.fixtures import next_domain_id

_CHILD = (
    'import sys, time\n'
    'from tvc_testing.fixtures import next_domain_id\n'
    'print(" ".join(str(next_domain_id()) for _ in range(5)), flush=True)\n'
    'sys.stdin.read()\n'      # hold the reservations until the parent is done
)


def test_a_domain_held_by_another_process_is_skipped(processes):
    child = processes.popen([sys.executable, '-c', _CHILD], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        theirs = {int(d) for d in child.stdout.readline().split()}
        assert len(theirs) == 5
        mine = {next_domain_id() for _ in range(5)}
        assert len(mine) == 5
        assert not mine & theirs
    finally:
        child.communicate('')


def test_domains_are_released_after_enough_newer_reservations():
    first = next_domain_id()
    later = [next_domain_id() for _ in range(20)]
    assert first not in later[:7]     # held while fewer than _HELD_MAX newer ones exist
    assert all(1 <= d <= 101 for d in [first, *later])
