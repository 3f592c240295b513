"""Live view figures: the live server's CPU at 50 Hz with one client, and what it adds to the graph's latency.

The real-time simulation graph (as ``bench_bringup_graph`` runs it: processes,
an in-process LatencyProbe) runs six times in one go, alternately without and
with ``live:=true``; while the server runs, one Foxglove WebSocket client of
our own subscribes the channels of the project's layout (what the Foxglove app
subscribes with that layout open: its panels' topics) in two of those runs
(``viz_live_*``), every channel it advertises in the third
(``viz_live_all_*``, the raw IMUs and the ground truth too).  The added latency
is the median with the server minus the median without; the noise is the
difference between the runs without it.  A last run serves with no client (the
server then holds no subscription).
"""
import json
import re
import sys
import threading
import time
from pathlib import Path

import numpy as np
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_bringup_graph as graph_bench  # noqa: E402
from tvc_viz.layout import layout_json  # noqa: E402

graph_bench.DOMAIN = 79          # not bench_bringup_graph's own: the two may run side by side
PORT = 18765
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
WALL = 14.0                      # s per run, CPU and latency sampled after SAMPLE_AFTER
SAMPLE_AFTER = 4.0


def layout_topics(namespace: str = 'tvc') -> set[str]:
    """The topics the layout's panels show (message paths ``/topic.field`` and topic settings)."""
    return set(re.findall(r'"(/(?:%s/[a-z_/]+|diagnostics))' % re.escape(namespace.strip('/')), layout_json(namespace)))


class Client(threading.Thread):
    """Subscribes the advertised channels of ``topics`` (None: all); counts the messages and bytes it receives."""

    def __init__(self, topics: set[str] | None = None):
        super().__init__(daemon=True)
        self.topics = topics
        self.stop = threading.Event()
        self.messages = 0
        self.bytes = 0
        self.t_first = None

    def run(self):
        ws = None
        while ws is None and not self.stop.is_set():
            try:
                ws = connect(f'ws://127.0.0.1:{PORT}', subprotocols=SUBPROTOCOLS, proxy=None,
                             compression=None, open_timeout=2).__enter__()   # a context manager (websockets 17.1)
            except OSError:
                time.sleep(0.2)
        next_id = 0
        while not self.stop.is_set():
            try:
                raw = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            except ConnectionClosed:        # the graph (and its server) ended first
                break
            if isinstance(raw, bytes):
                self.t_first = self.t_first or time.monotonic()
                self.messages += 1
                self.bytes += len(raw)
                continue
            msg = json.loads(raw)
            if msg['op'] == 'advertise':
                channels = [c for c in msg['channels'] if self.topics is None or c['topic'] in self.topics]
                subs = [{'id': next_id + k, 'channelId': c['id']} for k, c in enumerate(channels)]
                next_id += len(subs)
                ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
        ws.close()


def one(live: bool, watched: bool = True, every_channel: bool = False):
    args = ['mode:=realtime', 'duration:=0'] + (['live:=true', f'live_server.port:={PORT}'] if live else [])
    client = Client(None if every_channel else layout_topics()) if live and watched else None
    if client:
        client.start()
    t0 = time.monotonic()
    probe, stats = graph_bench.run(args, wall_limit=WALL, sample_after=SAMPLE_AFTER)
    rate = None
    if client:
        client.stop.set()
        client.join(timeout=5)
        if client.t_first:
            rate = (client.messages / (t0 + WALL - client.t_first), client.bytes / (t0 + WALL - client.t_first))
    return probe.latencies(), stats, rate


def main():
    runs = [one(live) for live in (False, True, False, True)]
    runs += [one(False), one(True, every_channel=True)]
    unwatched = one(True, watched=False)
    off, on = [r[0] for r in runs[0::2]], [r[0] for r in runs[1:4:2]]
    if not all(x.size for x in off + on + [runs[5][0]]):
        raise SystemExit('no latency samples: the graph did not run')
    for q in (50, 99):
        a, b = (np.percentile(np.concatenate(x), q) * 1e3 for x in (off, on))
        pcs = [np.percentile(x, q) * 1e3 for x in off]
        print(f'viz_live_off_latency_p{q}: {a:.3f} ms')
        print(f'viz_live_on_latency_p{q}: {b:.3f} ms')
        print(f'viz_live_added_latency_p{q}: {b - a:.3f} ms')
        print(f'viz_live_noise_latency_p{q}: {max(pcs) - min(pcs):.3f} ms')
        print(f'viz_live_all_added_latency_p{q}: {np.percentile(runs[5][0], q) * 1e3 - a:.3f} ms')
    live = [r for r in runs[1:4:2] if 'live_server' in r[1]]
    if live:
        print(f'viz_live_server_cpu: {np.mean([r[1]["live_server"][0] for r in live]) * 100:.1f} %')
        print(f'viz_live_server_rss: {max(r[1]["live_server"][1] for r in live) / 2**20:.1f} MiB')
    if unwatched[0].size and 'live_server' in unwatched[1]:
        a = np.percentile(np.concatenate(off), 50) * 1e3
        print(f'viz_live_unwatched_added_latency_p50: {np.percentile(unwatched[0], 50) * 1e3 - a:.3f} ms')
        print(f'viz_live_unwatched_server_cpu: {unwatched[1]["live_server"][0] * 100:.1f} %')
    markers = [r[1]['rig_markers'][0] for r in runs if 'rig_markers' in r[1]]
    if markers:
        print(f'viz_rig_markers_cpu: {np.mean(markers) * 100:.1f} %')
    rates = [r[2] for r in runs[1:4:2] if r[2]]
    if rates:
        print(f'viz_live_client_rate: {np.mean([r[0] for r in rates]):.0f} msg/s')
        print(f'viz_live_client_bandwidth: {np.mean([r[1] for r in rates]) / 1e3:.0f} kB/s')
    if 'live_server' in runs[5][1]:
        print(f'viz_live_all_server_cpu: {runs[5][1]["live_server"][0] * 100:.1f} %')
    if runs[5][2]:
        print(f'viz_live_all_client_rate: {runs[5][2][0]:.0f} msg/s')


if __name__ == '__main__':
    main()
