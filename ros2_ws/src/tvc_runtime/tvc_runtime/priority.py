"""CPU priority of a node process: the niceness the graph asks for in :data:`NICE_ENV`.

On the two cores of the target machine the control loop's five nodes share
the CPU with the nodes off the loop (the rig markers, the live server); when
both are runnable, a higher niceness makes the latter wait.  Lowering one's
own priority needs no privilege (raising it back would, and so would a
real-time scheduling class, ``CAP_SYS_NICE``, which is not used).  Plain
Python, no rclpy: the graph declaration sets it, :mod:`tvc_runtime.runner`
applies it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping

NICE_ENV = 'TVC_NICE'     # niceness the process takes before rclpy starts (unset or 0: unchanged)
NICE_MAX = 19             # the lowest priority Linux has


def niceness(environ: Mapping[str, str] = os.environ) -> int:
    """The niceness :data:`NICE_ENV` asks for (0 when unset or empty).

    Raises
    ------
    ValueError
        On anything but an integer 0 to :data:`NICE_MAX`.
    """
    text = environ.get(NICE_ENV, '').strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= NICE_MAX:
        raise ValueError(f'{NICE_ENV}={text!r}: expected an integer 0 to {NICE_MAX}')
    return value


def lower(by: int) -> None:
    """Add ``by`` (>= 0) to the niceness of every thread of this process, capped at :data:`NICE_MAX`.

    Linux keeps a niceness per thread (``os.nice`` changes the caller's only), and
    imports start threads before a node runs; threads started later inherit the
    niceness of the thread that starts them.
    """
    tasks = Path('/proc/self/task')
    for tid in (int(t.name) for t in tasks.iterdir()) if tasks.is_dir() else [0]:
        try:
            now = os.getpriority(os.PRIO_PROCESS, tid)
            os.setpriority(os.PRIO_PROCESS, tid, min(now + by, NICE_MAX))
        except ProcessLookupError:      # a thread that ended meanwhile
            pass
