"""Power unit and supply line (sec. 4.3, 7.1, app. B).

The thesis keeps the supply at a constant 15 bar (sec. 4.3) and leaves the
pipeline losses out "because of convergence difficulties" (sec. 7.1).  This
module is the lumped model that replaces the constant:

* **Pumps** (Eaton V10-1P3, each on an AC motor): delivery
  ``Q_p = N (D n / (2 pi) - G_leak p_n)`` with the motor speed
  ``n = n_s (1 - s_r T / T_r)`` falling linearly with the load torque
  ``T = D p_n / (2 pi)`` (the induction motor's slip), so
  ``Q_p = Q_0 - G_p p_n`` is linear in the pump pressure ``p_n``.
* **Relief valves** (CT-06-B-50): ``Q_r = G_r max(0, p_n - p_c)``, a cracking
  pressure and a linear override characteristic.
* **Supply line**: a laminar resistance ``R`` from the pump node to the
  valves (``Q_l = (p_n - p_s) / R``, "proportional to the actuator speed",
  sec. 4.3) and the line's oil volume at the valves, a compliance
  ``C = V_line / beta``:

  ``C dp_s/dt = Q_l(p_s) - Q_draw``                              (1)

  where ``Q_draw`` is what both valves take from the supply port (negative
  when a chamber pushes oil back into it).

The pump node has no volume, so ``p_n`` is algebraic: ``Q_0 - G_p p_n -
Q_r(p_n) = (p_n - p_s) / R`` is piecewise linear and has the closed-form root
of :meth:`SupplyUnit.pump_pressure`.  The only state is ``p_s``; the line
resistance is then no longer in an algebraic loop with the valve orifices
(which is what made the thesis's solver fail): the plant integrates (1)
implicitly each step (:mod:`tvc_sim.plant_model`).

What bounds the chamber pressures while the spool is open: oil a chamber
pushes back through the valve's supply-side orifice raises ``p_s`` until the
relief valves open, so ``p_s`` stays near the relief's override curve and a
chamber exceeds it only by the drop across the metering orifice that carries
its flow.  While the spool crosses its null, with both orifices nearly shut,
the seals' leakage above their rating bounds it (:mod:`tvc_model.seal_leakage`).
"""

from __future__ import annotations

import math

from .params import Platform


class SupplyUnit:
    """Pumps, relief valves and supply line of the power unit.

    Parameters
    ----------
    platform : Platform
        Uses the ``supply`` and ``hydraulics`` sections.
    """

    def __init__(self, platform: Platform):
        s = platform.supply
        self.parameters = s
        d = s.pump_displacement / (2.0 * math.pi)                    # m^3/rad
        self.q0 = s.pumps * d * s.motor_synchronous_speed             # Q_0, m^3/s
        # dn/dp = -n_s s_r / T_r * D / (2 pi): slip linear in the torque D p / (2 pi)
        self.g_pump = s.pumps * (d * d * s.motor_synchronous_speed * s.motor_rated_slip
                                 / s.motor_rated_torque + s.pump_leakage)
        self.p_crack = s.relief_cracking_pressure
        self.g_relief = s.relief_conductance
        self.r_line = s.line_resistance
        self.compliance = s.line_volume / platform.hydraulics.bulk_modulus   # C, m^3/Pa

    def pump_flow(self, p_n: float) -> float:
        """Delivery of all pumps at the pump pressure ``p_n`` (Pa gauge), m^3/s."""
        return self.q0 - self.g_pump * p_n

    def relief_flow(self, p_n: float) -> float:
        """Flow through the relief valves at ``p_n`` (Pa gauge), m^3/s (their override curve)."""
        return self.g_relief * max(0.0, p_n - self.p_crack)

    def relief_pressure(self, flow: float) -> float:
        """Pressure at which the relief valves pass ``flow`` (m^3/s, > 0), Pa: the override curve."""
        return self.p_crack + flow / self.g_relief

    def pump_pressure(self, p_s: float) -> tuple[float, float]:
        """Pump-node pressure for the valve-side supply pressure ``p_s`` and its slope.

        Root of ``Q_0 - G_p p_n - Q_r(p_n) = (p_n - p_s) / R`` (closed form: the
        left side is piecewise linear; with ``R = 0`` the node is the valve side).

        Returns
        -------
        p_n : float
            Pa gauge.
        dpn_dps : float
            ``dp_n / dp_s``.
        """
        if self.r_line <= 0.0:
            return p_s, 1.0
        g_l = 1.0 / self.r_line
        p_n = (self.q0 + g_l * p_s) / (self.g_pump + g_l)
        if p_n <= self.p_crack:
            return p_n, g_l / (self.g_pump + g_l)
        den = self.g_pump + self.g_relief + g_l
        return (self.q0 + self.g_relief * self.p_crack + g_l * p_s) / den, g_l / den

    def inflow(self, p_s: float) -> tuple[float, float]:
        """Flow the line delivers to the valves at ``p_s`` (Pa gauge) and ``dQ/dp_s``.

        Returns
        -------
        q : float
            m^3/s.
        dq_dps : float
            m^3/(s Pa), negative.
        """
        if self.r_line <= 0.0:
            # no line: the valve side is the pump node
            q = self.pump_flow(p_s) - self.relief_flow(p_s)
            return q, -self.g_pump - (self.g_relief if p_s > self.p_crack else 0.0)
        p_n, dpn = self.pump_pressure(p_s)
        return (p_n - p_s) / self.r_line, (dpn - 1.0) / self.r_line

    def steady_pressure(self, draw: float) -> float:
        """Valve-side supply pressure at which the line delivers ``draw`` (m^3/s), Pa.

        The steady state of eq. (1): ``Q_l(p_s) = Q_draw`` (closed form; the
        inflow is piecewise linear and falls with ``p_s``).  Below zero the
        pumps cannot deliver ``draw`` at any positive pressure and the result
        is negative.
        """
        # relief open: Q_0 - G_p p_n - G_r (p_n - p_c) = draw, p_s = p_n - R draw
        p_n = (self.q0 + self.g_relief * self.p_crack - draw) / (self.g_pump + self.g_relief)
        if p_n <= self.p_crack:
            p_n = (self.q0 - draw) / self.g_pump
        return p_n - self.r_line * draw

    def delivery_limit(self) -> float:
        """Largest steady draw at a non-negative supply pressure, m^3/s (all pumps, relief shut)."""
        return self.q0 / (1.0 + self.g_pump * self.r_line)
