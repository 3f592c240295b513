"""Raw DAQ codes <-> SI (tvc_model.sensor_scaling) against the data sheets and sec. 5.3."""

import math

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_model.sensor_scaling import ADC_CHANNELS, SensorScaling

PSI = 6894.757293168  # Pa per psi (NIST SP 811)
G0 = 9.80665          # standard gravity; the MPU-6050's "g" (data sheet)


@pytest.fixture(scope='module')
def scaling():
    return SensorScaling(load_platform())


def test_imu_sensitivities_match_the_mpu6050_data_sheet(scaling):
    # MPU-6050 product specification rev 3.4, tables 6.1/6.2: AFS_SEL=0 16384 LSB/g,
    # FS_SEL=0 131 LSB/(deg/s) (nominal 2^15/250 = 131.072).
    assert 1.0 / scaling.accel.lsb == pytest.approx(16384.0 / G0, rel=1e-6)
    assert math.radians(1.0) / scaling.gyro.lsb == pytest.approx(131.072, rel=1e-6)
    assert scaling.accel.to_counts(G0) == 16384
    assert scaling.gyro.to_counts(math.radians(-1.0)) == -131


def test_imu_saturates_at_int16_limits(scaling):
    assert scaling.accel.to_counts(3 * G0) == 32767
    assert scaling.accel.to_counts(-3 * G0) == -32768
    assert scaling.gyro.to_counts(math.radians(400.0)) == 32767
    assert scaling.accel.to_si(-32768) == pytest.approx(-2 * G0, rel=1e-6)
    assert scaling.accel.saturated(np.array([32767, 0, -32768])).tolist() == [True, False, True]


def test_encoder_resolution_is_0p18_deg(scaling):
    assert math.degrees(scaling.encoder.lsb) == pytest.approx(0.18, rel=1e-12)
    assert scaling.encoder.to_counts(math.radians(0.18 * 57)) == 57
    # nearest count: 0.089 deg -> 0, 0.091 deg -> 1, -0.091 deg -> -1
    c = scaling.encoder.to_counts(np.radians([0.089, 0.091, -0.091]))
    assert c.tolist() == [0, 1, -1]


def test_pressure_codes_follow_the_transducer_and_adc_equations(scaling):
    # 0.5 V at 0 psi, 62.5 psi/V (sec. 5.3); counts = round(V / 5 * 1023)
    for psi in (0.0, 62.5, 100.0, 217.5, 250.0):
        v = 0.5 + psi / 62.5
        assert scaling.pressure.to_counts(psi * PSI) == round(v / 5.0 * 1023)
    assert scaling.pressure.lsb / PSI == pytest.approx(62.5 * 5.0 / 1023, rel=1e-4)
    # transducer range 0..250 psi: outside it the output saturates
    assert scaling.pressure.to_counts(-1e5) == scaling.pressure.to_counts(0.0) == 102
    assert scaling.pressure.to_counts(300 * PSI) == 921


def test_quantization_error_is_at_most_half_a_count(scaling):
    rng = np.random.default_rng(1)
    for scale, lo, hi in ((scaling.accel, -19.0, 19.0), (scaling.gyro, -4.3, 4.3),
                          (scaling.encoder, -0.5, 0.5), (scaling.pressure, 0.0, 1.7e6),
                          (scaling.load_cell, -2400.0, 2400.0)):
        x = rng.uniform(lo, hi, 1000)
        err = scale.quantize(x) - x
        assert np.max(np.abs(err)) <= 0.5 * scale.lsb * (1 + 1e-9)
        # and the error really is a quantization (not zero): spread ~ lsb / sqrt(12)
        assert np.std(err) == pytest.approx(scale.lsb / math.sqrt(12), rel=0.15)


def test_load_cell_is_24_bit_signed_over_the_design_load(scaling):
    assert scaling.load_cell.lsb == pytest.approx(2500.0 / 2 ** 23)
    assert scaling.load_cell.to_counts(2500.0) == 2 ** 23 - 1
    assert scaling.load_cell.to_counts(-5000.0) == -2 ** 23
    assert scaling.load_cell.to_counts(-1000.0) == -round(1000.0 / 2500.0 * 2 ** 23)


def test_adc_frame_packs_the_contract_channels(scaling):
    pa, pb, ps = np.array([1e5, 2e5]), np.array([3e5, 4e5]), 15e5
    codes = scaling.pressures_to_adc(pa, pb, ps)
    assert codes.shape == (8,)
    assert [ADC_CHANNELS[k] for k in ('ha1_a', 'ha1_b', 'ha2_a', 'ha2_b', 'supply')] == [0, 1, 2, 3, 4]
    assert codes[0] == scaling.pressure.to_counts(1e5)
    assert codes[3] == scaling.pressure.to_counts(4e5)
    assert codes[4] == scaling.pressure.to_counts(15e5)
    assert codes[5:].tolist() == [0, 0, 0]
    a, b, s = scaling.adc_to_pressures(codes)
    np.testing.assert_allclose(a, pa, atol=scaling.pressure.lsb / 2)
    np.testing.assert_allclose(b, pb, atol=scaling.pressure.lsb / 2)
    assert s == pytest.approx(ps, abs=scaling.pressure.lsb / 2)
    with pytest.raises(ValueError):
        scaling.adc_to_pressures(codes[:5])
