"""Platform parameters: one YAML file, one typed and validated view of it.

Every package reads the platform through :func:`load_platform`; no constant of
the platform is written anywhere else.  The schema is the set of dataclasses
below: each field carries its unit and its admissible range, and the loader
rejects unknown keys, missing keys and out-of-range values with a message that
names the offending key (e.g. ``hydraulics.oil_density``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from .param_spec import Param

DEFAULT_PLATFORM_FILE = Path(__file__).with_name('platform.yaml')
#: The load every node and the graph default to (a name of ``loads`` in platform.yaml): Table 1's
#: load, the one of the thesis's experiments (sec. 6.1-6.3).
DEFAULT_LOAD = 'load1'
#: The node parameter that names the platform file (every node that reads the platform has it).
PLATFORM_FILE = Param('platform_file', '', 'platform parameter YAML; empty: the packaged '
                      'tvc_model/platform.yaml')


class ParameterError(ValueError):
    """A platform parameter file is malformed; the message names the key."""


def _q(unit: str, lo: float = -math.inf, hi: float = math.inf, *, vector: int = 0) -> Any:
    """Declare a field with its unit and closed admissible range [lo, hi]."""
    return field(metadata={'unit': unit, 'range': (lo, hi), 'vector': vector})


@dataclass(frozen=True)
class Geometry:
    """Mounting points and heights, from the joint centre O (Table 1)."""

    r_c31_s: np.ndarray = _q('m', -1.0, 1.0, vector=3)
    r_c21_f: np.ndarray = _q('m', -1.0, 1.0, vector=3)
    r_c32_s: np.ndarray = _q('m', -1.0, 1.0, vector=3)
    r_c22_f: np.ndarray = _q('m', -1.0, 1.0, vector=3)
    table_centre_height: float = _q('m', 0.0, 2.0)
    imu_lower_height: float = _q('m', 0.0, 2.0)
    imu_upper_height: float = _q('m', 0.0, 2.0)
    gravity: np.ndarray = _q('m/s^2', -20.0, 20.0, vector=3)

    @property
    def r_c3_s(self) -> np.ndarray:
        """Ball-joint centres C3i in S, one row per actuator, m."""
        return np.vstack([self.r_c31_s, self.r_c32_s])

    @property
    def r_c2_f(self) -> np.ndarray:
        """Base-joint centres C2i in F, one row per actuator, m."""
        return np.vstack([self.r_c21_f, self.r_c22_f])


@dataclass(frozen=True)
class Body:
    """An axisymmetric body on the table axis (Table 1, eq. 3.19)."""

    com_height: float = _q('m', 0.0, 2.0)
    mass: float = _q('kg', 0.0, 500.0)
    inertia_transverse: float = _q('kg m^2', 0.0, 100.0)
    inertia_axial: float = _q('kg m^2', 0.0, 100.0)


@dataclass(frozen=True)
class Actuator:
    """Single-rod cylinder (app. B)."""

    bore: float = _q('m', 1e-3, 0.5)
    rod: float = _q('m', 0.0, 0.5)
    stroke: float = _q('m', 1e-3, 1.0)
    neutral_stroke_fraction: float = _q('1', 0.0, 1.0)
    max_pressure: float = _q('Pa', 0.0, 1e8)
    seal_leakage_conductance: float = _q('m^3/(s Pa)', 0.0, 1e-8)

    @property
    def area_cap(self) -> float:
        """Embolus (cap-side, chamber A) area A_e, m^2."""
        return math.pi * self.bore ** 2 / 4.0

    @property
    def area_rod(self) -> float:
        """Annulus (rod-side, chamber B) area A_c, m^2."""
        return math.pi * (self.bore ** 2 - self.rod ** 2) / 4.0


@dataclass(frozen=True)
class Valve:
    """PDHV stepper drive (sec. 4.2, 5.2)."""

    stroke: float = _q('rad', 0.0, math.pi / 2)
    max_velocity: float = _q('rad/s', 0.0, 1e3)
    max_acceleration: float = _q('rad/s^2', 0.0, 1e6)
    reversal_dwell: float = _q('s', 0.0, 1.0)
    step_angle: float = _q('rad', 1e-6, 0.1)
    min_step_rate: float = _q('Hz', 0.0, 1e6)
    max_step_rate: float = _q('Hz', 1.0, 1e7)
    null_offset: float = _q('rad', -0.1, 0.1)
    output_full_scale: float = _q('1', 1.0, 1e6)

    @property
    def rad_per_output_unit(self) -> float:
        """Spool angle per controller output unit (0.072 deg), rad."""
        return self.stroke / self.output_full_scale


@dataclass(frozen=True)
class Daq:
    rate: float = _q('Hz', 1.0, 10000.0)

    @property
    def period(self) -> float:
        """Control period, s."""
        return 1.0 / self.rate


@dataclass(frozen=True)
class Hydraulics:
    """Supply, oil and PDHV orifice geometry (ch. 4)."""

    supply_pressure: float = _q('Pa', 0.0, 3e7)
    tank_pressure: float = _q('Pa', -1e5, 1e6)
    atmospheric_pressure: float = _q('Pa', 5e4, 2e5)
    discharge_coefficient: float = _q('1', 0.01, 1.0)
    oil_density: float = _q('kg/m^3', 500.0, 1500.0)
    spool_diameter: float = _q('m', 1e-3, 0.5)
    port_diameter: float = _q('m', 1e-4, 0.1)
    underlap: float = _q('rad', 0.0, 0.2)
    port_area_factor: float = _q('1', 0.01, 1.0)
    leakage_area: float = _q('m^2', 1e-14, 1e-4)
    bulk_modulus: float = _q('Pa', 1e7, 5e9)
    hose_volume: float = _q('m^3', 0.0, 1e-2)
    dead_volume: float = _q('m^3', 1e-8, 1e-2)
    vapour_pressure: float = _q('Pa', 0.0, 1e5)
    transition_pressure: float = _q('Pa', 1.0, 1e5)
    end_stop_stiffness: float = _q('N/m', 1e3, 1e10)
    end_stop_damping: float = _q('N s/m', 0.0, 1e7)


@dataclass(frozen=True)
class Supply:
    """Power unit and supply line (sec. 4.3, app. B); model in :mod:`tvc_model.supply`."""

    pumps: int = _q('1', 1, 8)
    pump_displacement: float = _q('m^3/rev', 1e-8, 1e-3)
    motor_synchronous_speed: float = _q('rad/s', 1.0, 1e3)
    motor_rated_slip: float = _q('1', 0.0, 0.5)
    motor_rated_torque: float = _q('N m', 0.01, 1e4)
    pump_leakage: float = _q('m^3/(s Pa)', 0.0, 1e-8)
    # the CT-06-B-50's adjustment range, 125-1000 psi (app. B)
    relief_cracking_pressure: float = _q('Pa', 8.618e5, 6.895e6)
    relief_conductance: float = _q('m^3/(s Pa)', 1e-12, 1e-5)
    line_resistance: float = _q('Pa s/m^3', 0.0, 1e12)
    line_volume: float = _q('m^3', 1e-6, 1e-1)


@dataclass(frozen=True)
class Friction:
    """Stribeck friction of one actuator (sec. 4.1)."""

    coulomb: float = _q('N', 0.0, 1e4)
    static: float = _q('N', 0.0, 1e4)
    stribeck_velocity: float = _q('m/s', 1e-6, 10.0)
    viscous: float = _q('N s/m', 0.0, 1e6)
    smoothing_velocity: float = _q('m/s', 1e-9, 1.0)


@dataclass(frozen=True)
class Imu:
    """MPU-6050 (sec. 5.3); noise model in tvc_sim.sensors."""

    accel_range: float = _q('m/s^2', 1.0, 1e3)
    gyro_range: float = _q('rad/s', 0.1, 1e3)
    bits: int = _q('bit', 8, 32)
    accel_noise_density: float = _q('m/s^2/sqrt(Hz)', 0.0, 1.0)
    gyro_noise_density: float = _q('rad/s/sqrt(Hz)', 0.0, 1.0)
    bandwidth: float = _q('Hz', 1.0, 1e4)
    noise_bandwidth_factor: float = _q('1', 1.0, 10.0)
    accel_bias_sigma: float = _q('m/s^2', 0.0, 10.0)
    gyro_bias_sigma: float = _q('rad/s', 0.0, 1.0)
    dlpf_accel_bandwidth: float = _q('Hz', 1.0, 1e4)
    dlpf_accel_delay: float = _q('s', 0.0, 0.1)
    dlpf_gyro_bandwidth: float = _q('Hz', 1.0, 1e4)
    dlpf_gyro_delay: float = _q('s', 0.0, 0.1)
    sample_lead: float = _q('s', 0.0, 0.01)
    accel_bias: np.ndarray = _q('m/s^2', -10.0, 10.0, vector=6)
    gyro_bias: np.ndarray = _q('rad/s', -1.0, 1.0, vector=6)

    @property
    def noise_bandwidth(self) -> float:
        """Equivalent noise bandwidth of the low-pass, ``factor * bandwidth``, Hz."""
        return self.noise_bandwidth_factor * self.bandwidth

    @property
    def accel_noise_sigma(self) -> float:
        """White-noise standard deviation of one accelerometer sample, m/s^2."""
        return self.accel_noise_density * math.sqrt(self.noise_bandwidth)

    @property
    def gyro_noise_sigma(self) -> float:
        """White-noise standard deviation of one gyroscope sample, rad/s."""
        return self.gyro_noise_density * math.sqrt(self.noise_bandwidth)


@dataclass(frozen=True)
class Encoder:
    ppr: int = _q('1/rev', 1, 1e6)
    quadrature: int = _q('1', 1, 4)
    count_bits: int = _q('bit', 8, 64)
    zero_offset: np.ndarray = _q('rad', -0.2, 0.2, vector=2)

    @property
    def resolution(self) -> float:
        """Angle per count (0.18 deg for 500 PPR in quadrature), rad."""
        return 2.0 * math.pi / (self.ppr * self.quadrature)


@dataclass(frozen=True)
class Pressure:
    range: float = _q('Pa', 1e3, 1e9)
    volts_at_zero: float = _q('V', 0.0, 10.0)
    volts_per_pascal: float = _q('V/Pa', 0.0, 1.0)
    adc_bits: int = _q('bit', 1, 32)
    adc_reference: float = _q('V', 0.1, 50.0)


@dataclass(frozen=True)
class LoadCell:
    range: float = _q('N', 1.0, 1e6)
    adc_bits: int = _q('bit', 1, 32)
    noise: float = _q('N', 0.0, 1e4)


@dataclass(frozen=True)
class Sensors:
    imu: Imu
    encoder: Encoder
    pressure: Pressure
    load_cell: LoadCell


@dataclass(frozen=True)
class Platform:
    """The whole platform; ``loads`` maps a load name to its body."""

    geometry: Geometry
    platform: Body
    loads: Mapping[str, Body]
    actuator: Actuator
    valve: Valve
    daq: Daq
    hydraulics: Hydraulics
    supply: Supply
    friction: Friction
    sensors: Sensors

    def load(self, name: str) -> Body:
        """The load body called ``name`` (``none``, ``load1``, ``load2``)."""
        try:
            return self.loads[name]
        except KeyError:
            raise ParameterError(
                f'unknown load {name!r}; known loads: {sorted(self.loads)}') from None


def _build(cls: type, data: Any, path: str) -> Any:
    if not isinstance(data, Mapping):
        raise ParameterError(f'{path or "<root>"}: expected a mapping, got {type(data).__name__}')
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ParameterError(f'{path + "." if path else ""}{unknown[0]}: unknown key '
                             f'(known keys: {sorted(fields)})')
    missing = sorted(set(fields) - set(data))
    if missing:
        raise ParameterError(f'{path + "." if path else ""}{missing[0]}: missing key')
    values = {}
    for name, f in fields.items():
        key = f'{path}.{name}' if path else name
        values[name] = _value(f, data[name], key)
    return cls(**values)


def _value(f: dataclasses.Field, raw: Any, key: str) -> Any:
    ftype = f.type if isinstance(f.type, str) else getattr(f.type, '__name__', str(f.type))
    if ftype.startswith('Mapping'):
        if not isinstance(raw, Mapping) or not raw:
            raise ParameterError(f'{key}: expected a non-empty mapping of named bodies')
        return {str(k): _build(Body, v, f'{key}.{k}') for k, v in raw.items()}
    sub = {'Sensors': Sensors, 'Imu': Imu, 'Encoder': Encoder, 'Pressure': Pressure,
           'LoadCell': LoadCell, 'Geometry': Geometry, 'Body': Body, 'Actuator': Actuator,
           'Valve': Valve, 'Daq': Daq, 'Hydraulics': Hydraulics, 'Supply': Supply,
           'Friction': Friction}
    if ftype in sub:
        return _build(sub[ftype], raw, key)
    lo, hi = f.metadata['range']
    unit = f.metadata['unit']
    n = f.metadata['vector']
    if n:
        if (not isinstance(raw, (list, tuple)) or len(raw) != n
                or not all(_is_number(x) for x in raw)):
            raise ParameterError(f'{key}: expected a list of {n} numbers ({unit})')
        arr = np.asarray(raw, dtype=float)
        if not np.all(np.isfinite(arr)) or np.any(arr < lo) or np.any(arr > hi):
            raise ParameterError(f'{key}: {raw} outside [{lo}, {hi}] {unit}')
        arr.setflags(write=False)
        return arr
    if not _is_number(raw):
        raise ParameterError(f'{key}: expected a number ({unit}), got {raw!r}')
    if ftype == 'int':
        if float(raw) != int(raw):
            raise ParameterError(f'{key}: expected an integer, got {raw!r}')
        raw = int(raw)
    else:
        raw = float(raw)
    if not math.isfinite(raw) or not lo <= raw <= hi:
        raise ParameterError(f'{key}: {raw} outside [{lo}, {hi}] {unit}')
    return raw


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def platform_from_dict(data: Mapping[str, Any]) -> Platform:
    """Validate a parsed parameter tree and build the :class:`Platform`."""
    return _build(Platform, data, '')


OVERLAY_BASE_KEY = 'base'


def merge_overlay(base: Mapping[str, Any], overlay: Mapping[str, Any], path: str = '') -> dict:
    """``base`` with the values of ``overlay`` put over it, mapping by mapping.

    Every key of the overlay must exist in the base (an overlay changes
    values, never the schema); a mapping replaces a mapping only key by key.

    Raises
    ------
    ParameterError
        On an overlay key the base does not have, or a mapping put over a value
        (or the reverse); the message names the key.
    """
    if not isinstance(overlay, Mapping):
        raise ParameterError(f'{path or "<root>"}: expected a mapping in the overlay')
    out = dict(base)
    for k, v in overlay.items():
        key = f'{path}.{k}' if path else str(k)
        if k not in base:
            raise ParameterError(f'{key}: unknown key in the overlay (known keys: {sorted(base)})')
        if isinstance(base[k], Mapping) != isinstance(v, Mapping):
            raise ParameterError(f'{key}: the overlay gives a {"mapping" if isinstance(v, Mapping) else "value"} '
                                 f'where the base has a {"mapping" if isinstance(base[k], Mapping) else "value"}')
        out[k] = merge_overlay(base[k], v, key) if isinstance(v, Mapping) else v
    return out


def _read_yaml(p: Path) -> Any:
    try:
        return yaml.safe_load(p.read_text())
    except OSError as exc:
        raise ParameterError(f'cannot read platform file {p}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ParameterError(f'{p}: not valid YAML: {exc}') from None


def load_platform(path: str | Path | None = None) -> Platform:
    """Load and validate the platform parameter file (or an overlay of one).

    An *overlay* is a YAML file with the top-level key ``base`` (the platform
    file it modifies: a path relative to the overlay, or empty for the
    packaged ``platform.yaml``) and any subset of the platform's sections and
    keys, whose values replace the base's (:func:`merge_overlay`; unknown keys
    are rejected).  ``tvc_bringup identify`` writes one; every node and tool
    that takes a platform file takes an overlay the same way.

    Parameters
    ----------
    path : str or Path, optional
        YAML file; the packaged ``platform.yaml`` when omitted or empty.

    Returns
    -------
    Platform
        The validated parameters (SI units).

    Raises
    ------
    ParameterError
        On an unreadable file, an unknown or missing key, or a value of the
        wrong type or out of range; the message names the key.
    """
    p = Path(path) if path else DEFAULT_PLATFORM_FILE
    data = _read_yaml(p)
    if isinstance(data, Mapping) and OVERLAY_BASE_KEY in data:
        base_name = data[OVERLAY_BASE_KEY]
        if base_name is not None and not isinstance(base_name, str):
            raise ParameterError(f'{p}: {OVERLAY_BASE_KEY}: expected a path or empty')
        base_path = (p.parent / base_name) if base_name else DEFAULT_PLATFORM_FILE
        if base_path.resolve() == p.resolve():
            raise ParameterError(f'{p}: {OVERLAY_BASE_KEY}: an overlay cannot be its own base')
        base = _read_yaml(base_path)
        if isinstance(base, Mapping) and OVERLAY_BASE_KEY in base:
            raise ParameterError(f'{p}: {OVERLAY_BASE_KEY}: {base_path} is itself an overlay')
        if not isinstance(base, Mapping):
            raise ParameterError(f'{base_path}: expected a mapping')
        try:
            data = merge_overlay(base, {k: v for k, v in data.items() if k != OVERLAY_BASE_KEY})
        except ParameterError as exc:
            raise ParameterError(f'{p}: {exc}') from None
    try:
        return platform_from_dict(data)
    except ParameterError as exc:
        raise ParameterError(f'{p}: {exc}') from None
