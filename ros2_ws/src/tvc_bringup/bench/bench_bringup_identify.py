"""Time of one identification (tvc_bringup.identification) and how close it lands.

The "rig": the plant with the metering factor +30 % and the leakage x1.5
(load 1, incompressible, pump supply), recorded through the sensor models into
a bag of the steps excitation (tvc_control.excitation, 7.9 s) by the offline
recorder; then the default fit from that bag (six hydraulic and friction
parameters, the two encoder offsets and the initial attitude, with the
transducer offsets and IMU biases in closed form).  Prints the wall and CPU
time of the fit alone and of read + fit, the replays it took, each
parameter's relative error and the encoder offsets' error.
"""

import math
import tempfile
import time
from pathlib import Path

from tvc_control import excitation
from tvc_bringup.identification import PARAMETERS, identify, nominal_values, read_record, with_values
from tvc_bringup.offline_record import record_run
from tvc_model.params import load_platform


def main() -> None:
    nominal = load_platform()
    h = nominal.hydraulics
    rig = with_values(nominal, {'port_area_factor': 1.3 * h.port_area_factor, 'leakage_area': 1.5 * h.leakage_area})
    total, target = excitation.program(('steps',), rest=0.5)
    with tempfile.TemporaryDirectory() as d:
        bag = record_run(Path(d) / 'rig', rig, target, total, load='load1', seed=11)
        t0 = time.perf_counter()
        record = read_record(bag)
        t1, c1 = time.perf_counter(), time.process_time()
        fit = identify([record], nominal, 'load1')
        t2, c2 = time.perf_counter(), time.process_time()
    print(f'identify_fit_time: {t2 - t1:.1f} s')
    print(f'identify_fit_cpu_time: {c2 - c1:.1f} s')
    print(f'identify_read_and_fit_time: {t2 - t0:.1f} s')
    print(f'identify_replays: {fit.evaluations} replays')
    truth = nominal_values(rig, fit.names)
    for n in fit.names:
        if n in PARAMETERS:
            print(f'identify_error_{n}: {100 * (fit.values[n] / truth[n] - 1):+.2f} %')
        else:
            print(f'identify_error_{n}: {math.degrees(fit.values[n] - truth[n]):+.4f} deg')
    print(f'identify_rms_angle_after: {fit.rms_after["angle_deg"]:.4f} deg')


if __name__ == '__main__':
    main()
