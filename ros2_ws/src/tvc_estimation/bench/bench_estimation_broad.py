"""Inclination RMSE of the unconstrained estimator on six BROAD trials, beside VQF.

BROAD (Laidig, Caruso, Cereatti, Seel, Data 2021; CC BY 4.0) gives real IMU
data at 285.7 Hz with an optical reference orientation of the IMU frame with
respect to an ENU frame (``opt_quat``, [w, x, y, z], NaN where the markers were
lost).  The reference is already expressed for the IMU frame (its README); the
inclination error is the angle between the reference and the estimated vertical
axis, both in the IMU frame, which does not depend on the unobservable heading.
As in the BROAD evaluation the error counts on the ``movement`` samples only.

Both filters get exactly the same samples: each trial decimated by 6 to
47.6 Hz (block means of the gyro and the accelerometer over the 6 raw samples,
i.e. the mean rate over each output interval; the reference at the block's last
sample).  ``tvc`` is :class:`tvc_estimation.estimator.AttitudeEstimator`
(its own 2 s rest calibration of the gyro bias), fed sample by sample, with
``filter='inclination'`` (in-sample lines at its defaults) and
``filter='inertial'`` (:mod:`tvc_estimation.inertial_inclination`: VQF's
structure with a coning-corrected strapdown and bias tracking at rest and in
motion); ``vqf`` is ``vqf.VQF`` (6D, default parameters; the PyPI package
``vqf`` 2.1.2, the authors' C++ core), fed the same arrays.

The accelerometer range of the estimator is set to BROAD's IMU (+-16 g) in a
copy of the platform, so that the MPU-6050's +-2 g saturation check does not
reject BROAD's fast trials.

Held-out figures (leave-one-out, :func:`tvc_estimation.holdout.leave_one_out`):
the ``inertial`` filter's motion bias gain and gate are chosen from :data:`INERTIAL_GRID`
on five trials and scored on the sixth, for each trial, at the decimated
47.6 Hz and at the native 285.7 Hz (block size 1: the raw samples), beside
VQF on the same samples.  The in-sample lines are the ``inclination``
filter's at its defaults (tuned on these six trials).

Run: ``python ros2_ws/src/tvc_estimation/bench/bench_estimation_broad.py [data_dir] [--no-native]``
(``--no-native`` leaves out the 285.7 Hz held-out figures: six times the samples).
"""

from __future__ import annotations

import dataclasses
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from vqf import VQF

from tvc_estimation.estimator import AttitudeEstimator, EstimatorConfig
from tvc_estimation.holdout import leave_one_out
from tvc_model.params import load_platform

#: The shared BROAD trials: ``shared/data/broad`` beside the checkout (main or a worktree of it).
DATA_DIR = next((p / 'shared' / 'data' / 'broad' for p in Path(__file__).resolve().parents
                 if (p / 'shared' / 'data' / 'broad').is_dir()), Path('shared/data/broad'))
DECIMATION = 6
BROAD_ACCEL_RANGE = 16 * 9.81     # m/s^2, the BROAD IMU's range (myon aktos-t, +-16 g)
#: (inertial_ki 1/s, inertial_bias_gate m/s^2) the leave-one-out protocol chooses from (VQF's 3 s
#: low-pass): the bias learning in motion at two rates, from samples within two distances of
#: gravity alone (at rest it always learns).
INERTIAL_GRID = tuple((ki, gate) for gate in (0.6, 1.0) for ki in (0.02, 0.05))


