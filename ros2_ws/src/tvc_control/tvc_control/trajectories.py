"""Desired attitude trajectories of the thesis's experiments (sec. 6.1, 6.4, 6.5).

Every trajectory is a function of the time ``t`` (s) since the trajectory
started and returns the setpoint ``(theta, phi, theta_rate, phi_rate)`` in
the (theta, phi) coordinates of fig. 6.1 (theta: tilt of the table axis from
the vertical; phi: azimuth of the tilt from -y towards +x).  All of them start
with ``rest_duration`` seconds at the vertical (the estimator's calibration
window, sec. 5.4), then:

``hold``
    stay at the vertical (the safe setpoint);
``step``
    jump to ``(amplitude, azimuth)`` and hold (step response, fig. 5.4);
``two_point``
    ``theta = amplitude``, phi alternating between ``azimuth`` and
    ``azimuth + 90 deg`` every ``period / 2`` (sec. 6.1.1: 15 deg, every 1 s);
``circle``
    ``theta = amplitude``, ``phi = azimuth + angular_rate * tau`` over one lap
    per cycle, then hold (sec. 6.1.3: 10 deg, pi rad/s);
``tricuspoid``
    the table centre's xy projection traces a tricuspoid (deltoid)
    ``x = r (2 cos s + cos 2s) / 3``, ``y = r (2 sin s - sin 2s) / 3``,
    ``s = 2 pi tau / period`` (sec. 6.1.2), with ``r = h sin(amplitude)`` so
    the largest tilt (at the three cusps) is ``amplitude``; ``h`` is the
    table-centre height ``|O C|``.

``tau = t - rest_duration`` is the motion time.  After ``cycles`` cycles
(``cycles = 0``: forever) the trajectory holds its final point with zero rates.

:class:`Reachability` then clips or rejects a setpoint whose actuator lengths
fall outside the stroke (:meth:`tvc_model.kinematics.PlatformKinematics.within_stroke`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from tvc_model.kinematics import PlatformKinematics

KINDS = ('hold', 'step', 'two_point', 'circle', 'tricuspoid')
REACH_MODES = ('clip', 'reject')


@dataclass(frozen=True)
class Setpoint:
    """One desired attitude.

    Attributes
    ----------
    theta, phi : float
        Tilt and azimuth of fig. 6.1, rad.
    theta_rate, phi_rate : float
        Their time derivatives (feedforward), rad/s.
    clipped : bool
        True when :class:`Reachability` reduced theta to the reachable set.
    """

    theta: float
    phi: float
    theta_rate: float = 0.0
    phi_rate: float = 0.0
    clipped: bool = False


@dataclass(frozen=True)
class TrajectorySpec:
    """Parameters of a trajectory (defaults: the circle of sec. 6.1.3).

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    amplitude : float
        Tilt theta of step, two_point and circle; largest tilt of the tricuspoid, rad.
    angular_rate : float
        phi rate of the circle (sign = direction), rad/s.
    period : float
        Full cycle of two_point (both points) and of the tricuspoid, s.
    rest_duration : float
        Time at the vertical before the motion starts, s.
    cycles : int
        Number of cycles (circle laps, two-point alternations, tricuspoid
        loops) before holding the final point; 0 repeats forever.
    azimuth : float
        phi of the first point (circle, step, two_point) or rotation of the
        tricuspoid about the vertical, rad.
    """

    kind: str = 'circle'
    amplitude: float = math.radians(10.0)
    angular_rate: float = math.pi
    period: float = 2.0
    rest_duration: float = 2.0
    cycles: int = 1
    azimuth: float = 0.0

    def errors(self) -> list[str]:
        """Human-readable problems with these parameters (empty when valid)."""
        out = []
        if self.kind not in KINDS:
            out.append(f'trajectory {self.kind!r} unknown; expected one of {list(KINDS)}')
        for name in ('amplitude', 'angular_rate', 'period', 'rest_duration', 'azimuth'):
            if not math.isfinite(getattr(self, name)):
                out.append(f'{name} must be finite, got {getattr(self, name)}')
        if not 0.0 <= self.amplitude < math.pi / 2:
            out.append(f'amplitude must be in [0, pi/2) rad, got {self.amplitude}')
        if self.kind == 'circle' and self.angular_rate == 0.0:
            out.append('angular_rate must be non-zero for the circle')
        if not self.period > 0.0:
            out.append(f'period must be > 0 s, got {self.period}')
        if not self.rest_duration >= 0.0:
            out.append(f'rest_duration must be >= 0 s, got {self.rest_duration}')
        if not (isinstance(self.cycles, int) and self.cycles >= 0):
            out.append(f'cycles must be an integer >= 0 (0 = forever), got {self.cycles!r}')
        return out


class Trajectory:
    """A trajectory of :data:`KINDS` as a function of time.

    Parameters
    ----------
    spec : TrajectorySpec
        Validated on construction.
    table_centre_height : float
        ``|O C|`` (``platform.geometry.table_centre_height``), m; used by the
        tricuspoid to turn the table-centre point into (theta, phi).

    Raises
    ------
    ValueError
        When ``spec`` is invalid; the message lists every problem.
    """

    def __init__(self, spec: TrajectorySpec, table_centre_height: float):
        problems = spec.errors()
        if not table_centre_height > 0.0:
            problems.append(f'table_centre_height must be > 0 m, got {table_centre_height}')
        if problems:
            raise ValueError('; '.join(problems))
        self.spec = spec
        self._h = table_centre_height
        self._motion = getattr(self, '_' + spec.kind)

    @property
    def cycle_duration(self) -> float:
        """Duration of one cycle of the motion, s (inf for hold and step)."""
        s = self.spec
        if s.kind == 'circle':
            return 2.0 * math.pi / abs(s.angular_rate)
        if s.kind in ('two_point', 'tricuspoid'):
            return s.period
        return math.inf

    @property
    def motion_duration(self) -> float:
        """Time from the end of the rest to the final hold, s (inf when it never ends)."""
        return self.cycle_duration * self.spec.cycles if self.spec.cycles else math.inf

    def __call__(self, t: float) -> Setpoint:
        """Setpoint at ``t`` seconds after the start (rest included)."""
        tau = t - self.spec.rest_duration
        if tau < 0.0:
            first = self._motion(0.0)
            return Setpoint(0.0, first.phi)   # at the vertical, phi of the first point
        end = self.motion_duration
        if tau >= end:
            last = self._motion(end, final=True)
            return Setpoint(last.theta, last.phi)
        return self._motion(tau)

    def _hold(self, tau: float, final: bool = False) -> Setpoint:
        return Setpoint(0.0, self.spec.azimuth)

    def _step(self, tau: float, final: bool = False) -> Setpoint:
        return Setpoint(self.spec.amplitude, self.spec.azimuth)

    def _two_point(self, tau: float, final: bool = False) -> Setpoint:
        # sec. 6.1.1: phi is a square wave between azimuth and azimuth + 90 deg.
        half = self.spec.period / 2.0
        second = final or math.floor(tau / half) % 2 == 1   # a cycle ends on the second point
        return Setpoint(self.spec.amplitude, self.spec.azimuth + (math.pi / 2 if second else 0.0))

    def _circle(self, tau: float, final: bool = False) -> Setpoint:
        # sec. 6.1.3: theta constant, phi_dot constant.
        s = self.spec
        return Setpoint(s.amplitude, s.azimuth + s.angular_rate * tau, 0.0, s.angular_rate)

    def _tricuspoid(self, tau: float, final: bool = False) -> Setpoint:
        # sec. 6.1.2: deltoid of the table centre C = h * axis, axis of fig. 6.1, so
        # x = h sin(theta) sin(phi), y = -h sin(theta) cos(phi).
        s = self.spec
        r = self._h * math.sin(s.amplitude)
        w = 2.0 * math.pi / s.period
        a = w * tau
        x = r * (2.0 * math.cos(a) + math.cos(2.0 * a)) / 3.0
        y = r * (2.0 * math.sin(a) - math.sin(2.0 * a)) / 3.0
        rho2 = x * x + y * y                     # >= (r/3)^2: the deltoid avoids the centre
        if rho2 == 0.0:                          # amplitude 0: the curve is the vertical
            return Setpoint(0.0, s.azimuth)
        xd = r * w * (-2.0 * math.sin(a) - 2.0 * math.sin(2.0 * a)) / 3.0
        yd = r * w * (2.0 * math.cos(a) - 2.0 * math.cos(2.0 * a)) / 3.0
        rho = math.sqrt(rho2)
        theta = math.asin(rho / self._h)          # rho = h sin(theta)
        phi = math.atan2(x, -y) + s.azimuth
        theta_rate = (x * xd + y * yd) / (rho * self._h * math.cos(theta))
        phi_rate = (x * yd - y * xd) / rho2
        if final:
            theta_rate = phi_rate = 0.0
        return Setpoint(theta, phi, theta_rate, phi_rate)


class Reachability:
    """Keeps setpoints inside the actuators' stroke.

    Parameters
    ----------
    kinematics : PlatformKinematics
        Platform and joint the setpoint is for.
    mode : str
        ``clip``: reduce theta along the same azimuth to the largest reachable
        tilt (:meth:`PlatformKinematics.clip_to_stroke`), mark the setpoint
        ``clipped`` and zero ``theta_rate`` (the rate of the unclipped request
        does not apply on the boundary); ``reject``: drop it.
    margin : float
        Distance kept from each stroke end, m.
    """

    def __init__(self, kinematics: PlatformKinematics, mode: str = 'clip', margin: float = 0.0):
        if mode not in REACH_MODES:
            raise ValueError(f'out_of_reach {mode!r} unknown; expected one of {list(REACH_MODES)}')
        stroke = float(kinematics.max_length[0] - kinematics.min_length[0])
        if not (math.isfinite(margin) and 0.0 <= margin < stroke / 2):
            raise ValueError(f'stroke margin must be in [0, {stroke / 2}) m, got {margin}')
        self.kinematics = kinematics
        self.mode = mode
        self.margin = margin

    def apply(self, sp: Setpoint) -> tuple[Setpoint | None, str]:
        """The setpoint to publish (None when rejected) and why it was changed ('' when not)."""
        k = self.kinematics
        lengths = k.lengths_for(sp.theta, sp.phi)
        if k.within_stroke(lengths, self.margin):
            return sp, ''
        why = (f'setpoint theta={math.degrees(sp.theta):.2f} deg phi={math.degrees(sp.phi):.2f} deg '
               f'needs actuator lengths {lengths[0] * 1e3:.1f}, {lengths[1] * 1e3:.1f} mm outside '
               f'[{(k.min_length[0] + self.margin) * 1e3:.1f}, {(k.max_length[0] - self.margin) * 1e3:.1f}] mm')
        if self.mode == 'reject':
            return None, why + ': rejected'
        theta = k.clip_to_stroke(sp.theta, sp.phi, self.margin)
        return replace(sp, theta=theta, theta_rate=0.0, clipped=True), \
            why + f': clipped to theta={math.degrees(theta):.2f} deg'
