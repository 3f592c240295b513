"""The plant's sensor set (the hardware-side topics and ``/clock``) as serialised messages.

The messages are :class:`tvc_runtime.hardware_messages.HardwareMessages`'
(frames, names, covariances: the serial bridge publishes the same), each
serialised once into a :class:`tvc_runtime.cdr_template.CdrTemplate`; a set's
numbers are written into those bytes, which the publishers send as they are.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

from tvc_runtime import hardware_messages as hw
from tvc_runtime.cdr_template import CdrTemplate

_STAMP = ('header.stamp.sec', 'header.stamp.nanosec')
_PAIR = ('[0]', '[1]')


class SetMessages:
    """Serialised ``/clock``, ``imu/<name>/data_raw``, ``gimbal/joint_states`` and ``actuators/state``.

    Parameters
    ----------
    accel_variance, gyro_variance : float
        Per-axis variance of one IMU sample, (m/s^2)^2 and (rad/s)^2 (the covariances).
    """

    def __init__(self, accel_variance: float, gyro_variance: float):
        msgs, zero = hw.HardwareMessages(accel_variance, gyro_variance), Time()
        self._clock = CdrTemplate(Clock(), ('clock.sec', 'clock.nanosec'))
        self._imu = {name: CdrTemplate(msgs.imu(name, zero, (0.0,) * 3, (0.0,) * 3),
                                       _STAMP + tuple(f'{v}.{c}' for v in ('angular_velocity', 'linear_acceleration')
                                                      for c in 'xyz'))
                     for name in hw.IMU_FRAMES}
        self._joints = CdrTemplate(msgs.joints(zero, (0.0, 0.0)), _STAMP + tuple(f'position{i}' for i in _PAIR))
        self._actuators = CdrTemplate(msgs.actuators(zero, (0.0, 0.0), (0.0, 0.0), 0.0, (0.0, 0.0)),
                                      _STAMP + tuple(f'{f}{i}' for f in ('pressure_a', 'pressure_b') for i in _PAIR)
                                      + ('supply_pressure',) + tuple(f'force{i}' for i in _PAIR))

    def clock(self, sec: int, nanosec: int) -> bytes:
        """``/clock`` at ``sec`` s + ``nanosec`` ns."""
        return self._clock(sec, nanosec)

    def imu(self, name: str, sec: int, nanosec: int, gyro, accel) -> bytes:
        """``imu/<name>/data_raw``: rates (3,) rad/s and specific force (3,) m/s^2 in S."""
        return self._imu[name](sec, nanosec, *gyro, *accel)

    def joints(self, sec: int, nanosec: int, angles) -> bytes:
        """``gimbal/joint_states``: the encoder angles (alpha, beta), rad."""
        return self._joints(sec, nanosec, *angles)

    def actuators(self, sec: int, nanosec: int, pressure_a, pressure_b, supply_pressure: float, force) -> bytes:
        """``actuators/state``: chamber and supply pressures (Pa gauge), load-cell forces (N); no spool encoder."""
        return self._actuators(sec, nanosec, *pressure_a, *pressure_b, supply_pressure, *force)
