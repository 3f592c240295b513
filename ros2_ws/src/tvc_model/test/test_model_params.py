"""The platform parameter file and its strict loader."""

import copy
import math

import numpy as np
import pytest
import yaml

from tvc_model.params import DEFAULT_PLATFORM_FILE, ParameterError, load_platform, platform_from_dict


@pytest.fixture(scope='module')
def raw():
    return yaml.safe_load(DEFAULT_PLATFORM_FILE.read_text())


def test_table_1_values():
    p = load_platform()
    g = p.geometry
    np.testing.assert_allclose(g.r_c31_s, [-0.065, 0.0, 0.2079])
    np.testing.assert_allclose(g.r_c21_f, [-0.135, 0.0, -0.030])
    np.testing.assert_allclose(g.r_c32_s, [0.0, -0.065, 0.2079])
    np.testing.assert_allclose(g.r_c22_f, [0.0, -0.135, -0.030])
    assert g.table_centre_height == pytest.approx(0.3543)
    assert (p.platform.com_height, p.platform.mass) == (0.26, 4.52)
    assert (p.platform.inertia_transverse, p.platform.inertia_axial) == (75.7e-3, 16.9e-3)
    l1, l2 = p.load('load1'), p.load('load2')
    assert (l1.com_height, l1.mass, l1.inertia_transverse, l1.inertia_axial) == (0.4211, 17.32, 53.6e-3, 45.8e-3)
    assert (l2.com_height, l2.mass, l2.inertia_transverse, l2.inertia_axial) == (0.4828, 31.67, 234.5e-3, 80.1e-3)
    assert p.load('none').mass == 0.0


def test_valve_drive_sec_4_2():
    v = load_platform().valve
    assert math.degrees(v.stroke) == pytest.approx(14.4)
    assert math.degrees(v.rad_per_output_unit) == pytest.approx(0.072)
    assert math.degrees(v.step_angle) == pytest.approx(0.072)
    assert math.degrees(v.null_offset) == pytest.approx(-0.08)
    assert (v.max_velocity, v.max_acceleration, v.reversal_dwell) == (21.0, 1613.0, 0.0065)


def test_sensor_resolutions_sec_5_3():
    s = load_platform().sensors
    assert math.degrees(s.encoder.resolution) == pytest.approx(0.18)
    assert s.pressure.range / 6894.757 == pytest.approx(250.0, rel=1e-6)
    assert 1.0 / (s.pressure.volts_per_pascal * 6894.757) == pytest.approx(62.5, rel=1e-3)


def test_unknown_key_is_named(raw):
    bad = copy.deepcopy(raw)
    bad['hydraulics']['oil_densty'] = 870.0
    with pytest.raises(ParameterError, match=r'hydraulics\.oil_densty: unknown key'):
        platform_from_dict(bad)


def test_missing_key_is_named(raw):
    bad = copy.deepcopy(raw)
    del bad['valve']['max_velocity']
    with pytest.raises(ParameterError, match=r'valve\.max_velocity: missing key'):
        platform_from_dict(bad)


@pytest.mark.parametrize('section,key,value,match', [
    ('hydraulics', 'oil_density', -1.0, r'hydraulics\.oil_density: -1\.0 outside'),
    ('valve', 'max_velocity', float('nan'), r'valve\.max_velocity: nan outside'),
    ('geometry', 'r_c31_s', [0.0, 0.0], r'geometry\.r_c31_s: expected a list of 3 numbers'),
    ('platform', 'mass', 'heavy', r'platform\.mass: expected a number'),
    ('daq', 'rate', True, r'daq\.rate: expected a number'),
])
def test_bad_values_are_named(raw, section, key, value, match):
    bad = copy.deepcopy(raw)
    bad[section][key] = value
    with pytest.raises(ParameterError, match=match):
        platform_from_dict(bad)


def test_bad_load_entry_is_named(raw):
    bad = copy.deepcopy(raw)
    bad['loads']['load1']['mass'] = -3.0
    with pytest.raises(ParameterError, match=r'loads\.load1\.mass'):
        platform_from_dict(bad)


def test_unknown_load_name():
    with pytest.raises(ParameterError, match='unknown load'):
        load_platform().load('load3')


def test_unreadable_file(tmp_path):
    with pytest.raises(ParameterError, match='cannot read platform file'):
        load_platform(tmp_path / 'absent.yaml')
    f = tmp_path / 'broken.yaml'
    f.write_text('geometry: [unclosed')
    with pytest.raises(ParameterError, match='not valid YAML'):
        load_platform(f)
