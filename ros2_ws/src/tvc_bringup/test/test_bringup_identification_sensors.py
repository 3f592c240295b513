"""Identification of the sensor biases and the chamber volumes, and of a homokinetic rig from its IMUs.

The "rigs" are the plant with perturbed parameters and sensor calibrations
(encoder zero offsets, IMU biases: ``sensors.encoder.zero_offset``,
``sensors.imu.accel_bias`` / ``gyro_bias``, on top of which the sensor model
draws its per-run biases and adds its noise), recorded by the offline
recorder and read back as a graph or rig bag.

Tolerances: the hydraulic terms as in test_bringup_identification (5 % for the
metering factor and the leakage, 15 % for friction); a bias or a volume lies
within twice its 95 % interval of the truth (the intervals come from the Fisher
information of independent residuals, and the encoder quantization and the
IMU's low-pass filter correlate them), and each interval is itself bounded, so
that the test cannot pass by an interval that says nothing.  The bounds are
what the Fisher information gives on these 8 s steps records (95 % half-widths
0.004 deg/s for a gyro bias, 0.005 m/s^2 for an accelerometer bias, 0.02 deg
for an encoder offset, 9 % for the dead volume), with a factor of about two
of margin: 0.01 deg/s, 0.01 m/s^2, 0.05 deg and 20 %.
"""

import math

import numpy as np
import pytest

from tvc_bringup.identification import (ENCODER_OFFSETS, identify, nominal_values, read_record,
                                        with_sensor_biases, with_values, write_overlay)
from tvc_bringup.offline_record import record_run
from tvc_control import excitation
from tvc_model.params import load_platform
from tvc_sim.sensors import SensorModel

NOMINAL = load_platform()
H = NOMINAL.hydraulics
ACCEL_BIAS = np.array([0.25, -0.2, 0.15, -0.1, 0.3, -0.05])     # m/s^2, the rig's calibration
GYRO_BIAS = np.array([0.02, -0.015, 0.01, -0.01, 0.025, 0.005])  # rad/s


def _record(tmp_path_factory, name, rig, joint, fluid, seed):
    total, target = excitation.program(('steps',), rest=0.5)
    bag = record_run(tmp_path_factory.mktemp(name) / name, rig, target, total, load='load1',
                     fluid=fluid, seed=seed, joint=joint)
    truth = SensorModel(rig, seed, joint)            # the same draws as the recorder's
    return read_record(bag), np.concatenate([truth.accel_bias.ravel(), truth.gyro_bias.ravel()])


def _within_interval(fit_value, truth, half, bound, what):
    assert half <= bound, f'{what}: 95 % interval +-{half:.3g} wider than {bound:.3g}'
    assert abs(fit_value - truth) <= 2.0 * half, f'{what}: {fit_value:.5g} vs {truth:.5g} (+-{half:.3g})'


@pytest.fixture(scope='module')
def gimbaled(tmp_path_factory):
    rig = with_values(NOMINAL, {'bulk_modulus': 0.7 * H.bulk_modulus, 'dead_volume': 3.0 * H.dead_volume,
                                'leakage_area': 1.5 * H.leakage_area,
                                ENCODER_OFFSETS[0]: math.radians(0.6), ENCODER_OFFSETS[1]: math.radians(-0.4)})
    rig = with_sensor_biases(rig, accel_bias=ACCEL_BIAS, gyro_bias=GYRO_BIAS)
    record, biases = _record(tmp_path_factory, 'gimbaled', rig, 'gimbaled', 'compressible', 3)
    # friction stays nominal in this rig: it is fitted in test_bringup_identification
    names = ('port_area_factor', 'leakage_area', 'bulk_modulus', 'dead_volume') + ENCODER_OFFSETS
    return rig, record, biases, identify([record], NOMINAL, 'load1', 'compressible', names)


