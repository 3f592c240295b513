"""Identifying the plant and sensor parameters in which a rig differs from the nominal model, from bags.

Output error, open loop: the recorded ``valves/command`` profiles (what the
valves executed, CONTRACTS.md) drive the offline plant
(:class:`tvc_sim.plant_model.PlantModel`) from the first frame's attitude at
rest, and the simulated sensors are compared with the recorded ones at every
frame: the encoder angles (``gimbal/joint_states``, gimbaled rig), the chamber
and supply pressures (``actuators/state``) and, where the bag has them, both
IMUs' raw samples (``imu/lower|upper/data_raw``, sensor_msgs/Imu: the only
attitude a homokinetic rig records).  ``scipy.optimize.least_squares`` fits

* ``hydraulics.port_area_factor`` (the valve metering gain),
* ``hydraulics.leakage_area`` (and so the no-load null, an output:
  :meth:`tvc_model.hydraulics.ValveHydraulics.null_flow_angle`),
* ``friction.static``, ``coulomb``, ``viscous``, ``stribeck_velocity``,
* with the compressible model, ``hydraulics.bulk_modulus`` and
  ``hydraulics.dead_volume`` (the chamber's volume at the stroke end; the
  dead and the hose volume enter only as their sum, so the hose volume is
  held at its nominal value and the fitted dead volume carries the
  difference: :data:`PARAMETERS` has ``hose_volume`` for a fit on request),

as log-multipliers of the nominal values (positive by construction, equally
scaled); on the gimbal, the encoders' zero offsets
(``sensors.encoder.zero_offset``, taken off the recorded readings as the encoders node does), in
encoder counts; and each record's initial attitude (nuisance parameters,
started from the first encoder reading less the offset, or on the homokinetic
joint from the first lower-accelerometer sample: a quantized or biased
reading, which a replay forced to start there would carry through the fit).
The pressure transducers' offsets and the IMUs' gyro and accelerometer biases
(``sensors.imu.gyro_bias``, ``accel_bias``) are solved in closed form inside
each residual evaluation (the mean of each channel's residual: a variable
projection).  Residuals are scaled by each measurement's resolution: 0.18 deg
encoder counts / sqrt(12), pressures by ``PRESSURE_SCALE``, the IMU channels
by their white noise and 16-bit step; the simulated pressures are clipped to
the transducer's range as the readings are, and the simulated IMUs pass
through the same MPU-6050 low-pass filter as the sensor model's.

Confidence intervals are the linearized ones from the Fisher information,
``+-1.96 s sqrt(diag((J^T J)^-1))`` with ``s^2`` the residual variance (mapped
through the log parameterization); for a closed-form bias, the variance of
the channel's mean plus what the fitted parameters' covariance carries into
it (its finite-difference gradient).  What the intervals show:

* An accelerometer's bias and the attitude it is read at are nearly the same
  signal at the few degrees of these experiments (``g`` times the tilt, the
  difference being of the order of the tilt squared); a small mounting tilt of
  the IMU is therefore part of the fitted accelerometer bias, and the bias's
  interval includes the initial attitude's (homokinetic) or the encoder
  offset's (gimbaled).
* The encoder offsets are seen only through what the absolute attitude does
  to the dynamics (gravity's moment, the lever arms, the chamber pressures
  that hold the table): +-0.02 deg on the steps record (8 s), a tenth of a
  count.
* The intervals assume independent residuals; the encoder quantization and
  the low-pass filter make them correlated, so they understate the error
  (the tests allow twice the interval): on the simulation graph's nominal
  identify_steps and identify_chirp bags, which have no encoder offset, the
  fit gives +0.04 and -0.08 deg, two and four half-widths away.

Excitation matters: on the simulation graph's nominal bags the steps or chirp
record alone, a closed-loop circle, or the three identify_* records together
give every hydraulic parameter within 10 % (the metering factor and the
leakage within 1 %), while the PRBS record alone (+-2 deg switched every 0.1 s:
the rods never reach a steady speed) cannot separate the Coulomb from the
viscous friction.  The records should excite the valves open loop
(:mod:`tvc_control.excitation`); a closed-loop record works too over a short
window but the open-loop replay drifts where the feedback held it.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares

from tvc_bags.reader import BagReader
from tvc_model.hydraulics import ValveHydraulics
from tvc_model.params import Platform
from tvc_model.rotations import rotation_vector_from_theta_phi, theta_phi_from_axis
from tvc_model.sensor_calibration import SensorCalibration
from tvc_model.sensor_scaling import SensorScaling
from tvc_model.stepper import SpoolMotion
from tvc_runtime.hardware_messages import TOPICS as HARDWARE_TOPICS
from tvc_sim.plant_model import PlantModel
from tvc_sim.sensors import IMU_NAMES, SensorModel

PRESSURE_SCALE = 0.01e5          # Pa: residual scale of a pressure reading (half the 0.021 bar ADC step)
INITIAL_TILT_SCALE = 0.01        # rad: scale of the homokinetic initial attitude (nuisance parameters)
PARAMETERS = {                   # name -> (section, key): plant parameters, fitted as log-multipliers
    'port_area_factor': ('hydraulics', 'port_area_factor'),
    'leakage_area': ('hydraulics', 'leakage_area'),
    'friction_static': ('friction', 'static'),
    'friction_coulomb': ('friction', 'coulomb'),
    'friction_viscous': ('friction', 'viscous'),
    'stribeck_velocity': ('friction', 'stribeck_velocity'),
    'bulk_modulus': ('hydraulics', 'bulk_modulus'),
    'dead_volume': ('hydraulics', 'dead_volume'),
    'hose_volume': ('hydraulics', 'hose_volume'),
}
#: Encoder zero offsets (``sensors.encoder.zero_offset``), fitted additively in encoder counts.
ENCODER_OFFSETS = ('encoder_offset_alpha', 'encoder_offset_beta')
INCOMPRESSIBLE = ('port_area_factor', 'leakage_area', 'friction_static', 'friction_coulomb',
                  'friction_viscous', 'stribeck_velocity')
COMPRESSIBLE = INCOMPRESSIBLE + ('bulk_modulus', 'dead_volume')
CHANNELS = ('HA1 A', 'HA1 B', 'HA2 A', 'HA2 B', 'supply')
#: The closed-form IMU biases, in the order of ``sensors.imu.accel_bias`` then ``gyro_bias``.
IMU_CHANNELS = tuple(f'{kind} {imu} {axis}' for kind in ('accel', 'gyro') for imu in IMU_NAMES
                     for axis in 'xyz')
_REQUIRED = {'valves/command': 'tvc_interfaces/msg/ValveCommand',
             'actuators/state': 'tvc_interfaces/msg/ActuatorState'}
_ENCODERS = ('gimbal/joint_states', 'sensor_msgs/msg/JointState')
_IMUS = tuple((HARDWARE_TOPICS[name][1], 'sensor_msgs/msg/Imu') for name in IMU_NAMES)


@dataclass
class Record:
    """One bag's measurements on the frame grid.

    Attributes
    ----------
    name : str
        The bag's name.
    joint : str
        ``gimbaled`` (the bag has encoders) or ``homokinetic`` (IMUs only).
    t : ndarray, shape (n,)
        Frame instants from the first, s.
    angles : ndarray, shape (n, 2) or None
        Encoder (alpha, beta), rad (None without encoders).
    pressures : ndarray, shape (n, 5)
        Readings of chambers A1, B1, A2, B2 and the supply, Pa gauge.
    imu : ndarray, shape (n, 12) or None
        Specific forces of the lower and upper IMU (m/s^2), then their rates
        (rad/s), in S, in the order of :data:`IMU_CHANNELS` (None without IMUs).
    commands : list
        Per frame, the two :class:`SpoolMotion` that start there, or None when
        no command answered the frame (the spools then hold).
    """

    name: str
    joint: str
    t: np.ndarray
    angles: np.ndarray | None
    pressures: np.ndarray
    imu: np.ndarray | None
    commands: list = field(repr=False)
    _spool: dict = field(default_factory=dict, init=False, repr=False)

    def spool(self, k: int, tau) -> np.ndarray:
        """Spool angles of both valves at ``tau`` (s after frame ``k``), rad, shape (2, n).

        Frame ``k``'s command, or, when none answered it, the spools held
        where the previous frame's motion ended.  Memoized per frame and time
        grid: every replay of a fit asks for the same instants.
        """
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        key = (k, tau.size, float(tau[-1]))
        hit = self._spool.get(key)
        if hit is not None and np.array_equal(hit[0], tau):
            return hit[1]
        out = np.array([m.state(tau)[0] for m in self.motions(k)], dtype=float).reshape(2, tau.size)
        self._spool[key] = (tau.copy(), out)
        return out

    def motions(self, k: int) -> tuple:
        """The two spool motions of frame ``k`` (held at rest where no command answered it)."""
        j = k
        while j >= 0 and self.commands[j] is None:
            j -= 1
        if j == k:
            return self.commands[k]
        if j < 0:
            return (SpoolMotion.at_rest(0.0), SpoolMotion.at_rest(0.0))
        dt = self.t[j + 1] - self.t[j]
        return tuple(SpoolMotion.at_rest(float(m.state(dt)[0])) for m in self.commands[j])

    def initial_attitude(self, platform: Platform) -> np.ndarray:
        """Joint coordinates at the first frame as the sensors read them at rest, rad.

        Gimbaled: the first encoder reading less ``platform``'s encoder zero offsets
        (:meth:`~tvc_model.sensor_calibration.SensorCalibration.encoder_angles`, as the encoders node).
        Homokinetic: the rotation vector (u, v) of the first lower-IMU sample: at rest
        the accelerometer reads ``-g`` in S, ``f = F_T_S^T (0, 0, g)``; for the joint's
        tilt without spin the table axis in F is then ``(-f_x, -f_y, f_z) / |f|``.
        """
        if self.angles is not None:
            return SensorCalibration.of(platform).encoder_angles(self.angles[0])
        f = self.imu[0, 0:3]
        axis = np.array([-f[0], -f[1], f[2]]) / np.linalg.norm(f)
        return np.asarray(rotation_vector_from_theta_phi(*theta_phi_from_axis(axis)), dtype=float)[:2]


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def read_record(bag: str | Path) -> Record:
    """The frames of ``bag`` that have every recorded sensor, with the commands that answered them.

    A bag needs ``valves/command`` and ``actuators/state``, and encoders or both IMUs.
    """
    reader = BagReader(bag)

    def topic(name: str, ty: str, required: bool) -> str | None:
        found = reader.find_topic(name)
        if found is not None and reader.topics[found].type != ty:
            found = None
        if found is None and required:
            raise ValueError(f'{bag}: the bag has no {name} topic')
        return found

    chosen = {c: topic(c, ty, True) for c, ty in _REQUIRED.items()}
    enc_topic = topic(*_ENCODERS, False)
    imu_topics = [topic(c, ty, False) for c, ty in _IMUS]
    if None in imu_topics:
        imu_topics = []
    if enc_topic is None and not imu_topics:
        raise ValueError(f'{bag}: the bag has neither gimbal/joint_states nor both IMUs\' data_raw')
    if enc_topic is not None:
        chosen['gimbal/joint_states'] = enc_topic
    for (c, _), name in zip(_IMUS, imu_topics):
        chosen[c] = name
    dec = {name: (c, reader.decoder(name)) for c, name in chosen.items()}
    enc, prs, cmd = {}, {}, {}
    imus = {c: {} for c, _ in _IMUS}
    for m in reader.messages(topics=list(dec)):
        c, d = dec[m.topic]
        msg = d(m.data)
        ns = _stamp_ns(msg)
        if c == 'gimbal/joint_states':
            if len(msg.position) >= 2:
                enc[ns] = (float(msg.position[0]), float(msg.position[1]))
        elif c == 'actuators/state':
            prs[ns] = (*msg.pressure_a, *msg.pressure_b, msg.supply_pressure)
        elif c in imus:
            a, w = msg.linear_acceleration, msg.angular_velocity
            imus[c][ns] = (a.x, a.y, a.z, w.x, w.y, w.z)
        elif not msg.null and len(msg.valves) == 2:
            cmd[ns] = tuple(SpoolMotion(v.start_angle, v.start_velocity, v.target_angle,
                                        np.array(v.durations, dtype=float),
                                        np.array(v.accelerations, dtype=float)) for v in msg.valves)
    stamps = set(prs)
    if enc_topic is not None:
        stamps &= set(enc)
    for c in (imus if imu_topics else ()):
        stamps &= set(imus[c])
    stamps = sorted(stamps)
    if len(stamps) < 3:
        raise ValueError(f'{bag}: fewer than 3 frames with every sensor')
    t = (np.array(stamps, dtype=np.int64) - stamps[0]) * 1e-9
    p = np.array([prs[s] for s in stamps], dtype=float)
    pressures = p[:, [0, 2, 1, 3, 4]]           # (A1, A2, B1, B2, S) -> A1, B1, A2, B2, S
    imu = None
    if imu_topics:
        lo, up = (np.array([imus[c][s] for s in stamps], dtype=float) for c, _ in _IMUS)
        imu = np.hstack([lo[:, :3], up[:, :3], lo[:, 3:], up[:, 3:]])
    angles = np.array([enc[s] for s in stamps], dtype=float) if enc_topic is not None else None
    return Record(Path(bag).name, 'gimbaled' if angles is not None else 'homokinetic', t, angles,
                  pressures, imu, [cmd.get(s) for s in stamps])


def with_values(platform: Platform, values: dict[str, float]) -> Platform:
    """``platform`` with the named parameters (:data:`PARAMETERS`, :data:`ENCODER_OFFSETS`) replaced."""
    sections: dict[str, dict] = {}
    for name, v in values.items():
        if name in PARAMETERS:
            sec, key = PARAMETERS[name]
            sections.setdefault(sec, {})[key] = float(v)
    out = dataclasses.replace(platform, **{sec: dataclasses.replace(getattr(platform, sec), **kv)
                                           for sec, kv in sections.items()})
    if any(n in values for n in ENCODER_OFFSETS):
        off = np.array(platform.sensors.encoder.zero_offset, dtype=float)
        for i, n in enumerate(ENCODER_OFFSETS):
            off[i] = values.get(n, off[i])
        out = with_sensor_biases(out, encoder_offset=off)
    return out


def with_sensor_biases(platform: Platform, encoder_offset=None, accel_bias=None, gyro_bias=None) -> Platform:
    """``platform`` with the given sensor calibration (``None`` keeps a value)."""
    s = platform.sensors

    def frozen(x):
        a = np.array(x, dtype=float)
        a.setflags(write=False)
        return a
    enc = s.encoder if encoder_offset is None else dataclasses.replace(s.encoder, zero_offset=frozen(encoder_offset))
    imu = s.imu
    if accel_bias is not None:
        imu = dataclasses.replace(imu, accel_bias=frozen(np.ravel(accel_bias)))
    if gyro_bias is not None:
        imu = dataclasses.replace(imu, gyro_bias=frozen(np.ravel(gyro_bias)))
    return dataclasses.replace(platform, sensors=dataclasses.replace(s, encoder=enc, imu=imu))


def nominal_values(platform: Platform, names) -> dict[str, float]:
    """The values of the named parameters in ``platform``."""
    out = {}
    for n in names:
        if n in ENCODER_OFFSETS:
            out[n] = float(platform.sensors.encoder.zero_offset[ENCODER_OFFSETS.index(n)])
        else:
            out[n] = float(getattr(getattr(platform, PARAMETERS[n][0]), PARAMETERS[n][1]))
    return out


@dataclass(frozen=True)
class Replay:
    """Simulated measurements of one record (noise- and bias-free).

    Attributes
    ----------
    angles : ndarray, shape (n, 2)
        Gimbal angles (alpha, beta) of the table axis, rad, without the encoders' offsets.
    pressures : ndarray, shape (n, 5)
        Chambers A1, B1, A2, B2 and supply, clipped to the transducer range, Pa.
    imu : ndarray, shape (n, 12) or None
        The IMUs through their low-pass filter (:data:`IMU_CHANNELS`), when the record has them.
    """

    angles: np.ndarray
    pressures: np.ndarray
    imu: np.ndarray | None


def replay(platform: Platform, record: Record, load: str, fluid: str = 'incompressible',
           supply: str = 'pump', initial=None) -> Replay:
    """Drive the plant with the record's commands from its first frame at rest.

    ``initial`` is the joint coordinates at the first frame (rad); by default
    :meth:`Record.initial_attitude` on ``platform``.
    """
    if initial is None:
        initial = record.initial_attitude(platform)
    plant = PlantModel(platform, record.joint, load, fluid, supply=supply)
    plant.reset(q=np.asarray(initial, dtype=float), qd=np.zeros(2))
    sensors = _imu_model(platform, record.joint) if record.imu is not None else None
    n = record.t.size
    angles, pressures = np.empty((n, 2)), np.empty((n, 5))
    imu = np.empty((n, 12)) if sensors is not None else None
    for k in range(n):
        s = plant.state
        angles[k] = s.alpha, s.beta
        pressures[k] = (s.pressure_a[0], s.pressure_b[0], s.pressure_a[1], s.pressure_b[1],
                        s.supply_pressure)
        if sensors is not None:
            f, w = sensors.imu_signals(s)
            imu[k] = np.concatenate([f.ravel(), w.ravel()])
        if k < n - 1:
            plant.advance(record.t[k + 1] - record.t[k], lambda tau, k=k: record.spool(k, tau))
    rng = platform.sensors.pressure.range
    return Replay(angles, np.clip(pressures, 0.0, rng), imu)


_IMU_MODELS: dict = {}


def _imu_model(platform: Platform, joint: str) -> SensorModel:
    """A fresh sensor model of ``platform`` for :meth:`SensorModel.imu_signals` (its filters at rest).

    Copied from one built per geometry and IMU settings (neither is fitted): building
    the low-pass filters takes four matrix exponentials, a copy none.
    """
    key = (joint, repr(platform.geometry), repr(platform.sensors.imu), repr(platform.daq))
    proto = _IMU_MODELS.get(key)
    if proto is None:
        proto = _IMU_MODELS[key] = SensorModel(platform, 0, joint)
    return copy.deepcopy(proto)


@dataclass
class Fit:
    """The identified parameters.

    Attributes
    ----------
    names : tuple of str
        Fitted parameters (:data:`PARAMETERS`, :data:`ENCODER_OFFSETS`).
    nominal, values : dict
        Values before and after the fit (SI; encoder offsets in rad).
    interval : dict
        95 % confidence interval of each value, (low, high).
    offsets, offsets_ci : ndarray, shape (5,)
        Pressure transducer offsets (reading - model) and the half-widths of their 95 % intervals, Pa.
    imu_biases, imu_biases_ci : ndarray, shape (12,) or None
        IMU biases (:data:`IMU_CHANNELS`, reading - model, m/s^2 and rad/s) and their 95 %
        half-widths, when the records have IMUs.
    initial_attitudes : dict
        Record name -> its fitted initial joint coordinates, rad.
    rms_before, rms_after : dict
        RMS residuals before and after: ``angle_deg``, ``pressure_bar`` and, with IMUs,
        ``accel_m_s2`` and ``gyro_deg_s``.
    null_angle : float
        No-load null of the fitted valve from the geometric centre, rad (the
        thesis's -0.08 deg for the nominal valve).
    evaluations : int
        Plant replays of each record.
    platform : Platform
        The nominal platform with the fitted values and sensor biases.
    """

    names: tuple
    nominal: dict
    values: dict
    interval: dict
    offsets: np.ndarray
    offsets_ci: np.ndarray
    imu_biases: np.ndarray | None
    imu_biases_ci: np.ndarray | None
    initial_attitudes: dict
    rms_before: dict
    rms_after: dict
    null_angle: float
    evaluations: int
    platform: Platform = field(repr=False)


class _Problem:
    """The least-squares problem: parameter vector, residuals and closed-form biases."""

    def __init__(self, platform, records, names, load, fluid, supply):
        self.platform, self.records, self.names = platform, records, tuple(names)
        self.load, self.fluid, self.supply = load, fluid, supply
        self.nominal = nominal_values(platform, self.names)
        res = platform.sensors.encoder.resolution
        self.angle_scale = res / math.sqrt(12.0)
        accel_var, gyro_var = SensorScaling(platform).imu_variances()
        self.imu_scale = np.repeat([math.sqrt(accel_var), math.sqrt(gyro_var)], 6)
        # x: log-multipliers, encoder offsets in counts, each record's initial attitude in
        # INITIAL_TILT_SCALE (a nuisance: the first reading is a quantized or biased one)
        self.scale = np.array([1.0 if n in PARAMETERS else res for n in self.names]
                              + [INITIAL_TILT_SCALE] * (2 * len(records)))
        self.x0 = np.concatenate([[self.nominal[n] / res if n in ENCODER_OFFSETS else 0.0 for n in self.names],
                                  *[r.initial_attitude(platform) / INITIAL_TILT_SCALE for r in records]])
        self.evaluations = 0
        self.has_imu = any(r.imu is not None for r in records)
        self.biases = (np.zeros(5), np.zeros(12))

    def values(self, x) -> dict:
        return {n: (self.nominal[n] * math.exp(float(xi)) if n in PARAMETERS else float(xi) * s)
                for n, xi, s in zip(self.names, x, self.scale)}

    def initial(self, x) -> list:
        """Each record's initial joint coordinates in ``x``, rad."""
        base = len(self.names)
        return [np.asarray(x[base + 2 * j: base + 2 * j + 2], dtype=float) * INITIAL_TILT_SCALE
                for j in range(len(self.records))]

    def simulate(self, x):
        """The platform of ``x`` and each record's replay with it."""
        p = with_values(self.platform, self.values(x))
        self.evaluations += 1
        return p, [replay(p, r, self.load, self.fluid, self.supply, q0)
                   for r, q0 in zip(self.records, self.initial(x))]

    def parts(self, x):
        """Residuals (reading - model) per kind, biases removed: angles, pressures, IMU."""
        p, sims = self.simulate(x)
        enc = SensorCalibration.of(p)            # the readings less the offsets, as the encoders node
        da = np.concatenate([(enc.encoder_angles(r.angles) - s.angles).ravel() for r, s in zip(self.records, sims)
                             if r.angles is not None] or [np.zeros(0)])
        dp = np.concatenate([r.pressures - s.pressures for r, s in zip(self.records, sims)])
        p_off = dp.mean(axis=0)                  # transducer offsets: closed form
        di = np.zeros((0, 12))
        i_off = np.zeros(12)
        if self.has_imu:
            di = np.concatenate([r.imu - s.imu for r, s in zip(self.records, sims) if r.imu is not None])
            i_off = di.mean(axis=0)             # IMU biases: closed form
        self.biases = (p_off, i_off)
        return da, dp - p_off, di - i_off

    def residuals(self, x):
        da, dp, di = self.parts(x)
        return np.concatenate([da / self.angle_scale, dp.ravel() / PRESSURE_SCALE,
                               (di / self.imu_scale).ravel()])

    def rms(self, x) -> dict:
        da, dp, di = self.parts(x)
        out = {'angle_deg': float(np.degrees(np.sqrt(np.mean(da * da)))) if da.size else math.nan,
               'pressure_bar': float(np.sqrt(np.mean(dp * dp)) * 1e-5)}
        if di.size:
            out['accel_m_s2'] = float(np.sqrt(np.mean(di[:, :6] ** 2)))
            out['gyro_deg_s'] = float(np.degrees(np.sqrt(np.mean(di[:, 6:] ** 2))))
        return out


def identify(records: list[Record], platform: Platform, load: str, fluid: str = 'incompressible',
             names=None, supply: str = 'pump', max_evaluations: int = 40) -> Fit:
    """Fit the parameters ``names`` (default: :data:`INCOMPRESSIBLE` or :data:`COMPRESSIBLE`, plus
    :data:`ENCODER_OFFSETS` when a record has encoders) and the closed-form sensor biases.

    Parameters
    ----------
    records : list of Record
        Measurements (:func:`read_record`), of one rig (one joint).
    platform : Platform
        The nominal model (start of the fit; every other parameter stays).
    load : str
        The rig's load (``none``, ``load1``, ``load2``).
    fluid, supply : str
        Plant options (:class:`PlantModel`).
    max_evaluations : int
        Cap on the optimizer's iterations (each costs ``len(names) + 1`` replays).
    """
    if not records:
        raise ValueError('no record to identify from')
    if len({r.joint for r in records}) > 1:
        raise ValueError('the records come from different joints (gimbaled and homokinetic)')
    gimbaled = records[0].joint == 'gimbaled'
    if names is None:
        names = (COMPRESSIBLE if fluid == 'compressible' else INCOMPRESSIBLE) + (ENCODER_OFFSETS if gimbaled else ())
    names = tuple(names)
    unknown = [n for n in names if n not in PARAMETERS and n not in ENCODER_OFFSETS]
    if unknown:
        raise ValueError(f'unknown parameter {unknown[0]!r}; expected some of '
                         f'{sorted(PARAMETERS) + list(ENCODER_OFFSETS)}')
    if not gimbaled and any(n in ENCODER_OFFSETS for n in names):
        raise ValueError('encoder offsets need records with encoders (gimbaled)')
    prob = _Problem(platform, records, names, load, fluid, supply)
    x0 = prob.x0
    before = prob.rms(x0)
    lo = np.array([math.log(0.1) if n in PARAMETERS else -0.2 / s for n, s in zip(names, prob.scale)]
                  + [-0.5 / INITIAL_TILT_SCALE] * (x0.size - len(names)))
    sol = least_squares(prob.residuals, x0, method='trf', x_scale=1.0, diff_step=1e-3,
                        bounds=(lo, -lo), max_nfev=max_evaluations, xtol=1e-6, ftol=1e-8)
    after = prob.rms(sol.x)
    values = prob.values(sol.x)
    p_off, i_off = (b.copy() for b in prob.biases)
    m, n = sol.fun.size, sol.x.size
    s2 = float(sol.fun @ sol.fun) / max(m - n, 1)
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * s2
    except np.linalg.LinAlgError:
        cov = np.full((n, n), np.inf)
    half = 1.96 * np.sqrt(np.clip(np.diag(cov), 0.0, None))
    interval = {}
    for j, name in enumerate(names):
        if name in PARAMETERS:
            interval[name] = (values[name] * math.exp(-half[j]), values[name] * math.exp(half[j]))
        else:
            interval[name] = (values[name] - half[j] * prob.scale[j], values[name] + half[j] * prob.scale[j])
    p_ci, i_ci = _bias_intervals(prob, sol.x, cov, (p_off, i_off))
    fitted = with_values(platform, values)
    imu_biases = imu_ci = None
    if prob.has_imu:
        imu_biases, imu_ci = i_off, i_ci
        fitted = with_sensor_biases(fitted, accel_bias=i_off[:6], gyro_bias=i_off[6:])
    initial = dict(zip((r.name for r in records), prob.initial(sol.x)))
    return Fit(names, prob.nominal, values, interval, p_off, p_ci, imu_biases, imu_ci, initial,
               before, after, ValveHydraulics(fitted).null_flow_angle(), prob.evaluations, fitted)


def _bias_intervals(prob: _Problem, x, cov, biases):
    """95 % half-widths of the closed-form biases: the channel mean's own variance plus
    ``G cov G^T``, ``G`` their gradient in the fitted parameters (forward differences)."""
    da, dp, di = prob.parts(x)
    flat = np.concatenate(biases)
    grad = np.zeros((flat.size, x.size))
    if np.all(np.isfinite(cov)):
        for j in range(x.size):
            step = 1e-3 * max(1.0, abs(float(x[j])))
            xj = np.array(x, dtype=float)
            xj[j] += step
            prob.parts(xj)
            grad[:, j] = (np.concatenate(prob.biases) - flat) / step
    prob.parts(x)
    own = np.concatenate([dp.var(axis=0) / max(dp.shape[0], 1),
                          di.var(axis=0) / max(di.shape[0], 1) if di.size else np.zeros(12)])
    carried = np.einsum('ij,jk,ik->i', grad, np.where(np.isfinite(cov), cov, 0.0), grad)
    half = 1.96 * np.sqrt(own + carried)
    if not np.all(np.isfinite(cov)):
        half[:] = np.inf
    return half[:5], half[5:]


def overlay(fit: Fit) -> dict:
    """The platform overlay of a fit (``base`` = the packaged platform.yaml)."""
    out: dict = {'base': ''}
    for name in fit.names:
        if name in PARAMETERS:
            sec, key = PARAMETERS[name]
            out.setdefault(sec, {})[key] = float(f'{fit.values[name]:.6g}')
    sensors: dict = {}
    if any(n in fit.names for n in ENCODER_OFFSETS):
        sensors['encoder'] = {'zero_offset': [float(f'{v:.6g}') for v in fit.platform.sensors.encoder.zero_offset]}
    if fit.imu_biases is not None:
        sensors['imu'] = {'accel_bias': [float(f'{v:.6g}') for v in fit.imu_biases[:6]],
                          'gyro_bias': [float(f'{v:.6g}') for v in fit.imu_biases[6:]]}
    if sensors:
        out['sensors'] = sensors
    return out


def write_overlay(fit: Fit, path: str | Path, records: list[Record]) -> Path:
    """Write the fit as a platform overlay YAML, with what it came from as comments."""
    path = Path(path)
    lines = ['# Platform overlay written by `tvc_bringup identify` (load it as the platform file:',
             '# tools/ros2run ... --ros-args -p platform_file:=THIS_FILE).',
             f'# records: {", ".join(r.name for r in records)}',
             f'# RMS residual: {_rms_text(fit)}',
             f'# no-load null of the fitted valve: {math.degrees(fit.null_angle):.4f} deg from the geometric centre',
             '# transducer offsets (reading - model), bar: '
             + ', '.join(f'{c} {o * 1e-5:+.3f}' for c, o in zip(CHANNELS, fit.offsets))]
    for name in fit.names:
        lo, hi = fit.interval[name]
        lines.append(f'# {name}: {fit.values[name]:.6g} (95 % CI {lo:.4g} .. {hi:.4g}; '
                     f'nominal {fit.nominal[name]:.6g})')
    if fit.imu_biases is not None:
        lines.append('# IMU biases (sensors.imu accel_bias, gyro_bias) +- 95 %: '
                     + ', '.join(f'{c} {b:+.4g} +- {h:.2g}'
                                 for c, b, h in zip(IMU_CHANNELS, fit.imu_biases, fit.imu_biases_ci)))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('\n'.join(lines) + '\n' + yaml.safe_dump(overlay(fit), sort_keys=False))
    return path


def _rms_text(fit: Fit) -> str:
    b, a = fit.rms_before, fit.rms_after
    parts = []
    if math.isfinite(b['angle_deg']):
        parts.append(f'angle {b["angle_deg"]:.4f} -> {a["angle_deg"]:.4f} deg')
    parts.append(f'pressure {b["pressure_bar"]:.3f} -> {a["pressure_bar"]:.3f} bar')
    if 'gyro_deg_s' in b:
        parts.append(f'accel {b["accel_m_s2"]:.4f} -> {a["accel_m_s2"]:.4f} m/s^2, '
                     f'gyro {b["gyro_deg_s"]:.4f} -> {a["gyro_deg_s"]:.4f} deg/s')
    return ', '.join(parts)


def format_fit(fit: Fit) -> str:
    """The fit as a table: each parameter with its interval, the biases and the residuals."""
    w = max(max(len(n) for n in fit.names), 16)
    rows = [f'{"parameter":<{w}}  {"nominal":>11}  {"fitted":>11}  95 % confidence interval']
    for n in fit.names:
        lo, hi = fit.interval[n]
        if n in ENCODER_OFFSETS:
            rows.append(f'{n + " [deg]":<{w}}  {math.degrees(fit.nominal[n]):11.5g}  '
                        f'{math.degrees(fit.values[n]):11.5g}  [{math.degrees(lo):.5g}, {math.degrees(hi):.5g}]')
        else:
            rows.append(f'{n:<{w}}  {fit.nominal[n]:11.5g}  {fit.values[n]:11.5g}  [{lo:.5g}, {hi:.5g}]')
    rows.append(f'no-load null (output): {math.degrees(fit.null_angle):.4f} deg from the geometric centre')
    rows.append('transducer offsets: ' + ', '.join(f'{c} {o * 1e-5:+.3f} +- {h * 1e-5:.3f} bar'
                                                   for c, o, h in zip(CHANNELS, fit.offsets, fit.offsets_ci)))
    if fit.imu_biases is not None:
        for kind, sl, unit, k in (('accel', slice(0, 6), 'm/s^2', 1.0), ('gyro', slice(6, 12), 'deg/s',
                                                                            math.degrees(1.0))):
            rows.append(f'IMU {kind} biases [{unit}]: ' + ', '.join(
                f'{c.split(" ", 1)[1]} {b * k:+.4f} +- {h * k:.4f}'
                for c, b, h in zip(IMU_CHANNELS[sl], fit.imu_biases[sl], fit.imu_biases_ci[sl])))
    for name, q in fit.initial_attitudes.items():
        rows.append(f'initial joint coordinates of {name}: {math.degrees(q[0]):+.4f}, {math.degrees(q[1]):+.4f} deg')
    rows.append(f'RMS residual: {_rms_text(fit)} ({fit.evaluations} replays)')
    return '\n'.join(rows)
