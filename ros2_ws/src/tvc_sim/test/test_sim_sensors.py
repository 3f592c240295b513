"""Sensor models (tvc_sim.sensors) against rigid-body kinematics and the converters' definitions."""

import dataclasses
import math
import pickle
from types import SimpleNamespace

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_model.rotations import gimbal_matrix
from tvc_sim.plant_model import PlantModel
from tvc_sim.sensors import IMU_NAMES, SensorModel

PLATFORM = load_platform()
G = PLATFORM.geometry.gravity


def state(q=(0.0, 0.0), qd=(0.0, 0.0), qdd=(0.0, 0.0), forces=(0.0, 0.0),
          pa=(2e5, 3e5), pb=(4e5, 5e5), ps=15e5):
    """The PlantState fields the sensors read (gimbaled: q = (alpha, beta))."""
    return SimpleNamespace(q=np.array(q), qd=np.array(qd), qdd=np.array(qdd), alpha=q[0], beta=q[1],
                           pressure_a=np.array(pa), pressure_b=np.array(pb), supply_pressure=ps,
                           forces=np.array(forces))


def ideal_platform(**imu):
    """The platform with IMU noise and bias removed (quantization and range kept)."""
    s = PLATFORM.sensors
    fields = dict(accel_noise_density=0.0, gyro_noise_density=0.0, accel_bias_sigma=0.0,
                  gyro_bias_sigma=0.0)
    fields.update(imu)
    return dataclasses.replace(PLATFORM, sensors=dataclasses.replace(
        s, imu=dataclasses.replace(s.imu, **fields),
        load_cell=dataclasses.replace(s.load_cell, noise=0.0)))


def imu_samples(model, st, n):
    acc = np.empty((n, 2, 3))
    gyr = np.empty((n, 2, 3))
    for k in range(n):
        r = model.read(st)
        acc[k] = [r.imu['lower'].accel, r.imu['upper'].accel]
        gyr[k] = [r.imu['lower'].gyro, r.imu['upper'].gyro]
    return acc, gyr


def test_static_tilt_reads_minus_rt_g_within_noise():
    alpha, beta = math.radians(8.0), math.radians(-12.0)
    expected = -gimbal_matrix(alpha, beta).T @ G          # eq. 5.1 with S a = 0
    model = SensorModel(PLATFORM, seed=3, joint='gimbaled')
    n = 400
    acc, gyr = imu_samples(model, state(q=(alpha, beta)), n)
    imu = PLATFORM.sensors.imu
    lsb = model.scaling.accel.lsb
    for i in range(2):
        # sample mean = truth + this run's bias, to within 5 standard errors
        mean = acc[:, i].mean(axis=0)
        tol = 5 * imu.accel_noise_sigma / math.sqrt(n) + lsb
        np.testing.assert_allclose(mean - model.accel_bias[i], expected, atol=tol)
        np.testing.assert_allclose(gyr[:, i].mean(axis=0) - model.gyro_bias[i], 0.0,
                                   atol=5 * imu.gyro_noise_sigma / math.sqrt(n) + model.scaling.gyro.lsb)
        # the scatter is the white noise of the data sheet density over the ENBW
        assert acc[:, i].std(axis=0) == pytest.approx(np.full(3, imu.accel_noise_sigma), rel=0.2)
        assert gyr[:, i].std(axis=0) == pytest.approx(np.full(3, imu.gyro_noise_sigma), rel=0.2)
    # the ENBW convention: sigma = density * sqrt(pi/2 * 50 Hz)
    assert imu.accel_noise_sigma == pytest.approx(3.9e-3 * math.sqrt(math.pi / 2 * 50.0))