def test_gimbaled_rig_encoder_offsets_imu_biases_and_volumes(gimbaled):
    rig, record, biases, fit = gimbaled
    truth = nominal_values(rig, fit.names)
    assert set(ENCODER_OFFSETS) | {'dead_volume', 'bulk_modulus'} <= set(fit.names)
    for n in ('port_area_factor', 'leakage_area'):
        assert fit.values[n] == pytest.approx(truth[n], rel=0.05), n
    assert fit.values['bulk_modulus'] == pytest.approx(truth['bulk_modulus'], rel=0.15)
    for n in ENCODER_OFFSETS:
        lo, hi = fit.interval[n]
        _within_interval(fit.values[n], truth[n], 0.5 * (hi - lo), math.radians(0.05), n)
    lo, hi = fit.interval['dead_volume']
    _within_interval(math.log(fit.values['dead_volume']), math.log(truth['dead_volume']),
                     0.5 * math.log(hi / lo), math.log(1.2), 'dead_volume')
    for c in range(6):
        _within_interval(fit.imu_biases[c], biases[c], fit.imu_biases_ci[c], 0.01, f'accel bias {c}')
    for c in range(6, 12):
        _within_interval(fit.imu_biases[c], biases[c], fit.imu_biases_ci[c], math.radians(0.01), f'gyro bias {c}')


def test_the_overlay_carries_the_sensor_calibration(gimbaled, tmp_path):
    _, record, _, fit = gimbaled
    overlay = load_platform(write_overlay(fit, tmp_path / 'rig.yaml', [record]))
    assert np.allclose(overlay.sensors.encoder.zero_offset,
                       [fit.values[n] for n in ENCODER_OFFSETS], rtol=1e-5, atol=1e-9)
    assert np.allclose(overlay.sensors.imu.accel_bias, fit.imu_biases[:6], rtol=1e-5, atol=1e-9)
    assert np.allclose(overlay.sensors.imu.gyro_bias, fit.imu_biases[6:], rtol=1e-5, atol=1e-12)
    assert overlay.hydraulics.dead_volume == pytest.approx(fit.values['dead_volume'], rel=1e-5)


@pytest.fixture(scope='module')
def homokinetic(tmp_path_factory):
    rig = with_values(NOMINAL, {'port_area_factor': 1.3 * H.port_area_factor, 'leakage_area': 1.5 * H.leakage_area})
    rig = with_sensor_biases(rig, accel_bias=ACCEL_BIAS, gyro_bias=GYRO_BIAS)
    record, biases = _record(tmp_path_factory, 'homokinetic', rig, 'homokinetic', 'incompressible', 5)
    return rig, record, biases, identify([record], NOMINAL, 'load1')


def test_homokinetic_rig_is_identified_from_its_imus(homokinetic):
    rig, record, biases, fit = homokinetic
    assert record.joint == 'homokinetic' and record.angles is None and record.imu.shape[1] == 12
    assert not set(ENCODER_OFFSETS) & set(fit.names)
    truth = nominal_values(rig, fit.names)
    for n in ('port_area_factor', 'leakage_area'):
        assert fit.values[n] == pytest.approx(truth[n], rel=0.05), (n, fit.values[n], truth[n])
    for n in ('friction_static', 'friction_coulomb', 'friction_viscous', 'stribeck_velocity'):
        assert fit.values[n] == pytest.approx(truth[n], rel=0.15), (n, fit.values[n], truth[n])
    for c in range(6, 12):
        _within_interval(fit.imu_biases[c], biases[c], fit.imu_biases_ci[c], math.radians(0.01), f'gyro bias {c}')
    # with no encoder, the accelerometer bias and the initial tilt are nearly one signal; the
    # dynamics (gravity's moment under the steps) still separate them to the same 0.01 m/s^2
    for c in range(6):
        _within_interval(fit.imu_biases[c], biases[c], fit.imu_biases_ci[c], 0.01, f'accel bias {c}')
    assert fit.rms_after['gyro_deg_s'] < fit.rms_before['gyro_deg_s']


def test_identify_command_on_a_homokinetic_bag(tmp_path, capsys):
    from tvc_bringup.identify import main
    rig = with_values(NOMINAL, {'port_area_factor': 1.2 * H.port_area_factor})
    bag = record_run(tmp_path / 'homo', rig, lambda t: excitation.targets('steps', 0, t)[:, 0], 2.0,
                     joint='homokinetic')
    assert main([str(bag), '-o', str(tmp_path / 'out'), '--parameters', 'port_area_factor']) == 0
    text = capsys.readouterr().out
    assert 'IMU gyro biases' in text and 'initial joint coordinates' in text
    overlay = load_platform(tmp_path / 'out' / 'platform_overlay.yaml')
    assert overlay.hydraulics.port_area_factor == pytest.approx(1.2 * H.port_area_factor, rel=0.05)
    assert (tmp_path / 'out' / 'identify_homo.png').stat().st_size > 10_000
    # encoder offsets need encoders
    assert main([str(bag), '-o', str(tmp_path / 'out2'), '--parameters', 'encoder_offset_alpha']) == 2
