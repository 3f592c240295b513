"""Raw DAQ frame -> SI measurements, with the per-rig calibration.

The nominal transducer scales (counts -> SI) are those of
:class:`tvc_model.sensor_scaling.SensorScaling`, built from
``platform.sensors``.  On top of them each rig has its own small corrections,
loaded from the bridge's YAML (``config/serial.yaml``):

* each scalar channel: ``si = gain * (nominal(counts) - offset)``, the offset
  being the nominal reading at a true zero (bias), in SI;
* the gimbal encoders: ``angle = sign * nominal(counts - zero_counts)``;
* each IMU: offsets and gains per *sensor* axis, then the axis map into the
  table frame S, a signed permutation given as three strings, e.g.
  ``['+x', '-y', '-z']`` = "S x is sensor +x, S y is sensor -y, S z is sensor -z".

No ROS import here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from tvc_model.params import Platform
from tvc_model.sensor_scaling import SensorScaling

from .protocol import (STATUS_GIMBAL_ENCODERS, STATUS_IMU_LOWER_FAULT, STATUS_IMU_UPPER_FAULT,
                       STATUS_LOAD_CELL_FAULT, STATUS_SPOOL_ENCODERS, SensorFrame)

#: Spool encoder of the test benches: Autonics E40S6-1000, 1000 PPR in
#: quadrature, 0.09 deg per count (sec. 5.3).
SPOOL_ENCODER_COUNTS_PER_REV = 4000
_AXES = {'x': 0, 'y': 1, 'z': 2}


class CalibrationError(ValueError):
    """An invalid calibration entry; the message names it."""


def axis_map(spec) -> np.ndarray:
    """Signed permutation matrix ``M`` with ``v_S = M v_sensor`` from e.g. ``['+x', '-y', '-z']``."""
    spec = list(spec)
    if len(spec) != 3:
        raise CalibrationError(f'axis map needs 3 entries, got {spec!r}')
    m = np.zeros((3, 3))
    for row, item in enumerate(spec):
        s = str(item).strip().lower()
        if len(s) == 1:
            s = '+' + s
        if len(s) != 2 or s[0] not in '+-' or s[1] not in _AXES:
            raise CalibrationError(f'axis map entry {item!r}: expected one of +x, -x, +y, ...')
        m[row, _AXES[s[1]]] = 1.0 if s[0] == '+' else -1.0
    if not np.allclose(np.abs(m).sum(axis=0), 1.0):
        raise CalibrationError(f'axis map {spec!r} uses a sensor axis twice')
    return m


def _vector(name: str, value, n: int, positive: bool = False) -> np.ndarray:
    v = np.asarray(value, dtype=float).ravel()
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise CalibrationError(f'{name}: expected {n} finite numbers, got {value!r}')
    if positive and np.any(v <= 0.0):
        raise CalibrationError(f'{name}: gains must be positive, got {value!r}')
    return v


@dataclass(frozen=True)
class ImuCalibration:
    """One MPU-6050: per-sensor-axis bias (SI) and gain, then the map into S."""

    axes: np.ndarray = field(default_factory=lambda: np.eye(3))
    accel_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))      # m/s^2, sensor axes
    accel_gain: np.ndarray = field(default_factory=lambda: np.ones(3))
    gyro_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))       # rad/s, sensor axes
    gyro_gain: np.ndarray = field(default_factory=lambda: np.ones(3))

    @staticmethod
    def from_dict(name: str, d: dict) -> ImuCalibration:
        return ImuCalibration(axis_map(d.get('axes', ['+x', '+y', '+z'])),
                              _vector(f'{name}.accel_offset', d.get('accel_offset', [0, 0, 0]), 3),
                              _vector(f'{name}.accel_gain', d.get('accel_gain', [1, 1, 1]), 3, True),
                              _vector(f'{name}.gyro_offset', d.get('gyro_offset', [0, 0, 0]), 3),
                              _vector(f'{name}.gyro_gain', d.get('gyro_gain', [1, 1, 1]), 3, True))


@dataclass(frozen=True)
class Calibration:
    """Per-rig corrections (see the module docstring); defaults are the nominal scales."""

    imu_lower: ImuCalibration = field(default_factory=ImuCalibration)
    imu_upper: ImuCalibration = field(default_factory=ImuCalibration)
    encoder_zero: np.ndarray = field(default_factory=lambda: np.zeros(2))       # counts at the vertical (alpha, beta)
    encoder_sign: np.ndarray = field(default_factory=lambda: np.ones(2))        # +1 or -1
    pressure_offset: np.ndarray = field(default_factory=lambda: np.zeros(5))    # Pa: HA1 A, HA1 B, HA2 A, HA2 B, supply
    pressure_gain: np.ndarray = field(default_factory=lambda: np.ones(5))
    load_cell_offset: np.ndarray = field(default_factory=lambda: np.zeros(2))   # N: HA1, HA2
    load_cell_gain: np.ndarray = field(default_factory=lambda: np.ones(2))
    spool_zero: np.ndarray = field(default_factory=lambda: np.zeros(2))         # counts at the valve null (HA1, HA2)
    spool_counts_per_rev: int = SPOOL_ENCODER_COUNTS_PER_REV

    @staticmethod
    def from_dict(d: dict) -> Calibration:
        """Build from the nested mapping of the YAML ``calibration`` section (missing keys: nominal)."""
        known = {'imu_lower', 'imu_upper', 'encoder_zero', 'encoder_sign', 'pressure_offset',
                 'pressure_gain', 'load_cell_offset', 'load_cell_gain', 'spool_zero',
                 'spool_counts_per_rev'}
        unknown = sorted(set(d) - known)
        if unknown:
            raise CalibrationError(f'unknown calibration key {unknown[0]!r} (known: {sorted(known)})')
        sign = _vector('encoder_sign', d.get('encoder_sign', [1, 1]), 2)
        if not np.all(np.abs(sign) == 1.0):
            raise CalibrationError(f'encoder_sign: entries must be +1 or -1, got {sign.tolist()}')
        cpr = d.get('spool_counts_per_rev', SPOOL_ENCODER_COUNTS_PER_REV)
        if not isinstance(cpr, int) or cpr <= 0:
            raise CalibrationError(f'spool_counts_per_rev: expected a positive integer, got {cpr!r}')
        return Calibration(
            ImuCalibration.from_dict('imu_lower', d.get('imu_lower', {})),
            ImuCalibration.from_dict('imu_upper', d.get('imu_upper', {})),
            _vector('encoder_zero', d.get('encoder_zero', [0, 0]), 2), sign,
            _vector('pressure_offset', d.get('pressure_offset', [0] * 5), 5),
            _vector('pressure_gain', d.get('pressure_gain', [1] * 5), 5, True),
            _vector('load_cell_offset', d.get('load_cell_offset', [0, 0]), 2),
            _vector('load_cell_gain', d.get('load_cell_gain', [1, 1]), 2, True),
            _vector('spool_zero', d.get('spool_zero', [0, 0]), 2), cpr)


@dataclass(frozen=True)
class Measurement:
    """One sample set in SI, what the hardware-side topics carry.

    ``accel_*`` are specific force (m/s^2) and ``gyro_*`` angular rate (rad/s),
    both in frame S; ``None`` when that IMU reported a fault.  ``gimbal`` is
    (alpha, beta) in rad, ``None`` without crosshead encoders.  Pressures Pa
    gauge; ``force`` N (NaN on a load-cell fault); ``spool_angle`` rad (NaN
    without spool encoders).
    """

    accel_lower: np.ndarray | None
    gyro_lower: np.ndarray | None
    accel_upper: np.ndarray | None
    gyro_upper: np.ndarray | None
    gimbal: np.ndarray | None
    pressure_a: np.ndarray
    pressure_b: np.ndarray
    supply_pressure: float
    force: np.ndarray
    spool_angle: np.ndarray


class FrameCalibrator:
    """Converts :class:`~.protocol.SensorFrame` to :class:`Measurement`.

    Parameters
    ----------
    platform : Platform
        For the nominal scales (``platform.sensors``).
    calibration : Calibration
        The rig's corrections.
    """

    def __init__(self, platform: Platform, calibration: Calibration | None = None):
        self.scaling = SensorScaling(platform)
        self.cal = calibration or Calibration()
        self._spool_lsb = 2.0 * math.pi / self.cal.spool_counts_per_rev

    def _imu(self, cal: ImuCalibration, accel, gyro) -> tuple[np.ndarray, np.ndarray]:
        sc = self.scaling
        a = cal.accel_gain * (sc.accel.to_si(accel) - cal.accel_offset)
        w = cal.gyro_gain * (sc.gyro.to_si(gyro) - cal.gyro_offset)
        return cal.axes @ a, cal.axes @ w

    def convert(self, f: SensorFrame) -> Measurement:
        """SI view of one frame (status bits decide what is present)."""
        c, sc = self.cal, self.scaling
        lower = (None, None) if f.status & STATUS_IMU_LOWER_FAULT else \
            self._imu(c.imu_lower, f.accel_lower, f.gyro_lower)
        upper = (None, None) if f.status & STATUS_IMU_UPPER_FAULT else \
            self._imu(c.imu_upper, f.accel_upper, f.gyro_upper)
        gimbal = None
        if f.status & STATUS_GIMBAL_ENCODERS:
            gimbal = c.encoder_sign * sc.encoder.to_si(np.asarray(f.encoders) - c.encoder_zero)
        pa, pb, ps = sc.adc_to_pressures(f.adc)
        # pressure_offset/gain order: HA1 A, HA1 B, HA2 A, HA2 B, supply
        po, pg = c.pressure_offset, c.pressure_gain
        pa = pg[[0, 2]] * (pa - po[[0, 2]])
        pb = pg[[1, 3]] * (pb - po[[1, 3]])
        ps = float(pg[4] * (ps - po[4]))
        if f.status & STATUS_LOAD_CELL_FAULT:
            force = np.full(2, math.nan)
        else:
            force = c.load_cell_gain * (sc.load_cell.to_si(f.load_cells) - c.load_cell_offset)
        if f.status & STATUS_SPOOL_ENCODERS:
            spool = (np.asarray(f.spool, dtype=float) - c.spool_zero) * self._spool_lsb
        else:
            spool = np.full(2, math.nan)
        return Measurement(lower[0], lower[1], upper[0], upper[1], gimbal, pa, pb, ps, force, spool)

    def spool_counts(self, angle) -> np.ndarray:
        """Spool encoder counts of spool angle(s) theta_V (rad), for the emulator (nominal rig)."""
        return np.rint(np.asarray(angle, dtype=float) / self._spool_lsb).astype(np.int64)
