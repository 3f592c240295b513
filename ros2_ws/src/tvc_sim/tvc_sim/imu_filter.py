"""The MPU-6050's digital low-pass filter (DLPF) as seen at the DAQ's 50 Hz frames.

The thesis sets the IMUs' low-pass filter to 50 Hz (sec. 5.3).  The MPU-6050
offers discrete settings (register 26, DLPF_CFG, register map rev. 4.2); the
one nearest 50 Hz is DLPF_CFG = 3: accelerometer 44 Hz with 4.9 ms delay,
gyroscope 42 Hz with 4.8 ms delay (``sensors.imu.dlpf_*``).  The data sheet
gives only the bandwidth and the delay, so each is modelled as the
second-order low-pass ``H(s) = w^2 / (s^2 + 2 z w s + w^2)`` whose -3 dB
frequency and low-frequency group delay ``2 z / w`` are exactly those two
figures (:func:`second_order_for`; the non-resonant solution, ``z >= 0.7``).

The DAQ reads each IMU once per frame, ``sensors.imu.sample_lead`` before the
frame's sample instant (the register holds the latest 1 kHz output).  The
plant gives the true signal only at the frames, so the filter input between
two frames is their linear interpolation (first-order hold), and the filter
is propagated exactly over the period (matrix exponential of the system
augmented with the input's value and slope).  With that input the filter
passes the 50 Hz content the plant resolves; what it adds is the attenuation
near the Nyquist frequency and, above all, the ~5 ms lag that the estimators
see.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm


def second_order_for(bandwidth: float, delay: float) -> tuple[float, float]:
    """Natural frequency and damping of the 2nd-order low-pass with this bandwidth and delay.

    With ``r = w_b / w`` and ``z = delay w / 2``, ``|H(j w_b)|^2 = 1/2`` reads
    ``(1 - r^2)^2 + (delay w_b)^2 = 2``; the root ``r^2 = 1 - sqrt(2 - (delay w_b)^2)``
    is the one without a resonant peak.

    Parameters
    ----------
    bandwidth : float
        -3 dB frequency, Hz.
    delay : float
        Low-frequency group delay, s.

    Returns
    -------
    omega : float
        rad/s.
    zeta : float
        Damping ratio.

    Raises
    ------
    ValueError
        When no such non-resonant filter exists (``1 <= (delay w_b)^2 <= 2`` is needed).
    """
    wb = 2.0 * math.pi * bandwidth
    x = (delay * wb) ** 2
    if not 1.0 <= x < 2.0:
        raise ValueError(f'no non-resonant 2nd-order low-pass has a {bandwidth} Hz bandwidth and '
                         f'a {delay * 1e3:.2f} ms delay ((delay * w_b)^2 = {x:.3f}, needs [1, 2))')
    r2 = 1.0 - math.sqrt(2.0 - x)
    omega = wb / math.sqrt(r2)
    return omega, 0.5 * delay * omega


class FrameLowPass:
    """A bank of identical 2nd-order low-passes sampled once per frame, input held first-order.

    Parameters
    ----------
    bandwidth, delay : float
        Hz and s (:func:`second_order_for`).
    period : float
        Frame period, s.
    lead : float
        The output is read this long before each frame's instant, s (0 <= lead < period).
    channels : int
        Number of independent signals.
    """

    def __init__(self, bandwidth: float, delay: float, period: float, lead: float, channels: int):
        if not 0.0 <= lead < period:
            raise ValueError(f'sample lead {lead!r} s outside [0, {period}) s')
        self.omega, self.zeta = second_order_for(bandwidth, delay)
        w, z = self.omega, self.zeta
        # z = [y, y', u, du/dt]: x' = A x + B u, u' = du/dt, (du/dt)' = 0
        m = np.zeros((4, 4))
        m[0, 1] = 1.0
        m[1, 0], m[1, 1], m[1, 2] = -w * w, -2.0 * z * w, w * w
        m[2, 3] = 1.0
        self._full = expm(m * period)[:2]          # rows of x at the next frame
        self._read = expm(m * (period - lead))[0]  # y at the read instant
        self.period = period
        self._x = None                             # (channels, 2)
        self._u = None
        self.channels = channels

    @property
    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """The frame's propagation: the read row (4,) and the next state's rows (2, 4) over
        ``z = [y, y', u, du/dt]`` (the compiled sensor frame applies them, :mod:`tvc_sim.fast_core`)."""
        return self._read, self._full

    def __call__(self, u) -> np.ndarray:
        """Advance one frame with the new input ``u`` (shape (channels,)); the output read this frame."""
        u = np.asarray(u, dtype=float).reshape(self.channels)
        if self._x is None:                        # start at rest on the first input
            self._x = np.stack([u, np.zeros_like(u)], axis=1)
            self._u = u.copy()
            return u.copy()
        du = (u - self._u) / self.period
        z = np.concatenate([self._x, self._u[:, None], du[:, None]], axis=1)   # (channels, 4)
        y = z @ self._read
        self._x = z @ self._full.T
        self._u = u.copy()
        return y
