"""Parameters of the ``estimator`` and ``encoders`` nodes (ROS-free).

The one place their defaults are written: the filter's tuning defaults are
those of :class:`tvc_estimation.estimator.EstimatorConfig` and
:class:`tvc_estimation.calibration.CalibrationLimits` (the core's), the joint
the graph's (:data:`tvc_model.kinematics.DEFAULT_JOINT`).  The tuning values
of :data:`tvc_estimation.estimator.TUNABLE` may change at run time.
"""

from __future__ import annotations

from tvc_model.kinematics import DEFAULT_JOINT, JOINTS
from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import PLATFORM_FILE
from tvc_runtime.authentication import auth_params

from .calibration import CalibrationLimits
from .estimator import IMUS, TUNABLE, EstimatorConfig
from .filters import FILTERS

_BIG = 1e6
FIXED_FRAME = Param('fixed_frame', 'base_link', 'header.frame_id of attitude (the fixed base frame F)')
DIAGNOSTICS_PERIOD = Param('diagnostics_period', 1.0, 'period of /diagnostics', 's', lo=0.01, hi=3600.0)


def _estimator_spec() -> ParamSpec:
    c, cal = EstimatorConfig(), CalibrationLimits()

    def tune(name, text, unit, lo, hi):
        return Param(name, getattr(c, name), text, unit, lo=lo, hi=hi, dynamic=name in TUNABLE)

    def limit(name, text, unit, lo, hi):
        return Param(f'calibration_{name}', getattr(cal, name), text, unit, lo=lo, hi=hi)

    return ParamSpec('estimator', [
        Param('filter', c.filter, 'complementary (thesis, eq. 5.2-5.10), mahony (bias tracking, '
              'lever-arm compensation, acceleration gating), inclination (free motion, no joint) or inertial '
              '(free motion, VQF-structured with coning correction)',
              choices=FILTERS),
        Param('joint', DEFAULT_JOINT, 'the joint constraint of the filter', choices=JOINTS),
        Param('imu', c.imu, 'subscribes imu/<imu>/data_raw and sets the IMU height (lower, 192 mm: '
              'the thesis\'s best; upper, 302 mm)', choices=IMUS),
        FIXED_FRAME,
        PLATFORM_FILE,
        tune('weight', 'gyro weight w of eq. 5.10 at the 0.02 s DAQ period', '', 0.0, 1.0),
        tune('mahony_kp', 'mahony tilt-correction gain (time constant 2 s: the gyro is trusted longer than '
             'the lever-arm-compensated accelerometer; bench_bringup_estimation_sim.py)',
             '1/s', 0.0, 100.0),
        tune('mahony_ki', 'mahony gyro-bias tracking gain', '1/s^2', 0.0, 100.0),
        tune('accel_gate', 'mahony: the accelerometer is rejected when | |s| - g | exceeds this',
             'm/s^2', 0.0, 100.0),
        tune('innovation_scale', 'mahony: up-direction innovation at which the gain is halved (3 deg)',
             'rad', 1e-6, 3.2),
        tune('recovery_time', 'mahony: a disagreement this long is not a transient: full gain again',
             's', 0.0, 600.0),
        tune('inclination_kp', 'inclination correction gain (tuned on BROAD, '
             'bench_estimation_broad.py)', '1/s', 0.0, 100.0),
        tune('inclination_ki', 'inclination gyro-bias tracking gain', '1/s^2', 0.0, 100.0),
        tune('inclination_tau', 'inclination accelerometer low-pass time constant in the inertial '
             'frame (VQF\'s default)', 's', 1e-3, 1000.0),
        tune('inertial_tau', 'inertial: Butterworth accelerometer low-pass time constant in the '
             'inertial frame (VQF\'s default 3 s)', 's', 1e-3, 1000.0),
        tune('inertial_ki', 'inertial: gyro-bias tracking gain in motion, while the specific force is '
             'gravity alone (inertial_bias_gate; 0: at rest only)', '1/s', 0.0, 100.0),
        tune('inertial_bias_gate', 'inertial: the bias learns in motion while | s - g up | is below this',
             'm/s^2', 1e-3, 100.0),
        tune('gap_periods', 'a step longer than this many nominal periods is bridged on the gyro alone',
             '', 1.0, _BIG),
        limit('duration', 'rest window at the start, vertical (sec. 5.4.1)', 's', 1e-3, 600.0),
        limit('gyro_std_max', 'largest per-axis gyro std at rest (MPU-6050 noise at 50 Hz: about '
              '1e-3)', 'rad/s', 1e-9, 10.0),
        limit('accel_std_max', 'largest per-axis accelerometer std at rest (noise: about 0.03)',
              'm/s^2', 1e-9, 100.0),
        limit('gyro_bias_max', 'largest believable gyro bias (a larger mean rate means turning)',
              'rad/s', 1e-9, 10.0),
        limit('accel_bias_max', 'largest believable accelerometer bias (a larger offset from '
              '[0, 0, g] means tilted or accelerating)', 'm/s^2', 1e-9, 100.0),
        DIAGNOSTICS_PERIOD,
        *auth_params(sender='estimator'),   # signs attitude
    ])


ESTIMATOR_SPEC = _estimator_spec()

ENCODERS_SPEC = ParamSpec('encoders', [
    Param('joint', 'gimbaled', 'must be gimbaled: only the gimbaled platform has encoders (sec. 5.2)',
          choices=('gimbaled',)),
    FIXED_FRAME,
    PLATFORM_FILE,
    DIAGNOSTICS_PERIOD,
    *auth_params(sender='encoders'),   # signs attitude
])


def estimator_config(values: dict) -> EstimatorConfig:
    """The core's configuration from the estimator node's parameter values (defaults filled in)."""
    p = ESTIMATOR_SPEC.resolve(values)
    limits = {k[len('calibration_'):]: v for k, v in p.items() if k.startswith('calibration_')}
    fields = set(EstimatorConfig.__dataclass_fields__) - {'calibration'}
    return EstimatorConfig(**{k: p[k] for k in fields}, calibration=CalibrationLimits(**limits))
