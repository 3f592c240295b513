"""PDHV valve, single-rod cylinder and actuator friction (ch. 4).

Valve (sec. 4.2, fig. 4.3): four variable orifices between the connections
1 (supply, ``p_S``), 2 (chamber B), 3 (tank, ``p_T``) and 4 (chamber A), each
obeying eq. 4.2, ``Q_ij = Cd A_ij sqrt(2 |p_i - p_j| / rho) sign(p_i - p_j)``,
with ``Cd = 0.35`` (eq. 4.7).  Positive ``theta_V`` extends the actuator: it
opens 1 -> 4 (supply to A) and 2 -> 3 (B to tank) and closes 1 -> 2 and 4 -> 3;
by the valve's symmetry ``A14 = A23`` and ``A12 = A43`` (sec. 4.2).

Orifice-area curve (fig. 4.5 is not in the text; built from the geometry):

* Each metering edge is a straight land edge of the 32 mm rotary spool that
  sweeps across a circular port hole of diameter ``d = 9.5 mm``.  The edge
  travels the arc ``s = R theta`` (``R = 16 mm``, the spool radius), so the
  uncovered port is a circular segment of height ``h = s``:
  ``A_seg(h) = r^2 acos((r - h)/r) - (r - h) sqrt(2 r h - h^2)``, ``r = d/2``,
  zero for ``h <= 0`` and ``pi r^2`` for ``h >= d``.  Over the +-14.4 deg stroke
  the edge travels at most 4.0 mm, less than half the port.
* Underlap: at the geometric centre every metering edge already uncovers its
  port by the arc angle ``u = hydraulics.underlap`` (an underlapped,
  symmetric, closed-centre valve, sec. 4 intro), so the opening edge sees
  ``h = R (u + theta_g)`` and the closing one ``h = R (u - theta_g)`` with
  ``theta_g = theta_V + valve.null_offset`` the angle from the geometric centre.
* Metered fraction: the area is ``f A_seg`` with ``f = hydraulics.port_area_factor``
  = 0.2.  The full segment passes 0.51 m/s (24 l/min) at full stroke and no
  load; with it the thesis's decentralized P loop (kp = 1e5 per m, 0.072 deg
  per unit, 50 Hz, sec. 5.2) chatters between the valve limits even with no
  load, while the thesis reports it stable.  The thesis's Cd = 0.35 was fitted
  with its own area curve (fig. 4.5, not in the text); ``f`` and ``Cd`` only
  appear as a product.  The supply does not fix ``f``: the two vane pumps
  (app. B, 2 x 11.2 l/min, :mod:`tvc_model.supply`) would feed both actuators
  at full stroke with f = 0.4 as well as with 0.2 (2 x 5.5 l/min).  A sweep of
  f in the offline loop of tvc_bringup/bench/bench_bringup_control_circle.py (P,
  kp = 1e5, encoders, stepper planner, load 1, second lap of the 10 deg
  circle) gave the maximum tracking error 3.1 / 1.0 / 0.88 / 0.83 / 1.1 / 2.4 deg
  for f = 0.1 / 0.15 / 0.2 / 0.25 / 0.3 / 0.4 (saturated periods 100 / 5 / 0 /
  0 / 7 / 57): 0.2 sits in the stable band; the thesis's PI gain and its
  step without overshoot point lower, to about 0.15
  (tvc_bringup/bench/bench_bringup_findings_model.py).  It is the first
  parameter ``tvc_bringup identify`` fits on a rig.
* Leakage: every orifice has the constant area ``hydraulics.leakage_area``
  added (the radial clearance between spool and bore around the port rim), so
  no area is ever zero (sec. 4.2).  0.091 mm^2 equals a 3 um clearance along
  the 30 mm rim of a 9.5 mm port; the centre leakage is 0.17 l/min per valve.

Why those numbers.  Zero no-load speed needs ``p_A A_e = p_B A_c`` with no
flow into either chamber, i.e. ``(A14 / A43)^2 = A_c / A_e`` (eq. 4.2-4.6 at
``v = 0``): the single rod makes the null sit at a negative ``theta_g``
(sec. 4.2).  With ``s = d ln A / d theta`` at the centre, that null is
``theta_g ~ -ln(A_e / A_c) / (4 s)``, so the thesis's -0.08 deg fixes
``s ~ 27 /rad``.  A pure segment (no leakage) gives ``s = 1.5 / u``, i.e. an
underlap of 3.2 deg, whose 5.5 mm chord at the centre makes the flow gain
around the null large.  The other branch is a small underlap with leakage:
one micro-step (0.072 deg = 20 um of edge travel, chord 0.87 mm), and then
the leakage above puts the null at -0.0800 deg (:meth:`ValveHydraulics.null_flow_angle`
reports what the curve gives; the leakage scales with ``f`` to keep it).
No-load speeds: 2.4 mm/s at 1 deg, 16 mm/s at 3.6 deg, 43 mm/s at 7.2 deg,
0.11 m/s at 14.4 deg.

Pressures are gauge; the tank is at ``hydraulics.tank_pressure`` (0); the
supply pressure is an argument (``hydraulics.supply_pressure``, the thesis's
constant 15 bar, when omitted; the plant's pump supply, :mod:`tvc_model.supply`,
passes its own).  No chamber pressure goes below the oil's
vapour pressure (absolute), ``p_vap = vapour_pressure - atmospheric_pressure``
gauge: a chamber that would need less cavitates and is held there (the flow
is then the one the orifices pass at ``p_vap``; the volume difference is
vapour, not tracked).

Cylinder (app. B): bore 32 mm, rod 12 mm, stroke 100 mm; chamber A on the cap
side (area ``A_e``), B on the rod side (``A_c``); ``Q_a = A_e l_dot`` and
``Q_b = A_c l_dot`` (eq. 4.5-4.6) in the incompressible model.

Friction (sec. 4.1, fig. 4.4 not in the text): a Stribeck curve of the speed
only, :func:`friction_force`.  The parameters (platform.yaml ``friction``) are
chosen for a 32 mm cylinder with hydraulic seals at 15 bar: kinetic (Coulomb)
40 N and break-away 60 N (3-5 % of the 1.2 kN the supply gives on A_e),
Stribeck speed 5 mm/s, viscous 400 N s/m (another 40 N at 0.1 m/s, the speed
of the circle trajectory), and a tanh of width 1 mm/s instead of the sign at
zero speed so that the force is continuous.  A narrower tanh (0.2 mm/s) made
the 2 ms integration of the circle depend on the step by 0.017 deg (sticking
phases resolved differently); 1 mm/s is 2 % of the circle's peak speed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .params import Friction, Platform
from .seal_leakage import SealLeakage


def friction_force(speed, friction: Friction):
    """Stribeck friction of one actuator (sec. 4.1).

    ``F_f = (F_C + (F_S - F_C) exp(-(v / v_S)^2)) tanh(v / v_delta) + b v``.

    Parameters
    ----------
    speed : float or ndarray
        Actuator speed ``l_dot``, m/s.
    friction : Friction
        Curve parameters.

    Returns
    -------
    float or ndarray
        Friction force opposing the motion (same sign as ``speed``), N.
    """
    v = np.asarray(speed, dtype=float)
    f = friction
    out = ((f.coulomb + (f.static - f.coulomb) * np.exp(-(v / f.stribeck_velocity) ** 2))
           * np.tanh(v / f.smoothing_velocity) + f.viscous * v)
    return float(out) if out.ndim == 0 else out


class StribeckFriction:
    """Scalar, fast form of :func:`friction_force` with its slope (for the integrator).

    Parameters
    ----------
    friction : Friction
        Curve parameters.
    """

    def __init__(self, friction: Friction):
        self.fc = friction.coulomb
        self.dfs = friction.static - friction.coulomb
        self.inv_vs = 1.0 / friction.stribeck_velocity
        self.inv_vd = 1.0 / friction.smoothing_velocity
        self.b = friction.viscous

    def force_and_slope(self, v: float) -> tuple[float, float]:
        """Friction force (N) and ``dF_f/dv`` (N s/m) at speed ``v`` (m/s)."""
        x = v * self.inv_vs
        e = math.exp(-x * x)
        mag = self.fc + self.dfs * e
        th = math.tanh(v * self.inv_vd)
        dmag = -2.0 * x * self.inv_vs * self.dfs * e
        return (mag * th + self.b * v,
                dmag * th + mag * (1.0 - th * th) * self.inv_vd + self.b)


def _segment_area(h: float, r: float) -> float:
    """Area of a circle of radius ``r`` uncovered up to the height ``h`` (circular segment), m^2."""
    if h <= 0.0:
        return 0.0
    if h >= 2.0 * r:
        return math.pi * r * r
    c = r - h
    return r * r * math.acos(c / r) - c * math.sqrt(h * (2.0 * r - h))


def _chamber_pressure(a_in: float, a_out: float, c: float, p_hi: float,
                      p_lo: float) -> tuple[float, float]:
    """Pressure of a chamber fed through ``a_in`` from ``p_hi`` and drained through ``a_out`` to ``p_lo``.

    Solves eq. 4.2-4.3 ``a_in s(p_hi - p) - a_out s(p - p_lo) = c`` with
    ``s(x) = sign(x) sqrt|x|`` and ``c = Q / (Cd sqrt(2/rho))`` in closed
    form (the left side falls monotonically in ``p``, so the root is unique;
    three branches for ``p`` below ``p_lo``, between, and above ``p_hi``).

    Returns
    -------
    p : float
        Chamber pressure, Pa.
    dp_dc : float
        ``dp/dc`` (negative), Pa / (m^2 sqrt(Pa)).
    """
    big_p = p_hi - p_lo
    sq = math.sqrt(big_p)
    if c > a_in * sq:
        # p < p_lo: x = sqrt(p_lo - p), y = sqrt(p_hi - p), a_in y + a_out x = c, y^2 - x^2 = P
        x = (c * c - big_p * a_in * a_in) / (
            c * a_out + a_in * math.sqrt(c * c + big_p * (a_out * a_out - a_in * a_in)))
        y = math.sqrt(big_p + x * x)
        p = p_lo - x * x
        dp_dc = -2.0 * x * y / (a_in * x + a_out * y) if x > 0.0 else -2.0 * sq / a_in
        return p, dp_dc
    if c < -a_out * sq:
        # p > p_hi: x = sqrt(p - p_lo), y = sqrt(p - p_hi), a_in y + a_out x = -c, x^2 - y^2 = P
        d = -c
        y = (d * d - big_p * a_out * a_out) / (
            d * a_in + a_out * math.sqrt(d * d + big_p * (a_in * a_in - a_out * a_out)))
        x = math.sqrt(big_p + y * y)
        p = p_hi + y * y
        dp_dc = -2.0 * x * y / (a_in * x + a_out * y) if y > 0.0 else -2.0 * sq / a_out
        return p, dp_dc
    # p_lo <= p <= p_hi: x = sqrt(p - p_lo), y = sqrt(p_hi - p), a_in y - a_out x = c, x^2 + y^2 = P
    s = a_in * a_in + a_out * a_out
    x = (a_in * math.sqrt(max(big_p * s - c * c, 0.0)) - c * a_out) / s
    x = min(max(x, 0.0), sq)
    y = math.sqrt(max(big_p - x * x, 0.0))
    p = p_lo + x * x
    den = a_in * x + a_out * y
    dp_dc = -2.0 * x * y / den if den > 0.0 else 0.0
    return p, dp_dc


class ValveHydraulics:
    """PDHV + single-rod cylinder of one actuator (eq. 4.1-4.7).

    Parameters
    ----------
    platform : Platform
        Uses the ``hydraulics``, ``actuator``, ``valve`` and ``friction`` sections.
    """

    def __init__(self, platform: Platform):
        h = platform.hydraulics
        self.hydraulics = h
        self.friction = platform.friction
        self.stribeck = StribeckFriction(platform.friction)
        self.null_offset = platform.valve.null_offset
        self.stroke = platform.valve.stroke
        self.area_a = platform.actuator.area_cap      # A_e
        self.area_b = platform.actuator.area_rod      # A_c
        self.supply = h.supply_pressure
        self.tank = h.tank_pressure
        self.vapour = h.vapour_pressure - h.atmospheric_pressure   # gauge floor
        self.k = h.discharge_coefficient * math.sqrt(2.0 / h.oil_density)  # Q = k A s(dp)
        self._r_spool = 0.5 * h.spool_diameter
        self._r_port = 0.5 * h.port_diameter
        self._underlap_arc = self._r_spool * h.underlap
        self._factor = h.port_area_factor
        self._leak = h.leakage_area
        self._dp_t2 = h.transition_pressure ** 2
        self.seal = SealLeakage(platform)

    # -- orifice areas -------------------------------------------------------------------
    def areas(self, theta_v: float) -> tuple[float, float]:
        """Opening and closing orifice areas at one spool angle (scalar, fast).

        Returns
        -------
        a_open : float
            ``A14 = A23`` (supply -> A, B -> tank), m^2.
        a_close : float
            ``A12 = A43`` (supply -> B, A -> tank), m^2.
        """
        arc = self._r_spool * (theta_v + self.null_offset)
        return (self._factor * _segment_area(self._underlap_arc + arc, self._r_port) + self._leak,
                self._factor * _segment_area(self._underlap_arc - arc, self._r_port) + self._leak)

    def orifice_areas(self, theta_v):
        """Orifice areas ``(A14, A43, A12, A23)`` at spool angle ``theta_v`` (eq. 4.2 naming), m^2.

        Parameters
        ----------
        theta_v : float or ndarray
            Spool angle from the valve null, rad.
        """
        th = np.asarray(theta_v, dtype=float)
        pairs = np.array([self.areas(float(t)) for t in th.ravel()]).reshape(th.shape + (2,))
        a_open, a_close = pairs[..., 0], pairs[..., 1]
        if th.ndim == 0:
            a_open, a_close = float(a_open), float(a_close)
        return a_open, a_close, a_close, a_open

    # -- flows and pressures ---------------------------------------------------------------
    def chamber_flows(self, theta_v: float, p_a: float, p_b: float) -> tuple[float, float]:
        """Flow into chamber A and out of chamber B (eq. 4.2-4.3), m^3/s.

        Parameters
        ----------
        theta_v : float
            Spool angle from the null, rad.
        p_a, p_b : float
            Chamber pressures, Pa gauge.
        """
        a_open, a_close = self.areas(theta_v)
        ps, pt = self.supply, self.tank

        def q(a: float, dp: float) -> float:
            return self.k * a * math.copysign(math.sqrt(abs(dp)), dp)   # eq. 4.2

        q_a = q(a_open, ps - p_a) - q(a_close, p_a - pt)     # Q_a = Q14 - Q43
        q_b = q(a_open, p_b - pt) - q(a_close, ps - p_b)     # Q_b = Q23 - Q12 (out of B)
        return q_a, q_b

    def supply_draw(self, a_open: float, a_close: float, p_s: float, p_a: float,
                    p_b: float) -> tuple[float, float]:
        """Flow one valve takes from the supply port, ``Q14 + Q12``, and its slope in ``p_s``.

        With the laminar-regularized orifice law (:meth:`regularized_flow`);
        negative when a chamber above ``p_s`` pushes oil back into the supply.

        Returns
        -------
        q : float
            m^3/s.
        dq_dps : float
            m^3/(s Pa) at fixed chamber pressures.
        """
        q1, s1 = self.regularized_flow(a_open, p_s - p_a)
        q2, s2 = self.regularized_flow(a_close, p_s - p_b)
        return q1 + q2, s1 + s2

    def regularized_flow(self, area: float, dp: float) -> tuple[float, float]:
        """Orifice flow of the compressible model and its slope ``dQ/d(dp)``.

        ``Q = Cd A sqrt(2/rho) dp / (dp^2 + dp_t^2)^(1/4)``: eq. 4.2 above the
        transition pressure ``dp_t``, laminar (linear) below it, so the slope
        is finite at ``dp = 0``.

        Returns
        -------
        q : float
            m^3/s from the high to the low side of ``dp``.
        slope : float
            m^3/(s Pa).
        """
        s = dp * dp + self._dp_t2
        r = s ** -0.25
        ka = self.k * area
        return ka * dp * r, ka * r * (0.5 * dp * dp + self._dp_t2) / s

    def pressures_and_slopes(self, a_open: float, a_close: float, speed: float,
                             supply: float | None = None) -> tuple[float, float, float, float]:
        """Incompressible chamber pressures and their speed derivatives (fast path).

        ``supply`` is the supply pressure (Pa gauge), ``hydraulics.supply_pressure``
        when None.

        Returns
        -------
        p_a, p_b : float
            Pa gauge, floored at the vapour pressure.
        dpa_dv, dpb_dv : float
            Pa s/m (zero where the floor is active).
        """
        ps, pt = (self.supply if supply is None else supply), self.tank
        c_a, c_b = self.area_a * speed / self.k, -self.area_b * speed / self.k
        p_a, dpa = _chamber_pressure(a_open, a_close, c_a, ps, pt)
        # chamber B: fed by A12 from supply, drained by A23 to tank; inflow = -A_c v
        p_b, dpb = _chamber_pressure(a_close, a_open, c_b, ps, pt)
        # above the seals' rating, their leakage bounds the peak (tvc_model.seal_leakage)
        p_a, dpa = self.seal.bound(a_open, a_close, c_a, ps, pt, self.k, p_a, dpa)
        p_b, dpb = self.seal.bound(a_close, a_open, c_b, ps, pt, self.k, p_b, dpb)
        dpa *= self.area_a / self.k
        dpb *= -self.area_b / self.k
        if p_a < self.vapour:
            p_a, dpa = self.vapour, 0.0
        if p_b < self.vapour:
            p_b, dpb = self.vapour, 0.0
        return p_a, p_b, dpa, dpb

    def incompressible_pressures(self, theta_v: float, speed: float,
                                 supply: float | None = None) -> tuple[float, float]:
        """Chamber pressures at actuator speed ``speed`` with incompressible oil (eq. 4.3-4.6).

        Parameters
        ----------
        theta_v : float
            Spool angle from the null, rad.
        speed : float
            Actuator speed ``l_dot``, m/s.
        supply : float, optional
            Supply pressure, Pa gauge (``hydraulics.supply_pressure`` when None).

        Returns
        -------
        p_a, p_b : float
            Pa gauge (never below the vapour pressure).
        """
        p_a, p_b, _, _ = self.pressures_and_slopes(*self.areas(theta_v), speed, supply)
        return p_a, p_b

    def hydraulic_force(self, theta_v: float, speed: float) -> float:
        """Piston force ``p_A A_e - p_B A_c`` at ``speed`` (eq. 4.1 without friction), N."""
        p_a, p_b = self.incompressible_pressures(theta_v, speed)
        return p_a * self.area_a - p_b * self.area_b

    def net_force(self, theta_v: float, speed: float) -> float:
        """Rod force ``p_A A_e - p_B A_c - F_f`` (eq. 4.1), N."""
        return self.hydraulic_force(theta_v, speed) - friction_force(speed, self.friction)

    def _speed_bracket(self) -> float:
        """A speed no actuator reaches at 15 bar (the free-flow speed of the full port), m/s."""
        full = math.pi * self._r_port ** 2 + self._leak
        return 2.0 * self.k * full * math.sqrt(self.supply - self.tank + 1e5) / self.area_b

    def steady_speed(self, theta_v: float, external_force: float) -> float:
        """Speed at which hydraulic force minus friction equals ``external_force``, m/s.

        Parameters
        ----------
        theta_v : float
            Spool angle from the null, rad.
        external_force : float
            Load the rod must hold, N (positive resists extension).

        Returns
        -------
        float
            The speed, clipped to +-(free-flow speed of the full port at the
            supply pressure plus 1 bar), a bound no actuator reaches.
        """
        vmax = self._speed_bracket()

        def g(v: float) -> float:
            return self.net_force(theta_v, v) - external_force

        lo, hi = g(-vmax), g(vmax)
        if lo <= 0.0:
            return -vmax
        if hi >= 0.0:
            return vmax
        return brentq(g, -vmax, vmax, xtol=1e-12, rtol=1e-12)

    def spool_angle_for(self, speed: float, external_force: float) -> float:
        """Spool angle (from the null) giving ``speed`` against ``external_force``, rad.

        Inverse of :meth:`steady_speed` for feed-forward; clipped to the valve
        stroke when the speed cannot be reached.
        """
        def g(th: float) -> float:
            return self.net_force(th, speed) - external_force

        lo, hi = g(-self.stroke), g(self.stroke)
        if lo >= 0.0:
            return -self.stroke
        if hi <= 0.0:
            return self.stroke
        return brentq(g, -self.stroke, self.stroke, xtol=1e-12, rtol=1e-12)

    def null_flow_angle(self) -> float:
        """Spool angle of zero no-load speed, measured from the geometric centre, rad.

        The thesis identifies -0.08 deg (sec. 4.2); this is what the area curve gives.
        """
        th_v = brentq(lambda th: self.hydraulic_force(th, 0.0), -0.05, 0.05, xtol=1e-15)
        return th_v + self.null_offset
