"""Parameters of the ``controller`` node (ROS-free): the one place their defaults are written.

Output units: ``valve.output_full_scale`` (200 units = 14.4 deg of spool,
sec. 5.2).  ``output_limit`` and the windup limits default to that full scale
and ``rate`` to ``daq.rate``, so the spec is built for a platform
(:func:`controller_spec`).  The gains default to the thesis's
(:data:`tvc_control.controllers.CONTROLLER_GAINS`); the gain names of each
kind are :data:`tvc_control.controllers.GAIN_NAMES`.

Anti-windup limit (sec. 6.5): an actuator's integral is reset when
``|kp e + ki I|`` exceeds it.  The default is the valve saturation: integrating
while the valve is saturated is what winds the integral up (after a setpoint
jump the P part alone saturates), while on the circle of sec. 6.1.3 the
tracking output stays below about 100 units (its 66 mm/s peak actuator speed
needs about 45 units with the valve model), so a lower limit would reset the
integral exactly where it is meant to remove the tracking lag.
"""

from __future__ import annotations

from tvc_model.kinematics import DEFAULT_JOINT, JOINTS
from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import DEFAULT_LOAD, PLATFORM_FILE, Platform
from tvc_runtime.authentication import auth_params

from .controllers import CONTROLLER_GAINS, GAIN_NAMES, KINDS

#: A gain changed at run time stays within [0, LIVE_GAIN_FACTOR x its default] (a zero default
#: stays zero); a wider gain only at start-up (``--params-file``, ``-p``), where it is deliberate.
LIVE_GAIN_FACTOR = 3.0
#: Unit, range and description of each gain (the same gain name means the same thing in every kind).
_GAINS = {
    ('p', 'kp'): ('units/m', 0.0, 1.0e8, 'P gain (sec. 5.2: no overshoot on a step, fig. 5.4)'),
    ('pi', 'kp'): ('units/m', 0.0, 1.0e8, 'PI proportional gain (sec. 6.5)'),
    ('pi', 'ki'): ('units/(m s)', 0.0, 1.0e9, 'PI integral gain (sec. 6.5)'),
    ('model_based', 'kv'): ('1/s', 0.0, 1.0e3, 'demanded actuator speed per length error '
                            '(kv T = 0.3 at T = 20 ms)'),
    ('model_based', 'ki'): ('1/s^2', 0.0, 1.0e5, 'demanded actuator speed per integrated length error '
                            '(0: the gravity feedforward removes the static load)'),
    ('gravity_comp', 'kp'): ('units/m', 0.0, 1.0e8, 'P gain under the gravity compensation (sec. 5.2 gain; '
                             'Takegaki and Arimoto 1981)'),
    ('computed_torque', 'wn'): ('1/s', 1.0e-3, 1.0e2, 'resting bandwidth of the error dynamics '
                                'e_ddot + 2 zeta wn e_dot + wn^2 e = 0'),
    ('computed_torque', 'zeta'): ('1', 0.0, 10.0, 'damping ratio of the error dynamics'),
    ('computed_torque', 'wn_max'): ('1/s', 1.0e-3, 1.0e2, 'upper bound of the self-tuned bandwidth '
                                    '(2 zeta wn_max T <= 0.3 keeps the delayed loop damped)'),
    ('computed_torque', 'gamma'): ('1/(s^2 m^2)', 0.0, 1.0e12, 'bandwidth adaptation rate: '
                                   'wn_dot = gamma e^2 - sigma (wn - wn_0)'),
    ('computed_torque', 'sigma'): ('1/s', 0.0, 1.0e3, 'leakage of the adapted bandwidth back to wn '
                                   '(sigma-modification)'),
    ('robust_id', 'kv'): ('1/s', 0.0, 1.0e3, 'demanded actuator speed per length error'),
    ('robust_id', 'spread'): ('1', 0.0, 10.0, 'relative bound of the model\'s speed error (the valve '
                              'flow-gain spread)'),
    ('robust_id', 'rho0'): ('m/s', 0.0, 1.0, 'floor of the model\'s speed-error bound (leakage, friction)'),
    ('robust_id', 'boundary'): ('m', 1.0e-6, 0.1, 'boundary-layer half width of the robust term'),
    ('excitation', 'kp'): ('units/m', 0.0, 1.0e8, 'hold gain under the identification excitation '
                           '(tvc_control.excitation)'),
    ('excitation', 'sequence'): ('', 0, 2, 'identification sequence: 0 steps, 1 chirp, 2 PRBS'),
    ('excitation', 'guard'): ('m', 1.0e-4, 0.1, 'actuator length error that stops the excitation for good'),
}


