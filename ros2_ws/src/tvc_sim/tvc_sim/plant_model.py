"""Plant model: table dynamics + two PDHV-driven actuators, integrated over a control period.

State: the joint coordinates ``q``, rates ``q_dot`` and, for the compressible
oil model, the four chamber pressures.  The actuator rod force is

    F_i = p_A A_e - p_B A_c - F_f(l_dot) + F_stop(l, l_dot)          (eq. 4.1)

with the pressures algebraic in the speed (``fluid='incompressible'``, eq.
4.3-4.6, :meth:`ValveHydraulics.pressures_and_slopes`) or integrated
(``fluid='compressible'``, ``p_dot = beta / V (Q - A l_dot)`` with
``V = dead + hose + swept volume`` and the laminar-regularized orifice law
:meth:`ValveHydraulics.regularized_flow`).  Neither lets a chamber go below the
oil's vapour pressure (cavitation holds it there).

Supply (``supply='pump'``, :mod:`tvc_model.supply`): the valve-side supply
pressure ``p_s`` is a state, ``C dp_s/dt = Q_l(p_s) - Q_draw``, fed by the
pumps through the supply line's resistance with the relief valves at the
pump node.  Each step first solves the rigid body with ``p_s`` of the step's
start, then ``p_s`` implicitly (the same BDF2 formula, a monotone scalar
equation) with the chamber pressures just solved: a staggered step whose
splitting error is of the step's order times the supply's rate of change,
measured by the step-halving bench.  ``supply='constant'`` is the thesis's
constant 15 bar.  Each interval also records every chamber's peak pressure
and its time above the seal limit ``actuator.max_pressure`` over the
integration steps (:attr:`PlantModel.interval_peaks`), for the seal monitor.  End stops: a one-sided
stiff, damped contact ``F_stop = -max(0, k (l - l_max) + c l_dot)`` past
``l_max`` (and the mirror image below ``l_min``); with the implicit step it
stops the table within a fraction of a millimetre of the stroke end without
any blow-up.

Integrator: fixed-step variable-coefficient BDF2 (L-stable, 2nd order; the
thesis used ode15s, a BDF code, with at most 2 ms steps).  An interval is
split into equal steps of at most ``max_step``.  The kinematics (mass matrix,
gravity/Coriolis bias, length Jacobian, lengths, chamber volumes) is
evaluated once per step at the BDF2 predictor of the new state (an O(h^3)
displacement from the converged point, so 2nd order is kept); the stiff part,
the actuator force as a function of speed, length and pressures, is solved by
Newton's method in the two joint rates, each compressible chamber pressure
being solved exactly for the current speed inside it (a monotone scalar
equation, safeguarded Newton), which is why the step is both stable and
cheap.  When the spool jumps at an interval's start (a new valve command) the
formula restarts with a graded start (h/4 backward Euler, h/4, h/2, then h).

Speed: the step loop and the state outputs run in a compiled transcription of
this module (:mod:`tvc_sim.fast_core`, built on first use; the Python code
here is the reference and the fallback, and a test holds the two together).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from tvc_model.hydraulics import ValveHydraulics
from tvc_model.supply import SupplyUnit
from tvc_model.kinematics import ActuatorKinematics
from tvc_model.params import Platform
from tvc_model.rotations import gimbal_angles_from_axis, quaternion_from_matrix, theta_phi_from_axis

from . import fast_core
from .dynamics import DynamicsTerms, RigidBodyDynamics

FLUIDS = ('incompressible', 'compressible')
SUPPLIES = ('pump', 'constant')


@dataclass(frozen=True)
class PlantState:
    """Plant outputs at one instant (index 0 of every pair is HA1).

    Attributes
    ----------
    t : float
        Simulation time since :meth:`PlantModel.reset`, s.
    q, qd, qdd : ndarray, shape (2,)
        Joint coordinates (gimbal (alpha, beta) or rotation vector (u, v)), rad, rad/s, rad/s^2.
    rotation : ndarray, shape (3, 3)
        ``F_T_S``.
    orientation : ndarray, shape (4,)
        The same rotation as a unit quaternion (x, y, z, w), w >= 0 (ROS order).
    omega, omega_dot : ndarray, shape (3,)
        Body angular velocity and acceleration in S, rad/s, rad/s^2.
    theta, phi : float
        Tilt and azimuth of the table axis (fig. 6.1), rad.
    alpha, beta : float
        Gimbal angles of the same table axis, rad.
    spin_rate : float
        ``omega`` along the table axis z'' (sec. 6.3.1), rad/s.
    lengths, velocities : ndarray, shape (2,)
        Actuator lengths |C2i C3i| (m) and their rates (m/s).
    forces : ndarray, shape (2,)
        Net rod force along C2i -> C3i (hydraulic - friction + end stop), N.
    friction : ndarray, shape (2,)
        Friction force (opposes ``velocities``), N.
    pressure_a, pressure_b : ndarray, shape (2,)
        Chamber pressures, Pa gauge.
    supply_pressure : float
        Pa gauge.
    spool : ndarray, shape (2,)
        Spool angles theta_V from the null, rad.
    at_end_stop : ndarray of bool, shape (2,)
        Actuator in contact with a stroke end.
    base_moment_z : float
        z-moment (frame F) the base exerts on the table through the joint, N m (fig. 6.28).
    base_moment_z_total : float
        z-moment (frame F) of the base on table + actuators (joint and actuator mounts), N m.
    kinetic_energy, potential_energy : float
        J; potential of gravity, zero at O.
    table_centre : ndarray, shape (3,)
        Table centre C in F, m.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    rotation: np.ndarray
    orientation: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray
    theta: float
    phi: float
    alpha: float
    beta: float
    spin_rate: float
    lengths: np.ndarray
    velocities: np.ndarray
    forces: np.ndarray
    friction: np.ndarray
    pressure_a: np.ndarray
    pressure_b: np.ndarray
    supply_pressure: float
    spool: np.ndarray
    at_end_stop: np.ndarray
    base_moment_z: float
    base_moment_z_total: float
    kinetic_energy: float
    potential_energy: float
    table_centre: np.ndarray


