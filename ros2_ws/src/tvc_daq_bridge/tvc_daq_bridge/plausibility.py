"""Plausibility of every sensor channel between the DAQ and the topics (no ROS import).

A frame with a valid CRC can still carry a broken sensor: an encoder counter
at int32 max, a spool beyond its stroke, a transducer wire open (ADC code 0)
or shorted (full code), a saturated load cell or IMU.  :class:`SensorPlausibility`
checks each channel of a calibrated :class:`~.calibration.Measurement` against
figures of ``tvc_model`` and returns the measurement with every faulted
channel replaced by NaN (an IMU in fault: ``None``, not published), so that no
implausible value reaches the topics as valid.

Limits (all derived from ``platform.yaml``, margins stated here):

* gimbal encoders (alpha, beta): ``|q| <= q_max + JOINT_MARGIN``, ``q`` being
  the reading less the platform's ``sensors.encoder.zero_offset``
  (:class:`tvc_model.sensor_calibration.SensorCalibration`: the joint's angle) and
  ``q_max`` the largest gimbal angle inside the actuators' stroke
  (:func:`joint_range`); and a change between two frames of at most
  ``RATE_MARGIN * qdot_max * dt`` plus two counts, ``qdot_max`` being the
  joint rate of the fastest rod (:func:`tvc_model.motion_limits.max_rod_speed`: full valve stroke at
  the supply pressure, the load cell's design load pushing along) through
  the length Jacobian at the vertical (eq. 3.15);
* spool angles: ``|theta_V| <= valve stroke + SPOOL_MARGIN``;
* pressures (the five used ADC channels): code 0 or full scale is a wire
  open or shorted; otherwise the nominal reading must lie inside the
  transducer's range widened by ``PRESSURE_MARGIN`` of it;
* load cells and IMUs: a code at a converter limit (saturation).

A fault is raised on the first implausible frame and cleared only after
``RECOVERY_TIME`` of consecutive plausible frames; both are returned as
:class:`Event` for the node to log, and counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from tvc_model.kinematics import PlatformKinematics
from tvc_model.motion_limits import max_joint_rate
from tvc_model.params import Platform
from tvc_model.sensor_calibration import SensorCalibration
from tvc_model.sensor_scaling import ADC_CHANNELS, SensorScaling

from .calibration import Measurement
from .protocol import (STATUS_GIMBAL_ENCODERS, STATUS_IMU_LOWER_FAULT, STATUS_IMU_UPPER_FAULT,
                       STATUS_LOAD_CELL_FAULT, STATUS_SPOOL_ENCODERS, SensorFrame)

#: Allowance beyond the stroke-limited tilt for encoder zero errors and joint play, rad (2 deg).
JOINT_MARGIN = math.radians(2.0)
#: Factor on the free-flow joint rate (the Jacobian varies over the workspace), -.
RATE_MARGIN = 2.0
#: Allowance beyond the valve stroke for the spool encoder, rad (1 deg).
SPOOL_MARGIN = math.radians(1.0)
#: Allowance beyond the pressure transducer's range, fraction of the range.
PRESSURE_MARGIN = 0.02
#: Consecutive plausible time before a faulted channel is trusted again, s.
RECOVERY_TIME = 0.5
#: Values of the other coordinate swept by :func:`joint_range`.
_SWEEP = 41

GIMBAL = ('gimbal_alpha', 'gimbal_beta')
SPOOL = ('spool_ha1', 'spool_ha2')
LOAD_CELL = ('load_cell_ha1', 'load_cell_ha2')
PRESSURE = tuple(f'pressure_{name}' for name in ADC_CHANNELS)
IMU = ('imu_lower', 'imu_upper')
CHANNELS = GIMBAL + SPOOL + PRESSURE + LOAD_CELL + IMU


@dataclass(frozen=True)
class Event:
    """A fault raised (``raised``) or cleared on ``channel``, with the reason or the recovery."""

    channel: str
    raised: bool
    reason: str


def joint_range(kinematics: PlatformKinematics) -> float:
    """Largest |alpha| or |beta| of any attitude inside the actuators' stroke, rad.

    Bisection along each coordinate and sign, the other coordinate swept over
    ``_SWEEP`` values of [-1, 1] rad (those inside the stroke at zero).
    """
    best = 0.0
    for k in range(2):
        for other in np.linspace(-1.0, 1.0, _SWEEP):
            q = np.zeros(2)
            q[1 - k] = other
            if not kinematics.within_stroke(kinematics.lengths(q)):
                continue
            for sign in (1.0, -1.0):
                lo, hi = 0.0, 1.0
                for _ in range(40):
                    q[k] = sign * 0.5 * (lo + hi)
                    lo, hi = (q[k] * sign, hi) if kinematics.within_stroke(kinematics.lengths(q)) \
                        else (lo, q[k] * sign)
                best = max(best, lo)
    return best


class SensorPlausibility:
    """Per-channel plausibility and fault state of one DAQ stream.

    Parameters
    ----------
    platform : Platform
        Figures of the limits and the encoders' zero offsets (module docstring).

    Attributes
    ----------
    joint_limit : float
        Bound of |alpha|, |beta|, rad.
    joint_rate : float
        Bound of the encoder rates, rad/s (``RATE_MARGIN`` included).
    active : dict
        Faulted channel -> reason.
    faults : dict
        Channel -> number of faults raised.
    faulted_frames : int
        Frames with at least one faulted channel.
    """

    def __init__(self, platform: Platform):
        kin = PlatformKinematics(platform, 'gimbaled')
        self.scaling = sc = SensorScaling(platform)
        self.joint_limit = joint_range(kin) + JOINT_MARGIN
        self.joint_rate = RATE_MARGIN * max_joint_rate(platform, kin)
        self.calibration = SensorCalibration.of(platform)
        self.spool_limit = platform.valve.stroke + SPOOL_MARGIN
        self.period = platform.daq.period
        self.recovery_frames = max(1, math.ceil(RECOVERY_TIME * platform.daq.rate))
        self._encoder_lsb = sc.encoder.lsb
        margin = PRESSURE_MARGIN * platform.sensors.pressure.range
        self._pressure_range = (sc.pressure.si_min - margin, sc.pressure.si_max + margin)
        self.active: dict[str, str] = {}
        self.faults = {c: 0 for c in CHANNELS}
        self.faulted_frames = 0
        self._good = {c: 0 for c in CHANNELS}     # consecutive plausible frames of a faulted channel
        self._last_gimbal: tuple[int, np.ndarray] | None = None   # (t_us, angles) of the previous frame

    # --- the checks: channel -> reason, for the implausible ones ----------
    def _gimbal(self, f: SensorFrame, q: np.ndarray) -> dict[str, str]:
        out = {}
        last, self._last_gimbal = self._last_gimbal, (f.t_us, q.copy())
        for k, ch in enumerate(GIMBAL):
            if not abs(q[k]) <= self.joint_limit:
                out[ch] = (f'{math.degrees(q[k]):.1f} deg outside the joint range '
                           f'+-{math.degrees(self.joint_limit):.1f} deg')
            elif last is not None and abs(last[1][k]) <= self.joint_limit:
                dt = ((f.t_us - last[0]) % (1 << 32)) * 1e-6 or self.period
                step = abs(q[k] - last[1][k])
                if step > self.joint_rate * dt + 2.0 * self._encoder_lsb:
                    out[ch] = (f'moved {math.degrees(step):.1f} deg in {dt * 1e3:.0f} ms, faster than '
                               f'{math.degrees(self.joint_rate):.0f} deg/s')
        return out

    def _pressures(self, f: SensorFrame) -> dict[str, str]:
        out = {}
        sc, (lo, hi) = self.scaling.pressure, self._pressure_range
        for name, ch in zip(ADC_CHANNELS, PRESSURE):
            code = f.adc[ADC_CHANNELS[name]]
            if code <= sc.count_min or code >= sc.count_max:
                out[ch] = f'ADC code {code} at the rail (wire open or shorted)'
            elif not lo <= float(sc.to_si(code)) <= hi:
                out[ch] = (f'{float(sc.to_si(code)) * 1e-5:.2f} bar outside the transducer range '
                           f'[0, {sc.si_max * 1e-5:.1f}] bar')
        return out

    def _findings(self, f: SensorFrame, m: Measurement) -> dict[str, str]:
        out = {}
        s = f.status
        if s & STATUS_GIMBAL_ENCODERS and m.gimbal is not None:
            out.update(self._gimbal(f, self.calibration.encoder_angles(m.gimbal)))
        if s & STATUS_SPOOL_ENCODERS:
            for k, ch in enumerate(SPOOL):
                if not abs(m.spool_angle[k]) <= self.spool_limit:
                    out[ch] = (f'{math.degrees(m.spool_angle[k]):.1f} deg outside the valve stroke '
                               f'+-{math.degrees(self.spool_limit):.1f} deg')
        out.update(self._pressures(f))
        if not s & STATUS_LOAD_CELL_FAULT:
            sat = self.scaling.load_cell.saturated(f.load_cells)
            for k, ch in enumerate(LOAD_CELL):
                if sat[k]:
                    out[ch] = f'load cell code {f.load_cells[k]} saturated'
        for ch, bit, codes in (('imu_lower', STATUS_IMU_LOWER_FAULT, (f.accel_lower, f.gyro_lower)),
                               ('imu_upper', STATUS_IMU_UPPER_FAULT, (f.accel_upper, f.gyro_upper))):
            if not s & bit:
                acc, gyr = self.scaling.accel.saturated(codes[0]), self.scaling.gyro.saturated(codes[1])
                if acc.any() or gyr.any():
                    out[ch] = ('accelerometer' if acc.any() else 'gyroscope') + ' saturated'
        return out

    # --- state --------------------------------------------------------------
    def check(self, f: SensorFrame, m: Measurement) -> tuple[Measurement, list[Event]]:
        """The measurement with every faulted channel masked, and the faults raised or cleared."""
        findings = self._findings(f, m)
        events = []
        for ch, why in findings.items():
            self._good[ch] = 0
            if ch not in self.active:
                self.faults[ch] += 1
                events.append(Event(ch, True, why))
            self.active[ch] = why
        for ch in [c for c in self.active if c not in findings]:
            self._good[ch] += 1
            if self._good[ch] >= self.recovery_frames:
                del self.active[ch]
                events.append(Event(ch, False, f'plausible for {self._good[ch]} frames '
                                                f'({self._good[ch] * self.period:.2f} s)'))
        if not self.active:
            return m, events
        self.faulted_frames += 1
        return self._masked(m), events

    def _masked(self, m: Measurement) -> Measurement:
        a = self.active

        def nan(values, names):
            v = np.array(values, dtype=float)
            v[[k for k, ch in enumerate(names) if ch in a]] = math.nan
            return v

        p = nan(np.concatenate([m.pressure_a, m.pressure_b, [m.supply_pressure]]),
                ('pressure_ha1_a', 'pressure_ha2_a', 'pressure_ha1_b', 'pressure_ha2_b', 'pressure_supply'))
        lower = (None, None) if 'imu_lower' in a else (m.accel_lower, m.gyro_lower)
        upper = (None, None) if 'imu_upper' in a else (m.accel_upper, m.gyro_upper)
        return replace(m, accel_lower=lower[0], gyro_lower=lower[1], accel_upper=upper[0],
                       gyro_upper=upper[1],
                       gimbal=None if m.gimbal is None else nan(m.gimbal, GIMBAL),
                       pressure_a=p[0:2], pressure_b=p[2:4], supply_pressure=float(p[4]),
                       force=nan(m.force, LOAD_CELL), spool_angle=nan(m.spool_angle, SPOOL))
