"""The CPU wake-up latency request (tvc_runtime.cpu_latency): what it writes, when it is refused, what it holds.

On a file of the test's own (the bytes the PM QoS interface takes: one native s32), on a path that cannot
be opened (not held, with the reason), and on the kernel's ``/dev/cpu_dma_latency`` where this user may open
it (reading the device gives the bound in force, the least of every request held: ours, 0 us).
"""

import os
import struct
from pathlib import Path

import pytest

from tvc_runtime.cpu_latency import CPU_LATENCY_ENV, DEVICE, MAX_US, CpuLatencyRequest, requested_us


@pytest.mark.parametrize('text, value', [(None, None), ('', None), (' ', None), ('0', 0), (' 20 ', 20),
                                         (str(MAX_US), MAX_US)])
def test_valid_requests(text, value):
    assert requested_us({} if text is None else {CPU_LATENCY_ENV: text}) == value


@pytest.mark.parametrize('text', ['-1', str(MAX_US + 1), '0.5', 'on', '1e3'])
def test_invalid_requests_name_the_variable_and_the_range(text):
    with pytest.raises(ValueError, match=rf"{CPU_LATENCY_ENV}='{text}': expected an integer 0 to {MAX_US}"):
        requested_us({CPU_LATENCY_ENV: text})


@pytest.mark.parametrize('us', [-1, MAX_US + 1, 0.0, True, '0'])
def test_a_bound_out_of_range_or_not_an_integer_is_refused(us, tmp_path):
    with pytest.raises(ValueError, match='expected an integer'):
        CpuLatencyRequest(us, tmp_path / 'qos')


def _open_files() -> set[str]:
    """The paths this process has open (proc(5): the targets of /proc/self/fd)."""
    fds = Path('/proc/self/fd')
    return {os.readlink(fd) for fd in fds.iterdir() if fd.exists()}


def test_the_request_writes_one_native_s32_and_holds_the_file_open_until_released(tmp_path):
    device = tmp_path / 'qos'
    device.write_bytes(b'')
    with CpuLatencyRequest(25, device) as request:
        assert request.held and request.reason == ''
        assert device.read_bytes() == struct.pack('=i', 25)
        assert str(device) in _open_files()
        request.release()
        request.release()                  # idempotent
        assert not request.held
    assert str(device) not in _open_files()


def test_a_device_that_cannot_be_opened_is_not_held_and_says_why(tmp_path):
    request = CpuLatencyRequest(0, tmp_path / 'missing')
    assert not request.held and request.reason == f'{tmp_path / "missing"}: No such file or directory'
    request.release()


@pytest.mark.skipif(not os.access(DEVICE, os.W_OK), reason=f'{DEVICE} cannot be opened by this user')
def test_the_kernel_applies_the_request_while_it_is_held():
    with CpuLatencyRequest(0) as request:
        assert request.held
        with open(DEVICE, 'rb') as f:
            assert struct.unpack('=i', f.read(4))[0] == 0
