"""Offline replay (tvc_bringup.replay): the estimator and controller cores against recorded bags.

One short lock-step run of the sec. 5.4.1 validation experiment (encoders in the
loop, the complementary filter as a shadow on attitude/estimate) is recorded
once for the module; constructed bags (tvc_bags.writer) test the reference and
setpoint-order logic against closed forms, and the error paths.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
from sensor_msgs.msg import Imu, JointState
from tvc_bags.cdr import encode
from tvc_bags.writer import BagWriter
from tvc_estimation.estimator import AttitudeEstimator
from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_testing.fixtures import next_domain_id, ros_env
from tvc_runtime.stamps import header_ns, header_seconds

from tvc_bringup import replay
from tvc_bringup.experiments import EXPERIMENTS, run

DT_NS = 20_000_000     # the DAQ period, 0.02 s


NEEDED = ('imu/lower/data_raw', 'gimbal/joint_states', 'sim/ground_truth', 'attitude', 'attitude/estimate',
          'attitude/setpoint', 'valves/demand')


def _complete(bag) -> list[str]:
    """What the recording lacks for the tests: topics, or IMU samples the shadow estimator took.

    Both are best effort: on a loaded machine the recorder can lose a sample the estimator
    received, and no replay can reproduce a filter fed a sample that is not in the bag.
    """
    b = replay.Bag(bag)
    lacking = [t for t in NEEDED if b.find(t) is None or b.reader.topics[b.find(t)].message_count < 100]
    if not lacking:
        imu = {header_ns(m.header) for _, m in b.read(b.find('imu/lower/data_raw'))}
        lost = [s for s in (header_ns(m.header) for _, m in b.read(b.find('attitude/estimate'))) if s not in imu]
        lacking += [f'{len(lost)} IMU samples the estimator took'] if lost else []
    return lacking


@pytest.fixture(scope='module')
def validation_bag(tmp_path_factory):
    """3 s of estimator_validation_gimbaled (2 s rest + 1 s of the circle), on a domain of its own.

    The plant holds set 0 until the recorder subscribes to sim/ground_truth only; on a loaded
    machine the recorder has been seen to discover other topics too late for a 3 s run, and the
    plant to give up waiting for a slow-starting graph (command_timeout), so a failed or
    incomplete recording is made again (at most three attempts).
    """
    bag = tmp_path_factory.mktemp('replay') / 'validation'
    problems = []
    for _ in range(3):
        with pytest.MonkeyPatch.context() as mp:
            for k, v in ros_env(next_domain_id()).items():
                mp.setenv(k, v)
            code = run(EXPERIMENTS['estimator_validation_gimbaled'], bag, extra=('duration:=3.0',),
                       wall_limit=60.0)
        missing = _complete(bag) if code == 0 else []
        if code == 0 and not missing:
            return bag
        problems.append(f'exit code {code}' if code else f'lacked {missing}')
    pytest.fail(f'three recordings failed: {problems}')


def _stamp(msg, k):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * DT_NS, 10 ** 9)
    return msg


# --- estimator ---------------------------------------------------------------------------------
def test_estimator_replay_reproduces_the_recorded_filter_bit_for_bit(validation_bag, tmp_path):
    r = replay.replay_estimator(replay.Bag(validation_bag))
    assert r['settings'] == {'filter': 'complementary', 'joint': 'gimbaled', 'imu': 'lower'}
    rec = r['recorded']
    # attitude is the encoders' (in the loop); the shadow filter's estimate is chosen
    assert rec['topic'].endswith('/attitude/estimate') and rec['from_a_filter']
    assert rec['matched'] == rec['messages'] > 100 and rec['missing_in_bag'] == 0
    # a shadow estimator outside the lock-step loop may miss best-effort IMU samples: the replay
    # then feeds the ones it estimated (each accepted sample gives one estimate)
    assert rec['messages'] + rec['missed_by_node'] == r['samples']
    assert all(v == 0.0 for v in rec['max_abs_diff_rad'].values())
    assert rec['status_differs'] == 0 and rec['reproduced']
    # The encoders quantize to 0.18 deg/count (platform.yaml), so the errors against them and
    # against the ground truth differ by at most half a count on average.
    half_count = 0.09
    for a in ('alpha', 'beta'):
        enc, gt = r['errors']['encoders'][a], r['errors']['ground_truth'][a]
        assert abs(enc['mean'] - gt['mean']) <= half_count
        assert abs(enc['max'] - gt['max']) <= 2 * half_count
    assert r['errors']['encoders']['samples'] > 40       # after the 2 s calibration
    paths = replay.write_estimator_outputs(r, tmp_path)
    assert [p.name for p in paths] == ['replay_estimator.csv', 'replay_estimator.json',
                                       'replay_estimator_alpha_beta.png']
    assert all(p.stat().st_size > 0 for p in paths)


def test_a_different_filter_does_not_reproduce_the_recording(validation_bag):
    r = replay.replay_estimator(replay.Bag(validation_bag), filter='mahony')
    assert not r['recorded']['reproduced']
    assert max(r['recorded']['max_abs_diff_rad'].values()) > 1e-6


def test_encoder_attitude_is_the_recorded_attitude_but_not_a_filter(validation_bag):
    r = replay.replay_estimator(replay.Bag(validation_bag), attitude_topic='attitude')
    assert r['recorded']['sources'] == [Attitude.SOURCE_ENCODERS]
    assert not r['recorded']['from_a_filter'] and not r['recorded']['reproduced']
    assert 'not a determinism check' in r['recorded']['note']


def _static_bag(path, alpha, beta, seconds=3.0, drop_imu=False, parameters=None):
    """A gimbal held at (alpha, beta) by the encoders while the IMU reads the vertical at rest.

    ``parameters``: string parameters the estimator node declared (on /parameter_events).
    """
    g = float(np.linalg.norm(load_platform().geometry.gravity))
    with BagWriter(path) as w:
        if not drop_imu:
            w.add_topic('/tvc/imu/lower/data_raw', 'sensor_msgs/msg/Imu')
        w.add_topic('/tvc/gimbal/joint_states', 'sensor_msgs/msg/JointState')
        if parameters:
            w.add_topic('/parameter_events', 'rcl_interfaces/msg/ParameterEvent')
            for name, value in parameters.items():
                ev = ParameterEvent(node='/tvc/estimator', new_parameters=[Parameter(
                    name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))])
                w.write('/parameter_events', encode('rcl_interfaces/msg/ParameterEvent', ev), 0)
        for k in range(int(round(seconds / 0.02)) + 1):
            imu = _stamp(Imu(), k)
            imu.linear_acceleration.z = g
            imu.orientation_covariance[0] = -1.0
            if not drop_imu:
                w.write('/tvc/imu/lower/data_raw', encode('sensor_msgs/msg/Imu', imu), k * DT_NS)
            js = _stamp(JointState(name=['gimbal_alpha_joint', 'gimbal_beta_joint'],
                                   position=[alpha, beta]), k)
            w.write('/tvc/gimbal/joint_states', encode('sensor_msgs/msg/JointState', js), k * DT_NS)
    return path


def _noisy_imu(k: int, rng) -> Imu:
    """An IMU sample at rest with white noise, stamped at DAQ step ``k``."""
    noise = rng.standard_normal(6)
    m = _stamp(Imu(), k)
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = (noise[:3] * 1e-3).tolist()
    m.linear_acceleration.x, m.linear_acceleration.y = (noise[3:5] * 0.03).tolist()
    m.linear_acceleration.z = float(np.linalg.norm(load_platform().geometry.gravity)) + 0.03 * noise[5]
    return m


def _write_run(path, in_bag: list, received: list, unrecorded=()):
    """A bag of the IMU samples ``in_bag`` and the homokinetic estimates of the samples a node ``received``.

    ``unrecorded``: steps whose estimate the recorder lost.
    """
    node = AttitudeEstimator(load_platform(), replay.estimator_config({'joint': 'homokinetic'}))
    with BagWriter(path) as w:
        w.add_topic('/tvc/imu/lower/data_raw', 'sensor_msgs/msg/Imu')
        w.add_topic('/tvc/attitude', 'tvc_interfaces/msg/Attitude')
        for m in in_bag:
            w.write('/tvc/imu/lower/data_raw', encode('sensor_msgs/msg/Imu', m), stamp_k(m) * DT_NS)
        for m in received:
            e = node.update(header_seconds(m.header), [m.angular_velocity.x, m.angular_velocity.y,
                                                            m.angular_velocity.z],
                            [m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z])
            if stamp_k(m) not in unrecorded:
                att = _stamp(Attitude(theta=e.theta, phi=e.phi, alpha=e.alpha, beta=e.beta, status=e.status,
                                      source=Attitude.SOURCE_COMPLEMENTARY), stamp_k(m))
                w.write('/tvc/attitude', encode('tvc_interfaces/msg/Attitude', att), stamp_k(m) * DT_NS + 1)
    return path


def test_replay_takes_the_samples_the_node_received(tmp_path):
    """A node that took the 3rd copy of the re-offered set 0, missed sample 60 and whose estimate 5 was lost."""
    rng = np.random.default_rng(3)
    samples = [_noisy_imu(0, rng) for _ in range(4)] + [_noisy_imu(k, rng) for k in range(1, 151)]
    received = [samples[2]] + [m for m in samples[4:] if stamp_k(m) != 60]
    _write_run(tmp_path / 'received', samples, received, unrecorded=(5,))
    r = replay.replay_estimator(replay.Bag(tmp_path / 'received'), joint='homokinetic')
    rec = r['recorded']
    assert (rec['reoffered_samples'], rec['took_another_copy']) == (3, 1)
    assert (rec['missed_by_node'], rec['lost_by_recorder']) == (1, 1)
    assert rec['reproduced'] and rec['matched'] == rec['messages'] == 149
    assert all(v == 0.0 for v in rec['max_abs_diff_rad'].values())
    # replaying the bag as it is (first copy of set 0, every sample) is not the node's run
    assert max(rec['full_replay_max_abs_diff_rad'].values()) > 0.0


def stamp_k(m):
    return (m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec) // DT_NS


def test_a_sample_the_recorder_lost_is_reported_not_reproduced(tmp_path):
    """The node estimated sample 60, which the (best-effort) recorder lost: no replay can feed it."""
    rng = np.random.default_rng(4)
    samples = [_noisy_imu(k, rng) for k in range(151)]
    bag = _write_run(tmp_path / 'lost', [m for m in samples if stamp_k(m) != 60], samples)
    rec = replay.replay_estimator(replay.Bag(bag), joint='homokinetic')['recorded']
    assert rec['missing_in_bag'] == 1 and rec['matched'] == rec['messages'] - 1 == 150
    assert not rec['reproduced'] and 'the recorder missed samples the estimator received' in rec['note']
    assert max(rec['max_abs_diff_rad'].values()) > 0.0      # the filter state after the gap differs


def test_error_against_the_encoders_is_the_held_angle(tmp_path):
    alpha, beta = math.radians(3.0), math.radians(-2.0)
    r = replay.replay_estimator(replay.Bag(_static_bag(tmp_path / 'static', alpha, beta)))
    assert r['settings']['joint'] == 'gimbaled'            # inferred: the bag has encoders
    assert r['calibrated'] and 'recorded' not in r and 'ground_truth' not in r['errors']
    e = r['errors']['encoders']
    # The IMU says vertical; the encoders say (alpha, beta): the error is the held angle, and the
    # tilt of the gimbal is acos(cos(alpha) cos(beta)) (z'' of either rotation order, eq. 3.1-3.2).
    assert e['alpha']['mean'] == pytest.approx(3.0, abs=1e-9)
    assert e['alpha']['max'] == pytest.approx(3.0, abs=1e-9)
    assert e['beta']['mean'] == pytest.approx(2.0, abs=1e-9)
    tilt = math.degrees(math.acos(math.cos(alpha) * math.cos(beta)))
    assert e['theta']['mean'] == pytest.approx(tilt, abs=1e-9)
    # every sample after the 2 s calibration window (the estimator spec's calibration_duration) up to t = 3 s
    assert 1.9 < r['window_start_s'] <= 2.0
    assert e['samples'] == 150 - round(r['window_start_s'] / 0.02) + 1


def test_settings_come_from_the_command_line_then_the_bag_then_the_config(tmp_path):
    bag = replay.Bag(_static_bag(tmp_path / 'params', 0.0, 0.0, seconds=0.5,
                                 parameters={'filter': 'mahony', 'joint': 'homokinetic'}))
    r = replay.replay_estimator(bag)
    assert r['settings'] == {'filter': 'mahony', 'joint': 'homokinetic', 'imu': 'lower'}
    assert r['settings_origin'] == {'filter': 'bag', 'joint': 'bag', 'imu': 'default'}
    assert r['differs_from_run'] == {}
    r = replay.replay_estimator(bag, filter='complementary')
    assert r['settings_origin']['filter'] == 'command line'
    assert r['differs_from_run'] == {'filter': {'replay': 'complementary', 'run': 'mahony'}}
    assert "the run used filter = 'mahony'" in replay.format_estimator(r)


# --- controller ---------------------------------------------------------------------------------
def test_controller_replay_reproduces_the_recorded_demand(validation_bag, tmp_path):
    r = replay.replay_controller(replay.Bag(validation_bag))
    assert r['settings']['controller'] == 'p' and r['settings']['joint'] == 'gimbaled'
    assert r['periods'] == r['recorded_demands'] > 100
    # with the setpoint the controller had, every period is reproduced exactly
    assert r['resolved']['periods_differing'] == 0
    assert r['resolved']['max_abs_output_diff'] == [0.0, 0.0]
    # periods that differ in bag order are all explained by the setpoint's arrival order
    assert r['bag_order']['periods_differing'] == r['resolved']['explained_by_setpoint_order']
    assert all('arrival order' in d['reason'] for d in r['differences'])
    paths = replay.write_controller_outputs(r, tmp_path)
    assert all(p.stat().st_size > 0 for p in paths)


def test_setpoint_logged_after_its_attitude_is_explained(tmp_path):
    """Demands made with setpoint k, but the bag logs setpoint k after attitude k for odd k."""
    platform = load_platform()
    kin = PlatformKinematics(platform, 'gimbaled')
    kp = replay.controller_defaults(platform)['p.kp']
    n, swapped = 30, 0
    with BagWriter(tmp_path / 'order') as w:
        for topic, t in (('/tvc/attitude', 'tvc_interfaces/msg/Attitude'),
                         ('/tvc/attitude/setpoint', 'tvc_interfaces/msg/AttitudeSetpoint'),
                         ('/tvc/valves/demand', 'tvc_interfaces/msg/ValveDemand')):
            w.add_topic(topic, t)
        for k in range(n):
            theta = math.radians(0.2 * k)                  # a ramp: each setpoint differs
            sp = _stamp(AttitudeSetpoint(theta=theta, phi=0.0), k)
            att = _stamp(Attitude(status=Attitude.STATUS_CALIBRATED, source=Attitude.SOURCE_ENCODERS), k)
            desired = kin.lengths_for(theta, 0.0)
            actual = kin.lengths_for(0.0, 0.0)
            u = np.clip(kp * (desired - actual), -200.0, 200.0)   # sec. 5.2: u = sat(kp e)
            d = _stamp(ValveDemand(output=u.tolist(), length_desired=desired.tolist(),
                                   length_actual=actual.tolist(), status=ValveDemand.STATUS_OK), k)
            order = [('/tvc/attitude', att), ('/tvc/attitude/setpoint', sp)] if k % 2 else \
                [('/tvc/attitude/setpoint', sp), ('/tvc/attitude', att)]
            swapped += k % 2
            for topic, msg in order + [('/tvc/valves/demand', d)]:
                w.write(topic, encode(type(msg).__module__.split('.')[0] + '/msg/' + type(msg).__name__, msg),
                        k * DT_NS)
    r = replay.replay_controller(replay.Bag(tmp_path / 'order'))
    assert r['bag_order']['periods_differing'] == swapped
    assert r['resolved']['explained_by_setpoint_order'] == swapped
    assert r['resolved']['periods_differing'] == 0
    first = r['differences'][0]
    assert first['t_s'] == pytest.approx(0.02)
    assert 'setpoint stamped 0.020000 s' in first['reason'] and 'logs 0.000000 s' in first['reason']
    # one period of the ramp: kp times the length change of 0.2 deg of tilt
    step = np.max(np.abs(kp * (kin.lengths_for(math.radians(0.2), 0.0) - kin.lengths_for(0.0, 0.0))))
    assert first['max_abs_diff'] == pytest.approx(step, rel=1e-6)


@pytest.mark.parametrize('answered_twice', [False, True])
def test_a_re_offered_set_0_is_one_period(tmp_path, answered_twice):
    """Set 0's attitude twice in the bag (the plant re-offered it): one period, whether the controller
    answered the repeat with the same demand again or (it held set 0 for its setpoint) only once."""
    neutral = PlatformKinematics(load_platform(), 'gimbaled').lengths_for(0.0, 0.0).tolist()
    with BagWriter(tmp_path / 'reoffer') as w:
        for topic, t in (('/tvc/attitude', 'tvc_interfaces/msg/Attitude'),
                         ('/tvc/attitude/setpoint', 'tvc_interfaces/msg/AttitudeSetpoint'),
                         ('/tvc/valves/demand', 'tvc_interfaces/msg/ValveDemand')):
            w.add_topic(topic, t)
        for i, k in enumerate([0, 0, *range(1, 10)]):
            w.write('/tvc/attitude/setpoint', encode('tvc_interfaces/msg/AttitudeSetpoint',
                                                     _stamp(AttitudeSetpoint(), k)), k * DT_NS)
            w.write('/tvc/attitude', encode('tvc_interfaces/msg/Attitude',
                                            _stamp(Attitude(status=Attitude.STATUS_CALIBRATED), k)), k * DT_NS)
            if i == 1 and not answered_twice:       # held: the repeat got no demand of its own
                continue
            d = _stamp(ValveDemand(length_desired=neutral, length_actual=neutral), k)
            w.write('/tvc/valves/demand', encode('tvc_interfaces/msg/ValveDemand', d), k * DT_NS)
    r = replay.replay_controller(replay.Bag(tmp_path / 'reoffer'))
    assert r['periods'] == r['recorded_demands'] == 10 and r['repeated_attitudes'] == 1
    assert r['watchdog_demands'] == 0 and r['repeated_demands'] == int(answered_twice)
    assert r['resolved']['periods_differing'] == 0


def test_stale_setpoint_gives_the_null_demand_after_stale_periods(tmp_path):
    """Setpoints stop after k = 9: from k = 12 (3 periods > 2 x 0.02 s) the node nulls the demand."""
    kin = PlatformKinematics(load_platform(), 'gimbaled')
    neutral = kin.lengths_for(0.0, 0.0).tolist()
    with BagWriter(tmp_path / 'stale') as w:
        for topic, t in (('/tvc/attitude', 'tvc_interfaces/msg/Attitude'),
                         ('/tvc/attitude/setpoint', 'tvc_interfaces/msg/AttitudeSetpoint'),
                         ('/tvc/valves/demand', 'tvc_interfaces/msg/ValveDemand')):
            w.add_topic(topic, t)
        for k in range(20):
            if k <= 9:
                w.write('/tvc/attitude/setpoint', encode('tvc_interfaces/msg/AttitudeSetpoint',
                                                         _stamp(AttitudeSetpoint(), k)), k * DT_NS)
            att = _stamp(Attitude(status=Attitude.STATUS_CALIBRATED), k)
            w.write('/tvc/attitude', encode('tvc_interfaces/msg/Attitude', att), k * DT_NS)
            status = ValveDemand.STATUS_STALE_SETPOINT if k >= 12 else ValveDemand.STATUS_OK
            d = _stamp(ValveDemand(length_desired=neutral, length_actual=neutral, status=status), k)
            w.write('/tvc/valves/demand', encode('tvc_interfaces/msg/ValveDemand', d), k * DT_NS)
    bag = replay.Bag(tmp_path / 'stale')
    r = replay.replay_controller(bag)
    assert r['settings']['setpoint_stale_periods'] == 2     # the controller spec's default
    assert r['bag_order']['periods_differing'] == r['resolved']['periods_differing'] == 0
    # a controller that waits one period longer would still have been OK at k = 12
    r = replay.replay_controller(bag, setpoint_stale_periods=3)
    assert r['resolved']['periods_differing'] == 1
    assert r['differences'][0]['t_s'] == pytest.approx(0.24)
    assert 'recorded status 2' in r['differences'][0]['reason']


# --- planner ---------------------------------------------------------------------------------
def test_planner_replay_reproduces_the_recorded_commands(validation_bag, tmp_path):
    """The planner core, fed the recorded demands, gives the recorded commands field for field."""
    r = replay.replay_planner(replay.Bag(validation_bag))
    assert r['compared'] > 100 and r['differing'] == 0 and r['commands_without_recording'] == 0
    assert r['counts']['rejected_out_of_order'] == 0
    paths = replay.write_planner_outputs(r, tmp_path)
    assert [p.name for p in paths] == ['replay_planner.csv', 'replay_planner.json']
    assert '0 differ' in replay.format_planner(r)


def test_planner_replay_with_another_period_differs_in_every_step(validation_bag):
    r = replay.replay_planner(replay.Bag(validation_bag), period=0.01)
    stepped = [d for d in r['differences'] if 'step' in d['fields']]
    assert r['origin']['period'] == 'command line' and len(stepped) == r['compared'] - 1   # step 0 is 0


# --- invalid input: message and exit code 2, no traceback ------------------------------------------
def _run_main(args, capsys):
    code = replay.main(args)
    return code, capsys.readouterr()


def test_not_a_bag(tmp_path, capsys):
    f = tmp_path / 'notes.txt'
    f.write_text('not an mcap file\n')
    for path, problem in ((f, 'not an MCAP file'), (tmp_path / 'missing', 'no bag at')):
        code, out = _run_main([str(path), '--what', 'estimator'], capsys)
        assert code == 2 and problem in out.err and str(path) in out.err and 'Traceback' not in out.err


def test_empty_bag(tmp_path, capsys):
    with BagWriter(tmp_path / 'empty') as w:
        w.add_topic('/tvc/imu/lower/data_raw', 'sensor_msgs/msg/Imu')
    code, out = _run_main([str(tmp_path / 'empty'), '--what', 'estimator'], capsys)
    assert code == 2 and 'holds no messages' in out.err


def test_missing_topics(tmp_path, capsys):
    bag = _static_bag(tmp_path / 'noimu', 0.0, 0.0, seconds=0.2, drop_imu=True)
    code, out = _run_main([str(bag), '--what', 'estimator'], capsys)
    assert code == 2 and "no topic 'imu/lower/data_raw'" in out.err
    code, out = _run_main([str(bag), '--what', 'controller'], capsys)
    assert code == 2 and "no topic 'attitude'" in out.err
    code, out = _run_main([str(bag), '--what', 'estimator', '--namespace', 'other'], capsys)
    assert code == 2 and "under namespace 'other'" in out.err


def test_bad_settings(validation_bag, capsys):
    code, out = _run_main([str(validation_bag), '--what', 'controller', '--kv', '3'], capsys)
    assert code == 2 and "no gain 'kv'" in out.err
    code, out = _run_main([str(validation_bag), '--what', 'controller', '--load', 'anvil'], capsys)
    assert code == 2 and 'anvil' in out.err
    with pytest.raises(SystemExit) as exc:
        replay.main([str(validation_bag), '--what', 'everything'])
    assert exc.value.code == 2


def test_command_line_writes_the_outputs(validation_bag, tmp_path, capsys):
    code, out = _run_main([str(validation_bag), '--what', 'estimator', '-o', str(tmp_path)], capsys)
    assert code == 0 and 'REPRODUCED' in out.out and 'thesis vs encoders' in out.out
    code, out = _run_main([str(validation_bag), '--what', 'controller', '-o', str(tmp_path)], capsys)
    assert code == 0 and 'resolved:' in out.out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'replay_controller.csv', 'replay_controller.json', 'replay_controller_output.png',
        'replay_estimator.csv', 'replay_estimator.json', 'replay_estimator_alpha_beta.png']
    assert os.path.getsize(tmp_path / 'replay_estimator.csv') > 1000
