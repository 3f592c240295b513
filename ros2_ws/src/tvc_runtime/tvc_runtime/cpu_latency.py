"""A CPU wake-up latency request (Linux PM QoS) held while the control loop runs.

Between two 20 ms periods every node of the loop sleeps, and an idle core
enters a sleep state (on a VM, the hypervisor takes the virtual CPU back).
Waking from it is slow, and so is the code that runs right after: on the
2-core VM of ``make bench``, 300 square roots in Python took 14 us of CPU back
to back and 67 us after a 20 ms sleep, and one rclpy hop had a p50 of 0.26 ms
(:mod:`tvc_runtime.priority` cannot help: nothing else is running).  Writing
a latency bound to ``/dev/cpu_dma_latency`` and keeping the file open asks
the kernel to keep every core in states that wake within that bound (0 us: it
polls instead of halting); the request ends when the file is closed, at the
latest when the process ends, so a killed node leaves nothing behind.  This
is what real-time test tools do (rt-tests' ``cyclictest`` holds 0 us by
default).  The cost is power: the cores do not sleep while it is held.

The device is ``root``'s by default (mode 0600); a udev rule can give it to a
group (README).  Without the right to open it, the request is not held and
:attr:`CpuLatencyRequest.reason` says why: the loop runs, only slower.
Plain Python, no rclpy: the graph declaration asks for it in
:data:`CPU_LATENCY_ENV`, :mod:`tvc_runtime.runner` holds it.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Mapping

from .env_setting import integer_setting

CPU_LATENCY_ENV = 'TVC_CPU_LATENCY'       # us the process asks every core to wake within (unset: no request)
DEVICE = Path('/dev/cpu_dma_latency')     # the PM QoS CPU latency interface (Documentation/power/pm_qos_interface)
MAX_US = 1_000_000                        # a bound above a second would be no request at all


def requested_us(environ: Mapping[str, str] = os.environ) -> int | None:
    """The latency bound :data:`CPU_LATENCY_ENV` asks for, us (None when unset or empty).

    Raises
    ------
    ValueError
        On anything but an integer 0 to :data:`MAX_US`.
    """
    return integer_setting(environ, CPU_LATENCY_ENV, MAX_US, unit='us')


class CpuLatencyRequest:
    """A PM QoS request that every core wake within ``us`` microseconds, held until :meth:`release`.

    Parameters
    ----------
    us : int
        The bound, 0 to :data:`MAX_US` us (ValueError otherwise).
    device : Path, optional
        The PM QoS file (tests give a file of their own).

    Attributes
    ----------
    held : bool
        Whether the request is in force.
    reason : str
        Why it is not ('' when held).
    """

    def __init__(self, us: int, device: Path = DEVICE):
        if isinstance(us, bool) or not isinstance(us, int) or not 0 <= us <= MAX_US:
            raise ValueError(f'CPU latency bound {us!r}: expected an integer 0 to {MAX_US} us')
        self.us, self.device = us, device
        self._fd: int | None = None
        self.reason = ''
        try:
            self._fd = os.open(device, os.O_WRONLY)
            os.write(self._fd, struct.pack('=i', us))     # the interface takes a native s32
        except OSError as exc:
            self.release()
            self.reason = f'{device}: {exc.strerror or exc}'

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        """End the request (closing the file is what ends it).  Idempotent."""
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)

    def __enter__(self) -> CpuLatencyRequest:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
