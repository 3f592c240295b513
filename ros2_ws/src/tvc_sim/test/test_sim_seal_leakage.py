"""The plant with the seals' leakage above their rating (tvc_model.seal_leakage): full-stroke
valve reversals with load 2, the meter-out braking that took the rod side past 100 bar."""

import dataclasses

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_model.seal_leakage import SealLeakage
from tvc_sim import fast_core
from tvc_sim.plant_model import PlantModel

PLATFORM = load_platform()
STROKE = PLATFORM.valve.stroke


def _spool(t, period=0.32):
    """Full-stroke reversals every ``period / 2`` s at the drive's 21 rad/s (sec. 4.2): a clipped triangle."""
    tri = period / 4 - np.abs(np.mod(np.asarray(t, dtype=float) + period / 4, period) - period / 2)
    return np.clip(PLATFORM.valve.max_velocity * tri, -STROKE, STROKE)


def _reversals(platform, fluid, compiled, periods=40):
    """Per period of the reversals: the chamber peaks, the largest rod speed and the state."""
    model = PlantModel(platform, 'gimbaled', 'load2', fluid, compiled=compiled)
    out = []
    for k in range(periods):
        s = model.advance(0.02, lambda t, t0=0.02 * k: np.vstack([_spool(t0 + t), -_spool(t0 + t)]))
        out.append((model.interval_peaks[0], np.abs(s.velocities).max(), s))
    return out


@pytest.mark.parametrize('fluid', ['incompressible', 'compressible'])
def test_reversal_peaks_are_bounded_by_the_seals(fluid):
    bounded = _reversals(PLATFORM, fluid, None)
    free = _reversals(dataclasses.replace(PLATFORM, actuator=dataclasses.replace(
        PLATFORM.actuator, seal_leakage_conductance=0.0)), fluid, None)
    peak = max(p.max() for p, _, _ in bounded)
    peak_free = max(p.max() for p, _, _ in free)
    seal = SealLeakage(PLATFORM)
    v_max = max(v for _, v, _ in bounded)
    # the case is one of braking: without the leak the rod side goes far above the rating
    assert peak_free > 1.5 * seal.onset
    assert seal.onset < peak
    # at most the whole piston flow (the cap side's larger area) crosses the seals: the override
    # curve at A_e v_max bounds every chamber (the compressible one by a little more, its
    # compression flow added)
    assert peak <= seal.pressure_for(PLATFORM.actuator.area_cap * v_max) * (1.0 if fluid == 'incompressible' else 1.05)


@pytest.mark.skipif(fast_core.load() is None, reason='no C compiler to build the core')
@pytest.mark.parametrize('fluid', ['incompressible', 'compressible'])
def test_compiled_matches_python_with_the_seals_leaking(fluid):
    a, b = _reversals(PLATFORM, fluid, False, 24), _reversals(PLATFORM, fluid, True, 24)
    assert max(p.max() for p, _, _ in a) > SealLeakage(PLATFORM).onset
    for (pa, _, sa), (pb, _, sb) in zip(a, b):
        assert pb == pytest.approx(pa, rel=1e-6, abs=1e-1)
        assert sb.q == pytest.approx(sa.q, rel=1e-7, abs=1e-11)
        assert sb.pressure_b == pytest.approx(sa.pressure_b, rel=1e-6, abs=1e-1)
        assert sb.pressure_a == pytest.approx(sa.pressure_a, rel=1e-6, abs=1e-1)
