"""QoS of the graph's reliable streams: setpoints, attitudes, demands, commands, ground truth, markers.

A reliable writer can only resend what its own history still holds, and with
``KEEP_LAST`` a full history drops its oldest sample whether or not every
reader has acknowledged it.  A lock-step run publishes its sets as fast as the
loop turns (several times real time), so a reader that falls behind for a
moment (the recorder, or a transport queue that overflowed) loses the samples
that left a depth-10 history before they were resent.  :data:`RELIABLE_STREAM`
keeps 100 samples, 2 s at the 50 Hz control rate: what a recorder that stalls
that long still gets.  The samples are small (< 1 kB, markers a few kB), so
this costs each writer at most a few hundred kB.  Sensor data stays best effort
(:data:`tvc_runtime.hardware_messages.QOS`): a late sample is worth nothing.
"""

from __future__ import annotations

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Reliable, the last 100 samples kept for readers that fall behind.
RELIABLE_STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
