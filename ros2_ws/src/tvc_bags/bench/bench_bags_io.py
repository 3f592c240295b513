"""Write and read throughput of tvc_bags' MCAP writer/reader (no ROS graph).

Prints ``NAME: VALUE UNIT`` lines.  The workload is a lock-step run's worth of
sim/ground_truth messages (the largest contract message), 50 Hz.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from tvc_interfaces.msg import GroundTruth

from tvc_bags.cdr import encode
from tvc_bags.reader import BagReader
from tvc_bags.writer import BagWriter

N = 20000


def main() -> None:
    msg = GroundTruth()
    msg.actuator_length = [0.25, 0.24]
    data = encode('tvc_interfaces/msg/GroundTruth', msg)
    t0 = time.perf_counter()
    payloads = [encode('tvc_interfaces/msg/GroundTruth', msg) for _ in range(2000)]
    enc_rate = len(payloads) / (time.perf_counter() - t0)
    for compression in ('zstd', 'lz4'):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / 'bench'
            t0 = time.perf_counter()
            with BagWriter(path, compression=compression) as w:
                w.add_topic('/tvc/sim/ground_truth', 'tvc_interfaces/msg/GroundTruth')
                for k in range(N):
                    w.write('/tvc/sim/ground_truth', data, k * 20_000_000)
            write = N / (time.perf_counter() - t0)
            size = sum(f.stat().st_size for f in path.glob('*.mcap'))
            t0 = time.perf_counter()
            n = sum(1 for _ in BagReader(path).messages())
            read = n / (time.perf_counter() - t0)
            print(f'bags_write_rate_{compression}: {write:.0f} msg/s')
            print(f'bags_read_rate_{compression}: {read:.0f} msg/s')
            print(f'bags_bytes_per_ground_truth_{compression}: {size / N:.1f} B')
    print(f'bags_cdr_encode_rate: {enc_rate:.0f} msg/s')
    print(f'bags_ground_truth_cdr_size: {len(data)} B')


if __name__ == '__main__':
    main()