class _ActuatorForces:
    """Cylinder constants of both actuators: end-stop contact and chamber volumes."""

    def __init__(self, platform: Platform, kinematics):
        self.valve = ValveHydraulics(platform)
        h = platform.hydraulics
        self.l_min = [float(x) for x in kinematics.min_length]
        self.l_max = [float(x) for x in kinematics.max_length]
        self.k_stop = h.end_stop_stiffness
        self.c_stop = h.end_stop_damping
        self.beta = h.bulk_modulus
        self.v0 = h.dead_volume + h.hose_volume
        self.a_e = self.valve.area_a
        self.a_c = self.valve.area_b
        self.stroke = platform.actuator.stroke

    def stop(self, i: int, length: float, v: float) -> tuple[float, float, float]:
        """End-stop contact force (N) and its slopes in length and speed."""
        over = length - self.l_max[i]
        if over > 0.0:
            f = self.k_stop * over + self.c_stop * v
            if f > 0.0:
                return -f, -self.k_stop, -self.c_stop
            return 0.0, 0.0, 0.0
        under = self.l_min[i] - length
        if under > 0.0:
            f = self.k_stop * under - self.c_stop * v
            if f > 0.0:
                return f, -self.k_stop, -self.c_stop
        return 0.0, 0.0, 0.0

    def volumes(self, i: int, length: float) -> tuple[float, float]:
        """Chamber volumes (hose included) at actuator length ``length``, m^3."""
        x = min(max(length - self.l_min[i], 0.0), self.stroke)
        return self.v0 + self.a_e * x, self.v0 + self.a_c * (self.stroke - x)


