"""Raw DAQ units <-> SI for every sensor of the platform (sec. 5.3, app. C).

Every sensor of the rig is a linear transducer followed by an integer
converter, so one class, :class:`LinearScale`, describes them all::

    si = offset + lsb * counts                       (to_si)
    counts = clip(round((clip(si) - offset) / lsb))  (to_counts)

Saturation is modelled as clipping, first of the physical quantity to the
transducer's measuring range, then of the code to the converter's range.
:class:`SensorScaling` builds the five scales from ``platform.sensors``:

========== ============================================ ============================
scale      converter                                    one count
========== ============================================ ============================
accel      MPU-6050 int16, +-2 g                         2 g / 2^15 = 0.598 mm/s^2
gyro       MPU-6050 int16, +-250 deg/s                   250/2^15 deg/s = 133 urad/s
encoder    500 PPR quadrature, int32, 0 at the vertical  0.18 deg
pressure   10-bit ADC of a 0.5 V + 62.5 psi/V            5 V / 1023 = 0.3055 psi
           transducer, 5 V reference, 0-250 psi
load_cell  24-bit signed ADC over +-range                2500 N / 2^23 = 0.298 mN
========== ============================================ ============================

The DAQ's eight 10-bit ADC channels carry the pressures in the order of
:data:`ADC_CHANNELS`; :meth:`SensorScaling.pressures_to_adc` and
:meth:`SensorScaling.adc_to_pressures` pack and unpack them.  No rclpy here:
the simulator and the DAQ bridge both use this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import Encoder, Imu, LoadCell, Platform, Pressure

#: DAQ ADC channel of each pressure (CONTRACTS.md); channels 5-7 are spare.
ADC_CHANNELS = {'ha1_a': 0, 'ha1_b': 1, 'ha2_a': 2, 'ha2_b': 3, 'supply': 4}
#: Number of ADC channels in the DAQ frame.
ADC_CHANNEL_COUNT = 8


@dataclass(frozen=True)
class LinearScale:
    """A linear transducer read through an integer converter.

    Attributes
    ----------
    lsb : float
        SI value of one count (unit of the quantity per count).
    offset : float
        SI value at count 0.
    count_min, count_max : int
        Converter output range (saturation codes included).
    si_min, si_max : float
        Measuring range of the transducer; inputs outside are clipped.
    """

    lsb: float
    offset: float
    count_min: int
    count_max: int
    si_min: float
    si_max: float

    def to_counts(self, value) -> np.ndarray:
        """Quantize SI value(s) to converter codes (round to nearest, saturating).

        Parameters
        ----------
        value : float or array_like
            Quantity in SI units; NaN is not allowed.

        Returns
        -------
        ndarray of int64
            Codes in [count_min, count_max], same shape as ``value``.
        """
        # np.minimum(np.maximum()) is np.clip (NaN passes through both) at a fraction of its call cost
        v = np.minimum(np.maximum(np.asarray(value, dtype=float), self.si_min), self.si_max)
        c = np.rint((v - self.offset) / self.lsb)
        return np.minimum(np.maximum(c, self.count_min), self.count_max).astype(np.int64)

    def to_si(self, counts) -> np.ndarray:
        """SI value(s) of converter codes (codes outside the range are clipped first)."""
        c = np.minimum(np.maximum(np.asarray(counts, dtype=float), self.count_min), self.count_max)
        return self.offset + self.lsb * c

    def quantize(self, value) -> np.ndarray:
        """``to_si(to_counts(value))``: what the DAQ reports for a true value."""
        return self.to_si(self.to_counts(value))

    def saturated(self, counts) -> np.ndarray:
        """Whether code(s) sit at a converter limit (boolean, same shape)."""
        c = np.asarray(counts)
        return (c <= self.count_min) | (c >= self.count_max)


def _signed(bits: int, full_scale: float) -> LinearScale:
    """Two's-complement converter of ``bits`` bits whose code -2^(bits-1) is -full_scale."""
    half = 1 << (bits - 1)
    return LinearScale(lsb=full_scale / half, offset=0.0, count_min=-half, count_max=half - 1,
                       si_min=-full_scale, si_max=full_scale)


def accel_scale(imu: Imu) -> LinearScale:
    """MPU-6050 accelerometer: int16 over +-accel_range (16384 LSB/g at +-2 g), m/s^2."""
    return _signed(imu.bits, imu.accel_range)


def gyro_scale(imu: Imu) -> LinearScale:
    """MPU-6050 gyroscope: int16 over +-gyro_range (131.07 LSB/(deg/s) at +-250 deg/s), rad/s."""
    return _signed(imu.bits, imu.gyro_range)


