"""The report command on a synthetic bag whose errors are known in closed form.

References: for two table axes with the same azimuth the angle between them is
the tilt difference; for the same tilt theta and azimuths differing by d, the
spherical law of cosines gives cos(angle) = cos^2(theta) + sin^2(theta) cos(d);
saturation times are sample counts times the 0.02 s period; the workspace
boundary is where an actuator length equals a stroke limit (tvc_model).
"""

from __future__ import annotations

import json
import math
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest
from std_msgs.msg import String
from tvc_interfaces.msg import ActuatorState, Attitude, AttitudeSetpoint, GroundTruth, ValveDemand
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_model.rotations import gimbal_angles_from_axis, table_axis

from tvc_bags.cdr import encode
from tvc_bags.report import report
from tvc_bags.workspace import workspace_boundary

N = 100
DT = 0.02
T0 = 10.0                      # s, first stamp (the report counts from here)
THETA = math.radians(10.0)
DTHETA = np.radians(0.5) * np.sin(2 * math.pi * np.arange(N) / N)   # true tilt error
DPHI = math.radians(0.3)                                             # estimator azimuth bias
LEN_ERR = np.stack([1e-3 * np.cos(2 * math.pi * np.arange(N) / N),
                    -2e-3 * np.ones(N)], axis=1)                     # m
MOMENT = 0.7 * np.sin(np.arange(N) * 0.3)


def _stamp(msg, k):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round((T0 + k * DT) * 1e9)), 10 ** 9)
    return msg


def _write_bag(path, kin):
    from tvc_bags.writer import BagWriter
    height = kin.platform.geometry.table_centre_height
    with BagWriter(path) as w:
        for topic, t in (('/tvc/attitude/setpoint', 'tvc_interfaces/msg/AttitudeSetpoint'),
                         ('/tvc/attitude', 'tvc_interfaces/msg/Attitude'),
                         ('/tvc/sim/ground_truth', 'tvc_interfaces/msg/GroundTruth'),
                         ('/tvc/valves/demand', 'tvc_interfaces/msg/ValveDemand'),
                         ('/tvc/actuators/state', 'tvc_interfaces/msg/ActuatorState'),
                         ('/chatter', 'std_msgs/msg/String')):
            w.add_topic(topic, t)
        for k in range(N):
            log = int((T0 + k * DT) * 1e9)
            phi = math.pi * k * DT
            sp = _stamp(AttitudeSetpoint(theta=THETA, phi=phi, phi_rate=math.pi), k)
            w.write('/tvc/attitude/setpoint', encode('tvc_interfaces/msg/AttitudeSetpoint', sp), log)
            th = THETA + DTHETA[k]
            a, b = gimbal_angles_from_axis(table_axis(th, phi))
            g = _stamp(GroundTruth(), k)
            g.attitude = _stamp(Attitude(theta=th, phi=phi, alpha=a, beta=b, spin_rate=0.01 * k,
                                         source=Attitude.SOURCE_GROUND_TRUTH), k)
            c = table_axis(th, phi) * height
            g.table_centre.x, g.table_centre.y, g.table_centre.z = c
            g.actuator_length = kin.lengths_for(th, phi)
            g.actuator_force = [100.0 * math.sin(k), -50.0]
            g.at_end_stop = [False, 20 <= k < 25]
            g.pressure_a = [15e5, 10e5]
            g.pressure_b = [5e5, 2e5]
            g.base_moment_z = float(MOMENT[k])
            w.write('/tvc/sim/ground_truth', encode('tvc_interfaces/msg/GroundTruth', g), log + 1)
            ea, eb = gimbal_angles_from_axis(table_axis(th, phi + DPHI))
            est = _stamp(Attitude(theta=th, phi=phi + DPHI, alpha=ea, beta=eb,
                                  source=Attitude.SOURCE_COMPLEMENTARY), k)
            w.write('/tvc/attitude', encode('tvc_interfaces/msg/Attitude', est), log + 2)
            d = _stamp(ValveDemand(), k)
            d.length_desired = kin.lengths_for(THETA, phi)
            d.length_actual = d.length_desired - LEN_ERR[k]
            d.length_error = LEN_ERR[k]
            d.output = [200.0 if k < 10 else 1e5 * LEN_ERR[k, 0], -150.0]
            d.saturated = [k < 10, False]
            w.write('/tvc/valves/demand', encode('tvc_interfaces/msg/ValveDemand', d), log + 3)
            st = _stamp(ActuatorState(pressure_a=[15e5, 10e5], pressure_b=[5e5, 2e5],
                                      supply_pressure=15e5, force=[1.0, 2.0],
                                      spool_angle=[math.nan, math.nan]), k)
            w.write('/tvc/actuators/state', encode('tvc_interfaces/msg/ActuatorState', st), log + 4)
        w.write('/chatter', encode('std_msgs/msg/String', String(data='not a contract topic')), 0)


EXPECTED_FIGURES = {'attitude_theta_phi', 'attitude_alpha_beta', 'actuator_lengths',
                    'actuator_forces', 'controller_output', 'chamber_pressures',
                    'table_centre_top_view', 'spin_rate', 'base_moment', 'errors'}