def test_centripetal_and_tangential_terms_at_each_height():
    # constant-rate spin about x (alpha) through the vertical: a = w x (w x r) = -w^2 h z,
    # and an angular acceleration about x adds w_dot x r = -w_dot h y (rigid body, O fixed).
    w, wd = 3.0, 10.0
    model = SensorModel(ideal_platform(), seed=0, joint='gimbaled')
    r = model.read(state(qd=(w, 0.0), qdd=(wd, 0.0)))
    for name, h in (('lower', 0.192), ('upper', 0.302)):
        expected_f = np.array([0.0, -wd * h, -w * w * h]) - G
        np.testing.assert_allclose(r.imu[name].accel, expected_f, atol=model.scaling.accel.lsb / 2)
        np.testing.assert_allclose(r.imu[name].gyro, [w, 0.0, 0.0], atol=model.scaling.gyro.lsb / 2)
    # the upper IMU feels the larger centripetal pull: difference w^2 (h_u - h_l)
    dz = r.imu['lower'].accel[2] - r.imu['upper'].accel[2]
    assert dz == pytest.approx(w * w * 0.110, abs=2 * model.scaling.accel.lsb)


def test_readings_are_quantized_to_16_bit_steps():
    model = SensorModel(ideal_platform(), seed=0, joint='gimbaled')
    sc = model.scaling
    r = model.read(state(q=(0.1234, -0.2345), qd=(0.3, -0.2)))
    for name in ('lower', 'upper'):
        m = r.imu[name]
        np.testing.assert_array_equal(m.accel, m.accel_counts * sc.accel.lsb)
        np.testing.assert_array_equal(m.gyro, m.gyro_counts * sc.gyro.lsb)
        forces, w = model.ideal_imu(state(q=(0.1234, -0.2345), qd=(0.3, -0.2)))
        f = forces[IMU_NAMES.index(name)]
        assert np.all(np.abs(m.accel - f) <= sc.accel.lsb / 2 + 1e-12)
        assert np.all(np.abs(m.gyro - w) <= sc.gyro.lsb / 2 + 1e-12)
    assert sc.accel.lsb == pytest.approx(2 * 9.80665 / 32768, rel=1e-6)


def test_ranges_saturate():
    # 300 deg/s exceeds +-250 deg/s; at 10 rad/s the upper IMU's centripetal -30 m/s^2 beats +-2 g
    model = SensorModel(PLATFORM, seed=1, joint='gimbaled')
    r = model.read(state(qd=(0.0, math.radians(300.0))))
    assert r.imu['lower'].gyro_counts[1] == 32767
    assert r.imu['lower'].gyro[1] == pytest.approx(model.scaling.gyro.to_si(32767))
    # a new run: the low-pass would carry the previous frame's rate into this one
    r = SensorModel(PLATFORM, seed=1, joint='gimbaled').read(state(qd=(10.0, 0.0)))
    assert r.imu['upper'].accel_counts[2] == -32768
    assert r.imu['upper'].gyro_counts[0] == 32767  # 10 rad/s > 4.36 rad/s


def test_seed_reproducibility():
    states = [state(q=(0.01 * k, -0.02 * k), qd=(0.1, 0.2), forces=(100.0 * k, -50.0)) for k in range(20)]

    def run(seed):
        m = SensorModel(PLATFORM, seed=seed, joint='gimbaled')
        out = []
        for s in states:
            r = m.read(s)
            out.append(np.concatenate([r.imu['lower'].accel_counts, r.imu['upper'].gyro_counts,
                                       r.load_cell_counts]))
        return np.array(out), m.accel_bias

    a, ba = run(42)
    b, bb = run(42)
    c, bc = run(43)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ba, bb)
    assert not np.array_equal(a, c)
    assert not np.array_equal(ba, bc)


def test_bias_is_constant_within_a_run_and_spread_across_runs():
    biases = np.array([SensorModel(PLATFORM, seed=s, joint='gimbaled').gyro_bias for s in range(200)])
    assert biases.std() == pytest.approx(PLATFORM.sensors.imu.gyro_bias_sigma, rel=0.1)
    # within one run, with no noise, two reads of the same state agree exactly
    p = ideal_platform(gyro_bias_sigma=0.035)
    m = SensorModel(p, seed=5, joint='gimbaled')
    r1, r2 = m.read(state()), m.read(state())
    np.testing.assert_array_equal(r1.imu['lower'].gyro, r2.imu['lower'].gyro)
    np.testing.assert_allclose(r1.imu['lower'].gyro, m.gyro_bias[0], atol=m.scaling.gyro.lsb / 2)


