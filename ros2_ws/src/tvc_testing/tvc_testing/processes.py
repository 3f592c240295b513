"""Processes started by tests, each leading its own process group, ended on every path.

A test that starts an executable (a node, a launcher that starts more, a
recorder) must not leave any of it running when an assertion fails, a wait
times out or pytest-timeout interrupts it: a graph left behind spins for hours
on a shared machine and disturbs every later run.  So every child starts in a
new session (``start_new_session=True``: its own process group, which its own
children join), and is ended by its group, not by its pid alone:

``popen(...)``
    ``subprocess.Popen`` in a new session, remembered until ended.
``run(...)``
    ``subprocess.run`` in a new session whose group is ended when it returns,
    on its timeout (``subprocess.TimeoutExpired`` is raised as usual) or on
    any exception.
``end_group(proc)``
    SIGTERM to the group, then SIGKILL to it once ``grace`` seconds passed
    with any member left.
The ``processes`` fixture (:mod:`tvc_testing.fixtures`) starts processes with
``processes.popen(...)`` (or ``processes.run(...)``) and ends their groups in its finalizer, whatever the
test did; a process the test already ended costs nothing there.  Any group
still remembered at interpreter exit is ended then too.
"""

from __future__ import annotations

import atexit
import os
import signal
import subprocess
import time
from typing import Sequence

# s: a node shuts down on SIGTERM in well under a second on an idle machine; several on a loaded one
GRACE_S = 5.0
_POLL_S = 0.02
_live: dict[int, subprocess.Popen] = {}        # pid (= process-group id) -> process, not yet ended


def popen(args: Sequence[str], **kwargs) -> subprocess.Popen:
    """``subprocess.Popen(args, **kwargs)`` leading a new process group; end it with :func:`end_group`."""
    kwargs['start_new_session'] = True
    proc = subprocess.Popen(args, **kwargs)
    _live[proc.pid] = proc
    return proc


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:       # a member changed its credentials: it exists
        return True
    return True


def _signal_group(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def end_group(proc: subprocess.Popen, grace: float = GRACE_S, sig: int = signal.SIGTERM) -> None:
    """End every process of ``proc``'s group: ``sig``, then SIGKILL after ``grace`` s.

    ``proc`` must lead its group (started by :func:`popen` or with
    ``start_new_session=True``).  Returns at once when the leader has exited
    and no member is left; the leader is reaped in any case.
    """
    pgid = proc.pid
    try:
        if proc.poll() is not None and not _group_alive(pgid):
            return
        _signal_group(pgid, sig)
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline:
            if proc.poll() is not None and not _group_alive(pgid):
                return
            time.sleep(_POLL_S)
        _signal_group(pgid, signal.SIGKILL)
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            pass
    finally:
        _live.pop(pgid, None)


def run(args: Sequence[str], *, timeout: float, input: str | bytes | None = None,
        capture_output: bool = False, check: bool = False, **kwargs) -> subprocess.CompletedProcess:
    """``subprocess.run`` in a new process group, which is ended however the call ends.

    On ``timeout`` (s, required) the group is killed and
    ``subprocess.TimeoutExpired`` raised, as ``subprocess.run`` does for its
    child alone; members the child left behind are ended too.  ``check``
    raises ``subprocess.CalledProcessError`` on a non-zero status.
    """
    if capture_output:
        kwargs['stdout'] = kwargs['stderr'] = subprocess.PIPE
    if input is not None:
        kwargs['stdin'] = subprocess.PIPE
    proc = popen(args, **kwargs)
    try:
        try:
            out, err = proc.communicate(input, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            end_group(proc, grace=0.0, sig=signal.SIGKILL)
            exc.stdout, exc.stderr = proc.communicate()
            raise
    finally:
        end_group(proc)
    if check and proc.returncode:
        raise subprocess.CalledProcessError(proc.returncode, proc.args, out, err)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


class Processes:
    """The processes one test started (the ``processes`` fixture); :meth:`end_all` ends their groups."""

    def __init__(self) -> None:
        self.started: list[subprocess.Popen] = []

    def popen(self, args: Sequence[str], **kwargs) -> subprocess.Popen:
        """:func:`popen`, ended by :meth:`end_all` at the latest."""
        proc = popen(args, **kwargs)
        self.started.append(proc)
        return proc

    @staticmethod
    def run(args: Sequence[str], **kwargs) -> subprocess.CompletedProcess:
        """:func:`run` (its group ended when it returns), here for symmetry with :meth:`popen`."""
        return run(args, **kwargs)

    def end_all(self, grace: float = GRACE_S) -> None:
        """End the group of every process started here, the latest first."""
        for proc in reversed(self.started):
            end_group(proc, grace)


@atexit.register
def _end_remembered() -> None:
    for proc in list(_live.values()):
        end_group(proc, grace=1.0)