def gain_param(kind: str, gain: str, platform: Platform) -> Param:
    """The ``<kind>.<gain>`` parameter (windup limits default to the valve saturation unless the kind sets one)."""
    if gain == 'windup_limit':
        return Param(f'{kind}.windup_limit', CONTROLLER_GAINS[kind].get('windup_limit',
                                                                       platform.valve.output_full_scale),
                     'an actuator\'s integral is reset when |output| exceeds this (sec. 6.5; '
                     'default: the valve saturation, half of it for computed_torque; a safety limit: '
                     'read-only at run time)', 'units', lo=1.0e-6, hi=1.0e6)
    unit, lo, hi, text = _GAINS[(kind, gain)]
    default = CONTROLLER_GAINS[kind][gain]
    live = (lo, min(hi, LIVE_GAIN_FACTOR * default)) if gain in ('kp', 'ki', 'kv') else None
    guard = gain == 'guard'      # bounds what the law may do to the rig: a safety parameter
    return Param(f'{kind}.{gain}', default, text + ('; a safety limit: read-only at run time' if guard else ''),
                 unit, lo=lo, hi=hi, dynamic=not guard, live=live)


def controller_spec(platform: Platform) -> ParamSpec:
    """The controller node's parameters for ``platform``."""
    valve = platform.valve
    return ParamSpec('controller', [
        PLATFORM_FILE,
        Param('controller', KINDS[0], 'control law: P (sec. 5.2), PI with anti-windup (sec. 6.5), '
              'model-based, identification excitation, or the future work of sec. 7.1: gravity '
              'compensation, computed torque with a self-tuning PD, robust inverse dynamics (a start-up '
              'choice: never switched under a running rig)', choices=KINDS, safety=True),
        *(gain_param(kind, g, platform) for kind in KINDS for g in GAIN_NAMES[kind]),
        Param('output_limit', valve.output_full_scale, 'output saturation (full spool stroke = '
              'valve.output_full_scale; a safety limit: read-only at run time)', 'units', lo=1.0e-6,
              hi=valve.output_full_scale),
        Param('joint', DEFAULT_JOINT, 'platform joint: actual lengths from alpha/beta (gimbaled) or '
              'from theta/phi (homokinetic)', choices=JOINTS),
        Param('load', DEFAULT_LOAD, 'payload of the model-based gravity compensation (platform.yaml '
              'loads)', choices=tuple(platform.loads), dynamic=True),
        Param('stale_periods', 5, 'control periods without an attitude before a null demand (a safety '
              'limit: read-only at run time)', lo=1, hi=10000),
        Param('setpoint_stale_periods', 2, 'control periods the setpoint used may lag the attitude '
              'before a null demand (a dead trajectory node nulls the valves within two periods; a '
              'safety limit: read-only at run time)', lo=1, hi=10000),
        Param('await_setpoint', False, 'lock-step: hold an attitude that arrives before its setpoint '
              'until the setpoint comes (a run independent of process scheduling; the graph sets it '
              'in lock-step)'),
        Param('setpoint_wait', 0.75, 'wall time an attitude is held for its setpoint (await_setpoint): '
              'above the plant\'s re-offer of set 0 (0.5 s), below its command_timeout (1 s)', 's',
              lo=0.001, hi=10.0),
        Param('rate', platform.daq.rate, 'control rate: stale detection and nominal dt (default: the '
              'DAQ rate)', 'Hz', lo=1.0, hi=1000.0),
        *auth_params(sender='controller', accept='estimator'),   # signs valves/demand, checks attitude
    ])