def test_encoders_quantize_at_0p18_deg():
    model = SensorModel(PLATFORM, seed=0, joint='gimbaled')
    alphas = np.radians(np.linspace(-2.0, 2.0, 401))
    counts = np.array([model.read(state(q=(a, -a))).encoder_counts for a in alphas])
    angles = np.array([model.read(state(q=(a, -a))).encoder_angles for a in alphas])
    steps = np.unique(np.round(np.degrees(np.diff(np.unique(angles[:, 0]))), 12))
    assert steps.tolist() == [0.18]
    assert np.all(np.abs(angles[:, 0] - alphas) <= math.radians(0.09) + 1e-12)
    np.testing.assert_array_equal(counts[:, 1], -counts[:, 0])
    assert counts[200].tolist() == [0, 0]            # zero at the vertical
    assert counts[-1, 0] == round(2.0 / 0.18)          # 2 deg -> 11 counts


def test_pressures_go_through_the_10_bit_adc_and_loads_through_24_bits():
    model = SensorModel(PLATFORM, seed=0, joint='gimbaled')
    sc = model.scaling
    st = state(pa=(2e5, 3e5), pb=(4e5, 2e6), ps=15e5, forces=(300.0, -200.0))
    r = model.read(st)
    assert r.adc_counts[:5].tolist() == [sc.pressure.to_counts(p) for p in (2e5, 4e5, 3e5, 2e6, 15e5)]
    np.testing.assert_allclose(r.pressure_a, [2e5, 3e5], atol=sc.pressure.lsb / 2)
    assert r.pressure_b[1] == pytest.approx(sc.pressure.si_max, abs=sc.pressure.lsb)  # 290 psi saturates
    assert r.supply_pressure == pytest.approx(15e5, abs=sc.pressure.lsb / 2)
    forces = np.array([model.read(st).forces for _ in range(500)])
    np.testing.assert_allclose(forces.mean(axis=0), [300.0, -200.0], atol=5 * 0.5 / math.sqrt(500))
    assert forces.std(axis=0) == pytest.approx([0.5, 0.5], rel=0.15)


def test_homokinetic_joint_uses_its_own_kinematics():
    # rotation vector (u, v) = theta p: a static tilt reads -R^T g of that rotation
    from tvc_model.rotations import rotation_vector_matrix
    rv = np.array([0.1, -0.15])
    model = SensorModel(ideal_platform(), seed=0, joint='homokinetic')
    st = state(q=tuple(rv))
    r = model.read(st)
    expected = -rotation_vector_matrix(np.array([rv[0], rv[1], 0.0])).T @ G
    np.testing.assert_allclose(r.imu['lower'].accel, expected, atol=model.scaling.accel.lsb / 2)


def test_dlpf_matches_the_data_sheet_bandwidth_and_delay():
    """The 2nd-order model of DLPF_CFG = 3: -3 dB at 44 / 42 Hz, group delay 4.9 / 4.8 ms (register map)."""
    from scipy.signal import freqs
    from tvc_sim.imu_filter import second_order_for
    imu = PLATFORM.sensors.imu
    for bw, delay in ((imu.dlpf_accel_bandwidth, imu.dlpf_accel_delay),
                      (imu.dlpf_gyro_bandwidth, imu.dlpf_gyro_delay)):
        w, z = second_order_for(bw, delay)
        assert z >= 1 / math.sqrt(2)                       # no resonant peak
        _, h = freqs([w * w], [1.0, 2 * z * w, w * w], worN=[2 * math.pi * bw, 1e-3])
        assert abs(h[0]) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
        # group delay at low frequency: -d(phase)/d(omega)
        dw = 1e-2
        _, hh = freqs([w * w], [1.0, 2 * z * w, w * w], worN=[dw, 2 * dw])
        tau = -(np.angle(hh[1]) - np.angle(hh[0])) / dw
        assert tau == pytest.approx(delay, rel=1e-4)
    with pytest.raises(ValueError):
        second_order_for(44.0, 1e-3)


