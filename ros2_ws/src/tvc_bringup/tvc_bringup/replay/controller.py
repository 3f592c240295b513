"""Offline replay of the controller core through the node's demand gate on a recorded bag (no rclpy)."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from tvc_control.actuator_targets import ActuatorTargets
from tvc_control.demand_gate import STAMP_TOLERANCE as _STAMP_TOLERANCE
from tvc_control.demand_gate import Demand, DemandGate
from tvc_control.controller_params import controller_spec
from tvc_control.controllers import GAIN_NAMES, KINDS, make_controller
from tvc_interfaces.msg import ValveDemand
from tvc_model.kinematics import JOINTS, PlatformKinematics
from tvc_model.params import ParameterError, Platform, load_platform
from tvc_runtime.stamps import header_ns, header_seconds

from .bag import Bag, ReplayError, differences_from_run, infer_joint, resolve_settings

OUTPUT_TOLERANCE = 1e-9            # units: a replayed demand this close to the recorded one is equal
LENGTH_TOLERANCE = 1e-12           # m
# Clocks of the controller replay's stale checks: the attitude stamp or the bag log time.
CLOCKS = ('stamp', 'log')


def controller_defaults(platform: Platform) -> dict[str, Any]:
    """The controller node's parameter defaults on ``platform`` (its spec, :mod:`tvc_control.controller_params`)."""
    return controller_spec(platform).defaults()


def _matches(d: Demand, rec) -> bool:
    return (d.status == rec.status
            and np.all(np.abs(d.output - np.asarray(rec.output)) <= OUTPUT_TOLERANCE)
            and np.all(np.abs(d.desired - np.asarray(rec.length_desired)) <= LENGTH_TOLERANCE))


