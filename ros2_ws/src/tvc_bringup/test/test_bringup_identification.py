"""Identification from bags: perturbed plants identified back, and the overlay reproduces a held-out run.

The "rigs" are the plant with perturbed parameters (the issue's list: area
factor +-30 %, leakage x1.5, friction x2, bulk modulus x0.5), recorded with the
sensor models (encoder counts, 10-bit pressures, IMU noise) by the project's
bag writer and read back through the same reader as a graph or rig bag.
"""

import math

import numpy as np
import pytest

from tvc_control import excitation
from tvc_bringup.identification import (INCOMPRESSIBLE, identify, nominal_values, read_record, with_values,
                                        write_overlay)
from tvc_bringup.offline_loop import closed_loop
from tvc_bringup.offline_record import record_run
from tvc_control.trajectories import TrajectorySpec
from tvc_model.params import load_platform
from tvc_model.rotations import table_axis

NOMINAL = load_platform()
H, F = NOMINAL.hydraulics, NOMINAL.friction
FRICTION = ('friction_static', 'friction_coulomb', 'friction_viscous', 'stribeck_velocity')
CASES = {
    'area+30_leak*1.5': ('incompressible', {'port_area_factor': 1.3 * H.port_area_factor,
                                            'leakage_area': 1.5 * H.leakage_area}),
    'area-30_friction*2': ('incompressible', {'port_area_factor': 0.7 * H.port_area_factor,
                                              'friction_static': 2 * F.static, 'friction_coulomb': 2 * F.coulomb,
                                              'friction_viscous': 2 * F.viscous}),
    'bulk*0.5_leak*1.5': ('compressible', {'bulk_modulus': 0.5 * H.bulk_modulus,
                                           'leakage_area': 1.5 * H.leakage_area}),
}


@pytest.fixture(scope='module')
def fits(tmp_path_factory):
    out = {}
    total, target = excitation.program(('steps',), rest=0.5)
    for seed, (name, (fluid, changes)) in enumerate(CASES.items()):
        rig = with_values(NOMINAL, changes)
        # encoders and pressures, as the gimbal's identification needs (the IMUs' biases and the
        # encoders' offsets: test_bringup_identification_sensors)
        bag = record_run(tmp_path_factory.mktemp('rig') / name, rig, target, total, load='load1',
                         fluid=fluid, seed=seed, imus=False)
        record = read_record(bag)
        names = INCOMPRESSIBLE + (('bulk_modulus',) if fluid == 'compressible' else ())
        out[name] = (rig, record, identify([record], NOMINAL, 'load1', fluid, names))
    return out


@pytest.mark.parametrize('name', list(CASES))
def test_perturbed_plant_is_identified_back(fits, name):
    rig, _, fit = fits[name]
    truth = nominal_values(rig, fit.names)
    for n in ('port_area_factor', 'leakage_area'):
        assert fit.values[n] == pytest.approx(truth[n], rel=0.05), (n, fit.values[n], truth[n])
    for n in FRICTION:
        assert fit.values[n] == pytest.approx(truth[n], rel=0.15), (n, fit.values[n], truth[n])
    if 'bulk_modulus' in fit.names:
        assert fit.values['bulk_modulus'] == pytest.approx(truth['bulk_modulus'], rel=0.15)
    # the fit explains the record down to the encoder's quantization (0.18 deg counts)
    assert fit.rms_after['angle_deg'] < 0.07 < fit.rms_before['angle_deg']
    for n in fit.names:
        lo, hi = fit.interval[n]
        assert lo <= fit.values[n] <= hi


def test_overlay_reproduces_a_held_out_circle(fits, tmp_path):
    """The identified overlay, loaded by the strict loader, tracks the P circle as the rig does.

    Criterion: the maximum tracking error after the initial jump (the thesis's figure, sec. 6.1.3)
    within 0.05 deg of the rig's.  Sample by sample the two runs differ by up to ~0.15 deg, where an
    encoder count flips a period earlier in one of them (0.18 deg counts close the loop).
    """
    rig, record, fit = fits['area-30_friction*2']
    overlay = load_platform(write_overlay(fit, tmp_path / 'rig.yaml', [record]))
    assert overlay.hydraulics.port_area_factor == pytest.approx(fit.values['port_area_factor'], rel=1e-5)
    spec = TrajectorySpec(kind='circle', amplitude=math.radians(10.0), rest_duration=0.5)

    def tracking(platform):
        axes, err = [], []
        for p in closed_loop(platform, spec, 2.5):
            z = p.state.rotation[:, 2]
            axes.append(z)
            if p.t >= 1.0:                            # after the jump from the vertical
                err.append(math.degrees(math.acos(min(1.0, float(table_axis(p.setpoint.theta,
                                                                             p.setpoint.phi) @ z)))))
        return np.array(axes), np.array(err)
    (a, ea), (b, eb), (c, ec) = tracking(rig), tracking(overlay), tracking(NOMINAL)
    assert abs(ea.max() - eb.max()) < 0.05
    gap = np.degrees(np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0)))
    nominal_gap = np.degrees(np.arccos(np.clip(np.sum(a * c, axis=1), -1.0, 1.0)))
    assert gap.max() < 0.25 < nominal_gap.max()
    # the nominal model does not reproduce it (the comparison can fail)
    assert abs(ea.max() - ec.max()) > 0.1


def test_identify_command_writes_overlay_fit_and_figures(tmp_path, capsys):
    from tvc_bringup.identify import main
    rig = with_values(NOMINAL, {'port_area_factor': 1.2 * H.port_area_factor})
    bag = record_run(tmp_path / 'short', rig, lambda t: excitation.targets('steps', 0, t)[:, 0], 2.0)
    assert main([str(bag), '-o', str(tmp_path / 'out'), '--parameters', 'port_area_factor']) == 0
    text = capsys.readouterr().out
    assert 'port_area_factor' in text and '95 % confidence interval' in text and 'RMS residual' in text
    overlay = load_platform(tmp_path / 'out' / 'platform_overlay.yaml')
    assert overlay.hydraulics.port_area_factor == pytest.approx(1.2 * H.port_area_factor, rel=0.05)
    assert overlay.friction == NOMINAL.friction
    assert (tmp_path / 'out' / 'identify_short.png').stat().st_size > 10_000
    assert (tmp_path / 'out' / 'fit.json').exists()


def test_identify_command_rejects_bad_input(tmp_path, capsys):
    from tvc_bringup.identify import main
    assert main([str(tmp_path / 'missing'), '-o', str(tmp_path / 'out')]) == 2
    bag = record_run(tmp_path / 'b', NOMINAL, lambda t: np.zeros(2), 0.2)
    assert main([str(bag), '-o', str(tmp_path / 'out'), '--parameters', 'port_area_factor,colour']) == 2
    assert 'colour' in capsys.readouterr().err