def test_dlpf_delays_a_ramp_by_its_group_delay():
    """A ramp of angular rate comes out late by the filter's delay plus the sample lead (first-order hold
    of a ramp is exact, so the steady lag is exactly that)."""
    imu = PLATFORM.sensors.imu
    model = SensorModel(ideal_platform(), seed=0, joint='gimbaled')
    slope = 0.5                                            # rad/s^2 about x (alpha)
    period = PLATFORM.daq.period
    out = []
    for k in range(40):
        out.append(model.read(state(qd=(slope * k * period, 0.0))).imu['lower'].gyro[0])
    lag = (slope * 39 * period - out[-1]) / slope
    assert lag == pytest.approx(imu.dlpf_gyro_delay + imu.sample_lead, abs=model.scaling.gyro.lsb / slope)
    instant = SensorModel(ideal_platform(), seed=0, joint='gimbaled', dlpf=False)
    assert instant.read(state(qd=(slope, 0.0))).imu['lower'].gyro[0] == pytest.approx(
        slope, abs=instant.scaling.gyro.lsb)


def test_dlpf_attenuates_a_rate_at_the_nyquist_frequency():
    """25 Hz alternating samples (the fastest a 50 Hz frame shows) lose most of their amplitude."""
    model = SensorModel(ideal_platform(), seed=0, joint='gimbaled')
    amp = 1.0
    out = [model.read(state(qd=(amp * (-1) ** k, 0.0))).imu['lower'].gyro[0] for k in range(60)]
    assert 0.1 < np.max(np.abs(out[30:])) < 0.6