def replay_controller(bag: Bag, controller: str | None = None, joint: str | None = None,
                      load: str | None = None, gains: dict[str, float] | None = None,
                      output_limit: float | None = None, stale_periods: int | None = None,
                      attitude_topic: str | None = None, clock: str = 'stamp',
                      platform: Platform | None = None,
                      setpoint_stale_periods: int | None = None) -> dict:
    """Replay the bag's attitude and setpoints through the controller core; compare with valves/demand.

    Parameters
    ----------
    bag : Bag
    controller, joint, load : str, optional
        Override the run's settings (else the bag's /parameter_events, else the
        package defaults; joint inferred from the bag's topics last).
    gains : dict, optional
        ``kp``, ``ki``, ``kv``, ``windup_limit`` of the chosen kind.
    output_limit : float, optional
        Units.
    stale_periods, setpoint_stale_periods : int, optional
        The controller's staleness limits of the attitude and the setpoint, periods.
    attitude_topic : str, optional
        Relative topic the controller subscribed (default ``attitude``).
    clock : str
        The node clock at each attitude, for the stale checks: ``stamp`` (the
        attitude's stamp: in lock-step the plant publishes the clock of period k+1
        only after command k, so the controller handles set k at t_k) or ``log``
        (the bag's log time: the recorder's receive time, which lags when the
        recorder falls behind).
    platform : Platform, optional

    Returns
    -------
    dict
        JSON-ready summary, plus ``_rows`` for the CSV and figure.
    """
    platform = platform or load_platform()
    defaults = controller_defaults(platform)
    recorded = bag.node_parameters('controller')
    cli = {'controller': controller, 'joint': joint, 'load': load, 'output_limit': output_limit,
           'stale_periods': stale_periods, 'setpoint_stale_periods': setpoint_stale_periods}
    kind = controller or recorded.get('controller') or defaults['controller']
    if clock not in CLOCKS:
        raise ReplayError(f'clock {clock!r}: expected one of {list(CLOCKS)}')
    if kind not in KINDS:
        raise ReplayError(f'controller {kind!r} unknown; expected one of {list(KINDS)}')
    unknown = sorted(set(gains or {}) - set(GAIN_NAMES[kind]))
    if unknown:
        raise ReplayError(f'the {kind} controller has no gain {unknown[0]!r} (it has {list(GAIN_NAMES[kind])})')
    cli.update({f'{kind}.{g}': v for g, v in (gains or {}).items()})
    values, origin = resolve_settings(cli, recorded, defaults)
    if 'joint' not in recorded and joint is None:
        values['joint'], origin['joint'] = infer_joint(bag), 'inferred from the bag topics'
    if values['joint'] not in JOINTS:
        raise ReplayError(f'joint {values["joint"]!r}: expected one of {list(JOINTS)}')
    gain_values = {g: values[f'{kind}.{g}'] for g in GAIN_NAMES[kind]}
    try:
        platform.load(values['load'])
        core = make_controller(kind, output_limit=values['output_limit'], platform=platform,
                               joint=values['joint'], load=values['load'], **gain_values)
    except (ValueError, ParameterError) as exc:
        raise ReplayError(f'controller settings: {exc}') from None
    targets = ActuatorTargets(PlatformKinematics(platform, values['joint']))
    period = 1.0 / values['rate']
    att_topic = bag.topic(attitude_topic or 'attitude')
    sp_topic = bag.topic('attitude/setpoint')
    dem_topic = bag.topic('valves/demand')

    recorded_demands: dict[int, Any] = {}
    watchdog = repeated_demands = 0
    for _, d in bag.read(dem_topic):
        key = header_ns(d.header)
        first = recorded_demands.get(key)
        if first is None:
            recorded_demands[key] = d
        elif d == first:                # the same demand again: the answer to a repeated attitude
            repeated_demands += 1
        else:                           # another demand at one stamp: the node's watchdog null
            watchdog += 1
            if first.status == ValveDemand.STATUS_STALE_FEEDBACK:
                recorded_demands[key] = d
    events = bag.merged([att_topic, sp_topic])
    setpoints = [m for t, _, m in events if t == sp_topic]

    naive = DemandGate(core, targets, period, values['stale_periods'], values['setpoint_stale_periods'])
    resolved = DemandGate(copy.deepcopy(core), targets, period, values['stale_periods'],
                          values['setpoint_stale_periods'])
    rows = []
    explained, unexplained = [], []
    unmatched = 0
    t0 = None
    for topic, log_time, msg in events:
        if topic == sp_topic:
            naive.on_setpoint(msg)
            resolved.on_setpoint(msg)
            continue
        key = header_ns(msg.header)
        t0 = key if t0 is None else t0
        if clock == 'stamp':        # lock-step: set k is handled at sim time t_k, its stamp
            now = header_seconds(msg.header)
        else:                       # the recorder's receive time (None before the first /clock)
            now = log_time * 1e-9 if log_time else None
        bag_order_setpoint = _setpoint_stamp(naive.setpoint_for(header_seconds(msg.header)))
        repeats = naive.repeats
        a = naive.on_attitude(msg, now)
        if naive.repeats > repeats:     # the plant's re-offer of set 0: not a new period
            continue
        rec = recorded_demands.get(key)
        if rec is None:
            resolved.on_attitude(msg, now)
            unmatched += 1
            continue
        b, used, why = _resolve(resolved, msg, now, rec, setpoints)
        t = (key - t0) * 1e-9
        entry = {'t_s': round(t, 6), 'stamp_ns': key,
                 'max_abs_diff': float(np.max(np.abs(a.output - np.asarray(rec.output, dtype=float))))}
        if why is not None:
            unexplained.append({**entry, 'reason': why})
        elif not _matches(a, rec):
            explained.append({**entry, 'reason': f'the controller used the setpoint stamped {used}; the bag '
                                                 f'logs {bag_order_setpoint} before this attitude '
                                                 '(setpoint arrival order)'})
        rows.append((t, key, a, b, rec))
    if not rows:
        raise ReplayError(f'{dem_topic}: no demand has the stamp of an attitude on {att_topic}')

    out_a = np.array([r[2].output for r in rows])
    out_b = np.array([r[3].output for r in rows])
    out_rec = np.array([list(r[4].output) for r in rows], dtype=float)
    result = {
        'what': 'controller', 'bag': str(bag.path), 'topics': {'attitude': att_topic, 'setpoint': sp_topic,
                                                               'demand': dem_topic},
        'settings': {'controller': kind, 'joint': values['joint'], 'load': values['load'],
                     'gains': gain_values, 'output_limit': values['output_limit'],
                     'stale_periods': values['stale_periods'],
                     'setpoint_stale_periods': values['setpoint_stale_periods'], 'period_s': period,
                     'clock': clock},
        'settings_origin': {k: origin[k] for k in ('controller', 'joint', 'load', 'output_limit',
                                                    'stale_periods', 'setpoint_stale_periods')},
        'differs_from_run': differences_from_run({**values, 'controller': kind}, recorded,
                                                  ('controller', 'joint', 'load', *cli)),
        'periods': len(rows), 'recorded_demands': len(recorded_demands) + watchdog,
        'watchdog_demands': watchdog, 'repeated_demands': repeated_demands,
        'repeated_attitudes': naive.repeats, 'attitudes_without_demand': unmatched,
        'bag_order': {'max_abs_output_diff': np.max(np.abs(out_a - out_rec), axis=0).tolist(),
                      'periods_differing': int(sum(not _matches(r[2], r[4]) for r in rows)),
                      'status_differs': int(sum(r[2].status != r[4].status for r in rows))},
        'resolved': {'max_abs_output_diff': np.max(np.abs(out_b - out_rec), axis=0).tolist(),
                     'periods_differing': int(sum(not _matches(r[3], r[4]) for r in rows)),
                     'explained_by_setpoint_order': len(explained), 'unexplained': len(unexplained)},
        'differences': explained + unexplained}
    result['_rows'] = rows
    return result


