"""CPU priority of a node process: the niceness the graph asks for in :data:`NICE_ENV`.

On the two cores of the target machine the control loop's five nodes share
the CPU with the nodes off the loop (the rig markers, the live server); when
both are runnable, a higher niceness makes the latter wait.  :data:`IDLE`
goes further: Linux's ``SCHED_IDLE`` class, whose threads run only when no
other thread wants the core, and which a waking thread of any other class
preempts at once (the kernel also counts a core running only idle-class
threads as free when it places a waking thread).  It suits a process whose
lag costs nothing but its own view (the live server); one whose output is
recorded (the rig markers) would starve on a saturated machine and lose it.
Lowering one's own priority needs no privilege (raising it back would, and
so would a real-time scheduling class, ``CAP_SYS_NICE``, which is not used).
Plain Python, no rclpy: the graph declaration sets it,
:mod:`tvc_runtime.runner` applies it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping

from .env_setting import integer_setting

NICE_ENV = 'TVC_NICE'     # priority the process takes before rclpy starts (unset or 0: unchanged)
NICE_MAX = 19             # the lowest niceness Linux has
IDLE = 'idle'             # NICE_ENV value for the SCHED_IDLE class, below every niceness


def niceness(environ: Mapping[str, str] = os.environ) -> int | str:
    """The priority :data:`NICE_ENV` asks for: a niceness (0 when unset or empty) or :data:`IDLE`.

    Raises
    ------
    ValueError
        On anything but an integer 0 to :data:`NICE_MAX` or :data:`IDLE`.
    """
    value = integer_setting(environ, NICE_ENV, NICE_MAX, (IDLE,))
    return 0 if value is None else value


def lower(by: int | str) -> None:
    """Lower the priority of every thread of this process: ``by`` (>= 0) more niceness, or :data:`IDLE`.

    A niceness is capped at :data:`NICE_MAX`.  Linux keeps the niceness and the
    scheduling class per thread (``os.nice`` changes the caller's only), and
    imports start threads before a node runs; threads started later inherit
    both from the thread that starts them.
    """
    tasks = Path('/proc/self/task')
    for tid in (int(t.name) for t in tasks.iterdir()) if tasks.is_dir() else [0]:
        try:
            if by == IDLE:
                os.sched_setscheduler(tid, os.SCHED_IDLE, os.sched_param(0))
            else:
                now = os.getpriority(os.PRIO_PROCESS, tid)
                os.setpriority(os.PRIO_PROCESS, tid, min(now + by, NICE_MAX))
        except ProcessLookupError:      # a thread that ended meanwhile
            pass
