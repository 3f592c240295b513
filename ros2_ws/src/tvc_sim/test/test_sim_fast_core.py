"""The compiled step (fast_core) reproduces the Python step of PlantModel."""

import math
import os
import sys

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_model.rotations import quaternion_from_matrix
from tvc_sim import fast_core
from tvc_sim.plant_model import PlantModel

pytestmark = pytest.mark.skipif(fast_core.load() is None, reason='no C compiler to build the core')


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
@pytest.mark.parametrize('fluid', ['incompressible', 'compressible'])
@pytest.mark.parametrize('actuated', [True, False])
def test_compiled_matches_python(joint, fluid, actuated):
    p = load_platform()
    models = [PlantModel(p, joint, 'load1', fluid, actuated=actuated, compiled=c) for c in (False, True)]
    assert not models[0].compiled and models[1].compiled
    q0 = models[0].kinematics.joint.from_theta_phi(math.radians(9.0), 0.7)
    for m in models:
        m.reset(q0, np.array([0.2, -0.1]))
    hit = False
    for k in range(60):
        # steps, a continuous sine, and full-stroke pushes into the end stops
        if k < 15:
            def spool(t, k=k):
                return np.repeat(np.array([[0.1 * (-1) ** k], [-0.07]]), np.size(t), axis=1)
        elif k < 30:
            def spool(t, k=k):
                return 0.2 * np.vstack([np.sin(25 * (0.02 * k + np.atleast_1d(t))),
                                        np.cos(31 * (0.02 * k + np.atleast_1d(t)))])
        else:
            def spool(t):
                return np.full((2, np.size(t)), 0.25)
        a, b = (m.advance(0.02, spool) for m in models)
        # (the compressible chamber solves stop at 1e-12 relative; differences grow from there)
        assert b.q == pytest.approx(a.q, rel=1e-7, abs=1e-11)
        assert b.qd == pytest.approx(a.qd, rel=1e-7, abs=1e-9)
        assert b.pressure_a == pytest.approx(a.pressure_a, rel=1e-7, abs=1e-2)
        assert b.pressure_b == pytest.approx(a.pressure_b, rel=1e-7, abs=1e-2)
        hit = hit or bool(np.any(a.at_end_stop))
        # every output of the state, computed in C or in Python
        for name in ('qdd', 'rotation', 'orientation', 'omega', 'omega_dot', 'lengths', 'velocities',
                     'forces', 'friction', 'table_centre'):
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-6, abs=1e-6), name
        for name in ('theta', 'phi', 'alpha', 'beta', 'spin_rate', 'base_moment_z',
                     'base_moment_z_total', 'kinetic_energy', 'potential_energy'):
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-6, abs=1e-6), name
        assert np.array_equal(b.at_end_stop, a.at_end_stop)
        # the pump supply's state and the steps' chamber peaks (seal monitor)
        assert b.supply_pressure == pytest.approx(a.supply_pressure, rel=1e-7, abs=1e-2)
        (pa, oa), (pb, ob) = models[0].interval_peaks, models[1].interval_peaks
        assert pb == pytest.approx(pa, rel=1e-7, abs=1e-2)
        assert ob == pytest.approx(oa, abs=1e-12)
    assert hit == actuated          # the last phase drives the actuators into their stops


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_compiled_terms_match_the_dynamics(joint):
    p = load_platform()
    model = PlantModel(p, joint, 'load2', compiled=True)
    rng = np.random.default_rng(8)
    for q in [np.zeros(2), np.array([1e-4, -2e-4])] + [rng.uniform(-0.4, 0.4, 2) for _ in range(10)]:
        qd = rng.normal(0, 1.0, 2)
        a, b = model.dynamics.terms(q, qd), model._terms(q, qd)
        for name in ('mass', 'bias', 'rotation', 'jw', 'omega', 'jwd_qd'):
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-12, abs=1e-12), name
        for name in ('length', 'axis', 'c3_f', 'jacobian'):
            assert getattr(b.actuators, name) == pytest.approx(getattr(a.actuators, name),
                                                                rel=1e-12, abs=1e-12)


def test_falls_back_to_python_without_a_compiler(tmp_path, processes):
    """No C compiler and no cached library: the model runs on the Python step."""
    code = ('import numpy as np\n'
            'from tvc_model.params import load_platform\n'
            'from tvc_sim.plant_model import PlantModel\n'
            'm = PlantModel(load_platform(), "gimbaled", "none")\n'
            'assert not m.compiled\n'
            's = m.advance(0.02, lambda t: np.full((2, np.size(t)), 0.05))\n'
            'assert np.all(np.isfinite(s.q))\n'
            'try:\n'
            '    PlantModel(load_platform(), "gimbaled", "none", compiled=True)\n'
            'except RuntimeError:\n'
            '    print("fallback ok")\n')
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path), CC=str(tmp_path / 'no-such-cc'),
               TMPDIR=str(tmp_path))
    out = processes.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                        timeout=60)
    assert out.returncode == 0, out.stderr
    assert 'fallback ok' in out.stdout


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_core_quaternion_is_the_rotations_quaternion(joint):
    """The orientation the core computes is tvc_model.rotations.quaternion_from_matrix of its
    rotation (scipy's branch choice, w >= 0), over tilts that take every branch."""
    model = PlantModel(load_platform(), joint, 'load1', compiled=True)
    rng = np.random.default_rng(3)
    for q in [np.zeros(2)] + [rng.uniform(-3.0, 3.0, 2) for _ in range(200)]:
        model.reset(q, np.zeros(2))
        s = model.state
        assert s.orientation == pytest.approx(quaternion_from_matrix(s.rotation), abs=1e-15)