def decimate(trial: dict, factor: int = DECIMATION) -> dict:
    """Block means of gyro and accelerometer, reference and movement at each block's end."""
    n = (len(trial['imu_gyr']) // factor) * factor
    blocks = lambda a: a[:n].reshape(-1, factor, a.shape[1]).mean(axis=1)  # noqa: E731
    last = slice(factor - 1, n, factor)
    return {'gyr': np.ascontiguousarray(blocks(trial['imu_gyr'])),
            'acc': np.ascontiguousarray(blocks(trial['imu_acc'])),
            'quat': trial['opt_quat'][last], 'movement': trial['movement'][last],
            'ts': factor / float(trial['sampling_rate'])}


def vertical_in_sensor(quat_wxyz: np.ndarray) -> np.ndarray:
    """The reference frame's z axis in the IMU frame, one row per sample (third row of R)."""
    return Rotation.from_quat(quat_wxyz[:, [1, 2, 3, 0]]).as_matrix()[:, 2, :]


def inclination_rmse(up_est: np.ndarray, quat_ref: np.ndarray, mask: np.ndarray) -> float:
    """RMS angle between the estimated and reference vertical in the sensor frame, deg."""
    ok = mask & np.all(np.isfinite(quat_ref), axis=1)
    ref = vertical_in_sensor(quat_ref[ok])
    est = up_est[ok] / np.linalg.norm(up_est[ok], axis=1)[:, None]
    cos = np.clip(np.sum(ref * est, axis=1), -1.0, 1.0)
    return float(np.degrees(np.sqrt(np.mean(np.arccos(cos) ** 2))))


def run_tvc(d: dict, platform, kind: str = 'inclination', **gains: float) -> np.ndarray:
    """Up direction in S after every sample (rows), from the estimator's ``kind`` filter and ``gains``."""
    est = AttitudeEstimator(platform, EstimatorConfig(filter=kind, **gains))
    up = np.empty_like(d['acc'])
    for k in range(len(up)):
        e = est.update(k * d['ts'], d['gyr'][k], d['acc'][k])
        up[k] = e.rotation[2, :]
    return up


def run_vqf(d: dict) -> np.ndarray:
    """Up direction in S after every sample (rows), from VQF 6D."""
    f = VQF(d['ts'])
    out = f.updateBatch(d['gyr'], d['acc'])
    return vertical_in_sensor(out['quat6D'])


def held_out(trials: dict[str, dict], factor: int, platform, rate: str) -> None:
    """Print the leave-one-out held-out RMSE of each trial at ``rate`` beside VQF, and their means."""
    data = {name: decimate(t, factor) for name, t in trials.items()}
    scores = {(ki, gate): {name: inclination_rmse(run_tvc(d, platform, 'inertial', inertial_ki=ki,
                                                          inertial_bias_gate=gate), d['quat'], d['movement'])
                           for name, d in data.items()} for ki, gate in INERTIAL_GRID}
    tvc, ref = [], []
    for fold in leave_one_out(scores):
        d = data[fold.trial]
        vqf_rmse = inclination_rmse(run_vqf(d), d['quat'], d['movement'])
        tvc.append(fold.held_out_score)
        ref.append(vqf_rmse)
        print(f'broad_{rate}_{fold.trial}_tvc_heldout_incl_rmse: {fold.held_out_score:.3f} deg '
              f'(ki {fold.candidate[0]} /s, bias gate {fold.candidate[1]} m/s^2 '
              f'chosen on the other {len(fold.tuned_on)})')
        print(f'broad_{rate}_{fold.trial}_vqf_incl_rmse: {vqf_rmse:.3f} deg')
    print(f'broad_{rate}_mean_tvc_heldout_incl_rmse: {np.mean(tvc):.3f} deg')
    print(f'broad_{rate}_mean_vqf_incl_rmse: {np.mean(ref):.3f} deg')


def main(argv: list[str]) -> int:
    native = '--no-native' not in argv
    argv = [a for a in argv if a != '--no-native']
    data_dir = Path(argv[0]) if argv else DATA_DIR
    files = sorted(data_dir.glob('*.npz'))
    if not files:
        print(f'no BROAD trials in {data_dir}', file=sys.stderr)
        return 1
    base = load_platform()
    imu = dataclasses.replace(base.sensors.imu, accel_range=BROAD_ACCEL_RANGE)
    platform = dataclasses.replace(base, sensors=dataclasses.replace(base.sensors, imu=imu))
    trials = {f.stem: dict(np.load(f)) for f in files}
    tvc_all, vqf_all = [], []
    for name, trial in trials.items():
        d = decimate(trial)
        tvc = inclination_rmse(run_tvc(d, platform), d['quat'], d['movement'])
        ref = inclination_rmse(run_vqf(d), d['quat'], d['movement'])
        tvc_all.append(tvc)
        vqf_all.append(ref)
        print(f'broad_{name}_tvc_incl_rmse: {tvc:.3f} deg')
        print(f'broad_{name}_vqf_incl_rmse: {ref:.3f} deg')
    print(f'broad_mean_tvc_incl_rmse: {np.mean(tvc_all):.3f} deg')
    print(f'broad_mean_vqf_incl_rmse: {np.mean(vqf_all):.3f} deg')
    print(f'broad_vqf_version: {version("vqf")}')
    held_out(trials, DECIMATION, platform, '47hz')
    if native:
        held_out(trials, 1, platform, '286hz')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
