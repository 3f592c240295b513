"""The offline paths on a platform overlay: the sensor calibrations taken off as the nodes do.

On the reference bag of the sec. 5.4.1 validation (recorded on the packaged platform, zero
calibrations) the nominal estimator replay reproduces the recorded filter bit for bit; an
overlay's encoder offsets move only the encoder reference, an IMU bias moves the filter.  The
offline closed loop reads the rig's offsets and takes off those of the controller's platform.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from tvc_control.trajectories import TrajectorySpec
from tvc_model.params import load_platform

from tvc_bringup import replay
from tvc_bringup.offline_loop import closed_loop

BAG = Path(__file__).resolve().parents[4] / 'bags' / 'estimator_validation_gimbaled'
ALPHA_OFFSET = math.radians(1.0)
NOMINAL = load_platform()


def _overlay(tmp_path, sensors) -> Path:
    path = tmp_path / 'platform_overlay.yaml'
    path.write_text(yaml.safe_dump({'base': '', 'sensors': sensors}))
    return path


@pytest.fixture(scope='module')
def nominal():
    return replay.replay_estimator(replay.Bag(BAG))


def test_the_nominal_calibrations_change_nothing(nominal):
    rec = nominal['recorded']
    # the bag holds the estimator's platform_file when its recorder caught the node's first
    # parameter event (a race of the run's start-up): then the bag is the origin, else the default
    recorded = 'platform_file' in replay.Bag(BAG).node_parameters('estimator')
    assert nominal['platform_file'] == {'file': 'the packaged platform.yaml',
                                        'origin': 'bag' if recorded else 'default'}
    assert rec['reproduced'] and rec['matched'] == rec['messages'] > 200
    assert all(v == 0.0 for v in rec['max_abs_diff_rad'].values()) and rec['status_differs'] == 0


def test_encoder_offsets_move_the_encoder_reference_only(nominal, tmp_path):
    f = _overlay(tmp_path, {'encoder': {'zero_offset': [ALPHA_OFFSET, 0.0]}})
    r = replay.replay_estimator(replay.Bag(BAG), platform_file=str(f))
    assert r['platform_file'] == {'file': str(f), 'origin': 'command line'}
    assert r['recorded']['reproduced']                    # the IMU filter's input is unchanged
    # the encoders now read the truth less a degree: the filter (on the truth) is a degree off them
    enc, gt = r['errors']['encoders']['alpha'], r['errors']['ground_truth']['alpha']
    assert gt == nominal['errors']['ground_truth']['alpha']
    assert abs(enc['mean'] - 1.0) <= nominal['errors']['encoders']['alpha']['mean'] + 0.09
    assert r['errors']['encoders']['beta'] == nominal['errors']['encoders']['beta']


def test_an_imu_bias_moves_the_replayed_filter(tmp_path):
    f = _overlay(tmp_path, {'imu': {'gyro_bias': [0.01, 0.0, 0.0, 0.0, 0.0, 0.0]}})
    r = replay.replay_estimator(replay.Bag(BAG), platform_file=str(f))
    assert not r['recorded']['reproduced'] and max(r['recorded']['max_abs_diff_rad'].values()) > 1e-6


def test_the_command_line_takes_the_overlay(tmp_path, capsys):
    f = _overlay(tmp_path, {'encoder': {'zero_offset': [ALPHA_OFFSET, 0.0]}})
    assert replay.main([str(BAG), '--what', 'estimator', '--platform', str(f)]) == 0
    assert f'{f} (command line)' in capsys.readouterr().out
    assert replay.main([str(BAG), '--what', 'estimator', '--platform', str(tmp_path / 'none.yaml')]) == 2
    assert 'cannot read platform file' in capsys.readouterr().err
    bad = _overlay(tmp_path, {'encoder': {'zero_offset': [1.0, 0.0]}})      # beyond the loader's +-0.2 rad
    assert replay.main([str(BAG), '--what', 'estimator', '--platform', str(bad)]) == 2
    assert 'sensors.encoder.zero_offset' in capsys.readouterr().err


def test_the_offline_loop_takes_the_rig_offsets_off(tmp_path):
    """The loop on a rig with encoder offsets (whole counts) runs as the nominal rig's when the
    controller's platform knows them, and holds the reading, not the table, when it does not."""
    res = NOMINAL.sensors.encoder.resolution
    rig = load_platform(_overlay(tmp_path, {'encoder': {'zero_offset': [6 * res, -3 * res]}}))
    spec = TrajectorySpec(kind='step', amplitude=math.radians(3.0), rest_duration=0.2)

    def final(platform, model=None):
        periods = list(closed_loop(platform, spec, 1.5, model_platform=model))
        return np.array([p.output for p in periods]), periods[-1].state
    u0, s0 = final(NOMINAL)
    u1, s1 = final(rig)
    assert np.allclose(u1, u0, rtol=0.0, atol=1e-9)
    assert abs(s1.alpha - s0.alpha) < 1e-9 and abs(s1.beta - s0.beta) < 1e-9
    _, s2 = final(rig, NOMINAL)           # the controller's platform without the offsets
    assert (s0.alpha - s2.alpha) == pytest.approx(6 * res, abs=2 * res)
    assert (s0.beta - s2.beta) == pytest.approx(-3 * res, abs=2 * res)
