"""Parameters of the ``serial`` bridge node ``daq_bridge`` (ROS-free): the one place their defaults are written.

Nominal scales (counts -> SI) come from ``tvc_model`` platform.yaml through
:mod:`tvc_model.sensor_scaling`; the ``calibration.*`` parameters are the
per-rig corrections ``si = gain * (nominal(counts) - offset)``
(``docs/PROTOCOL.md`` sec. 6), neutral by default.
"""

from __future__ import annotations

from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import PLATFORM_FILE
from tvc_runtime.authentication import auth_params

_C = 'calibration.'


def _imu(imu: str, height: str) -> list[Param]:
    return [
        Param(f'{_C}{imu}.axes', ['+x', '+y', '+z'], f'{imu} (MPU-6050 at {height}): the S axes as signed '
              'sensor axes (+x, +y, +z: mounted aligned with S)'),
        Param(f'{_C}{imu}.accel_offset', [0.0] * 3, f'{imu}: accelerometer reading at zero specific force, '
              'per sensor axis', 'm/s^2'),
        Param(f'{_C}{imu}.accel_gain', [1.0] * 3, f'{imu}: accelerometer gain per sensor axis'),
        Param(f'{_C}{imu}.gyro_offset', [0.0] * 3, f'{imu}: gyro bias per sensor axis (the estimator '
              'removes the run bias)', 'rad/s'),
        Param(f'{_C}{imu}.gyro_gain', [1.0] * 3, f'{imu}: gyro gain per sensor axis'),
    ]


SERIAL_SPEC = ParamSpec('daq_bridge', [
    Param('port', '/dev/ttyACM0', 'serial device of the DAQ (its USB CDC device; a symlink is fine, '
          'e.g. the emulator\'s --link)'),
    Param('baud', 115200, 'baud rate (8N1); USB CDC and ptys ignore it', 'baud', lo=1200, hi=4_000_000),
    PLATFORM_FILE,
    Param('autostart', True, 'main() configures and activates the node at once (no lifecycle manager '
          'needed)'),
    Param('reconnect_backoff_min', 0.05, 'first reconnection delay, doubled after each failed reopening',
          's', lo=0.001, hi=10.0),
    Param('reconnect_backoff_max', 2.0, 'longest reconnection delay', 's', lo=0.001, hi=60.0),
    Param('clock_drift_ppm', 200.0, 'largest DAQ-slower-than-host clock drift followed', 'ppm',
          lo=0.0, hi=10000.0),
    Param('diagnostics_period', 1.0, 'period of /diagnostics', 's', lo=0.05, hi=60.0),
    Param('max_command_age', 0.0, 'a valves/command older than this (node clock - stamp) is dropped; '
          '0: one DAQ period (platform daq.rate)', 's', lo=0.0, hi=1.0),
    Param('command_watchdog_periods', 5, 'DAQ periods without a valid valves/command (after the first) '
          'after which the bridge sends the null itself, every period until commands return: a '
          'second line behind the firmware\'s own watchdog (3 periods)', 'periods', lo=1, hi=50),
    Param('imu_lower_frame', 'imu_lower_link', 'frame_id of imu/lower/data_raw'),
    Param('imu_upper_frame', 'imu_upper_link', 'frame_id of imu/upper/data_raw'),
    *_imu('imu_lower', '192 mm'),
    *_imu('imu_upper', '302 mm'),
    Param(f'{_C}encoder_zero', [0, 0], 'gimbal encoder counts at the vertical (alpha, beta); the DAQ '
          'zeroes at power-up', 'counts'),
    Param(f'{_C}encoder_sign', [1, 1], 'gimbal encoder direction (+1/-1; alpha, beta)'),
    Param(f'{_C}pressure_offset', [0.0] * 5, 'pressure bias (HA1 A, HA1 B, HA2 A, HA2 B, supply)', 'Pa'),
    Param(f'{_C}pressure_gain', [1.0] * 5, 'pressure gain (HA1 A, HA1 B, HA2 A, HA2 B, supply)'),
    Param(f'{_C}load_cell_offset', [0.0] * 2, 'load-cell reading unloaded (HA1, HA2)', 'N'),
    Param(f'{_C}load_cell_gain', [1.0] * 2, 'load-cell gain (HA1, HA2)'),
    Param(f'{_C}spool_zero', [0, 0], 'spool encoder counts at the valve null (HA1, HA2; test benches)',
          'counts'),
    Param(f'{_C}spool_counts_per_rev', 4000, 'spool encoder counts per revolution (Autonics E40S6-1000: '
          '1000 PPR in quadrature, sec. 5.3)', 'counts', lo=1, hi=10_000_000),
    *auth_params(accept='planner'),   # checks valves/command
])