@pytest.fixture(scope='module')
def kin():
    return PlatformKinematics(load_platform(), 'gimbaled')


def test_report_metrics_and_figures(tmp_path, kin):
    bag = tmp_path / 'synthetic'
    _write_bag(bag, kin)
    m = report(bag, tmp_path / 'out')
    deg = math.degrees(1.0)
    # truth vs setpoint: same azimuth, tilt off by DTHETA
    assert m['tracking_error_truth_deg']['max'] == pytest.approx(np.max(np.abs(DTHETA)) * deg,
                                                                 abs=1e-9)
    assert m['tracking_error_truth_deg']['rms'] == pytest.approx(
        math.sqrt(np.mean(DTHETA ** 2)) * deg, abs=1e-9)
    # estimate vs truth: same tilt, azimuth off by DPHI (spherical law of cosines)
    th = THETA + DTHETA
    ref = np.arccos(np.cos(th) ** 2 + np.sin(th) ** 2 * math.cos(DPHI))
    assert m['estimation_error_deg']['max'] == pytest.approx(np.max(ref) * deg, rel=1e-6)
    assert m['estimation_error_deg']['rms'] == pytest.approx(math.sqrt(np.mean(ref ** 2)) * deg,
                                                             rel=1e-6)
    assert m['tracking_error_deg']['max'] > m['tracking_error_truth_deg']['max']
    assert m['length_error_mm'][0]['max'] == pytest.approx(1.0)
    assert m['length_error_mm'][1]['max'] == pytest.approx(2.0)
    assert m['length_error_mm'][1]['rms'] == pytest.approx(2.0)
    assert m['saturation_time_s'] == pytest.approx([10 * DT, 0.0])
    assert m['end_stop_time_s'] == pytest.approx([0.0, 5 * DT])
    assert m['max_output'] == pytest.approx([200.0, 150.0])
    assert m['max_base_moment_z_Nm'] == pytest.approx(np.max(np.abs(MOMENT)))
    assert m['max_pressure_bar'] == pytest.approx(15.0)
    assert m['duration_s'] == pytest.approx((N - 1) * DT)
    assert m['topics']['valves/demand'] == {'bag_topic': '/tvc/valves/demand', 'messages': N}
    assert 'chatter' not in json.dumps(m['topics'])
    # files
    saved = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert saved['length_error_mm'] == m['length_error_mm']
    assert {f[:-4] for f in saved['figures']} == EXPECTED_FIGURES
    for f in saved['figures']:
        img = mpimg.imread(tmp_path / 'out' / f)
        assert img.shape[0] > 300 and img.shape[1] > 500
        assert np.std(img) > 0.01                       # not a blank canvas


def test_report_command_line(tmp_path, kin, processes):
    bag = tmp_path / 'synthetic'
    _write_bag(bag, kin)
    out = tmp_path / 'cli'
    r = processes.run([sys.executable, '-m', 'tvc_bags.report', str(bag), '-o', str(out),
                       '--namespace', 'tvc'], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert 'HA2 length error' in r.stdout and 'max 2.000 mm' in r.stdout
    assert (out / 'metrics.json').exists() and (out / 'errors.png').exists()
    bad = processes.run([sys.executable, '-m', 'tvc_bags.report', str(bag), '-o', str(out),
                         '--namespace', 'other'], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and 'none of the contract topics' in bad.stderr


def test_workspace_boundary_is_at_a_stroke_limit(kin):
    b = workspace_boundary(kin, n=72)
    assert np.all(b['theta'] < math.radians(60.0))    # every azimuth meets a limit
    for th, ph, lengths in zip(b['theta'], b['phi'], b['lengths']):
        gap = np.minimum(np.abs(lengths - kin.min_length), np.abs(lengths - kin.max_length))
        assert np.min(gap) < 1e-6                     # one actuator at min or max length
        assert kin.within_stroke(kin.lengths_for(0.99 * th, ph))
        assert not kin.within_stroke(kin.lengths_for(1.01 * th, ph))
    # the thesis's two-point and circle setpoints lie inside (fig. 6.7, 6.14)
    for th, ph in ((15.0, 0.0), (15.0, 90.0), (10.0, 45.0), (10.0, 225.0)):
        assert kin.within_stroke(kin.lengths_for(math.radians(th), math.radians(ph)))


def test_steady_tracking_error_excludes_the_settling_after_a_step():
    from types import SimpleNamespace
    from tvc_bags.metrics import SETTLE_TIME, steady_mask
    t = np.arange(0.0, 4.0, 0.02)
    theta = np.where(t >= 2.0, math.radians(10.0), 0.0)     # the circle's jump from the vertical
    phi = np.where(t >= 2.0, math.pi * (t - 2.0), 0.0)       # then 0.63 deg per period: no jump
    s = SimpleNamespace(data={'attitude/setpoint': {'theta': theta, 'phi': phi}},
                        t={'attitude/setpoint': t})
    keep = steady_mask(s, t)
    excluded = t[~keep]
    assert excluded.min() == pytest.approx(2.0) and excluded.max() == pytest.approx(2.0 + SETTLE_TIME - 0.02)
    assert keep[t < 2.0].all() and keep[t >= 2.0 + SETTLE_TIME].all()
