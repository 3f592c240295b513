"""CPU time of the live server's own path per message: the Foxglove SDK's channel log, as the node calls it.

A :class:`tvc_viz.live_server.LiveServer` on a free port serves one channel
(``visualization_msgs/msg/MarkerArray``) to one WebSocket client of our own,
in a thread of this process, subscribed to it.  Each message is logged as the
node's forwarder does (:meth:`LiveServer.log`: the watched check and
``Channel.log`` with its log time), 1 ms apart, and the calling thread's CPU
time (``time.thread_time_ns``) is taken per call: what the node's spinning
thread spends per message beside rclpy's own take and dispatch (the SDK
frames and sends on threads of its own).

Figures: ``viz_live_log_cpu_<size>`` (median, us) for a 200 B message (an
attitude) and a 3.5 kB one (a MarkerArray), and ``viz_live_log_delivered``, the
share of the logged messages the client received.
"""

import json
import threading
import time

import numpy as np
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from tvc_viz.live_server import LiveServer

TOPIC = '/tvc/rig/markers'
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
N = 2000
PERIOD = 0.001       # s between messages


def subscribe_all(url: str, received: list) -> None:
    """A client that subscribes every channel advertised and counts the binary messages in ``received[0]``."""
    ws = connect(url, subprotocols=SUBPROTOCOLS, proxy=None, compression=None, open_timeout=5).__enter__()
    try:
        while True:
            raw = ws.recv()
            if isinstance(raw, bytes):
                received[0] += 1
                continue
            msg = json.loads(raw)
            if msg['op'] == 'advertise':
                ws.send(json.dumps({'op': 'subscribe',
                                    'subscriptions': [{'id': c['id'], 'channelId': c['id']} for c in msg['channels']]}))
    except ConnectionClosed:
        pass


def main() -> None:
    server = LiveServer('127.0.0.1', 0)
    try:
        server.add_topic(TOPIC, 'visualization_msgs/msg/MarkerArray')
        received = [0]
        threading.Thread(target=subscribe_all, args=(server.url, received), daemon=True).start()
        deadline = time.monotonic() + 10.0
        while not server.watched(TOPIC):
            if time.monotonic() > deadline:
                raise SystemExit('the client never subscribed')
            time.sleep(0.05)
        for size in (200, 3500):
            data = bytes(size)
            cpu = []
            for _ in range(N):
                t0 = time.thread_time_ns()
                server.log(TOPIC, data, time.time_ns())
                cpu.append(time.thread_time_ns() - t0)
                time.sleep(PERIOD)
            print(f'viz_live_log_cpu_{size}B: {np.median(cpu) * 1e-3:.1f} us', flush=True)
        while received[0] < 2 * N and time.monotonic() < deadline + 10.0:
            time.sleep(0.05)
        print(f'viz_live_log_delivered: {received[0] / (2 * N) * 100:.1f} %', flush=True)
    finally:
        server.close()


if __name__ == '__main__':
    main()
