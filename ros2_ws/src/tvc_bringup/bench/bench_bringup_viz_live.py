"""Live view figures: the live server's CPU at 50 Hz with one client, and what it adds to the graph's latency.

The real-time simulation graph (as ``bench_bringup_graph`` runs it: processes,
an in-process LatencyProbe; the rig markers always run) is compared without
the live server (A) and with ``live:=true`` and one Foxglove WebSocket client
of our own that subscribes the channels of the project's layout (B: what the
Foxglove app subscribes with that layout open, its panels' topics), as a
paired comparison (:mod:`paired_latency`: its ``ROUNDS`` rounds, alternating
order): ``viz_live_off/on_latency_p50/p99``, ``viz_live_added_latency_*``
with its sign-test interval and the A/A noise ``viz_live_noise_latency_*``
(the goal, none measurable beyond noise: ``viz_live_added_latency_*_beyond_noise: 0``).
Process CPU is sampled after the warm-up: ``viz_live_server_cpu`` and the
client's ``viz_live_client_rate``/``_bandwidth`` over the B runs, and their
ratio ``viz_live_server_cpu_per_message`` (the server's whole process: rclpy's
take and dispatch, the middleware's and the SDK's threads; ``bench_viz_live_log``
has the SDK's log path alone); ``viz_rig_markers_cpu`` over all runs.  Two
single runs follow: a client of every channel the server advertises
(``viz_live_all_*``, the raw IMUs and the ground truth too), and the server
with no client (``viz_live_unwatched_*``: it then holds no subscription);
their latency percentiles are one run each, to be read against the A runs'
and the noise.

``python bench_bringup_viz_live.py [ROUNDS [SECONDS]]`` runs fewer or shorter rounds.
"""
import json
import math
import multiprocessing
import re
import sys
import time
from pathlib import Path

import numpy as np
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

sys.path.insert(0, str(Path(__file__).resolve().parent))
import paired_latency  # noqa: E402
from tvc_viz.layout import layout_json  # noqa: E402

PORT = 18765
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
SECONDS = 12.0                   # wall s sampled per run (22 runs: about 7 min with warm-up, start and stop)


def layout_topics(namespace: str = 'tvc') -> set[str]:
    """The topics the layout's panels show (message paths ``/topic.field`` and topic settings)."""
    return set(re.findall(r'"(/(?:%s/[a-z_/]+|diagnostics))' % re.escape(namespace.strip('/')), layout_json(namespace)))


def watch(topics: set[str] | None, stop, counts) -> None:
    """A Foxglove client: subscribe the advertised channels of ``topics`` (None: all) until ``stop`` is set.

    ``counts`` (shared doubles): messages and bytes received, monotonic time of the first message.
    """
    ws = None
    while ws is None and not stop.is_set():
        try:
            ws = connect(f'ws://127.0.0.1:{PORT}', subprotocols=SUBPROTOCOLS, proxy=None,
                         compression=None, open_timeout=2).__enter__()   # a context manager (websockets 17.1)
        except OSError:
            time.sleep(0.2)
    next_id = 0
    while ws is not None and not stop.is_set():
        try:
            raw = ws.recv(timeout=0.2)
        except TimeoutError:
            continue
        except ConnectionClosed:        # the graph (and its server) ended first
            break
        if isinstance(raw, bytes):
            counts[2] = counts[2] or time.monotonic()
            counts[0] += 1
            counts[1] += len(raw)
            continue
        msg = json.loads(raw)
        if msg['op'] == 'advertise':
            channels = [c for c in msg['channels'] if topics is None or c['topic'] in topics]
            subs = [{'id': next_id + k, 'channelId': c['id']} for k, c in enumerate(channels)]
            next_id += len(subs)
            ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
    if ws is not None:
        ws.close()


