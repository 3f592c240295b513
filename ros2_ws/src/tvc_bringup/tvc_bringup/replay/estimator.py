"""Offline replay of the attitude estimator (thesis sec. 5.4.1, fig. 5.7) on a recorded bag (no rclpy)."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tvc_estimation.encoder_attitude import EncoderAttitude
from tvc_estimation.estimator import AttitudeEstimator, EstimatorConfig
from tvc_estimation.estimator_params import ESTIMATOR_SPEC, estimator_config
from tvc_interfaces.msg import Attitude
from tvc_model.params import Platform, load_platform
from tvc_runtime.stamps import header_ns, header_seconds

from .bag import Bag, ReplayError, differences_from_run, infer_joint, resolve_settings

ANGLES = ('alpha', 'beta', 'theta', 'phi')
PHI_MIN_TILT = math.radians(1.0)   # phi compared only above this reference tilt (as bench_bringup_estimation_sim)
# The thesis's validation against the encoders (sec. 5.4.1, fig. 5.7), deg: (mean, max).
THESIS_ENCODER_ERROR = {'alpha': (0.2, 1.3), 'beta': (0.1, 0.6)}
_FILTER_SOURCES = (Attitude.SOURCE_COMPLEMENTARY, Attitude.SOURCE_ESTIMATOR)


def error_stats(err: np.ndarray) -> dict[str, float]:
    e = np.abs(np.asarray(err, dtype=float))
    if e.size == 0:
        return {'mean': float('nan'), 'max': float('nan'), 'samples': 0}
    return {'mean': float(np.mean(e)), 'max': float(np.max(e)), 'samples': int(e.size)}


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angle differences into [-pi, pi), rad (phi is an azimuth)."""
    return np.remainder(np.asarray(angle) + math.pi, 2.0 * math.pi) - math.pi


