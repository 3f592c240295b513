"""The seal-limit ERROR fires on the load-2 15 deg circle (sec. 6.4), in the offline loop of the graph."""

import math

from tvc_bringup.experiments import REST
from tvc_bringup.offline_loop import closed_loop
from tvc_control.trajectories import TrajectorySpec
from tvc_model.params import load_platform
from tvc_model.seal_leakage import SealLeakage
from tvc_sim.seal_monitor import SealMonitor


PLATFORM = load_platform()


def _run(theta_deg, load):
    monitor = SealMonitor(PLATFORM.actuator.max_pressure)
    spec = TrajectorySpec(kind='circle', amplitude=math.radians(theta_deg), rest_duration=REST)
    speed = 0.0
    for period in closed_loop(PLATFORM, spec, REST + 3.0, load=load):
        monitor.update(period.t, period.peaks, period.above)
        speed = max(speed, float(abs(period.state.velocities).max()))
    return monitor, speed


def test_seal_error_on_the_load2_15deg_circle():
    m, speed = _run(15.0, 'load2')
    r = m.report()
    assert r.exceeded
    # HA1's rod side brakes the load (the thesis sees HA1 saturate on this run, sec. 6.4) past the
    # rating, and the seals' leakage holds it below their override curve at the rod's largest
    # speed (tvc_model.seal_leakage; with its conductance at 0 the peak is 124 bar)
    peak = float(r.values['HA1_B_peak_bar']) * 1e5
    assert PLATFORM.actuator.max_pressure < peak <= SealLeakage(PLATFORM).pressure_for(
        PLATFORM.actuator.area_rod * speed)
    assert float(r.values['HA1_B_above_s']) > 0.01
    assert 'HA1 B' in r.message
    # the rest at the vertical before the circle stays within the limit
    assert float(r.values['HA1_B_first_above_s']) >= REST