class Client:
    """:func:`watch` in a process of its own, as a Foxglove app is: it takes no CPU or GIL from the probe."""

    def __init__(self, topics: set[str] | None = None):
        ctx = multiprocessing.get_context('spawn')
        self._stop = ctx.Event()
        self._counts = ctx.Array('d', 3, lock=False)
        self._proc = ctx.Process(target=watch, args=(topics, self._stop, self._counts), daemon=True)

    def start(self) -> None:
        self._proc.start()

    def stop(self) -> tuple[float, float, float]:
        """Stop the client; returns messages and bytes received and the monotonic time of the first (0: none)."""
        self._stop.set()
        self._proc.join(timeout=5)
        if self._proc.is_alive():
            self._proc.kill()
        return tuple(self._counts)


class Runs:
    """The graph runs of this bench; keeps each run's process stats and client rate by variant."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.stats: dict[str, list[dict]] = {}
        self.rates: dict[str, list[tuple[float, float]]] = {}

    def one(self, name: str, live: bool, watched: bool = True, every_channel: bool = False) -> np.ndarray:
        """One run of variant ``name``; returns its latencies, s."""
        args = ['live:=true', f'live_server.port:={PORT}'] if live else []
        client = Client(None if every_channel else layout_topics()) if live and watched else None
        if client:
            client.start()
        lat, stats = paired_latency.graph_latencies(args, self.seconds, sample_after=paired_latency.WARM_UP)
        t_end = time.monotonic()
        self.stats.setdefault(name, []).append(stats)
        if client:
            messages, size, t_first = client.stop()
            if t_first:
                self.rates.setdefault(name, []).append((messages / (t_end - t_first), size / (t_end - t_first)))
        return lat

    def cpu(self, name: str, node: str) -> float:
        """Mean CPU (fraction of a core) of ``node`` over the runs of ``name``; NaN when never sampled."""
        x = [s[node][0] for s in self.stats.get(name, []) if node in s]
        return float(np.mean(x)) if x else math.nan


def main(rounds: int = paired_latency.ROUNDS, seconds: float = SECONDS) -> None:
    runs = Runs(seconds)
    result = paired_latency.paired(lambda i: runs.one('off', False), lambda i: runs.one('on', True),
                                   rounds=rounds, log=lambda line: print(line, file=sys.stderr, flush=True))
    every = runs.one('all', True, every_channel=True)
    unwatched = runs.one('unwatched', True, watched=False)
    paired_latency.report('viz_live', result, names=('off', 'on'))
    print(f'viz_live_server_cpu: {runs.cpu("on", "live_server") * 100:.1f} %', flush=True)
    rss = [s['live_server'][1] for s in runs.stats['on'] if 'live_server' in s]
    if rss:
        print(f'viz_live_server_rss: {max(rss) / 2**20:.1f} MiB', flush=True)
    markers = [s['rig_markers'][0] for v in runs.stats.values() for s in v if 'rig_markers' in s]
    if markers:
        print(f'viz_rig_markers_cpu: {np.mean(markers) * 100:.1f} %', flush=True)
    if runs.rates.get('on'):
        print(f'viz_live_client_rate: {np.mean([r[0] for r in runs.rates["on"]]):.0f} msg/s', flush=True)
        print(f'viz_live_client_bandwidth: {np.mean([r[1] for r in runs.rates["on"]]) / 1e3:.0f} kB/s', flush=True)
        rate = np.mean([r[0] for r in runs.rates['on']])
        print(f'viz_live_server_cpu_per_message: {runs.cpu("on", "live_server") / rate * 1e6:.0f} us', flush=True)
    for name, lat in (('all', every), ('unwatched', unwatched)):
        p50, p99 = (v * 1e3 for v in paired_latency.percentiles(lat))
        print(f'viz_live_{name}_latency_p50: {p50:.3f} ms', flush=True)
        print(f'viz_live_{name}_latency_p99: {p99:.3f} ms', flush=True)
        print(f'viz_live_{name}_server_cpu: {runs.cpu(name, "live_server") * 100:.1f} %', flush=True)
    if runs.rates.get('all'):
        print(f'viz_live_all_client_rate: {runs.rates["all"][0][0]:.0f} msg/s', flush=True)


if __name__ == '__main__':
    main(*(f(a) for f, a in zip((int, float), sys.argv[1:])))
