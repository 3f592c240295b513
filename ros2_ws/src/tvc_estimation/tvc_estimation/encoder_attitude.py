"""Attitude of the gimbaled table from its two crosshead encoders (sec. 5.2).

The encoders give (alpha, beta) directly (zero at the vertical, less the
platform's ``sensors.encoder.zero_offset``:
:meth:`tvc_model.sensor_calibration.SensorCalibration.encoder_angles`); the
attitude is ``gimbal_matrix(alpha, beta)`` (eq. 3.1-3.2) and the body angular
velocity ``S w = J_w(q) q_dot`` (eq. 3.5) with ``q_dot`` the finite difference
of successive samples over their stamps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tvc_interfaces.msg import Attitude
from tvc_model.kinematics import GimbalJoint
from tvc_model.params import Platform
from tvc_model.sensor_calibration import SensorCalibration
from tvc_runtime.repeats import LastAnswer

from .estimator import Estimate, make_estimate


@dataclass
class EncoderCounters:
    """Diagnostics counters."""

    accepted: int = 0
    non_finite: int = 0
    out_of_order: int = 0
    duplicate: int = 0
    repeated: int = 0
    malformed: int = 0


class EncoderAttitude:
    """Encoder samples in, attitude out.

    Parameters
    ----------
    platform : Platform
        Gives the encoders' zero offsets (``sensors.encoder.zero_offset``), taken off every sample.
    """

    def __init__(self, platform: Platform):
        self.calibration = SensorCalibration.of(platform)
        self.joint = GimbalJoint()
        self.counters = EncoderCounters()
        self._last: tuple[float, np.ndarray] | None = None     # stamp and angles of the last sample
        self._answers = LastAnswer()      # a repeated sample gets the previous estimate (lock-step)

    def update(self, stamp: float, alpha: float, beta: float) -> Estimate | None:
        """Process one sample (rad, stamp in s); None when rejected (non-finite, out of order, duplicate).

        A repeat of the previous sample (same stamp and angles: the lock-step plant's re-offer of
        set 0) returns the previous estimate, counted apart, so a node downstream that missed it
        gets it.
        """
        if not (math.isfinite(stamp) and math.isfinite(alpha) and math.isfinite(beta)):
            self.counters.non_finite += 1
            return None
        previous = self._answers.repeat((stamp, alpha, beta))
        if previous is not None:
            self.counters.repeated += 1
            return previous
        q = self.calibration.encoder_angles((alpha, beta))
        omega = np.zeros(3)
        if self._last is not None:
            t0, q0 = self._last
            if stamp <= t0:
                if stamp == t0:
                    self.counters.duplicate += 1
                else:
                    self.counters.out_of_order += 1
                return None
            omega = self.joint.angular_velocity_jacobian(q) @ ((q - q0) / (stamp - t0))   # eq. 3.5
        self.counters.accepted += 1
        est = make_estimate(stamp, self.joint.rotation(q), q, omega, np.full(3, np.nan),
                            Attitude.STATUS_CALIBRATED)
        self._last = (stamp, q)
        return self._answers.keep((stamp, alpha, beta), est)
