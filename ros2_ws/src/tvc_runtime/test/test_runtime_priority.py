"""The priority a node process is asked for (TVC_NICE): unset means unchanged, 0-19 or 'idle', anything else refused.

And what :func:`lower` does to the threads of a process of its own (a subprocess: the test process keeps its priority).
"""

import os
import subprocess
import sys
import textwrap

import pytest

from tvc_runtime.priority import IDLE, NICE_ENV, NICE_MAX, niceness


@pytest.mark.parametrize('text, value', [(None, 0), ('', 0), (' ', 0), ('0', 0), ('10', 10), (' 5 ', 5),
                                         (str(NICE_MAX), NICE_MAX), ('idle', IDLE), (' idle ', IDLE)])
def test_valid_niceness(text, value):
    assert niceness({} if text is None else {NICE_ENV: text}) == value


@pytest.mark.parametrize('text', ['-1', '20', '2.5', 'low', '0x3', 'IDLE', 'idle 5'])
def test_invalid_niceness_names_the_variable_and_the_range(text):
    with pytest.raises(ValueError, match=rf"{NICE_ENV}='{text}': expected an integer 0 to 19 or 'idle'"):
        niceness({NICE_ENV: text})


_THREADS = textwrap.dedent('''
    import os, sys, threading
    from tvc_runtime.priority import lower
    before = threading.Event(); done = threading.Event()
    def park(): before.wait(); done.wait()
    early = threading.Thread(target=park); early.start()       # a thread started before, as imports do
    lower(int(sys.argv[1]) if sys.argv[1] != 'idle' else 'idle')
    late = threading.Thread(target=park); late.start()          # and one after: it inherits
    tids = [int(t) for t in os.listdir('/proc/self/task')]
    print(len(tids), *{(os.sched_getscheduler(t), os.getpriority(os.PRIO_PROCESS, t)) for t in tids})
    before.set(); done.set()
''')


@pytest.mark.parametrize('by, policy, nice', [('idle', os.SCHED_IDLE, 0), ('7', os.SCHED_OTHER, 7)])
def test_lower_reaches_every_thread_of_the_process_and_those_started_after(by, policy, nice):
    out = subprocess.run([sys.executable, '-c', _THREADS, by], capture_output=True, text=True, timeout=60,
                         check=True).stdout.split(maxsplit=1)
    assert int(out[0]) >= 3 and out[1].strip() == str((policy, nice))
