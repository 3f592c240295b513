"""CPU time and resident memory of a process tree, from /proc (Linux)."""

from __future__ import annotations

import os
from pathlib import Path

_CLK_TCK = os.sysconf('SC_CLK_TCK')


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f'/proc/{pid}/task').glob('*'):
        f = task / 'children'
        if f.exists():
            out += [int(c) for c in f.read_text().split()]
    return out


def tree(pid: int) -> list[int]:
    """``pid`` and all its descendants."""
    seen, todo = [], [pid]
    while todo:
        p = todo.pop()
        if p in seen or not Path(f'/proc/{p}').exists():
            continue
        seen.append(p)
        todo += _children(p)
    return seen


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of ``pid`` and its descendants, s."""
    total = 0.0
    for p in tree(pid):
        try:
            fields = Path(f'/proc/{p}/stat').read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / _CLK_TCK   # utime, stime (proc(5))
    return total


def rss_bytes(pid: int) -> int:
    """Resident set size of ``pid`` and its descendants, bytes."""
    total = 0
    for p in tree(pid):
        try:
            for line in Path(f'/proc/{p}/status').read_text().splitlines():
                if line.startswith('VmRSS:'):
                    total += int(line.split()[1]) * 1024
        except OSError:
            continue
    return total