@dataclass
class Series4:
    """Angles (alpha, beta, theta, phi) at integer-ns stamps."""

    stamps: np.ndarray                      # int64 ns
    angles: np.ndarray                      # (n, 4) rad
    status: np.ndarray                      # Attitude STATUS_* flags

    def at(self, stamps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices into ``stamps`` and into this series of the equal stamps."""
        _, i, j = np.intersect1d(stamps, self.stamps, return_indices=True)
        return i, j


def _first_per_stamp(msgs: list[tuple[int, Any]]) -> list[tuple[int, Any]]:
    """The first message of each header stamp: a node answers the plant's re-offer of set 0 again."""
    seen: set[int] = set()
    return [(t, m) for t, m in msgs if not (header_ns(m.header) in seen or seen.add(header_ns(m.header)))]


def _attitude_series(msgs: list[tuple[int, Any]], get=lambda m: m) -> Series4:
    msgs = _first_per_stamp(msgs)
    stamps = np.array([header_ns(m.header) for _, m in msgs], dtype=np.int64)
    ang = np.array([[getattr(get(m), a) for a in ANGLES] for _, m in msgs], dtype=float).reshape(-1, 4)
    status = np.array([int(getattr(get(m), 'status', 0)) for _, m in msgs], dtype=int)
    return Series4(stamps, ang, status)


def _encoder_series(msgs: list[tuple[int, Any]], platform: Platform) -> Series4:
    """The encoders' (alpha, beta) through the encoder attitude (theta, phi of the gimbal, eq. 3.1-3.2).

    ``platform`` gives the encoders' zero offsets, taken off as the encoders node does.
    """
    enc = EncoderAttitude(platform)
    stamps, ang = [], []
    for _, m in msgs:
        pos = dict(zip(m.name, m.position))
        if 'gimbal_alpha_joint' not in pos or 'gimbal_beta_joint' not in pos:
            continue
        e = enc.update(header_seconds(m.header), pos['gimbal_alpha_joint'], pos['gimbal_beta_joint'])
        if e is not None and not (stamps and stamps[-1] == header_ns(m.header)):   # not a repeat's answer
            stamps.append(header_ns(m.header))
            ang.append([e.alpha, e.beta, e.theta, e.phi])
    return Series4(np.array(stamps, dtype=np.int64), np.array(ang, dtype=float).reshape(-1, 4),
                   np.full(len(stamps), Attitude.STATUS_CALIBRATED))


def angle_errors(est: np.ndarray, ref: np.ndarray) -> dict[str, dict[str, float]]:
    """Mean and max |est - ref| per angle, deg (phi wrapped, only where the reference tilt > PHI_MIN_TILT)."""
    d = est - ref
    d[:, 3] = wrap(d[:, 3])
    out = {}
    for i, name in enumerate(ANGLES):
        sel = ref[:, 2] > PHI_MIN_TILT if name == 'phi' else slice(None)
        out[name] = error_stats(np.degrees(d[sel, i]))
    return out


def replay_estimator(bag: Bag, filter: str | None = None, joint: str | None = None, imu: str | None = None,
                     attitude_topic: str | None = None, platform: Platform | None = None,
                     platform_file: str | None = None) -> dict:
    """Replay the bag's IMU samples through the estimator core; compare with the bag.

    Parameters
    ----------
    bag : Bag
    filter, joint, imu : str, optional
        Override the run's settings (else the bag's /parameter_events, else the
        package config; joint inferred from the bag's topics last).
    attitude_topic : str, optional
        Relative topic of the recorded estimate; default: ``attitude`` when it came
        from a filter, else ``attitude/estimate`` (the shadow estimator) when present.
    platform : Platform, optional
        The platform the estimator and the encoder reference run on (its sensor
        calibrations are taken off the recorded readings, as the nodes do);
        default: :func:`tvc_model.params.load_platform` of ``platform_file``.
    platform_file : str, optional
        Platform file or overlay; default: the run's ``platform_file`` as the bag's
        /parameter_events recorded it, else the packaged ``platform.yaml``.

    Returns
    -------
    dict
        JSON-ready summary, plus ``_rows`` (per-sample arrays for the CSV and figure).
    """
    defaults = ESTIMATOR_SPEC.defaults()
    recorded = bag.node_parameters('estimator')
    values, origin = resolve_settings({'filter': filter, 'joint': joint, 'imu': imu,
                                       'platform_file': platform_file}, recorded, defaults)
    if 'joint' not in recorded and joint is None:
        values['joint'], origin['joint'] = infer_joint(bag), 'inferred from the bag topics'
    try:
        platform = platform or load_platform(values['platform_file'])
        config = estimator_config(values)
        AttitudeEstimator(platform, config)
    except (ValueError, TypeError, KeyError) as exc:
        raise ReplayError(f'estimator settings: {exc}') from None
    imu_topic = bag.topic(f'imu/{config.imu}/data_raw')
    imu_msgs = bag.read(imu_topic)
    replay, estimator = run_estimator(platform, config, imu_msgs)
    if not len(replay.stamps):
        raise ReplayError(f'{imu_topic}: no valid IMU sample to replay')
    t0 = int(replay.stamps[0])
    result: dict[str, Any] = {
        'what': 'estimator', 'bag': str(bag.path), 'imu_topic': imu_topic,
        'settings': {k: values[k] for k in ('filter', 'joint', 'imu')},
        'settings_origin': {k: origin[k] for k in ('filter', 'joint', 'imu')},
        'platform_file': {'file': values['platform_file'] or 'the packaged platform.yaml',
                          'origin': origin['platform_file']},
        'differs_from_run': differences_from_run(values, recorded,
                                                 ('filter', 'joint', 'imu', 'weight', 'platform_file')),
        'samples': int(len(replay.stamps)), 'counters': vars(estimator.counters).copy(),
        'calibrated': bool(estimator.calibrated),
        'gyro_bias_rad_s': estimator.gyro_bias.tolist(), 'accel_bias_m_s2': estimator.accel_bias.tolist()}
    rows = {'stamp_ns': replay.stamps, 'replay': replay}

    # (a) the recorded estimate
    recorded_topic = _recorded_attitude_topic(bag, attitude_topic)
    if recorded_topic is not None:
        msgs = bag.read(recorded_topic)
        rec = _attitude_series(msgs)
        sources = sorted({int(m.source) for _, m in msgs})
        same_filter = all(s in _FILTER_SOURCES for s in sources)
        r = result['recorded'] = {
            'topic': recorded_topic, 'sources': sources, 'from_a_filter': same_filter,
            'messages': int(len(rec.stamps)),
            'missing_in_bag': int(len(np.setdiff1d(rec.stamps, replay.stamps))),
            'replayed': 'every IMU sample of the bag', 'missed_by_node': 0, 'lost_by_recorder': 0,
            'took_another_copy': 0}
        compared = replay
        reoffered = len(imu_msgs) - len({header_ns(m.header) for _, m in imu_msgs})
        r['reoffered_samples'] = reoffered
        if same_filter and (reoffered or len(np.setdiff1d(replay.stamps, rec.stamps))):
            compared, skipped, lost, other_copy = replay_as_received(platform, config, imu_msgs, rec)
            r['missed_by_node'], r['lost_by_recorder'] = len(skipped), len(lost)
            r['took_another_copy'] = len(other_copy)
            if skipped:
                r['replayed'] = f'the {len(compared.stamps) + len(lost)} IMU samples the node received'
                r['first_missed_s'] = float((skipped[0] - t0) * 1e-9)
            r['full_replay_max_abs_diff_rad'] = _compare(replay, rec)[0]
        r['max_abs_diff_rad'], r['matched'], r['status_differs'], r['first_difference_s'] = _compare(
            compared, rec, t0)
        r['reproduced'] = bool(same_filter and r['matched'] == len(rec.stamps) and r['status_differs'] == 0
                               and max(r['max_abs_diff_rad'].values()) <= 1e-12)
        notes = []
        if not same_filter:
            notes.append(f'the recorded attitude is not an IMU filter\'s (source {sources}): '
                         'not a determinism check')
        if r['missing_in_bag']:
            notes.append(f'{r["missing_in_bag"]} estimates have no IMU sample in the bag: the recorder missed '
                         'samples the estimator received (sensor-data QoS is best effort)')
        if r.get('missed_by_node'):
            notes.append(f'the estimator node missed {r["missed_by_node"]} of the bag\'s IMU samples (first at '
                         f't = {r["first_missed_s"]:.2f} s; a late start or best-effort QoS): the replay skips them '
                         'to reproduce its estimates; the errors below are of the replay of every sample')
        if r.get('took_another_copy'):
            notes.append(f'the plant re-offered {reoffered} samples (set 0, until the graph answered); the node '
                         f'took another copy than the bag\'s first at {r["took_another_copy"]} stamp(s)')
        if r.get('lost_by_recorder'):
            notes.append(f'the recorder lost {r["lost_by_recorder"]} of the estimates (e.g. it subscribed '
                         'after the first ones)')
        if notes:
            r['note'] = '; '.join(notes)
        i, j = rec.at(replay.stamps)
        rows['recorded'] = (rec, i, j)

    # (b) references: ground truth and, on the gimbal, the encoders
    calibrated = (replay.status & Attitude.STATUS_CALIBRATED) != 0
    result['window_start_s'] = float((replay.stamps[calibrated][0] - t0) * 1e-9) if calibrated.any() else None
    result['errors'] = {}
    refs = {}
    gt = bag.find('sim/ground_truth')
    if gt is not None and bag.reader.topics[gt].message_count:
        refs['ground_truth'] = (gt, _attitude_series(bag.read(gt), get=lambda m: m.attitude))
    js = bag.find('gimbal/joint_states')
    if js is not None and bag.reader.topics[js].message_count:
        refs['encoders'] = (js, _encoder_series(bag.read(js), platform))
    for name, (topic, ref) in refs.items():
        i, j = ref.at(replay.stamps)
        rows[name] = (ref, i, j)
        keep = calibrated[i]
        if keep.any():       # errors only of a calibrated filter (before, it reports its start-up)
            result['errors'][name] = {'topic': topic, 'samples': int(np.sum(keep)),
                                      **angle_errors(replay.angles[i[keep]], ref.angles[j[keep]])}
    result['_rows'] = rows
    return result


def run_estimator(platform: Platform, config: EstimatorConfig,
                  imu_msgs: list[tuple[int, Any]]) -> tuple[Series4, AttitudeEstimator]:
    """The estimates of IMU messages, fed as ``EstimatorNode._on_imu`` does, in recorded order."""
    estimator = AttitudeEstimator(platform, config)
    stamps, angles, status = [], [], []
    for _, msg in imu_msgs:
        key = header_ns(msg.header)
        gyro = np.array([msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z])
        accel = np.array([msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z])
        est = estimator.update(header_seconds(msg.header), gyro, accel)
        if est is not None and not (stamps and stamps[-1] == key):   # a repeat is answered, not re-estimated
            stamps.append(key)
            angles.append([est.alpha, est.beta, est.theta, est.phi])
            status.append(est.status)
    return Series4(np.array(stamps, dtype=np.int64), np.array(angles, dtype=float).reshape(-1, 4),
                   np.array(status, dtype=int)), estimator


def replay_as_received(platform: Platform, config: EstimatorConfig, imu_msgs: list[tuple[int, Any]],
                       rec: Series4) -> tuple[Series4, list[int], list[int], list[int]]:
    """Replay the IMU samples the estimator node received, told from the estimates it published.

    The node publishes one estimate per accepted sample; a rejected sample
    (duplicate stamp, out of order, non-finite) leaves the filter untouched.
    Two things make the bag's samples differ from the node's:

    * the lock-step plant re-offers sensor set 0 until the graph answers, each
      time read afresh (new noise): the node accepted whichever copy reached it
      first, which is not necessarily the bag's first; of the samples sharing a
      recorded stamp, the one that reproduces the recorded estimate is fed;
    * a sample without a recorded estimate was either missed by the node
      (best-effort QoS) or processed with its estimate lost by the recorder
      (e.g. not yet subscribed): it is fed exactly when feeding it, and not
      skipping it, reproduces the next recorded estimate.

    Greedy, one decision per stamp.

    Returns
    -------
    Series4, list of int, list of int, list of int
        The estimates at recorded stamps; stamps (ns) judged missed by the node;
        stamps judged processed with the estimate lost; stamps where the node
        took another copy than the bag's first.
    """
    index = {int(s): k for k, s in enumerate(rec.stamps)}
    by_stamp: dict[int, list[tuple]] = {}
    for _, m in imu_msgs:
        by_stamp.setdefault(header_ns(m.header), []).append((
            header_seconds(m.header),
            np.array([m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]),
            np.array([m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z])))
    order = list(by_stamp)

    def clone(e: AttitudeEstimator) -> AttitudeEstimator:
        return copy.deepcopy(e, {id(e.platform): e.platform})

    def same(x, key: int) -> bool:
        k = index[key]
        return x is not None and x.status == rec.status[k] and bool(np.all(
            np.array([x.alpha, x.beta, x.theta, x.phi]) == rec.angles[k]))

    def feed_recorded(e: AttitudeEstimator, key: int):
        """Feed the copy at ``key`` that reproduces the recorded estimate (else the first).

        Returns the estimator, the estimate and the index of the copy fed.
        """
        for c, sample in enumerate(by_stamp[key]):
            trial = clone(e)
            x = trial.update(*sample)
            if same(x, key):
                return trial, x, c
        x = e.update(*by_stamp[key][0])
        return e, x, 0

    def agrees(e: AttitudeEstimator, start: int) -> bool:
        """Whether ``e`` reproduces the next recorded estimate, skipping unrecorded stamps on the way."""
        for key in order[start:]:
            if key in index:
                return same(feed_recorded(clone(e), key)[1], key)
        return False

    est = AttitudeEstimator(platform, config)
    stamps, angles, status, skipped, lost, other_copy = [], [], [], [], [], []
    for n, key in enumerate(order):
        if key in index:
            est, x, c = feed_recorded(est, key)
            if c:
                other_copy.append(key)
            if x is not None:
                stamps.append(key)
                angles.append([x.alpha, x.beta, x.theta, x.phi])
                status.append(x.status)
            continue
        trial = clone(est)
        if trial.update(*by_stamp[key][0]) is not None and agrees(trial, n + 1) and not agrees(est, n + 1):
            est = trial
            lost.append(key)
        else:
            skipped.append(key)
    return (Series4(np.array(stamps, dtype=np.int64), np.array(angles, dtype=float).reshape(-1, 4),
                    np.array(status, dtype=int)), skipped, lost, other_copy)


def _compare(replay: Series4, rec: Series4, t0: int | None = None) -> tuple[dict, int, int, float | None]:
    """Max |replay - recorded| per angle (rad), matched samples, status differences, first difference (s)."""
    i, j = rec.at(replay.stamps)
    diff = np.abs(replay.angles[i] - rec.angles[j])
    diff[:, 3] = np.abs(wrap(replay.angles[i, 3] - rec.angles[j, 3]))
    worst = {a: float(diff[:, k].max()) if len(i) else float('nan') for k, a in enumerate(ANGLES)}
    first = _first_difference(replay.stamps[i], diff, t0 if t0 is not None else int(replay.stamps[0]))
    return worst, int(len(i)), int(np.sum(replay.status[i] != rec.status[j])), first


def _recorded_attitude_topic(bag: Bag, requested: str | None) -> str | None:
    if requested is not None:
        return bag.topic(requested)
    candidates = [t for t in (bag.find('attitude'), bag.find('attitude/estimate'))
                  if t is not None and bag.reader.topics[t].message_count]
    for t in candidates:
        if all(int(m.source) in _FILTER_SOURCES for _, m in bag.read(t)[:1]):
            return t
    return candidates[0] if candidates else None


def _first_difference(stamps: np.ndarray, diff: np.ndarray, t0: int) -> float | None:
    bad = np.flatnonzero(np.any(diff > 1e-12, axis=1))
    return float((stamps[bad[0]] - t0) * 1e-9) if len(bad) else None
