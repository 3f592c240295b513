"""What the hardware graph's discovery confinement costs: one rclpy hop with and without its profile.

With ``discovery:=localhost`` every process of the hardware graph runs on
``security/fastdds_localhost.xml`` (UDPv4 bound to the loopback, no shared
memory; README "Discovery").  The hop between processes of ``hop_floor`` (probe and
echo process, reliable ``sensor_msgs/Imu``) is measured on Fast DDS's default
transports and on that profile, alternating twice in one run so that the
machine's load drifts alike over both: ``rclpy_hop_default_*`` and
``rclpy_hop_localhost_profile_*`` (p50 and p99 of each round).
"""
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import hop_floor  # noqa: E402
import numpy as np  # noqa: E402

from tvc_bringup.ament import share_directory  # noqa: E402
from tvc_bringup.graph import LOCALHOST_PROFILE  # noqa: E402

DOMAIN = 84


def main() -> None:
    profile = str(Path(share_directory('tvc_bringup')) / LOCALHOST_PROFILE)
    os.environ.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
    for k in range(2):
        for prefix, value in (('rclpy_hop_default', None), ('rclpy_hop_localhost_profile', profile)):
            if value is None:
                os.environ.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
            else:
                os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = value   # read when the participant is made
            hop = hop_floor.between_processes(DOMAIN + 2 * k + (value is not None), None)
            print(f'{prefix}_round{k + 1}_latency_p50: {np.percentile(hop, 50) * 1e3:.3f} ms')
            print(f'{prefix}_round{k + 1}_latency_p99: {np.percentile(hop, 99) * 1e3:.3f} ms')


if __name__ == '__main__':
    main()