def _reference_read(model, scaling, rng, forces, rates, state):
    """The frame converted sensor by sensor, each with its own scale and noise draw (the
    definition the stacked conversion of SensorModel.read must reproduce)."""
    imu, s = {}, PLATFORM.sensors
    for i, name in enumerate(IMU_NAMES):
        f = forces[i] + model.accel_bias[i] + rng.normal(0.0, s.imu.accel_noise_sigma, 3)
        w = rates[i] + model.gyro_bias[i] + rng.normal(0.0, s.imu.gyro_noise_sigma, 3)
        imu[name] = (scaling.accel.to_counts(f), scaling.gyro.to_counts(w))
    enc = scaling.encoder.to_counts(np.array([state.alpha, state.beta]))
    adc = scaling.pressures_to_adc(state.pressure_a, state.pressure_b, state.supply_pressure)
    lc = scaling.load_cell.to_counts(np.asarray(state.forces) + rng.normal(0.0, s.load_cell.noise, 2))
    return imu, enc, adc, scaling.adc_to_pressures(adc), lc


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_stacked_frame_equals_each_sensor_converted_on_its_own(joint):
    """The one-pass conversion (one scale over 21 channels, one noise draw) gives the codes and SI
    of converting each sensor with its own scale and draws, from the same generator state."""
    model = SensorModel(PLATFORM, seed=11, joint=joint, dlpf=False)
    reference_rng = np.random.default_rng(11)
    reference_rng.normal(0.0, 1.0, 12)                  # the biases drawn at construction
    rng = np.random.default_rng(4)
    for _ in range(30):
        q = rng.uniform(-0.3, 0.3, 2)
        st = state(q=q, qd=rng.normal(0, 2, 2), qdd=rng.normal(0, 40, 2), forces=rng.uniform(-3e3, 3e3, 2),
                   pa=rng.uniform(-1e5, 2e6, 2), pb=rng.uniform(0, 2e6, 2), ps=float(rng.uniform(0, 2e6)))
        if joint == 'homokinetic':
            st.alpha, st.beta = model.kinematics.joint.gimbal_angles(q)
        forces, rate = model.ideal_imu(st)
        r = model.read(st)
        imu, enc, adc, (pa, pb, ps), lc = _reference_read(model, model.scaling, reference_rng, forces,
                                                          np.vstack([rate, rate]), st)
        for name in IMU_NAMES:
            np.testing.assert_array_equal(r.imu[name].accel_counts, imu[name][0])
            np.testing.assert_array_equal(r.imu[name].gyro_counts, imu[name][1])
            np.testing.assert_allclose(r.imu[name].accel, model.scaling.accel.to_si(imu[name][0]), rtol=1e-12)
            np.testing.assert_allclose(r.imu[name].gyro, model.scaling.gyro.to_si(imu[name][1]), rtol=1e-12)
        np.testing.assert_array_equal(r.encoder_counts, enc)
        np.testing.assert_allclose(r.encoder_angles, model.scaling.encoder.to_si(enc), rtol=1e-12)
        np.testing.assert_array_equal(r.adc_counts, adc)
        np.testing.assert_allclose(r.pressure_a, pa, rtol=1e-12)
        np.testing.assert_allclose(r.pressure_b, pb, rtol=1e-12)
        assert r.supply_pressure == pytest.approx(ps, rel=1e-12)
        np.testing.assert_array_equal(r.load_cell_counts, lc)
        np.testing.assert_allclose(r.forces, model.scaling.load_cell.to_si(lc), rtol=1e-12)


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_ideal_imu_from_the_plant_state_equals_the_joint_kinematics(joint):
    """A PlantState's rotation, omega and omega_dot give the specific forces and rate of the
    kinematics evaluated at its q, qd, qdd (to round-off)."""
    plant = PlantModel(PLATFORM, joint, 'load1')
    model = SensorModel(PLATFORM, seed=0, joint=joint)
    for k in range(10):
        s = plant.advance(0.02, lambda t, k=k: np.full((2, np.size(t)), 0.05 * (-1) ** k))
        f_state, w_state = model.ideal_imu(s)
        f_q, w_q = model.ideal_imu(state(q=s.q, qd=s.qd, qdd=s.qdd))
        np.testing.assert_allclose(f_state, f_q, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(w_state, w_q, rtol=1e-12, atol=1e-14)


def _assert_same_reading(a, b):
    for name in IMU_NAMES:
        for field in ('accel_counts', 'gyro_counts', 'accel', 'gyro'):
            np.testing.assert_array_equal(getattr(a.imu[name], field), getattr(b.imu[name], field))
    for field in ('encoder_counts', 'encoder_angles', 'adc_counts', 'pressure_a', 'pressure_b',
                  'supply_pressure', 'load_cell_counts', 'forces'):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_compiled_frame_equals_the_numpy_reference(joint):
    """The compiled frame (tvc_sensor_frame) reads what the numpy code reads, code for code, along a
    plant run with the DLPF on (its state carried across frames) and on random states that
    saturate every converter with it off; both draw the same normals from the seed's generator."""
    plant = PlantModel(PLATFORM, joint, 'load1')
    fast = SensorModel(PLATFORM, seed=7, joint=joint, compiled=True)
    reference = SensorModel(PLATFORM, seed=7, joint=joint, compiled=False)
    for k in range(60):
        s = plant.advance(0.02, lambda t, k=k: np.full((2, np.size(t)), 0.08 * math.sin(0.3 * k)))
        _assert_same_reading(fast.read(s), reference.read(s))
    fast = SensorModel(PLATFORM, seed=8, joint=joint, dlpf=False, compiled=True)
    reference = SensorModel(PLATFORM, seed=8, joint=joint, dlpf=False, compiled=False)
    rng = np.random.default_rng(5)
    for _ in range(60):
        st = state(q=rng.uniform(-0.4, 0.4, 2), qd=rng.normal(0, 30, 2), qdd=rng.normal(0, 3e3, 2),
                   forces=rng.uniform(-2e4, 2e4, 2), pa=rng.uniform(-5e5, 5e7, 2), pb=rng.uniform(-5e5, 5e7, 2),
                   ps=float(rng.uniform(-5e5, 5e7)))
        _assert_same_reading(fast.read(st), reference.read(st))


def test_a_pickled_compiled_model_reads_on_from_where_it_was():
    """A compiled sensor model sent to a worker process (pickled, as the identification's pool
    does) carries its filter state and generator and reads what the original reads next."""
    plant = PlantModel(PLATFORM, 'gimbaled', 'load1')
    model = SensorModel(PLATFORM, seed=3, joint='gimbaled', compiled=True)
    for k in range(5):
        s = plant.advance(0.02, lambda t, k=k: np.full((2, np.size(t)), 0.05 * k))
        model.read(s)
    copy = pickle.loads(pickle.dumps(model))
    s = plant.advance(0.02, lambda t: np.full((2, np.size(t)), 0.1))
    _assert_same_reading(copy.read(s), model.read(s))
