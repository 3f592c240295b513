"""Sensor models of the platform (sec. 5.3): what the DAQ would read from a plant state.

* Two MPU-6050 IMUs on the table axis at ``geometry.imu_lower_height`` and
  ``geometry.imu_upper_height``, axes aligned with the table frame S.  True
  specific force and angular rate from
  :meth:`tvc_model.kinematics.PlatformKinematics.imu` (eq. 5.1 with the
  tangential and centripetal acceleration of the mounting point), through
  the MPU-6050's digital low-pass filter (``dlpf``, :mod:`tvc_sim.imu_filter`:
  the thesis's 50 Hz setting with its ~5 ms delay, read ``sample_lead``
  before the frame's instant; it is stateful, so :meth:`SensorModel.read`
  is called once per DAQ frame, in order), plus

  - a constant bias per axis: the rig's calibration ``sensors.imu.accel_bias`` /
    ``gyro_bias`` (zero nominally; an identified overlay carries them; added by
    :class:`tvc_model.sensor_calibration.SensorCalibration`, whose inverse the
    consumers apply) plus a per-run ``N(0, bias_sigma)`` drawn at construction
    (unknown to the consumers: the estimator's rest window finds it);
  - white noise per sample, ``sigma = noise_density * sqrt(ENBW)`` with
    ``ENBW = noise_bandwidth_factor * bandwidth`` (see :class:`tvc_model.params.Imu`;
    pi/2 * 50 Hz, the first-order-filter value; the 3 ms filter time constant is
    much shorter than the 20 ms sample period, so successive samples are
    independent);
  - 16-bit quantization and saturation at the full-scale range
    (:mod:`tvc_model.sensor_scaling`).

* Gimbal encoders: alpha and beta plus the encoders' zero offsets
  ``sensors.encoder.zero_offset`` (:class:`~tvc_model.sensor_calibration.SensorCalibration`)
  quantized to 0.18 deg counts (no noise: an
  optical incremental encoder does not miss counts at these speeds).
* Pressure transducers (chambers A and B of both actuators, supply) through the
  10-bit ADC; the 0.3 psi quantization dominates their noise, so none is added.
* Load cells: the rod force plus white noise ``sensors.load_cell.noise``,
  through the 24-bit ADC.

Every random number comes from one ``numpy.random.default_rng(seed)``: the
same seed and the same sequence of states give the same readings.

A frame is converted in one pass: the 21 channels (both IMUs, encoders,
pressures, load cells) go through one :class:`tvc_model.sensor_scaling.LinearScale`
whose limits are per-channel arrays, and the frame's noise is one draw of
standard normals in the generator's order (lower IMU accelerometer and gyro,
upper IMU, load cells), scaled per channel; the readings are those of
converting each sensor on its own.  The frame after the draw (ideal IMUs,
filter, biases, noise scaling, converters) runs in the compiled core
(:mod:`tvc_sim.fast_core`, ``tvc_sensor_frame``) when it can be built; this
module's numpy code is its reference (``compiled=False``), and the readings
of the two agree (test_sim_sensors.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import Platform
from tvc_model.sensor_calibration import IMU_NAMES, SensorCalibration
from tvc_model.sensor_scaling import ADC_CHANNEL_COUNT, ADC_CHANNELS, LinearScale, SensorScaling

from . import fast_core
from .imu_filter import FrameLowPass

# The frame's channels, in the order of SensorModel's stacked scale.
_ACCEL, _GYRO, _ENCODER = slice(0, 6), slice(6, 12), slice(12, 14)   # accel, gyro: lower then upper
_PRESSURE, _LOAD_CELL = slice(14, 19), slice(19, 21)                 # pressures: ADC_CHANNELS order
_PRESSURE_A, _PRESSURE_B, _SUPPLY = slice(14, 18, 2), slice(15, 18, 2), 18   # HA1 then HA2; supply
_IMU_CHANNELS = tuple(zip(IMU_NAMES, (slice(0, 3), slice(3, 6)), (slice(6, 9), slice(9, 12))))   # accel, gyro
_CHANNELS = 21
# Where each of the frame's standard normals goes: drawn per IMU (accel 3, gyro 3), then the load cells.
_NOISE_ORDER = np.array([0, 1, 2, 6, 7, 8, 3, 4, 5, 9, 10, 11, 19, 20])
# ADC codes of the pressures, in the order of _PRESSURE.
_ADC_INDEX = np.array(list(ADC_CHANNELS.values()))


def _stacked(scales) -> LinearScale:
    """One LinearScale over several channels: (scale, count) pairs, each field a per-channel array."""
    def field(name):
        return np.concatenate([np.full(n, float(getattr(sc, name))) for sc, n in scales])
    return LinearScale(*(field(f) for f in ('lsb', 'offset', 'count_min', 'count_max', 'si_min', 'si_max')))


@dataclass(frozen=True)
class ImuReading:
    """One IMU sample.

    Attributes
    ----------
    accel_counts, gyro_counts : ndarray of int64, shape (3,)
        Raw int16 codes, axes of S.
    accel : ndarray, shape (3,)
        Specific force from the codes, m/s^2.
    gyro : ndarray, shape (3,)
        Angular rate from the codes, rad/s.
    """

    accel_counts: np.ndarray
    gyro_counts: np.ndarray
    accel: np.ndarray
    gyro: np.ndarray


@dataclass(frozen=True)
class SensorReading:
    """The full DAQ frame at one instant, in raw codes and in SI.

    Attributes
    ----------
    imu : dict[str, ImuReading]
        ``'lower'`` and ``'upper'``.
    encoder_counts : ndarray of int64, shape (2,)
        Gimbal encoders (alpha, beta), zero at the vertical.
    encoder_angles : ndarray, shape (2,)
        (alpha, beta) from the counts, rad.
    adc_counts : ndarray of int64, shape (8,)
        10-bit ADC frame (channels of :data:`tvc_model.sensor_scaling.ADC_CHANNELS`).
    pressure_a, pressure_b : ndarray, shape (2,)
        Chamber pressures from the ADC, Pa gauge.
    supply_pressure : float
        Pa gauge, from the ADC.
    load_cell_counts : ndarray of int64, shape (2,)
        24-bit load-cell codes.
    forces : ndarray, shape (2,)
        Rod forces from the codes, N (positive pushes).
    """

    imu: dict
    encoder_counts: np.ndarray
    encoder_angles: np.ndarray
    adc_counts: np.ndarray
    pressure_a: np.ndarray
    pressure_b: np.ndarray
    supply_pressure: float
    load_cell_counts: np.ndarray
    forces: np.ndarray


class SensorModel:
    """All sensors of one run.

    Parameters
    ----------
    platform : Platform
        Validated parameters (geometry for the IMU heights, sensors).
    seed : int
        Seed of the run's random generator (biases and noise).
    joint : str
        ``gimbaled`` or ``homokinetic`` (the kinematics of ``state.q``).
    dlpf : bool
        Pass the IMU signals through the digital low-pass filter (False:
        instantaneous samples, for measuring what the filter does).
    compiled : bool or None
        Convert the frame in the compiled core (:mod:`tvc_sim.fast_core`):
        None when it can be built, False never (the numpy reference), True requires it.

    Attributes
    ----------
    scaling : SensorScaling
        The converters.
    calibration : SensorCalibration
        The rig's constant biases (``platform.sensors``), added to the readings.
    heights : ndarray, shape (2,)
        Heights of the lower and upper IMU above O, m (rows in :data:`IMU_NAMES` order).
    accel_bias, gyro_bias : ndarray, shape (2, 3)
        This run's constant IMU biases (row per IMU: the rig's plus this run's draw),
        m/s^2 and rad/s.
    encoder_offset : ndarray, shape (2,)
        Encoder reading minus the true (alpha, beta), rad.
    """

    def __init__(self, platform: Platform, seed: int, joint: str, dlpf: bool = True,
                 compiled: bool | None = None):
        self.kinematics = PlatformKinematics(platform, joint)
        self.scaling = SensorScaling(platform)
        self.calibration = SensorCalibration.of(platform)
        s = platform.sensors
        self._imu = s.imu
        self._load_cell_noise = s.load_cell.noise
        g = platform.geometry
        self.heights = np.array([g.imu_lower_height, g.imu_upper_height])
        self._rng = np.random.default_rng(seed)
        self.accel_bias = self.calibration.accel_bias + self._rng.normal(0.0, s.imu.accel_bias_sigma, (2, 3))
        self.gyro_bias = self.calibration.gyro_bias + self._rng.normal(0.0, s.imu.gyro_bias_sigma, (2, 3))
        self.encoder_offset = self.calibration.encoder_offset
        period, lead = platform.daq.period, s.imu.sample_lead
        self._filters = (None if not dlpf else (
            FrameLowPass(s.imu.dlpf_accel_bandwidth, s.imu.dlpf_accel_delay, period, lead, 6),
            FrameLowPass(s.imu.dlpf_gyro_bandwidth, s.imu.dlpf_gyro_delay, period, lead, 6)))
        sc = self.scaling
        self._frame_scale = _stacked([(sc.accel, 6), (sc.gyro, 6), (sc.encoder, 2), (sc.pressure, 5),
                                      (sc.load_cell, 2)])
        self._bias = np.zeros(_CHANNELS)
        self._bias[_ACCEL], self._bias[_GYRO] = self.accel_bias.ravel(), self.gyro_bias.ravel()
        self._bias[_ENCODER] = self.encoder_offset
        self._noise_sigma = np.concatenate([np.full(3, s.imu.accel_noise_sigma), np.full(3, s.imu.gyro_noise_sigma),
                                            np.full(3, s.imu.accel_noise_sigma), np.full(3, s.imu.gyro_noise_sigma),
                                            np.full(2, s.load_cell.noise)])
        self._lib = None if compiled is False else fast_core.load()
        if compiled and self._lib is None:
            raise RuntimeError('the compiled sensor frame could not be built (no C compiler?)')
        if self._lib is not None:
            self._params = self._pack_parameters(g.gravity, period)
            self._state = np.zeros(self._lib.tvc_sensor_layout(1))
            self._in = np.empty(24)
            self._out = np.empty(2 * _CHANNELS)
            self._bind()

    def _bind(self) -> None:
        """The addresses of the compiled frame's arrays, passed on every call."""
        self._ptr = tuple(a.ctypes.data for a in (self._params, self._state, self._in, self._out))

    def __getstate__(self) -> dict:
        """Picklable state (for worker processes): the library and the addresses are this process's."""
        state = dict(self.__dict__)
        state['_lib'] = state['_lib'] is not None
        state.pop('_ptr', None)
        return state

    def __setstate__(self, state: dict) -> None:
        """Load the compiled core again in this process and bind the copied arrays."""
        self.__dict__.update(state)
        if self._lib:
            self._lib = fast_core.load()
            if self._lib is None:
                raise RuntimeError('the compiled sensor frame could not be loaded in this process')
            self._bind()
        else:
            self._lib = None

    def _pack_parameters(self, gravity, period: float) -> np.ndarray:
        """Parameter array of the compiled frame (layout in :mod:`tvc_sim.fast_core`)."""
        on = self._filters is not None
        filters = [np.concatenate([f.coefficients[0], f.coefficients[1].ravel()]) if on else np.zeros(12)
                   for f in (self._filters or (None, None))]
        sc = self._frame_scale
        values = np.concatenate([self.heights, np.asarray(gravity, float), [float(on), period], *filters,
                                 *(np.asarray(getattr(sc, f), float) for f in
                                   ('lsb', 'offset', 'count_min', 'count_max', 'si_min', 'si_max')),
                                 self._bias, self._noise_sigma, _NOISE_ORDER.astype(float)])
        if values.size != self._lib.tvc_sensor_layout(0):
            raise RuntimeError(f'sensor parameter layout mismatch: {values.size} != '
                               f'{self._lib.tvc_sensor_layout(0)}')
        return values

    def _motion(self, state) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``F_T_S`` (3, 3), omega and omega_dot (3,) in S of ``state`` (see :meth:`ideal_imu`)."""
        if getattr(state, 'omega_dot', None) is None:
            k = self.kinematics
            return (k.joint.rotation(state.q), k.angular_velocity(state.q, state.qd),
                    k.angular_acceleration(state.q, state.qd, state.qdd))
        return state.rotation, state.omega, state.omega_dot

    def ideal_imu(self, state) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free readings in S of both IMUs: specific forces (2, 3), m/s^2, one row per
        ``IMU_NAMES`` entry (lower, upper), and the angular rate (3,), rad/s, the same for both.

        From the table's motion a :class:`tvc_sim.plant_model.PlantState` carries (``rotation``,
        ``omega``, ``omega_dot``); a state with only the joint coordinates ``q, qd, qdd`` gets
        it from the joint's kinematics.
        """
        return self.kinematics.imu_at(*self._motion(state), self.heights)

    def imu_signals(self, state) -> tuple[np.ndarray, np.ndarray]:
        """Noise- and bias-free IMU signals at ``state`` after the DLPF (when on).

        Stateful like :meth:`read` (the filter): call once per DAQ frame, in order.

        Returns
        -------
        specific_force, angular_rate : ndarray, shape (2, 3)
            One row per ``IMU_NAMES`` entry, in S, m/s^2 and rad/s.
        """
        forces, rate = self.ideal_imu(state)
        rates = np.vstack([rate, rate])
        if self._filters is not None:
            forces = self._filters[0](forces.ravel()).reshape(2, 3)
            rates = self._filters[1](rates.ravel()).reshape(2, 3)
        return forces, rates

    def read(self, state) -> SensorReading:
        """Sample every sensor at ``state``.

        Parameters
        ----------
        state : tvc_sim.plant_model.PlantState
            Uses ``rotation, omega, omega_dot`` (or ``q, qd, qdd``: :meth:`ideal_imu`),
            ``alpha, beta, pressure_a, pressure_b, supply_pressure, forces``.

        Returns
        -------
        SensorReading
        """
        if self._lib is not None:
            return self._read_compiled(state)
        forces, rates = self.imu_signals(state)
        v = np.empty(_CHANNELS)
        v[_ACCEL], v[_GYRO] = forces.ravel(), rates.ravel()
        v[_ENCODER] = state.alpha, state.beta
        v[_PRESSURE_A], v[_PRESSURE_B], v[_SUPPLY] = state.pressure_a, state.pressure_b, state.supply_pressure
        v[_LOAD_CELL] = state.forces
        v += self._bias       # reading = truth + bias (SensorCalibration's convention), then + noise
        v[_NOISE_ORDER] += self._rng.standard_normal(_NOISE_ORDER.size) * self._noise_sigma
        counts = self._frame_scale.to_counts(v)
        return self._reading(counts, self._frame_scale.to_si(counts))

    def _read_compiled(self, state) -> SensorReading:
        """:meth:`read` in the compiled core: the same draw of the generator, the same frame."""
        x = self._in
        x[0:9], x[9:12], x[12:15] = (np.asarray(a, float).ravel() for a in self._motion(state))
        x[15], x[16] = state.alpha, state.beta
        x[17:19], x[19:21], x[21], x[22:24] = (state.pressure_a, state.pressure_b, state.supply_pressure,
                                               state.forces)
        noise = self._rng.standard_normal(_NOISE_ORDER.size)
        params, st, inp, out = self._ptr
        self._lib.tvc_sensor_frame(params, st, inp, noise.ctypes.data, out)
        return self._reading(self._out[:_CHANNELS].astype(np.int64), self._out[_CHANNELS:].copy())

    def _reading(self, counts: np.ndarray, si: np.ndarray) -> SensorReading:
        """The frame's codes and their SI values (21 channels) as a :class:`SensorReading`."""
        imu = {name: ImuReading(counts[a], counts[g], si[a], si[g]) for name, a, g in _IMU_CHANNELS}
        adc = np.zeros(ADC_CHANNEL_COUNT, dtype=np.int64)
        adc[_ADC_INDEX] = counts[_PRESSURE]
        return SensorReading(imu=imu, encoder_counts=counts[_ENCODER], encoder_angles=si[_ENCODER],
                             adc_counts=adc, pressure_a=si[_PRESSURE_A], pressure_b=si[_PRESSURE_B],
                             supply_pressure=float(si[_SUPPLY]), load_cell_counts=counts[_LOAD_CELL],
                             forces=si[_LOAD_CELL])
