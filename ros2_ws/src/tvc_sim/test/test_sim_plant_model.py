"""PlantModel API (CONTRACTS.md) and its outputs."""

import math

import numpy as np
import pytest

from tvc_model.params import ParameterError, load_platform
from tvc_model.rotations import table_axis
from tvc_sim.plant_model import PlantModel


@pytest.fixture(scope='module')
def platform():
    return load_platform()


def test_rejects_bad_arguments(platform):
    with pytest.raises(ValueError):
        PlantModel(platform, 'gimbaled', 'none', fluid='water')
    with pytest.raises(ValueError):
        PlantModel(platform, 'cardan', 'none')
    with pytest.raises(ValueError):
        PlantModel(platform, 'gimbaled', 'none', max_step=0.0)
    with pytest.raises(ParameterError):
        PlantModel(platform, 'gimbaled', 'load9')
    model = PlantModel(platform, 'gimbaled', 'none')
    with pytest.raises(ValueError):
        model.reset(q=np.array([np.nan, 0.0]))
    with pytest.raises(ValueError):
        model.advance(-0.02, lambda t: np.zeros((2, np.size(t))))
    with pytest.raises(ValueError):
        model.advance(0.02, lambda t: np.full((2, np.size(t)), np.inf))


def test_scalar_and_vector_spool_functions_agree(platform):
    """spool(t) may be vectorized ((2, n) for t of shape (n,)) or scalar-only."""
    def vec(t):
        return 0.05 * np.vstack([np.sin(30 * np.asarray(t)), np.cos(30 * np.asarray(t))])

    def scalar(t):
        t = float(t)       # raises TypeError on arrays of more than one element
        return np.array([0.05 * math.sin(30 * t), 0.05 * math.cos(30 * t)])
    a, b = PlantModel(platform, 'homokinetic', 'load1'), PlantModel(platform, 'homokinetic', 'load1')
    for _ in range(5):
        sa, sb = a.advance(0.02, vec), b.advance(0.02, scalar)
    assert sa.q == pytest.approx(sb.q, abs=1e-14)
    assert sa.spool == pytest.approx(vec(0.02)[:, 0])
    assert sa.t == pytest.approx(0.1)


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_state_is_consistent(platform, joint):
    model = PlantModel(platform, joint, 'load1')
    q0 = model.kinematics.joint.from_theta_phi(math.radians(8.0), math.radians(-40.0))
    model.reset(q0, np.array([0.1, -0.2]))
    s = model.advance(0.02, lambda t: np.vstack([0.03 + 0 * np.atleast_1d(t), -0.02 + 0 * np.atleast_1d(t)]))
    kin, dyn = model.kinematics, model.dynamics
    assert s.rotation == pytest.approx(kin.joint.rotation(s.q))
    assert s.rotation[:, 2] == pytest.approx(table_axis(s.theta, s.phi))
    assert (s.alpha, s.beta) == pytest.approx(kin.joint.gimbal_angles(s.q))
    assert s.omega == pytest.approx(kin.angular_velocity(s.q, s.qd))
    assert s.spin_rate == s.omega[2]
    assert s.omega_dot == pytest.approx(kin.angular_acceleration(s.q, s.qd, s.qdd))
    assert s.lengths == pytest.approx(kin.lengths(s.q))
    assert s.velocities == pytest.approx(kin.actuators(s.q).jacobian @ s.qd)
    assert s.qdd == pytest.approx(dyn.acceleration(s.q, s.qd, s.forces))
    hyd = s.pressure_a * model.valve.area_a - s.pressure_b * model.valve.area_b
    assert s.forces == pytest.approx(hyd - s.friction)
    assert s.table_centre == pytest.approx(kin.table_centre(s.q))
    # the pump supply sits on the relief's override curve, below its no-draw 15 bar
    su = model.supply_unit
    assert su.p_crack < s.supply_pressure < platform.hydraulics.supply_pressure
    assert PlantModel(platform, joint, 'load1', supply='constant').state.supply_pressure == (
        platform.hydraulics.supply_pressure)
    assert s.kinetic_energy == pytest.approx(dyn.kinetic_energy(s.q, s.qd))
    assert s.potential_energy == pytest.approx(dyn.potential_energy(s.q))
    # joint moment = total minus the actuator forces' z-moment about O (F frame)
    act = kin.actuators(s.q)
    m_act_z = sum(f * np.cross(c3, u)[2] for f, c3, u in zip(s.forces, act.c3_f, act.axis))
    assert s.base_moment_z == pytest.approx(s.base_moment_z_total - m_act_z, abs=1e-9)
    assert not np.any(s.at_end_stop)
    # reset returns to rest at the vertical
    model.reset()
    assert model.state.t == 0.0 and np.all(model.state.q == 0.0) and model.state.theta == 0.0


def test_homokinetic_is_regular_at_the_vertical(platform):
    """Starting exactly at theta = 0 (singular in (theta, phi), eq. 3.43-3.44) is fine."""
    model = PlantModel(platform, 'homokinetic', 'none')
    s = model.advance(0.1, lambda t: np.vstack([0.05 + 0 * np.atleast_1d(t), 0.05 + 0 * np.atleast_1d(t)]))
    assert np.all(np.isfinite(s.q)) and s.theta > 0.0


def test_compressible_chamber_solves_take_a_few_newton_steps(platform, monkeypatch):
    """Each compressible chamber pressure costs a few residual evaluations (Newton from the
    previous iterate): a Newton step within the tolerance ends the solve even when it rounds to
    nothing at the bracket's edge, instead of bisecting back from there (about 9 evaluations on
    average before); the count the compiled twin's speed rests on."""
    from tvc_sim import plant_model as pm
    counts = []
    root = pm._monotone_root

    def counted(residual, guess, floor):
        n = [0]

        def r(x):
            n[0] += 1
            return residual(x)
        out = root(r, guess, floor)
        counts.append(n[0])
        return out
    monkeypatch.setattr(pm, '_monotone_root', counted)
    model = PlantModel(platform, 'gimbaled', 'load1', 'compressible', compiled=False)
    for k in range(8):
        model.advance(0.02, lambda t, k=k: 0.08 * np.vstack([np.sin(12.0 * (0.02 * k + np.atleast_1d(t))),
                                                             np.cos(12.0 * (0.02 * k + np.atleast_1d(t)))]))
    assert len(counts) > 500 and np.mean(counts) < 4.0
