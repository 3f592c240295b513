"""Decentralized actuator-length controllers (fig. 5.3, sec. 5.2, 6.5) and a model-based one.

Each actuator has its own loop on the length error ``e = l_desired - l_actual``
(m); the output ``u`` is in controller units (``valve.output_full_scale`` = 200
units = 14.4 deg of spool, sec. 5.2), positive extends the actuator, saturated
at ``+-output_limit``.

``p``
    ``u = kp e`` (kp = 1.0e5 units/m, sec. 5.2).
``pi``
    ``u = kp e + ki int(e dt)`` (kp = 1.5e5, ki = 2.0e3, sec. 6.5) with the
    thesis's anti-windup: an actuator's integral is reset to zero when the
    magnitude of its output exceeds ``windup_limit``.
``excitation`` (identification experiments, :mod:`tvc_control.excitation`)
    ``u = kp e + u_x(t)``: a weak P hold on the setpoint plus an open-loop
    valve sequence (steps, chirp or PRBS per valve, ``sequence`` 0 / 1 / 2),
    ``t`` counted from the first update.  Safe limits: the sequence stops for
    good as soon as either length error exceeds ``guard`` (m), leaving the P
    hold, and the output saturates as every law's does.
``model_based`` (beyond the thesis, its future work sec. 7.1)
    speed-space control through the inverse valve model: each actuator is
    asked for the speed ``v = l_d_dot + kv e + ki int(e dt)`` (``l_d_dot =
    J_l q_d_dot``, the setpoint's velocity feedforward), and the spool angle
    that delivers ``v`` against the static gravity load ``F = -J_l^-T Q_g(q_d)``
    (:class:`~tvc_control.static_load.StaticLoad`) comes from inverting the
    valve-flow model (``ValveHydraulics.spool_angle_for(speed, external_force)``).
    Inverting the valve makes the loop linear in speed (the valve's gain grows
    several-fold from the null to full opening, which is what makes a fixed
    kp either sluggish near the null or oscillating at large openings), and the
    feedforward removes the tracking lag of the P/PI loops.

The future-work controllers of sec. 7.1 (beyond the thesis).  All three map a
demanded actuator speed ``v`` and a predicted rod force ``F`` to a spool angle
through the same inverse valve model (``spool_angle_for(v, F)``), because the
incompressible PDHV actuator is a flow source: once the spool is open the rod
moves at the speed the valve's flow gives against its load, and the force is
what the dynamics require of it.
``gravity_comp`` (PD plus gravity compensation, Takegaki and Arimoto 1981; Spong,
    Hutchinson and Vidyasagar, *Robot Modeling and Control*, 2006, sec. 8.4)
    ``u = kp e + u_g``, ``u_g = theta_v(0, F_g(q_d)) / rad_per_output_unit``:
    the thesis's P law plus the spool angle at which the valve holds the
    table still against gravity, ``F_g = -J_l^-T Q_g`` (no velocity
    feedforward: it is the P loop with its gravity droop removed).
``computed_torque`` (computed torque with a self-tuning PD; Craig, *Introduction
    to Robotics*, 3rd ed., sec. 10.5 for the law; Ioannou and Sun, *Robust
    Adaptive Control*, 1996, sec. 8.5.2 for the sigma-modified gain adaptation)
    the inverse dynamics along the setpoint give the rod forces
    ``F = J_l^-T (M(q_d) q_d_ddot - b(q_d, q_d_dot))`` (``M q_ddot = b + J_l^T F``,
    :mod:`tvc_sim.dynamics`), and the PD in acceleration space,
    ``l_ddot = l_d_ddot + kd e_dot + kp e``, integrated once (the valve sets
    speed, not force) is the demanded speed
    ``v = l_d_dot + kd e + kp int(e dt)``, giving the error dynamics
    ``e_ddot + kd e_dot + kp e = 0`` with ``kp = wn^2``, ``kd = 2 zeta wn``.  Self-tuning:
    each actuator's bandwidth follows ``wn_dot = gamma e^2 - sigma (wn - wn_0)``
    within ``[wn_0, wn_max]``: a persistent error raises the stiffness, a quiet
    loop relaxes back to ``wn_0`` (the leakage keeps the gain bounded under noise).
``robust_id`` (robust inverse dynamics; Spong, IEEE TAC 32(9) 1987; Taghirad,
    *Parallel Robots: Mechanics and Control*, 2013, sec. 6.6)
    the same inverse-dynamics force and ``v = l_d_dot + kv e + rho sat(e / boundary)``,
    where ``rho = spread (|l_d_dot| + kv |e|) + rho0`` bounds the speed the
    nominal model gets wrong (``spread``: the relative uncertainty of the
    valve's flow gain; ``rho0``: the leakage and friction floor, m/s).  With a
    plant speed ``v + eta``, ``|eta| <= rho``, ``V = e^2 / 2`` gives
    ``V_dot = -kv e^2 - rho |e| - e eta <= -kv e^2`` outside the boundary layer:
    the error enters ``|e| <= boundary`` and stays (the boundary layer trades the
    discontinuous switching term for a continuous one, Slotine and Li 1991, sec. 7.2).

API (CONTRACTS.md): :func:`make_controller` returns an object with
``update(error, dt, context) -> output`` and ``reset()``; ``context`` is the
:class:`~tvc_control.actuator_targets.DesiredState` of the setpoint (used by
the model-based controller only).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from tvc_model.hydraulics import ValveHydraulics
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import Platform, load_platform
from tvc_sim.dynamics import RigidBodyDynamics

from .actuator_targets import DesiredState
from .excitation import KINDS as EXCITATION_KINDS
from .excitation import program
from .static_load import StaticLoad

KINDS = ('p', 'pi', 'model_based', 'excitation', 'gravity_comp', 'computed_torque', 'robust_id')
#: Kinds built on the inverse valve model (they need hydraulics and the platform's loads).
MODEL_KINDS = ('model_based', 'gravity_comp', 'computed_torque', 'robust_id')

# Defaults of the thesis: P of sec. 5.2, PI of sec. 6.5.
P_GAINS = {'kp': 1.0e5}
PI_GAINS = {'kp': 1.5e5, 'ki': 2.0e3}
# Model-based (chosen, sec. 7.1 future work): kv is the bandwidth of the speed-space error loop.
# With one control period T of transport delay plus the spool's travel, kv T = 0.3 (kv = 15 1/s)
# keeps the discrete loop well damped: in the offline closed loop
# (tvc_bringup/bench/bench_bringup_control_circle.py) a 10 deg step overshoots 0.04 mm at kv = 15,
# 0.3 mm at 20, 1.5 mm at 25.  ki = 0: the gravity feedforward already removes the static load;
# any integral adds overshoot after setpoint jumps.
MODEL_BASED_GAINS = {'kv': 15.0, 'ki': 0.0}
# Excitation (chosen): a hold a third of the P loop's gain (a 10 mm drift costs 33 units, a
# third of the sequence's largest 8 deg = 111 units) and a 25 mm guard (a quarter of the stroke).
EXCITATION_GAINS = {'kp': 3.3e4, 'sequence': 0, 'guard': 0.025}
# Gravity compensation: the thesis's P gain (sec. 5.2), the compensation adds no gain of its own.
GRAVITY_COMP_GAINS = {'kp': 1.0e5}
# Computed torque (chosen): critically damped (zeta = 1); kd = 2 wn stays within the model-based
# kv bound (kv T <= 0.3 at T = 20 ms): wn_0 = 6 1/s (kd = 12), wn_max = 7.5 1/s (kd = 15).
# gamma: a 1 mm error held for 1 s raises wn by 1 1/s; sigma = 0.5 1/s relaxes it back in about 2 s.
# Windup limit 100 units (half the stroke): integrating the speed demand makes the error dynamics
# start with e_dot(0) = -kd e0 after a setpoint jump, so a step overshoots (e0 e^-2 = 13.5 % in the
# closed form, 9 mm on the 10 deg step with the saturated valve at the full-stroke limit); resetting
# the integral above 100 units cuts that to 0.4 mm and leaves the circle's 0.13 deg unchanged
# (tvc_bringup/bench/bench_bringup_control_circle.py).
COMPUTED_TORQUE_GAINS = {'wn': 6.0, 'zeta': 1.0, 'wn_max': 7.5, 'gamma': 1.0e6, 'sigma': 0.5,
                         'windup_limit': 100.0}
# Robust inverse dynamics (chosen): kv as the model-based; spread 0.2 = the stated nominal spread
# of the valve's flow gain (+-20 %), rho0 = 1 mm/s (leakage and friction floor), and a 0.5 mm
# boundary layer (3 encoder counts of actuator length).
ROBUST_ID_GAINS = {'kv': 15.0, 'spread': 0.2, 'rho0': 1.0e-3, 'boundary': 5.0e-4}
#: The default gains of each kind (the controller node's defaults, :mod:`.controller_params`).
CONTROLLER_GAINS = {'p': P_GAINS, 'pi': PI_GAINS, 'model_based': MODEL_BASED_GAINS,
                    'excitation': EXCITATION_GAINS, 'gravity_comp': GRAVITY_COMP_GAINS,
                    'computed_torque': COMPUTED_TORQUE_GAINS, 'robust_id': ROBUST_ID_GAINS}
#: The gains each kind takes (node parameters ``<kind>.<gain>``); the windup limit defaults to the
#: output limit unless the kind's gains give one.
GAIN_NAMES = {'p': ('kp',), 'pi': ('kp', 'ki', 'windup_limit'), 'model_based': ('kv', 'ki', 'windup_limit'),
              'excitation': ('kp', 'sequence', 'guard'), 'gravity_comp': ('kp',),
              'computed_torque': ('wn', 'zeta', 'wn_max', 'gamma', 'sigma', 'windup_limit'),
              'robust_id': ('kv', 'spread', 'rho0', 'boundary')}
_NON_NEGATIVE = ('kp', 'ki', 'kv', 'zeta', 'gamma', 'sigma', 'spread', 'rho0')
_POSITIVE = ('windup_limit', 'output_limit', 'guard', 'wn', 'wn_max', 'boundary')


class Hydraulics(Protocol):
    """The part of :class:`tvc_model.hydraulics.ValveHydraulics` the model-based controller needs."""

    def spool_angle_for(self, speed: float, external_force: float) -> float: ...


def gain_errors(kind: str, gains: dict[str, float]) -> list[str]:
    """Problems with a controller configuration (empty when valid).

    Gains must be finite and non-negative, limits finite and positive, and
    only the gains of ``kind`` may be given.
    """
    allowed = {k: {*names, 'output_limit'} for k, names in GAIN_NAMES.items()}
    if kind not in allowed:
        return [f'controller {kind!r} unknown; expected one of {list(KINDS)}']
    out = [f'{kind}: unknown gain {k!r} (expected {sorted(allowed[kind])})'
           for k in sorted(set(gains) - allowed[kind])]
    for k, v in gains.items():
        if k not in allowed[kind]:
            continue
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            out.append(f'{kind}.{k} must be a finite number, got {v!r}')
        elif k in _NON_NEGATIVE and v < 0.0:
            out.append(f'{kind}.{k} must be >= 0, got {v}')
        elif k in _POSITIVE and v <= 0.0:
            out.append(f'{kind}.{k} must be > 0, got {v}')
        elif k == 'sequence' and (v != int(v) or not 0 <= v < len(EXCITATION_KINDS)):
            out.append(f'{kind}.{k} must be one of {list(range(len(EXCITATION_KINDS)))} '
                       f'({", ".join(EXCITATION_KINDS)}), got {v}')
    if kind == 'computed_torque' and not out:
        wn = gains.get('wn', COMPUTED_TORQUE_GAINS['wn'])
        wn_max = gains.get('wn_max', COMPUTED_TORQUE_GAINS['wn_max'])
        if wn_max < wn:
            out.append(f'{kind}.wn_max ({wn_max}) must be >= {kind}.wn ({wn})')
    return out


def saturate(u: np.ndarray, limit: float) -> np.ndarray:
    """Clip the output to ``+-limit`` units (``numpy.clip``'s result, NaN kept, without its overhead)."""
    return np.minimum(np.maximum(u, -limit), limit)


class PController:
    """``u = sat(kp e)`` per actuator (sec. 5.2).

    Parameters
    ----------
    kp : float
        Proportional gain, units/m.
    output_limit : float
        Saturation, units.
    """

    kind = 'p'

    def __init__(self, output_limit: float, kp: float = P_GAINS['kp']):
        self.kp = float(kp)
        self.output_limit = float(output_limit)

    def update(self, error: np.ndarray, dt: float, context: Any = None) -> np.ndarray:
        """Output (units, shape (2,)) for the length error ``error`` (m)."""
        return saturate(self.kp * np.asarray(error, dtype=float), self.output_limit)

    def reset(self) -> None:
        """Stateless: nothing to reset."""


class PIController:
    """PI with integral reset above ``windup_limit`` (sec. 6.5), per actuator.

    Parameters
    ----------
    kp : float
        Proportional gain, units/m.
    ki : float
        Integral gain, units/(m s).
    output_limit : float
        Saturation, units.
    windup_limit : float, optional
        An actuator's integral is reset when ``|kp e + ki I|`` exceeds this,
        units; default ``output_limit``: the integral restarts whenever the
        valve would saturate (integrating while saturated is what winds up).
    """

    kind = 'pi'

    def __init__(self, output_limit: float, kp: float = PI_GAINS['kp'], ki: float = PI_GAINS['ki'],
                 windup_limit: float | None = None):
        self.kp, self.ki = float(kp), float(ki)
        self.windup_limit = float(output_limit if windup_limit is None else windup_limit)
        self.output_limit = float(output_limit)
        self.integral = np.zeros(2)    # m s

    def feedback(self, error: np.ndarray, dt: float) -> np.ndarray:
        """Unsaturated ``kp e + ki I`` after integrating and applying the reset, units."""
        e = np.asarray(error, dtype=float)
        self.integral = self.integral + e * dt
        u = self.kp * e + self.ki * self.integral
        wound = np.abs(u) > self.windup_limit
        self.integral[wound] = 0.0                # anti-windup reset (sec. 6.5)
        return np.where(wound, self.kp * e, u)

    def update(self, error: np.ndarray, dt: float, context: Any = None) -> np.ndarray:
        """Output (units, shape (2,)) for the length error ``error`` (m) over ``dt`` (s)."""
        return saturate(self.feedback(error, dt), self.output_limit)

    def reset(self) -> None:
        """Zero both integrals."""
        self.integral = np.zeros(2)


class ExcitationController:
    """P hold plus an open-loop valve sequence, for identification experiments.

    Parameters
    ----------
    rad_per_output_unit : float
        ``valve.rad_per_output_unit``, rad/unit (the sequence is in spool angle).
    output_limit : float
        Saturation, units.
    kp : float
        Hold gain, units/m.
    sequence : int
        0 steps, 1 chirp, 2 PRBS (:data:`tvc_control.excitation.KINDS`).
    guard : float
        Length error (m) beyond which the sequence stops for good.
    """

    kind = 'excitation'

    def __init__(self, rad_per_output_unit: float, output_limit: float, kp: float = EXCITATION_GAINS['kp'],
                 sequence: int = EXCITATION_GAINS['sequence'], guard: float = EXCITATION_GAINS['guard']):
        self.kp, self.guard = float(kp), float(guard)
        self.output_limit = float(output_limit)
        self.rad_per_output_unit = float(rad_per_output_unit)
        self.sequence = EXCITATION_KINDS[int(sequence)]
        self.duration, self._target = program((self.sequence,))
        self.reset()

    def update(self, error: np.ndarray, dt: float, context: Any = None) -> np.ndarray:
        """Output (units, shape (2,)) for the length error ``error`` (m); advances the sequence by ``dt`` (s)."""
        e = np.asarray(error, dtype=float)
        if np.any(np.abs(e) > self.guard):
            self.stopped = True
        u = self.kp * e
        if not self.stopped:
            u = u + self._target(self.t) / self.rad_per_output_unit
        self.t += float(dt)
        return saturate(u, self.output_limit)

    def reset(self) -> None:
        """Restart the sequence."""
        self.t = 0.0
        self.stopped = False


class ModelBasedController:
    """Speed-space control through the inverse valve model, with velocity and gravity feedforward.

    Parameters
    ----------
    hydraulics : Hydraulics
        Valve-flow model (``tvc_model.hydraulics.ValveHydraulics``).
    static_load : StaticLoad
        Gravity-balancing actuator forces of the platform and its load.
    rad_per_output_unit : float
        ``valve.rad_per_output_unit``, rad/unit.
    output_limit : float
        Saturation, units.
    kv : float
        Speed per length error, 1/s.
    ki : float
        Speed per integrated length error, 1/s^2.
    windup_limit : float, optional
        An actuator's integral is reset when ``|u|`` exceeds this, units
        (default ``output_limit``).
    """

    kind = 'model_based'

    def __init__(self, hydraulics: Hydraulics, static_load: StaticLoad, rad_per_output_unit: float,
                 output_limit: float, kv: float = MODEL_BASED_GAINS['kv'], ki: float = MODEL_BASED_GAINS['ki'],
                 windup_limit: float | None = None):
        self.hydraulics = hydraulics
        self.static_load = static_load
        self.rad_per_output_unit = float(rad_per_output_unit)
        self.output_limit = float(output_limit)
        self.kv, self.ki = float(kv), float(ki)
        self.windup_limit = float(output_limit if windup_limit is None else windup_limit)
        self.integral = np.zeros(2)    # m s

    def command(self, speeds: np.ndarray, desired: DesiredState) -> np.ndarray:
        """Unsaturated output (units) at which the valves deliver ``speeds`` (m/s) against gravity at ``desired.q``."""
        return valve_command(self.hydraulics, speeds, self.static_load.actuator_forces(desired.q),
                             self.rad_per_output_unit)

    def feedforward(self, desired: DesiredState) -> np.ndarray:
        """Output (units) for the setpoint's own actuator speeds ``J_l q_d_dot`` (zero error)."""
        return self.command(desired.length_rates, desired)

    def update(self, error: np.ndarray, dt: float, context: DesiredState) -> np.ndarray:
        """Output (units, shape (2,)) for the length error (m), ``dt`` (s) and the setpoint state."""
        if context is None:
            raise ValueError('the model-based controller needs the DesiredState as context')
        e = np.asarray(error, dtype=float)
        self.integral = self.integral + e * dt
        u = self.command(context.length_rates + self.kv * e + self.ki * self.integral, context)
        wound = np.abs(u) > self.windup_limit
        if self.ki and np.any(wound):
            self.integral[wound] = 0.0            # anti-windup reset, as the PI (sec. 6.5)
            u = self.command(context.length_rates + self.kv * e + self.ki * self.integral, context)
        return saturate(u, self.output_limit)

    def reset(self) -> None:
        """Zero both integrals."""
        self.integral = np.zeros(2)


def valve_command(hydraulics: Hydraulics, speeds: np.ndarray, forces: np.ndarray,
                  rad_per_output_unit: float) -> np.ndarray:
    """Output (units) at which each valve delivers ``speeds`` (m/s) against the rod forces ``forces`` (N).

    The inverse valve model (``spool_angle_for``), clipped to the spool stroke
    when a speed cannot be reached.
    """
    angles = [hydraulics.spool_angle_for(float(v), float(f)) for v, f in zip(speeds, forces)]
    return np.asarray(angles) / rad_per_output_unit


class GravityCompensationController:
    """``u = sat(kp e + theta_v(0, F_g(q_d)) / rad_per_output_unit)``: P plus gravity compensation.

    Parameters
    ----------
    hydraulics : Hydraulics
        Valve-flow model.
    static_load : StaticLoad
        Gravity-balancing actuator forces.
    rad_per_output_unit : float
        ``valve.rad_per_output_unit``, rad/unit.
    output_limit : float
        Saturation, units.
    kp : float
        Proportional gain, units/m.
    """

    kind = 'gravity_comp'

    def __init__(self, hydraulics: Hydraulics, static_load: StaticLoad, rad_per_output_unit: float,
                 output_limit: float, kp: float = GRAVITY_COMP_GAINS['kp']):
        self.hydraulics, self.static_load = hydraulics, static_load
        self.rad_per_output_unit = float(rad_per_output_unit)
        self.output_limit = float(output_limit)
        self.kp = float(kp)

    def compensation(self, desired: DesiredState) -> np.ndarray:
        """Output (units) at which the valves hold the table still at ``desired.q`` against gravity."""
        return valve_command(self.hydraulics, np.zeros(2), self.static_load.actuator_forces(desired.q),
                             self.rad_per_output_unit)

    def update(self, error: np.ndarray, dt: float, context: DesiredState) -> np.ndarray:
        """Output (units, shape (2,)) for the length error (m) and the setpoint state."""
        if context is None:
            raise ValueError('the gravity-compensation controller needs the DesiredState as context')
        return saturate(self.kp * np.asarray(error, dtype=float) + self.compensation(context),
                        self.output_limit)

    def reset(self) -> None:
        """Stateless: nothing to reset."""


class InverseDynamics:
    """Rod forces the setpoint's motion requires: ``F = J_l^-T (M(q_d) q_d_ddot - b(q_d, q_d_dot))``.

    ``q_d_ddot`` is the backward difference of the setpoint's ``q_rate`` over
    the control period (zero on the first period after a reset); the terms
    are those of the plant's rigid-body model (:class:`tvc_sim.dynamics.RigidBodyDynamics`).

    Parameters
    ----------
    dynamics : RigidBodyDynamics
        Of the platform, joint and load.
    """

    def __init__(self, dynamics: RigidBodyDynamics):
        self.dynamics = dynamics
        self.reset()

    def forces(self, desired: DesiredState, dt: float) -> np.ndarray:
        """Rod forces (N, positive pushes) for the setpoint ``desired`` one period ``dt`` (s) after the last."""
        q_rate = np.asarray(desired.q_rate, dtype=float)
        accel = np.zeros(2) if self._last_rate is None or dt <= 0.0 else (q_rate - self._last_rate) / dt
        self._last_rate = q_rate
        terms = self.dynamics.terms(np.asarray(desired.q, dtype=float), q_rate)
        return np.linalg.solve(terms.actuators.jacobian.T, terms.mass @ accel - terms.bias)

    def reset(self) -> None:
        """Forget the last setpoint rate."""
        self._last_rate = None


class ComputedTorqueController:
    """Computed torque with a self-tuning PD (acceleration-level PD integrated into a speed demand).

    Parameters
    ----------
    hydraulics : Hydraulics
        Valve-flow model.
    inverse_dynamics : InverseDynamics
        Rod forces along the setpoint.
    rad_per_output_unit : float
        ``valve.rad_per_output_unit``, rad/unit.
    output_limit : float
        Saturation, units.
    wn, wn_max : float
        Initial (and resting) bandwidth and its upper bound, 1/s.
    zeta : float
        Damping ratio of the error dynamics.
    gamma : float
        Adaptation rate, 1/(s^2 m^2).
    sigma : float
        Leakage of the adaptation towards ``wn``, 1/s.
    windup_limit : float
        An actuator's integral is reset when ``|u|`` exceeds this, units.
    """

    kind = 'computed_torque'

    def __init__(self, hydraulics: Hydraulics, inverse_dynamics: InverseDynamics, rad_per_output_unit: float,
                 output_limit: float, wn: float = COMPUTED_TORQUE_GAINS['wn'],
                 zeta: float = COMPUTED_TORQUE_GAINS['zeta'], wn_max: float = COMPUTED_TORQUE_GAINS['wn_max'],
                 gamma: float = COMPUTED_TORQUE_GAINS['gamma'], sigma: float = COMPUTED_TORQUE_GAINS['sigma'],
                 windup_limit: float = COMPUTED_TORQUE_GAINS['windup_limit']):
        self.hydraulics, self.inverse_dynamics = hydraulics, inverse_dynamics
        self.rad_per_output_unit = float(rad_per_output_unit)
        self.output_limit = float(output_limit)
        self.wn0, self.zeta, self.wn_max = float(wn), float(zeta), float(wn_max)
        self.gamma, self.sigma = float(gamma), float(sigma)
        self.windup_limit = float(windup_limit)
        self.reset()

    def speeds(self, error: np.ndarray, desired: DesiredState) -> np.ndarray:
        """Demanded actuator speeds ``l_d_dot + kd e + kp I`` at the current bandwidth, m/s."""
        kp, kd = self.wn ** 2, 2.0 * self.zeta * self.wn
        return desired.length_rates + kd * error + kp * self.integral

    def update(self, error: np.ndarray, dt: float, context: DesiredState) -> np.ndarray:
        """Output (units, shape (2,)) for the length error (m), ``dt`` (s) and the setpoint state."""
        if context is None:
            raise ValueError('the computed-torque controller needs the DesiredState as context')
        e = np.asarray(error, dtype=float)
        forces = self.inverse_dynamics.forces(context, dt)
        self.integral = self.integral + e * dt
        # self-tuning bandwidth (sigma-modification, Ioannou and Sun sec. 8.5.2), explicit Euler
        self.wn = np.clip(self.wn + dt * (self.gamma * e ** 2 - self.sigma * (self.wn - self.wn0)),
                          self.wn0, self.wn_max)
        u = valve_command(self.hydraulics, self.speeds(e, context), forces, self.rad_per_output_unit)
        wound = np.abs(u) > self.windup_limit
        if np.any(wound):
            self.integral[wound] = 0.0            # anti-windup reset, as the PI (sec. 6.5)
            u = valve_command(self.hydraulics, self.speeds(e, context), forces, self.rad_per_output_unit)
        return saturate(u, self.output_limit)

    def reset(self) -> None:
        """Zero the integrals, return the bandwidths to ``wn`` and forget the setpoint rate."""
        self.integral = np.zeros(2)
        self.wn = np.full(2, self.wn0)
        self.inverse_dynamics.reset()


class RobustInverseDynamicsController:
    """Robust inverse dynamics: nominal inverse model plus a boundary-layer term sized by the model-error bound.

    Parameters
    ----------
    hydraulics : Hydraulics
        Valve-flow model.
    inverse_dynamics : InverseDynamics
        Rod forces along the setpoint.
    rad_per_output_unit : float
        ``valve.rad_per_output_unit``, rad/unit.
    output_limit : float
        Saturation, units.
    kv : float
        Speed per length error, 1/s.
    spread : float
        Relative uncertainty of the delivered speed (the valve's flow gain).
    rho0 : float
        Speed-error floor, m/s.
    boundary : float
        Boundary-layer half width, m.
    """

    kind = 'robust_id'

    def __init__(self, hydraulics: Hydraulics, inverse_dynamics: InverseDynamics, rad_per_output_unit: float,
                 output_limit: float, kv: float = ROBUST_ID_GAINS['kv'], spread: float = ROBUST_ID_GAINS['spread'],
                 rho0: float = ROBUST_ID_GAINS['rho0'], boundary: float = ROBUST_ID_GAINS['boundary']):
        self.hydraulics, self.inverse_dynamics = hydraulics, inverse_dynamics
        self.rad_per_output_unit = float(rad_per_output_unit)
        self.output_limit = float(output_limit)
        self.kv, self.spread, self.rho0, self.boundary = float(kv), float(spread), float(rho0), float(boundary)

    def speeds(self, error: np.ndarray, desired: DesiredState) -> np.ndarray:
        """Demanded speeds ``l_d_dot + kv e + rho sat(e / boundary)``, m/s."""
        rho = self.spread * (np.abs(desired.length_rates) + self.kv * np.abs(error)) + self.rho0
        return desired.length_rates + self.kv * error + rho * np.clip(error / self.boundary, -1.0, 1.0)

    def update(self, error: np.ndarray, dt: float, context: DesiredState) -> np.ndarray:
        """Output (units, shape (2,)) for the length error (m), ``dt`` (s) and the setpoint state."""
        if context is None:
            raise ValueError('the robust inverse-dynamics controller needs the DesiredState as context')
        e = np.asarray(error, dtype=float)
        forces = self.inverse_dynamics.forces(context, dt)
        return saturate(valve_command(self.hydraulics, self.speeds(e, context), forces,
                                      self.rad_per_output_unit), self.output_limit)

    def reset(self) -> None:
        """Forget the setpoint rate."""
        self.inverse_dynamics.reset()


def make_controller(kind: str, *, output_limit: float | None = None, platform: Platform | None = None,
                    joint: str = 'gimbaled', load: str = 'load1', hydraulics: Hydraulics | None = None,
                    static_load: StaticLoad | None = None, dynamics: Any = None,
                    rad_per_output_unit: float | None = None, **gains: float) -> Any:
    """Build a controller of ``kind`` (:data:`KINDS`) from validated gains.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    output_limit : float, optional
        Saturation, units; default ``platform.valve.output_full_scale`` (the full spool stroke).
    platform : Platform, optional
        Source of the defaults (``load_platform()`` when omitted).
    joint, load : str
        For the default models of the :data:`MODEL_KINDS`.
    hydraulics, static_load, dynamics, rad_per_output_unit : optional
        Models of the :data:`MODEL_KINDS` (ignored by the others); when
        omitted, ``ValveHydraulics(platform)``, ``StaticLoad`` and
        ``tvc_sim.dynamics.RigidBodyDynamics`` of ``joint`` and ``load``, and
        ``platform.valve.rad_per_output_unit``.
    **gains : float
        The kind's gains (:data:`GAIN_NAMES`); missing ones take the defaults
        (:data:`CONTROLLER_GAINS`; windup_limit = output_limit).

    Raises
    ------
    ValueError
        On an unknown kind, joint or load, an unknown, non-finite or negative
        gain, or a non-positive limit.
    """
    if platform is None and (output_limit is None or kind not in ('p', 'pi')):
        platform = load_platform()
    if output_limit is None:
        output_limit = platform.valve.output_full_scale
    problems = gain_errors(kind, {**gains, 'output_limit': output_limit})
    if problems:
        raise ValueError('; '.join(problems))
    if kind == 'p':
        return PController(output_limit, **gains)
    if kind == 'pi':
        return PIController(output_limit, **gains)
    rpu = rad_per_output_unit or platform.valve.rad_per_output_unit
    if kind == 'excitation':
        return ExcitationController(rpu, output_limit, **gains)
    hydraulics = hydraulics or ValveHydraulics(platform)
    if kind in ('computed_torque', 'robust_id'):
        dynamics = dynamics or RigidBodyDynamics(platform, joint, load)   # the plant's own rigid-body model
        cls = ComputedTorqueController if kind == 'computed_torque' else RobustInverseDynamicsController
        return cls(hydraulics, InverseDynamics(dynamics), rpu, output_limit, **gains)
    if static_load is None:
        static_load = StaticLoad(PlatformKinematics(platform, joint), platform.load(load))
    if kind == 'gravity_comp':
        return GravityCompensationController(hydraulics, static_load, rpu, output_limit, **gains)
    return ModelBasedController(hydraulics, static_load, rpu, output_limit, **gains)
