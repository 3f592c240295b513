"""LogThrottle: one message a period reaches the logger, the others are dropped and counted."""

from tvc_runtime.log_throttle import LogThrottle


class FakeClock:
    """Monotonic seconds set by the test (binary fractions: sums are exact)."""

    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_one_message_a_period_reaches_the_logger():
    clock, logged = FakeClock(), []
    warn = LogThrottle(logged.append, period=1.0, clock=clock)
    passed = []
    for k in range(20):                  # a message every 0.125 s for 2.375 s
        passed.append(warn(f'm{k}'))
        clock.t += 0.125
    assert logged == ['m0', 'm8', 'm16']           # the first, then one each full period
    assert passed == [k % 8 == 0 for k in range(20)] and warn.dropped == 17


def test_a_message_exactly_a_period_after_the_last_goes_out():
    clock, logged = FakeClock(), []
    warn = LogThrottle(logged.append, period=2.0, clock=clock)
    assert warn('a') and not warn('b')
    clock.t += 1.5
    assert not warn('c')
    clock.t += 0.5
    assert warn('d')
    assert logged == ['a', 'd'] and warn.dropped == 2
