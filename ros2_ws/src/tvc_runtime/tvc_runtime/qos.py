"""QoS of the graph's reliable streams: setpoints, attitudes, demands, commands, ground truth, markers.

A reliable writer can only resend what its own history still holds, and with
``KEEP_LAST`` a full history drops its oldest sample whether or not every
reader has acknowledged it.  A reader learns that it missed a sample (a
transport queue that overflowed while it was busy, its first datagrams while
the shared-memory port was being opened) only from the writer's next
heartbeat, and Fast DDS sends one every 3 s of wall time.  A lock-step run
publishes its sets as fast as the loop turns, up to about 8 times real time
composed, so 3 s of wall time is up to 1200 sets: a history of 100 (2 s at the
50 Hz control rate) had lost the missing sample before the reader could ask
for it (a recording that lacked set 2 of a composed run).
:data:`RELIABLE_STREAM` keeps 2000 samples, 40 s of sim time.  The samples
are small (< 1 kB, markers a few kB) and the history holds only what was
published, so this costs each writer at most a few MB.  Sensor data stays best
effort (:data:`tvc_runtime.hardware_messages.QOS`): a late sample is worth
nothing.
"""

from __future__ import annotations

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Reliable, the last 2000 samples kept for readers that fall behind.
RELIABLE_STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000, reliability=ReliabilityPolicy.RELIABLE)