class PlantModel:
    """The simulated platform: rigid body, valves, cylinders, friction, end stops.

    Parameters
    ----------
    platform : Platform
        Validated parameters.
    joint : str
        ``gimbaled`` or ``homokinetic``.
    load : str
        ``none``, ``load1`` or ``load2``.
    fluid : str
        ``incompressible`` (thesis) or ``compressible``.
    max_step : float
        Largest internal step, s.
    actuated : bool
        False removes the actuators (no hydraulic, friction or end-stop
        force): the free platform under gravity, for energy checks.
    compiled : bool or None
        Run the step loop in the compiled core (:mod:`tvc_sim.fast_core`):
        None uses it when it can be built, False never, True requires it.
    supply : str
        ``pump`` (pumps, relief valves and supply line, :mod:`tvc_model.supply`)
        or ``constant`` (``hydraulics.supply_pressure``, the thesis's model).
    """

    def __init__(self, platform: Platform, joint: str, load: str, fluid: str = 'incompressible',
                 max_step: float = 2e-3, *, actuated: bool = True, compiled: bool | None = None,
                 supply: str = 'pump'):
        if fluid not in FLUIDS:
            raise ValueError(f'unknown fluid model {fluid!r}; expected one of {FLUIDS}')
        if supply not in SUPPLIES:
            raise ValueError(f'unknown supply model {supply!r}; expected one of {SUPPLIES}')
        self.supply = supply
        self.supply_unit = SupplyUnit(platform)
        self.seal_limit = platform.actuator.max_pressure
        if not (math.isfinite(max_step) and 1e-6 <= max_step <= 0.02):
            raise ValueError(f'max_step {max_step!r} s outside [1e-6, 0.02]')
        self.platform = platform
        self.dynamics = RigidBodyDynamics(platform, joint, load)
        self.kinematics = self.dynamics.kinematics
        self.fluid = fluid
        self._gimbaled = joint == 'gimbaled'
        self.max_step = float(max_step)
        self.actuated = actuated
        self._act = _ActuatorForces(platform, self.kinematics)
        self.valve = self._act.valve
        self._lib = None if compiled is False else fast_core.load()
        if compiled and self._lib is None:
            raise RuntimeError('the compiled plant step could not be built (no C compiler?)')
        self._grids: dict[float, tuple] = {}
        self._buffers: dict[float, tuple] = {}   # per duration: spool angles held for the core
        if self._lib is not None:
            self._params = self._pack_parameters(joint)
            self._st = np.zeros(self._lib.tvc_layout(1))     # the state, in the core's layout
            self._out = np.empty(self._lib.tvc_layout(2))    # the core writes the outputs here
            # addresses of the arrays the core reads and writes (ctypes' lookup costs ~1 us each)
            self._ptr = (self._params.ctypes.data, self._st.ctypes.data, self._out.ctypes.data)
        self.reset()

    @property
    def _supply_on(self) -> bool:
        return self.supply == 'pump' and self.actuated

    @property
    def interval_peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Chamber peaks over the integration steps of the last :meth:`advance`.

        Returns
        -------
        peak : ndarray, shape (4,)
            Largest pressure of chambers A1, B1, A2, B2, Pa gauge.
        over : ndarray, shape (4,)
            Time each spent above the seal limit ``actuator.max_pressure``, s.
        """
        if self._lib is not None:
            return self._st[22:26].copy(), self._st[26:30].copy()
        return self._peak.copy(), self._over.copy()

    @property
    def compiled(self) -> bool:
        """Whether the step loop runs in the compiled core."""
        return self._lib is not None

    def _pack_parameters(self, joint: str) -> np.ndarray:
        """Parameter array of the compiled core (layout in :mod:`tvc_sim.fast_core`)."""
        dyn, act, valve = self.dynamics, self._act, self.valve
        g, h, f = self.platform.geometry, self.platform.hydraulics, self.platform.friction
        su = self.supply_unit
        values = np.concatenate([
            [0.0 if joint == 'gimbaled' else 1.0, dyn.c1, dyn.i3, dyn.mass_moment], dyn.gravity,
            g.r_c31_s, g.r_c32_s, g.r_c21_f, g.r_c22_f, act.l_min, act.l_max,
            [act.k_stop, act.c_stop, act.beta, act.v0, act.a_e, act.a_c, act.stroke,
             valve.supply, valve.tank, valve.vapour, valve.k, 0.5 * h.spool_diameter,
             0.5 * h.port_diameter, 0.5 * h.spool_diameter * h.underlap, h.port_area_factor,
             h.leakage_area, valve.null_offset, h.transition_pressure ** 2,
             f.coulomb, f.static - f.coulomb, 1.0 / f.stribeck_velocity, 1.0 / f.smoothing_velocity,
             f.viscous, 1.0 if self.actuated else 0.0, 1.0 if self.fluid == 'compressible' else 0.0,
             1.0 if self._supply_on else 0.0, su.q0, su.g_pump, su.g_relief, su.p_crack,
             su.r_line, su.compliance, self.seal_limit, valve.seal.conductance]])
        if values.size != self._lib.tvc_layout(0):
            raise RuntimeError('compiled plant step has a different parameter layout')
        return np.ascontiguousarray(values, dtype=float)

    # -- public API ---------------------------------------------------------------------
    def reset(self, q: np.ndarray | None = None, qd: np.ndarray | None = None) -> None:
        """Start again at rest (or at ``q``, ``qd``) at t = 0 with the spools at the null.

        The compressible chamber pressures start at their incompressible values.
        """
        self._t = 0.0
        self._q = np.zeros(2) if q is None else np.array(q, dtype=float)
        self._qd = np.zeros(2) if qd is None else np.array(qd, dtype=float)
        if self._q.shape != (2,) or self._qd.shape != (2,) or not (
                np.all(np.isfinite(self._q)) and np.all(np.isfinite(self._qd))):
            raise ValueError('q and qd must be finite arrays of shape (2,)')
        self._spool = np.zeros(2)
        act = self.kinematics.actuators(self._q)
        v = act.jacobian @ self._qd
        self._ps = self._initial_supply(v)
        self._p = np.zeros(4)
        for i in range(2):
            self._p[2 * i:2 * i + 2] = self.valve.incompressible_pressures(0.0, float(v[i]), self._ps)
        self._peak = self._p.copy()
        self._over = np.zeros(4)
        self._prev = None            # (q, qd, p, h, p_s) of the previous step, for BDF2
        self._qdd = np.zeros(2)
        if self._lib is not None:
            # the compiled core keeps the whole state (history included) in this array
            st = self._st
            st[:] = 0.0
            st[0:2], st[2:4], st[4:8], st[20] = self._q, self._qd, self._p, self._ps
            st[22:26] = self._p
        self.state = self._make_state()

    def _initial_supply(self, speeds: np.ndarray) -> float:
        """Steady supply pressure with the spools at the null and the actuators at ``speeds``, Pa."""
        if not self._supply_on:
            return self.valve.supply
        ps = self.valve.supply
        areas = self.valve.areas(0.0)
        for _ in range(50):
            draw = 0.0
            for i in range(2):
                pa, pb = self.valve.incompressible_pressures(0.0, float(speeds[i]), ps)
                draw += self.valve.supply_draw(*areas, ps, pa, pb)[0]
            nps = self.supply_unit.steady_pressure(draw)
            if abs(nps - ps) < 1e-6:
                return nps
            ps = nps
        return ps

    def advance(self, duration: float,
                spool: Callable[[np.ndarray | float], np.ndarray]) -> PlantState:
        """Integrate over ``[0, duration]`` s with the spool angles ``spool(t)``.

        Parameters
        ----------
        duration : float
            Length of the interval, s (> 0).
        spool : callable
            ``spool(t)`` -> spool angles theta_V of both valves (rad), ``t`` in
            s since the interval's start.  It is called once with the array
            of sub-step end times, ``t`` of shape (n,), and must then return
            shape (2, n); if it does not, it is called once per sub-step with
            a float and must return shape (2,).

        Returns
        -------
        PlantState
            The state at the end of the interval (also ``self.state``).
        """
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f'duration must be finite and positive, got {duration!r}')
        times, restart_sizes, sizes = self._grid(duration)
        angles = self._spool_angles(spool, times)
        s0, s1 = self._spool
        history = self._st[17] != 0.0 if self._lib is not None else self._prev is not None
        restart = not history or abs(angles[0, 0] - s0) > 1e-12 or abs(angles[1, 0] - s1) > 1e-12
        self._t += duration
        self._spool = angles[:, -1].copy()
        if self._lib is not None:
            self.state = self._advance_compiled(duration, restart, angles)
            return self.state
        if restart:
            self._prev = None
            sizes, angles = restart_sizes, angles[:, 1:]
        else:
            angles = angles[:, 3:]
        self._peak = np.full(4, -math.inf)
        self._over = np.zeros(4)
        for k in range(sizes.size):
            self._step(float(sizes[k]), angles[0, k], angles[1, k])
            self._peak = np.maximum(self._peak, self._p)
            self._over += np.where(self._p > self.seal_limit, float(sizes[k]), 0.0)
        self.state = self._make_state()
        return self.state

    # -- internals ----------------------------------------------------------------------
    def _grid(self, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sub-step times and sizes of an interval of ``duration`` s (cached per duration).

        The interval is split into ``n`` equal steps ``h <= max_step``.  A spool
        that jumps at the interval's start (a new command) makes the actuator
        speed relax over a few ms; the multistep formula is then restarted with
        a graded start, h/4 (backward Euler), h/4, h/2 (BDF2, step ratios 1 and
        2), then h, so that no step straddles the jump and the restart's
        first-order error stays small.  A continuous spool keeps the BDF2
        history.

        Returns
        -------
        times : ndarray, shape (n + 3,)
            0, h/4, h/2, then the ends of the ``n`` uniform steps (the last is ``duration``), s.
        restart_sizes : ndarray, shape (n + 2,)
            Step sizes of the graded restart (its ends are ``times[1:]``), s.
        sizes : ndarray, shape (n,)
            Step sizes of a continuing interval (its ends are ``times[3:]``), s.
        """
        grid = self._grids.get(duration)
        if grid is None:
            n = max(1, math.ceil(duration / self.max_step - 1e-9))
            h = duration / n
            uniform = h * np.arange(1, n + 1)
            uniform[-1] = duration
            grid = (np.concatenate([[0.0, 0.25 * h, 0.5 * h], uniform]),
                    np.array([0.25 * h, 0.25 * h, 0.5 * h] + [h] * (n - 1)), np.full(n, h))
            for a in grid:
                a.setflags(write=False)
            if len(self._grids) < 64:              # periods repeat: a few entries
                self._grids[duration] = grid
        return grid

    @staticmethod
    def _spool_angles(spool, times: np.ndarray) -> np.ndarray:
        """``spool(times)`` as a (2, n) array of finite angles, rad."""
        out = None
        try:
            out = np.asarray(spool(times), dtype=float)
        except (TypeError, ValueError):
            out = None
        if out is None or out.shape != (2, times.size):
            out = np.array([np.asarray(spool(float(t)), dtype=float).reshape(2) for t in times]).T
        if not np.isfinite(out).all():
            raise ValueError('spool(t) returned a non-finite angle')
        return out

    def _advance_compiled(self, duration: float, restart: bool, angles: np.ndarray) -> PlantState:
        """The same steps as :meth:`_step` and the outputs of :meth:`_make_state`, in one call of the core.

        ``angles`` (2, n + 3): the spool angles at ``times`` of :meth:`_grid`.
        """
        buf = self._buffers.get(duration)
        if buf is None:
            times, restart_sizes, sizes = self._grid(duration)
            held = np.empty((2, times.size))
            buf = (held, restart_sizes, sizes, held.ctypes.data, 8 * times.size,
                   restart_sizes.ctypes.data, sizes.ctypes.data)
            if len(self._buffers) < 64:
                self._buffers[duration] = buf
        held, restart_sizes, sizes, base, row, restart_ptr, sizes_ptr = buf
        held[...] = angles
        n, ptr = (restart_sizes.size, restart_ptr) if restart else (sizes.size, sizes_ptr)
        first = 8 * (held.shape[1] - n)            # the step ends: the last n columns
        params, st, out = self._ptr
        if restart:
            self._st[17] = 0.0                     # no history: the core restarts the formula
        self._lib.tvc_advance_outputs(params, st, n, ptr, base + first, base + row + first, out)
        return self._compiled_state(self._out.copy())

    def _step(self, h: float, th1: float, th2: float) -> None:
        """One BDF2 step of size ``h`` with spool angles ``th1``, ``th2`` at its end."""
        q_n, qd_n, p_n, ps_n = self._q, self._qd, self._p, self._ps
        if self._prev is None:
            a1, a2, b = 1.0, 0.0, 1.0
            q_b, qd_b, p_b = q_n, qd_n, p_n
            ps_b = ps_n
        else:
            q_m, qd_m, p_m, h_m, ps_m = self._prev
            w = h / h_m
            a1 = (1.0 + w) ** 2 / (1.0 + 2.0 * w)
            a2 = -w * w / (1.0 + 2.0 * w)
            b = (1.0 + w) / (1.0 + 2.0 * w)
            q_b = a1 * q_n + a2 * q_m
            qd_b = a1 * qd_n + a2 * qd_m
            p_b = a1 * p_n + a2 * p_m
            ps_b = a1 * ps_n + a2 * ps_m
        bh = b * h
        if self._prev is None:
            # restart (after a possible spool jump): no acceleration history to
            # extrapolate; one corrector pass re-evaluates the kinematics at the
            # solved point so the step's error does not depend on the jump
            qd_pred = qd_n
            passes = 2
        else:
            qd_pred = qd_n + h * self._qdd
            passes = 1
        for _ in range(passes):
            q_pred = q_b + bh * qd_pred
            terms = self.dynamics.terms(q_pred, qd_pred)
            qd_new, p_new = self._solve(terms, qd_b, p_b, qd_pred, bh, (th1, th2), ps_n)
            qd_pred = qd_new
        if self._supply_on:
            self._ps = self._supply_pressure(ps_b, bh / self.supply_unit.compliance, ps_n,
                                             (self.valve.areas(th1), self.valve.areas(th2)), p_new)
        self._prev = (q_n, qd_n, p_n, h, ps_n)
        self._qdd = (qd_new - qd_b) / bh
        self._q = q_b + bh * qd_new
        self._qd = qd_new
        self._p = p_new

    def _supply_pressure(self, base: float, cb: float, guess: float, areas, p: np.ndarray) -> float:
        """Implicit supply pressure of one step (eq. (1) of :mod:`tvc_model.supply`).

        Solves ``r(x) = x - base - cb (Q_l(x) - sum_i Q_draw,i(x)) = 0`` with the
        chamber pressures ``p`` of the step held (``cb = b h / C``) by Newton's
        method safeguarded with bisection; ``r`` rises monotonically (the line
        delivers less and the valves draw more as ``x`` rises), so the root is
        unique; the vapour pressure is its floor.
        """
        valve, su = self.valve, self.supply_unit

        def residual(x: float) -> tuple[float, float]:
            q_in, dq_in = su.inflow(x)
            q_d, dq_d = 0.0, 0.0
            for i in range(2):
                qi, si = valve.supply_draw(areas[i][0], areas[i][1], x, float(p[2 * i]),
                                           float(p[2 * i + 1]))
                q_d += qi
                dq_d += si
            return x - base - cb * (q_in - q_d), 1.0 + cb * (dq_d - dq_in)

        return _monotone_root(residual, guess, valve.vapour)[0]

    def _solve(self, terms, qd_b, p_b, qd_pred, bh, thetas, ps):
        """Newton solve of the implicit step for the new rates and pressures at supply ``ps``."""
        m = terms.mass
        m00, m01, m10, m11 = float(m[0, 0]), float(m[0, 1]), float(m[1, 0]), float(m[1, 1])
        bias0, bias1 = float(terms.bias[0]), float(terms.bias[1])
        jl = terms.actuators.jacobian
        j00, j01, j10, j11 = float(jl[0, 0]), float(jl[0, 1]), float(jl[1, 0]), float(jl[1, 1])
        x0, x1 = float(qd_pred[0]), float(qd_pred[1])
        b0, b1 = float(qd_b[0]), float(qd_b[1])
        if not self.actuated:
            # linear: M (qd - qd_b) = bh bias
            det = m00 * m11 - m01 * m10
            r0, r1 = bh * bias0, bh * bias1
            return (np.array([b0 + (m11 * r0 - m01 * r1) / det, b1 + (m00 * r1 - m10 * r0) / det]),
                    p_b.copy())
        act = self._act
        valve = self.valve
        lp = terms.actuators.length
        l_pred = (float(lp[0]), float(lp[1]))
        areas = (valve.areas(thetas[0]), valve.areas(thetas[1]))
        compressible = self.fluid == 'compressible'
        p = [float(x) for x in p_b]
        if compressible:
            vols = (act.volumes(0, l_pred[0]), act.volumes(1, l_pred[1]))
            cb = [bh * act.beta / vols[0][0], bh * act.beta / vols[0][1],
                  bh * act.beta / vols[1][0], bh * act.beta / vols[1][1]]
        jrows = ((j00, j01), (j10, j11))
        for _ in range(12):
            f = [0.0, 0.0]
            d = [0.0, 0.0]
            for i in range(2):
                ji0, ji1 = jrows[i]
                v = ji0 * x0 + ji1 * x1
                length = l_pred[i] + bh * (ji0 * (x0 - float(qd_pred[0])) + ji1 * (x1 - float(qd_pred[1])))
                ff, dff = valve.stribeck.force_and_slope(v)
                fs, dfs_dl, dfs_dv = act.stop(i, length, v)
                a_o, a_c = areas[i]
                if compressible:
                    # each chamber pressure solved exactly for this speed (a scalar,
                    # monotone equation), so the Newton iteration runs in q_dot only
                    pa, dpa = self._chamber(float(p_b[2 * i]), cb[2 * i], a_o, a_c,
                                            -act.a_e * v, -act.a_e, p[2 * i], ps)
                    pb, dpb = self._chamber(float(p_b[2 * i + 1]), cb[2 * i + 1], a_c, a_o,
                                            act.a_c * v, act.a_c, p[2 * i + 1], ps)
                    p[2 * i], p[2 * i + 1] = pa, pb
                    f[i] = pa * act.a_e - pb * act.a_c - ff + fs
                    d[i] = act.a_e * dpa - act.a_c * dpb - dff + dfs_dv + bh * dfs_dl
                else:
                    pa, pb, dpa, dpb = valve.pressures_and_slopes(a_o, a_c, v, ps)
                    p[2 * i], p[2 * i + 1] = pa, pb
                    f[i] = pa * act.a_e - pb * act.a_c - ff + fs
                    d[i] = act.a_e * dpa - act.a_c * dpb - dff + dfs_dv + bh * dfs_dl
            # residual R = M (x - qd_b) - bh (bias + J_l^T F)
            r0 = m00 * (x0 - b0) + m01 * (x1 - b1) - bh * (bias0 + j00 * f[0] + j10 * f[1])
            r1 = m10 * (x0 - b0) + m11 * (x1 - b1) - bh * (bias1 + j01 * f[0] + j11 * f[1])
            # Jacobian  M - bh J_l^T D J_l
            k00 = m00 - bh * (j00 * d[0] * j00 + j10 * d[1] * j10)
            k01 = m01 - bh * (j00 * d[0] * j01 + j10 * d[1] * j11)
            k10 = m10 - bh * (j01 * d[0] * j00 + j11 * d[1] * j10)
            k11 = m11 - bh * (j01 * d[0] * j01 + j11 * d[1] * j11)
            det = k00 * k11 - k01 * k10
            dx0 = -(k11 * r0 - k01 * r1) / det
            dx1 = -(k00 * r1 - k10 * r0) / det
            x0 += dx0
            x1 += dx1
            if abs(dx0) + abs(dx1) <= 1e-12 * (1.0 + abs(x0) + abs(x1)):
                break
        return np.array([x0, x1]), np.array(p)

    def _chamber(self, base: float, cb: float, a_in: float, a_out: float, demand: float,
                 d_demand: float, guess: float, ps: float) -> tuple[float, float]:
        """Implicit compressible chamber pressure of one step and its speed slope.

        Solves ``r(p) = p - base - cb (q(a_in, p_S - p) - q(a_out, p - p_T) - Q_seal(p) + D) = 0``
        (``cb = b h beta / V``, ``D`` the piston's volume-rate term, ``-A_e v`` for
        A and ``+A_c v`` for B, ``Q_seal`` the seals' leakage above their rating,
        :mod:`tvc_model.seal_leakage`) by Newton's method safeguarded with
        bisection; the root is unique because ``r`` rises monotonically.  Below the vapour
        pressure the chamber is held at it (cavitation).

        Returns
        -------
        p : float
            Pa gauge.
        dp_dv : float
            Pa s/m, ``cb dD/dv / r'(p)`` (0 when cavitating).
        """
        valve = self.valve
        pt = valve.tank
        seal = valve.seal

        def residual(x: float) -> tuple[float, float]:
            q1, s1 = valve.regularized_flow(a_in, ps - x)
            q2, s2 = valve.regularized_flow(a_out, x - pt)
            q3, s3 = seal.flow(x)
            return x - base - cb * (q1 - q2 - q3 + demand), 1.0 + cb * (s1 + s2 + s3)

        x, cavitating = _monotone_root(residual, guess, valve.vapour)
        if cavitating:
            return x, 0.0
        _, dr = residual(x)
        return x, cb * d_demand / dr

    def _outputs(self, terms, qd, spool):
        """Actuator speeds, forces, friction, pressures and stop flags at a state."""
        act = self._act
        jl = terms.actuators.jacobian
        vel = jl @ qd
        forces = np.zeros(2)
        fric = np.zeros(2)
        pa = np.zeros(2)
        pb = np.zeros(2)
        stop = np.zeros(2, dtype=bool)
        for i in range(2):
            v = float(vel[i])
            if self.fluid == 'compressible':
                pa[i], pb[i] = self._p[2 * i], self._p[2 * i + 1]
            else:
                pa[i], pb[i] = self.valve.incompressible_pressures(float(spool[i]), v, self._ps)
            if not self.actuated:
                continue
            fric[i] = self.valve.stribeck.force_and_slope(v)[0]
            fs = act.stop(i, float(terms.actuators.length[i]), v)[0]
            stop[i] = (terms.actuators.length[i] >= act.l_max[i]
                       or terms.actuators.length[i] <= act.l_min[i])
            forces[i] = pa[i] * act.a_e - pb[i] * act.a_c - fric[i] + fs
        return vel, forces, fric, pa, pb, stop

    def _terms(self, q: np.ndarray, qd: np.ndarray) -> DynamicsTerms:
        """:meth:`RigidBodyDynamics.terms`, from the compiled core when there is one."""
        if self._lib is None:
            return self.dynamics.terms(q, qd)
        o = np.empty(45)
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.ascontiguousarray(qd, dtype=float)
        self._lib.tvc_terms(self._params.ctypes.data, q.ctypes.data, qd.ctypes.data, o.ctypes.data)
        return self._unpack_terms(o)

    @staticmethod
    def _unpack_terms(o: np.ndarray) -> DynamicsTerms:
        """DynamicsTerms from the compiled core's flat layout (:mod:`tvc_sim.fast_core`)."""
        act = ActuatorKinematics(o[10:12], o[39:45].reshape(2, 3), o[33:39].reshape(2, 3),
                                 o[6:10].reshape(2, 2))
        return DynamicsTerms(o[0:4].reshape(2, 2), o[4:6], act, o[12:21].reshape(3, 3),
                             o[21:27].reshape(3, 2), o[30:33], o[27:30])

    def _make_state(self) -> PlantState:
        """The state at the current point, from the compiled core or the Python reference."""
        if self._lib is not None:
            o = np.empty(self._out.size)
            spool = np.ascontiguousarray(self._spool, dtype=float)
            self._lib.tvc_outputs(self._params.ctypes.data, self._st.ctypes.data, spool.ctypes.data,
                                  o.ctypes.data)
            return self._compiled_state(o)
        q, qd = self._q.copy(), self._qd.copy()
        dyn = self.dynamics
        terms = dyn.terms(q, qd)
        vel, forces, fric, pa, pb, stop = self._outputs(terms, qd, self._spool)
        qdd = np.linalg.solve(terms.mass, terms.bias + terms.actuators.jacobian.T @ forces)
        omega_dot = terms.jw @ qdd + terms.jwd_qd
        m_joint, m_total = dyn.base_moments(terms, omega_dot, forces)
        w = terms.omega
        ke, pe = 0.5 * float(w @ (dyn.inertia @ w)), dyn.potential_energy_of(terms.rotation)
        rot = terms.rotation
        theta, phi = theta_phi_from_axis(rot[:, 2])
        alpha, beta = ((float(q[0]), float(q[1])) if self._gimbaled
                       else gimbal_angles_from_axis(rot[:, 2]))
        return PlantState(
            t=self._t, q=q, qd=qd, qdd=qdd, rotation=rot, orientation=quaternion_from_matrix(rot),
            omega=w, omega_dot=omega_dot, theta=theta, phi=phi, alpha=alpha, beta=beta,
            spin_rate=float(w[2]), lengths=terms.actuators.length.copy(),
            velocities=vel, forces=forces, friction=fric, pressure_a=pa, pressure_b=pb,
            supply_pressure=self._ps, spool=self._spool.copy(), at_end_stop=stop,
            base_moment_z=m_joint, base_moment_z_total=m_total,
            kinetic_energy=ke, potential_energy=pe,
            table_centre=rot[:, 2] * self.platform.geometry.table_centre_height)

    def _compiled_state(self, o: np.ndarray) -> PlantState:
        """PlantState from the core's state array and its output array ``o`` (layout in :mod:`tvc_sim.fast_core`)."""
        st, v = self._st, o.tolist()       # the scalars as floats in one conversion
        q = st[0:2].copy()
        z = (v[14], v[17], v[20])          # table axis, third column of F_T_S
        theta, phi = theta_phi_from_axis(z)
        alpha, beta = (float(q[0]), float(q[1])) if self._gimbaled else gimbal_angles_from_axis(z)
        return PlantState(
            t=self._t, q=q, qd=st[2:4].copy(), qdd=o[57:59], rotation=o[12:21].reshape(3, 3),
            orientation=o[67:71], omega=o[30:33], omega_dot=o[59:62], theta=theta, phi=phi,
            alpha=alpha, beta=beta, spin_rate=v[32], lengths=o[10:12], velocities=o[45:47],
            forces=o[47:49], friction=o[49:51], pressure_a=o[51:53], pressure_b=o[53:55],
            supply_pressure=float(st[20]), spool=self._spool.copy(), at_end_stop=o[55:57] > 0.5,
            base_moment_z=v[62], base_moment_z_total=v[63], kinetic_energy=v[64], potential_energy=v[65],
            table_centre=o[14:21:3] * self.platform.geometry.table_centre_height)


