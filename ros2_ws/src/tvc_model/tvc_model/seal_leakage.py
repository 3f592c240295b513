"""Seal leakage above the cylinders' rating: what bounds the chamber peaks on the rig (app. B).

The thesis's cylinders are pneumatic ones (Belton APBS032D-Z01) "with the
sealing changed to hydraulic application.  Hence, the pressure is limited to
30 bar" (app. B).  The peaks above that limit come from meter-out braking: a
valve reversal while the rod moves (the controller's output swinging from full
opening in one direction to the other on the 15 deg load-2 circle) passes the
spool through its null with the load still moving, and the chamber that the
load compresses has its outlet nearly closed for a few milliseconds.  Of what
could bound those peaks on the rig:

* a cross-port relief: the circuit of app. B (fig. B.1) has none, only the
  power unit's relief valves (CT-06-B-50);
* the pump's relief seen through the valve: it bounds a chamber once the spool
  connects it to the supply (the :mod:`tvc_model.supply` model already does
  so), but not while the spool crosses its null, which is when the peaks form;
* the actuators' end stops: the peaks form mid-stroke;
* the seals: a lip seal made for compressed air holds up to its rating and is
  lifted off its land above it, so the leakage past it rises steeply with the
  pressure in excess of the rating.

The seals are the only one of the four that acts at the null crossing, and
the only limit the thesis names, so they are the model: each chamber leaks,
above the rating ``actuator.max_pressure``, with the linear override
characteristic of a relief valve,

    ``Q_seal = G_seal max(0, p - p_seal)``,

to the drain (the rod seal's leakage leaves the cylinder; the piston seal's
goes to the other chamber, which during the braking is the one being filled
and cavitating, so sending it to the tank instead changes only how long that
chamber stays at the vapour pressure).  The conductance ``G_seal``
(``actuator.seal_leakage_conductance``) is chosen, not measured: the thesis
reports no seal failure and its transducers (0-250 psi, 17.2 bar) could not
see the peaks.  It is the value at which the largest braking flow of the
experiments (the annulus area times the 0.1 m/s rod speed of the 15 deg
load-2 circle, 6.9e-5 m^3/s) passes 5 bar above the rating: a momentary
leak of about a millilitre per reversal.  ``0`` turns the bound off (the
thesis's model).
"""

from __future__ import annotations

import math

from .params import Platform


class SealLeakage:
    """Leakage of a chamber's seals above their rating (the override curve above).

    Parameters
    ----------
    platform : Platform
        Uses ``actuator.max_pressure`` and ``actuator.seal_leakage_conductance``.
    """

    def __init__(self, platform: Platform):
        self.onset = platform.actuator.max_pressure                 # p_seal, Pa gauge
        self.conductance = platform.actuator.seal_leakage_conductance   # G_seal, m^3/(s Pa)

    def flow(self, p: float) -> tuple[float, float]:
        """Leakage out of a chamber at ``p`` (Pa gauge) and its slope, m^3/s and m^3/(s Pa)."""
        if p <= self.onset or self.conductance <= 0.0:
            return 0.0, 0.0
        return self.conductance * (p - self.onset), self.conductance

    def pressure_for(self, flow: float) -> float:
        """Chamber pressure at which the seals pass ``flow`` (m^3/s, > 0), Pa: the override curve."""
        return self.onset + flow / self.conductance

    def bound(self, a_in: float, a_out: float, c: float, p_hi: float, p_lo: float, k: float,
              p: float, dp_dc: float) -> tuple[float, float]:
        """The incompressible chamber pressure with the seals' leakage, from the one without.

        Solves ``a_in s(p_hi - x) - a_out s(x - p_lo) - Q_seal(x) / k = c`` (eq.
        4.2-4.3 with the leak; ``s(x) = sign(x) sqrt|x|``, ``k = Cd sqrt(2/rho)``)
        when the root without the leak, ``p``, lies above the onset: the left
        side falls monotonically in ``x`` and is positive at the onset and
        negative at ``p``, so the root is bracketed there (Newton safeguarded
        by bisection).

        Returns
        -------
        p : float
            Pa gauge.
        dp_dc : float
            ``dp/dc`` (negative), as :func:`tvc_model.hydraulics._chamber_pressure` gives.
        """
        if p <= self.onset or self.conductance <= 0.0:
            return p, dp_dc
        g_k = self.conductance / k

        def residual(x: float) -> tuple[float, float]:
            hi, lo = p_hi - x, x - p_lo
            r = (a_in * math.copysign(math.sqrt(abs(hi)), hi) - a_out * math.copysign(math.sqrt(abs(lo)), lo)
                 - g_k * (x - self.onset) - c)
            dr = -0.5 * a_in / math.sqrt(max(abs(hi), 1e-300)) - 0.5 * a_out / math.sqrt(max(abs(lo), 1e-300)) - g_k
            return r, dr

        lo, hi = self.onset, p
        x = 0.5 * (lo + hi)
        for _ in range(100):
            r, dr = residual(x)
            if r > 0.0:
                lo = x
            else:
                hi = x
            nx = x - r / dr
            if not lo < nx < hi:
                nx = 0.5 * (lo + hi)
            if abs(nx - x) <= 1e-12 * (1.0 + abs(x)):
                x = nx
                break
            x = nx
        return x, 1.0 / residual(x)[1]