def encoder_scale(encoder: Encoder) -> LinearScale:
    """Incremental encoder read as a signed counter, zero at the vertical, rad.

    One count is ``encoder.resolution`` (2 pi / (500 * 4) = 0.18 deg, sec. 5.3).
    Rounding to the nearest count models edges half a count either side of the
    zero set at the vertical; the counter width (int32) bounds the range.
    """
    s = _signed(encoder.count_bits, 1.0)
    return LinearScale(lsb=encoder.resolution, offset=0.0, count_min=s.count_min,
                       count_max=s.count_max, si_min=s.count_min * encoder.resolution,
                       si_max=s.count_max * encoder.resolution)


def pressure_scale(pressure: Pressure) -> LinearScale:
    """Pressure transducer (Sensata 100CP2-74) on the 10-bit ADC, Pa gauge.

    ``V = volts_at_zero + volts_per_pascal * p`` (0.5 V at 0, 62.5 psi/V, sec. 5.3),
    ``counts = round(V / adc_reference * (2^bits - 1))``; the transducer saturates
    outside 0..range (0.5..4.5 V), so codes span about 102..921.
    """
    full = (1 << pressure.adc_bits) - 1
    lsb = pressure.adc_reference / full / pressure.volts_per_pascal
    return LinearScale(lsb=lsb, offset=-pressure.volts_at_zero / pressure.volts_per_pascal,
                       count_min=0, count_max=full, si_min=0.0, si_max=pressure.range)


def load_cell_scale(load_cell: LoadCell) -> LinearScale:
    """Load cell on a 24-bit signed ADC over +-range, N (positive pushes, extends)."""
    return _signed(load_cell.adc_bits, load_cell.range)


class SensorScaling:
    """All sensor scales of one platform.

    Parameters
    ----------
    platform : Platform
        Validated parameters; only ``platform.sensors`` is used.

    Attributes
    ----------
    accel, gyro, encoder, pressure, load_cell : LinearScale
        See the module docstring.
    """

    def __init__(self, platform: Platform):
        s = platform.sensors
        self.accel = accel_scale(s.imu)
        self.gyro = gyro_scale(s.imu)
        self.encoder = encoder_scale(s.encoder)
        self.pressure = pressure_scale(s.pressure)
        self.load_cell = load_cell_scale(s.load_cell)
        self._imu = s.imu

    def imu_variances(self) -> tuple[float, float]:
        """Per-axis variance of one accelerometer and one gyroscope sample about (truth + bias).

        White noise plus quantisation (lsb^2 / 12, the variance of a uniform
        rounding error), (m/s^2)^2 and (rad/s)^2: the covariances the
        hardware-side ``sensor_msgs/Imu`` messages carry.
        """
        return (self._imu.accel_noise_sigma ** 2 + self.accel.lsb ** 2 / 12.0,
                self._imu.gyro_noise_sigma ** 2 + self.gyro.lsb ** 2 / 12.0)

    def pressures_to_adc(self, pressure_a, pressure_b, supply_pressure: float) -> np.ndarray:
        """Pack pressures into the DAQ's 8 ADC codes (spare channels read 0).

        Parameters
        ----------
        pressure_a, pressure_b : array_like, shape (2,)
            Chamber pressures of HA1 and HA2, Pa gauge.
        supply_pressure : float
            Pa gauge.

        Returns
        -------
        ndarray of int64, shape (8,)
        """
        codes = np.zeros(ADC_CHANNEL_COUNT, dtype=np.int64)
        pa, pb = np.asarray(pressure_a, float), np.asarray(pressure_b, float)
        p = {'ha1_a': pa[0], 'ha1_b': pb[0], 'ha2_a': pa[1], 'ha2_b': pb[1],
             'supply': supply_pressure}
        codes[list(ADC_CHANNELS.values())] = self.pressure.to_counts([p[name] for name in ADC_CHANNELS])
        return codes

    def adc_to_pressures(self, codes) -> tuple[np.ndarray, np.ndarray, float]:
        """Unpack the 8 ADC codes into (pressure_a (2,), pressure_b (2,), supply), Pa gauge."""
        c = np.asarray(codes)
        if c.shape != (ADC_CHANNEL_COUNT,):
            raise ValueError(f'expected {ADC_CHANNEL_COUNT} ADC codes, got shape {c.shape}')
        p = self.pressure.to_si(c)
        ch = ADC_CHANNELS
        return (np.array([p[ch['ha1_a']], p[ch['ha2_a']]]),
                np.array([p[ch['ha1_b']], p[ch['ha2_b']]]),
                float(p[ch['supply']]))