def _monotone_root(residual, guess: float, floor: float) -> tuple[float, bool]:
    """Root above ``floor`` of a monotonically rising residual: Newton safeguarded by bisection.

    Newton from ``guess`` inside a bracket ``[lo, hi]`` that shrinks with each
    residual's sign (``hi`` starts open); a step within the tolerance ends the
    iteration, a larger one that leaves the bracket is replaced by bisection;
    the floor is tested once, when a step heads below it.

    Parameters
    ----------
    residual : callable
        ``x -> (r(x), r'(x))`` with ``r`` rising, so the root is unique.
    guess : float
        Starting point (the previous step's value).
    floor : float
        Lowest admissible value (the vapour pressure, Pa gauge).

    Returns
    -------
    x : float
        The root, or ``floor`` when ``r(floor) >= 0`` (the root lies below it).
    at_floor : bool
        Whether ``x`` is held at the floor.
    """
    lo, hi = floor, math.inf
    floor_checked = False
    x = max(guess, floor)
    for _ in range(100):
        r, dr = residual(x)
        if r > 0.0:
            hi = x
        else:
            lo = x
        nx = x - r / dr
        if abs(nx - x) <= 1e-12 * (1.0 + abs(x)):
            # converged; tested before the bracket, which a step rounded to nothing
            # (nx == x == hi) would otherwise turn into some 40 bisections
            return nx, False
        if nx <= lo:
            if lo == floor and not floor_checked:
                floor_checked = True
                if residual(floor)[0] >= 0.0:
                    return floor, True
            nx = 0.5 * (lo + (hi if hi < math.inf else x))
        elif nx >= hi:
            nx = 0.5 * (lo + hi)
        if abs(nx - x) <= 1e-12 * (1.0 + abs(x)):
            return nx, False
        x = nx
    return x, False