def _setpoint_stamp(sp) -> str:
    return 'none' if sp is None else f'{header_seconds(sp.header):.6f} s'


def _resolve(replica: DemandGate, msg, now, rec, setpoints: list) -> tuple[Demand, str, str | None]:
    """Demand of ``replica`` with the setpoint that reproduces ``rec``.

    Tries the replica's own (bag-order) setpoint first, then every setpoint recorded
    within the stale limit before the attitude's stamp (latest first), then none.
    Returns the demand, the stamp of the setpoint used, and None when the
    recorded demand was reproduced, else why not (the bag-order result is kept).
    """
    state = replica.snapshot()
    bag_order = replica.setpoint_for(header_seconds(msg.header))
    first = replica.on_attitude(msg, now)
    if _matches(first, rec):
        return first, _setpoint_stamp(replica.setpoint_for(header_seconds(msg.header))), None
    first_state = replica.snapshot()
    stamp = header_seconds(msg.header)
    window = [sp for sp in setpoints
              if stamp - replica.setpoint_limit - _STAMP_TOLERANCE <= header_seconds(sp.header)
              <= stamp + _STAMP_TOLERANCE]
    same_lengths = None         # (setpoint, output difference) of a candidate giving the recorded l_d
    for sp in sorted(window, key=stamp_seconds_key, reverse=True) + [None]:
        replica.restore(state)
        replica.clear_setpoints()
        if sp is not None:
            replica.keep_setpoint(sp)
        replica.setpoint_invalid = ''
        trial = replica.on_attitude(msg, now)
        if _matches(trial, rec):
            return trial, _setpoint_stamp(sp), None
        if same_lengths is None and trial.status == rec.status and \
                np.all(np.abs(trial.desired - np.asarray(rec.length_desired)) <= LENGTH_TOLERANCE):
            same_lengths = (sp, float(np.max(np.abs(trial.output - np.asarray(rec.output, dtype=float)))))
    replica.restore(first_state)
    if first.status != rec.status:
        why = f'recorded status {rec.status} ({rec.reason or "ok"}), replay {first.status} ({first.reason or "ok"})'
    elif same_lengths is not None:
        why = (f'the setpoint stamped {_setpoint_stamp(same_lengths[0])} gives the recorded desired lengths '
               f'but the output differs by {same_lengths[1]:.3g} units (another controller kind, gains or '
               'integral state)')
    else:
        why = 'no recorded setpoint reproduces the recorded desired lengths'
    return first, _setpoint_stamp(bag_order), why


def stamp_seconds_key(sp) -> float:
    return header_seconds(sp.header)
