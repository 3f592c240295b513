"""The estimator's sample pipeline, without ROS: validation, calibration, gaps, filter, status.

One :class:`AttitudeEstimator` consumes stamped IMU samples (raw gyro and
accelerometer, body frame S) in arrival order and returns an :class:`Estimate`
for every accepted sample:

1. non-finite samples are skipped and counted; stamps not later than the
   previous accepted one (out of order or duplicate) are rejected and counted,
   except a repeat (the previous sample again, same stamp and readings: the
   lock-step plant's re-offer of set 0), answered with the previous estimate so
   that a node downstream that missed it gets it, and counted apart;
2. an accelerometer axis at the sensor's range (within 2 LSB of
   ``platform.sensors.imu.accel_range``) marks the sample saturated: its
   accelerometer is not used (STATUS_ACCEL_SATURATED | STATUS_ACCEL_REJECTED);
   then the rig's constant biases (``platform.sensors.imu``, zero nominally,
   an identified overlay's otherwise) are taken off the reading
   (:meth:`tvc_model.sensor_calibration.SensorCalibration.imu_calibrated`);
3. until a rest window has been accepted (:mod:`.calibration`) the estimate is
   flagged INITIALISING and DEGRADED (and MOVING_AT_START after a refused
   window); on acceptance the run's remaining biases are set and the filter
   restarts from the calibrated accelerometer attitude (the vertical, for the joints);
4. the step dt is taken from the stamps; the nominal period is the median of
   the recent steps, so any sample rate works; a step longer than
   ``gap_periods`` nominal periods is bridged on the gyro alone
   (STATUS_GYRO_ONLY, accelerometer unused on that step);
5. the filter (:mod:`.filters`) advances with the bias-corrected samples.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import statistics
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from tvc_interfaces.msg import Attitude
from tvc_model.params import Platform
from tvc_model.kinematics import DEFAULT_JOINT
from tvc_model.rotations import gimbal_angles_from_axis, theta_phi_from_axis
from tvc_model.sensor_calibration import SensorCalibration
from tvc_runtime.repeats import LastAnswer

from .calibration import CalibrationLimits, CalibrationResult, RestCalibrator
from .filters import FILTERS, ComplementaryFilter, InclinationFilter, MahonyFilter
from .inertial_inclination import InertialInclinationFilter

IMUS = ('lower', 'upper')
# Tuning values that may change while running.
TUNABLE = ('weight', 'mahony_kp', 'mahony_ki', 'accel_gate', 'innovation_scale', 'recovery_time',
           'inclination_kp', 'inclination_ki', 'inclination_tau', 'inertial_tau', 'inertial_ki',
           'inertial_bias_gate', 'gap_periods')
_PERIOD_HISTORY = 25


@dataclass
class EstimatorConfig:
    """Choices and tuning of the estimator (node parameters: :mod:`.estimator_params`).

    Attributes
    ----------
    filter : str
        ``complementary`` (thesis, sec. 5.4), ``mahony`` (bias tracking,
        lever-arm compensation, acceleration gating; on the joint) or
        ``inclination`` (the same filter, unconstrained, for free motion) or
        ``inertial`` (free motion, VQF-structured with coning correction:
        :mod:`.inertial_inclination`).
    joint : str
        ``gimbaled`` or ``homokinetic`` (ignored by ``inclination``).
    imu : str
        ``lower`` or ``upper``: the IMU's height above O from the platform geometry.
    weight : float
        Gyro weight w of eq. 5.10 at the platform's DAQ period.
    mahony_kp, mahony_ki : float
        Gains of the ``mahony`` filter, 1/s and 1/s^2.
    accel_gate : float
        Largest ``| |s| - g |`` at which the accelerometer is used, m/s^2 (mahony).
    innovation_scale : float
        Innovation angle at which the mahony gain is halved, rad.
    recovery_time : float
        Persistent disagreement after which mahony uses its full gain, s.
    inclination_kp, inclination_ki : float
        Gains of the ``inclination`` filter, 1/s and 1/s^2.
    inclination_tau : float
        Time constant of its accelerometer low-pass in the inertial frame, s.
    inertial_tau : float
        Time constant of the ``inertial`` filter's Butterworth low-pass, s.
    inertial_ki : float
        Its motion bias-tracking gain, 1/s.
    inertial_bias_gate : float
        Its bias learns in motion only while the specific force is within
        this of gravity along the estimated up direction, m/s^2.
    gap_periods : float
        A step longer than this many nominal periods is a gap.
    calibration : CalibrationLimits
        Rest-window thresholds.
    """

    filter: str = 'complementary'
    joint: str = DEFAULT_JOINT
    imu: str = 'lower'
    weight: float = 0.98
    mahony_kp: float = 0.5
    mahony_ki: float = 0.02
    accel_gate: float = 1.0
    innovation_scale: float = math.radians(3.0)
    recovery_time: float = 1.0
    inclination_kp: float = 0.7
    inclination_ki: float = 0.002
    inclination_tau: float = 3.0
    inertial_tau: float = 3.0
    inertial_ki: float = 0.02
    inertial_bias_gate: float = 0.6
    gap_periods: float = 5.0
    calibration: CalibrationLimits = field(default_factory=CalibrationLimits)

    def errors(self) -> list[str]:
        """Every invalid choice, as messages naming the parameter."""
        out = []
        if self.filter not in FILTERS:
            out.append(f'filter={self.filter!r}: expected one of {FILTERS}')
        if self.joint not in ('gimbaled', 'homokinetic'):
            out.append(f"joint={self.joint!r}: expected 'gimbaled' or 'homokinetic'")
        if self.imu not in IMUS:
            out.append(f'imu={self.imu!r}: expected one of {IMUS}')
        if not 0.0 <= self.weight <= 1.0:
            out.append(f'weight={self.weight}: must be in [0, 1]')
        for name in ('mahony_kp', 'mahony_ki', 'accel_gate', 'inclination_kp', 'inclination_ki',
                     'inertial_ki'):
            if not getattr(self, name) >= 0.0:
                out.append(f'{name}={getattr(self, name)}: must be >= 0')
        for name in ('inclination_tau', 'inertial_tau', 'inertial_bias_gate', 'innovation_scale'):
            if not getattr(self, name) > 0.0:
                out.append(f'{name}={getattr(self, name)}: must be > 0')
        if not self.recovery_time >= 0.0:
            out.append(f'recovery_time={self.recovery_time}: must be >= 0')
        if not self.gap_periods > 1.0:
            out.append(f'gap_periods={self.gap_periods}: must be > 1')
        c = self.calibration
        if not c.duration > 0.0:
            out.append(f'calibration_duration={c.duration}: must be > 0')
        for name in ('gyro_std_max', 'accel_std_max', 'gyro_bias_max', 'accel_bias_max'):
            if not getattr(c, name) > 0.0:
                out.append(f'calibration_{name}={getattr(c, name)}: must be > 0')
        return out


@dataclass(frozen=True)
class Estimate:
    """The attitude after one accepted sample.

    Attributes
    ----------
    stamp : float
        The input stamp, s.
    rotation : ndarray, shape (3, 3)
        ``F_T_S``.
    theta, phi, alpha, beta : float
        Fig. 6.1 tilt/azimuth and gimbal angles (for the homokinetic joint and
        free motion: the gimbal that points the table axis the same way), rad.
    angular_velocity : ndarray, shape (3,)
        Bias-corrected ``S w``, rad/s.
    specific_force : ndarray, shape (3,)
        Bias-corrected accelerometer sample, m/s^2.
    status : int
        OR of the ``tvc_interfaces/Attitude`` STATUS_* flags.
    """

    stamp: float
    rotation: np.ndarray
    theta: float
    phi: float
    alpha: float
    beta: float
    angular_velocity: np.ndarray
    specific_force: np.ndarray
    status: int


@dataclass
class Counters:
    """Diagnostics counters (samples since start)."""

    accepted: int = 0
    non_finite: int = 0
    out_of_order: int = 0
    duplicate: int = 0
    repeated: int = 0
    gaps: int = 0
    accel_saturated: int = 0
    accel_rejected: int = 0
    calibration_refused: int = 0


class AttitudeEstimator:
    """IMU samples in, attitude out (see the module docstring).

    Parameters
    ----------
    platform : Platform
        Gives the IMU height, |g|, the DAQ period, the accelerometer range and the IMU's
        constant biases.
    config : EstimatorConfig
        Validated choices (``ValueError`` lists every error otherwise).
    """

    def __init__(self, platform: Platform, config: EstimatorConfig):
        errors = config.errors()
        if errors:
            raise ValueError('; '.join(errors))
        self.platform = platform
        self.config = config
        self.sensor_calibration = SensorCalibration.of(platform)
        geo = platform.geometry
        imu = platform.sensors.imu
        self.gravity = float(np.linalg.norm(geo.gravity))
        self.height = geo.imu_lower_height if config.imu == 'lower' else geo.imu_upper_height
        lsb = 2.0 * imu.accel_range / 2 ** imu.bits
        self.accel_limit = imu.accel_range - 2.0 * lsb
        self.unconstrained = config.filter in ('inclination', 'inertial')
        self.filter = self._make_filter()
        expected = None if self.unconstrained else -geo.gravity   # [0, 0, +g] at the vertical
        self.calibrator = RestCalibrator(config.calibration, expected)
        self.counters = Counters()
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        self.calibrated = False
        self.refused = False
        self.last_refusal = ''
        self._last_stamp: float | None = None
        self._answers = LastAnswer()      # a repeated sample gets the previous estimate (lock-step)
        self._periods: collections.deque[float] = collections.deque(maxlen=_PERIOD_HISTORY)
        self._started = False

    def _make_filter(self) -> ComplementaryFilter | MahonyFilter | InclinationFilter | InertialInclinationFilter:
        c = self.config
        if c.filter == 'inertial':
            return InertialInclinationFilter(c.inertial_tau, c.inertial_ki, gravity=self.gravity,
                                             bias_limit=c.calibration.gyro_bias_max,
                                             bias_gate=c.inertial_bias_gate)
        if c.filter == 'complementary':
            return ComplementaryFilter(c.joint, c.weight, self.platform.daq.period)
        if c.filter == 'inclination':
            return InclinationFilter(c.inclination_kp, c.inclination_ki, c.inclination_tau,
                                     bias_limit=c.calibration.gyro_bias_max)
        return MahonyFilter(c.joint, c.mahony_kp, c.mahony_ki, self.gravity, c.accel_gate, self.height,
                            bias_limit=c.calibration.gyro_bias_max,
                            innovation_scale=c.innovation_scale, recovery_time=c.recovery_time)

    def retune(self, **values: float) -> None:
        """Change tuning values at run time (any of :data:`TUNABLE`); invalid values raise ValueError."""
        unknown = sorted(set(values) - set(TUNABLE))
        if unknown:
            raise ValueError(f'{unknown[0]} cannot be changed at run time')
        trial = dataclasses.replace(self.config, **values)
        errors = trial.errors()
        if errors:
            raise ValueError('; '.join(errors))
        self.config = trial
        c, f = trial, self.filter
        if isinstance(f, ComplementaryFilter):
            f.weight = c.weight
        elif isinstance(f, MahonyFilter):
            f.kp, f.ki, f.accel_gate = c.mahony_kp, c.mahony_ki, c.accel_gate
            f.innovation_scale, f.recovery_time = c.innovation_scale, c.recovery_time
        elif isinstance(f, InertialInclinationFilter):
            f.tau, f.ki, f.bias_gate = c.inertial_tau, c.inertial_ki, c.inertial_bias_gate
        else:
            f.kp, f.ki, f.tau = c.inclination_kp, c.inclination_ki, c.inclination_tau

    @property
    def period(self) -> float | None:
        """Nominal sample period: median of the recent steps, s (None before two samples).

        ``statistics.median``: the middle step, or the mean of the two middle ones, as
        ``numpy.median`` gives it, without its array overhead on every sample.
        """
        return float(statistics.median(self._periods)) if self._periods else None

    def update(self, stamp: float, gyro: Sequence[float], accel: Sequence[float]) -> Estimate | None:
        """Process one sample; None when it is rejected (non-finite, out of order, duplicate).

        A repeat of the previous sample returns the previous estimate (not processed twice).

        Parameters
        ----------
        stamp : float
            Sample time, s.
        gyro : sequence of float, shape (3,)
            Raw angular rate in S, rad/s.
        accel : sequence of float, shape (3,)
            Raw specific force in S, m/s^2.
        """
        g = tuple(map(float, gyro))       # three floats: checked and compared without arrays
        a = tuple(map(float, accel))
        if not (math.isfinite(stamp) and all(map(math.isfinite, g)) and all(map(math.isfinite, a))):
            self.counters.non_finite += 1
            return None
        key = (stamp, g, a)
        previous = self._answers.repeat(key)
        if previous is not None:
            self.counters.repeated += 1
            return previous
        if self._last_stamp is not None and stamp <= self._last_stamp:
            if stamp == self._last_stamp:
                self.counters.duplicate += 1
            else:
                self.counters.out_of_order += 1
            return None
        dt = None if self._last_stamp is None else stamp - self._last_stamp
        self._last_stamp = stamp
        self.counters.accepted += 1
        return self._answers.keep(key, self._process(stamp, dt, g, a))

    def _process(self, stamp: float, dt: float | None, g: tuple, a: tuple) -> Estimate:
        """Steps 2 to 5 of the module docstring for one accepted sample (``g``, ``a``: three floats each)."""
        status = 0

        limit = self.accel_limit
        saturated = abs(a[0]) >= limit or abs(a[1]) >= limit or abs(a[2]) >= limit   # the raw codes' range
        accel, gyro = self.sensor_calibration.imu_calibrated(self.config.imu, np.array(a), np.array(g))
        if saturated:
            self.counters.accel_saturated += 1
            status |= Attitude.STATUS_ACCEL_SATURATED
        gap = False
        if dt is not None:
            period = self.period
            gap = period is not None and dt > self.config.gap_periods * period
            self._periods.append(dt)
            if gap:
                self.counters.gaps += 1
                status |= Attitude.STATUS_GYRO_ONLY

        if not self.calibrated:
            result = self.calibrator.add(stamp, gyro, accel, valid=not (saturated or gap))
            if result is not None:
                self._finish_calibration(result)
                if result.accepted:
                    return self._estimate(stamp, gyro - self.gyro_bias, accel, status)

        omega = gyro - self.gyro_bias
        force = accel - self.accel_bias
        if not self._started:
            self.filter.initialise(force if not saturated else -self.platform.geometry.gravity)
            self._started = True
        else:
            usable = not (saturated or gap)
            self.filter.update(dt, omega, force if usable else None)
            if not self.filter.accel_used:
                self.counters.accel_rejected += 1
                status |= Attitude.STATUS_ACCEL_REJECTED
            omega = self.filter.angular_velocity
        return self._estimate(stamp, omega, accel, status)

    def _finish_calibration(self, result: CalibrationResult) -> None:
        if not result.accepted:
            self.refused = True
            self.last_refusal = result.reason
            self.counters.calibration_refused += 1
            return
        self.calibrated = True
        self.gyro_bias = result.gyro_bias
        self.accel_bias = result.accel_bias
        # At rest the bias-corrected mean specific force is exactly the
        # expected one (the vertical) for the joints; free motion starts from
        # the tilt of the mean sample.
        self.filter.initialise(result.mean_specific_force - result.accel_bias)
        self._started = True

    def _estimate(self, stamp: float, omega: np.ndarray, accel: np.ndarray, status: int) -> Estimate:
        if self.calibrated:
            status |= Attitude.STATUS_CALIBRATED
        else:
            status |= Attitude.STATUS_INITIALISING | Attitude.STATUS_DEGRADED
            if self.refused:
                status |= Attitude.STATUS_MOVING_AT_START
        r = self.filter.rotation
        gimbal = self.filter.coordinates(r) if (
            not self.unconstrained and self.config.joint == 'gimbaled') else None
        return make_estimate(stamp, r, gimbal, omega, accel - self.accel_bias, status)


def make_estimate(stamp: float, rotation: np.ndarray, gimbal: np.ndarray | None, omega: np.ndarray,
                  specific_force: np.ndarray, status: int) -> Estimate:
    """An :class:`Estimate` with the angles of ``rotation``.

    Parameters
    ----------
    gimbal : ndarray, shape (2,) or None
        (alpha, beta) when ``rotation`` is on the gimbal's manifold; otherwise
        the angles of the gimbal that points the table axis the same way.
    """
    axis = rotation[:, 2]
    theta, phi = theta_phi_from_axis(axis)
    alpha, beta = (float(gimbal[0]), float(gimbal[1])) if gimbal is not None \
        else gimbal_angles_from_axis(axis)
    return Estimate(stamp, rotation.copy(), theta, phi, alpha, beta,
                    np.array(omega, dtype=float), np.array(specific_force, dtype=float), status)
