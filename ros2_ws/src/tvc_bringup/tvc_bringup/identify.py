"""``ros2 run tvc_bringup identify BAG... -o DIR``: fit the plant to a rig's bags.

Reads each bag's ``valves/command``, ``actuators/state`` and the attitude
sensors, ``gimbal/joint_states`` on a gimbaled rig and the IMUs'
``imu/lower|upper/data_raw`` (all a homokinetic rig has), recorded from the
simulation graph or from the rig through the serial bridge; fits the
parameters of :mod:`tvc_bringup.identification` (valve, leakage, friction,
bulk modulus and dead volume, encoder offsets) with ``scipy.optimize`` over
the offline plant and the sensor biases (transducer offsets, IMU gyro and
accelerometer biases) in closed form, prints each with its 95 % confidence
interval and the residuals, and writes into DIR:

* ``platform_overlay.yaml``: the fitted values (and ``sensors.encoder.zero_offset``,
  ``sensors.imu.accel_bias`` / ``gyro_bias``) as a platform overlay, which the
  strict loader merges over platform.yaml; start any node or tool with it
  (``-p platform_file:=DIR/platform_overlay.yaml``, ``--platform ...``);
* ``fit.json``: the same figures, machine-readable;
* ``identify_<bag>.png``: measured against simulated encoder angles (gimbaled)
  or gyro rates (homokinetic) and chamber pressures, with the nominal model and
  with the fitted one.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from tvc_model.params import ParameterError, load_platform

from .identification import (CHANNELS, ENCODER_OFFSETS, IMU_CHANNELS, INCOMPRESSIBLE, PARAMETERS, Fit, Record,
                             format_fit, identify, read_record, replay, write_overlay)


def figure(record: Record, nominal, fit: Fit, load: str, fluid: str, out: Path) -> Path:
    """Measured vs simulated (nominal and fitted) angles and pressures of one record."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    runs = {'nominal': replay(nominal, record, load, fluid),
            'fitted': replay(fit.platform, record, load, fluid, initial=_initial(fit, record))}
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    if record.angles is not None:
        off = {'nominal': np.asarray(nominal.sensors.encoder.zero_offset),
               'fitted': np.asarray(fit.platform.sensors.encoder.zero_offset)}
        for i, name in enumerate(('alpha', 'beta')):
            axs[0].plot(record.t, np.degrees(record.angles[:, i]), label=f'{name} encoder', lw=1)
            for run, sim in runs.items():
                axs[0].plot(record.t, np.degrees(sim.angles[:, i] + off[run][i]),
                            ls='--' if run == 'nominal' else '-', label=f'{name} {run}', lw=0.8)
        axs[0].set_ylabel('angle [deg]')
    else:
        for c in (6, 7):                           # the lower IMU's gyro x and y
            bias = {'nominal': 0.0, 'fitted': fit.imu_biases[c]}
            axs[0].plot(record.t, np.degrees(record.imu[:, c]), label=f'{IMU_CHANNELS[c]} measured', lw=1)
            for run, sim in runs.items():
                axs[0].plot(record.t, np.degrees(sim.imu[:, c] + bias[run]),
                            ls='--' if run == 'nominal' else '-', label=f'{IMU_CHANNELS[c]} {run}', lw=0.8)
        axs[0].set_ylabel('rate [deg/s]')
    for ax, chans in ((axs[1], (0, 1)), (axs[2], (2, 3))):
        for c in chans:
            ax.plot(record.t, record.pressures[:, c] * 1e-5, label=f'{CHANNELS[c]} measured', lw=1)
            for run, sim in runs.items():
                off = fit.offsets[c] if run == 'fitted' else 0.0
                ax.plot(record.t, (sim.pressures[:, c] + off) * 1e-5, ls='--' if run == 'nominal' else '-',
                        label=f'{CHANNELS[c]} {run}', lw=0.8)
        ax.set_ylabel('pressure [bar]')
    for ax in axs:
        ax.grid(True)
        ax.legend(fontsize=7, ncol=3, loc='best')
    axs[0].set_title(f'{record.name}: measured and simulated, nominal and identified model')
    axs[-1].set_xlabel('time [s]')
    path = out / f'identify_{record.name}.png'
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _initial(fit: Fit, record: Record):
    """The fitted initial joint coordinates of a record (None: the replay's default)."""
    return fit.initial_attitudes.get(record.name)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='ros2 run tvc_bringup identify', description=__doc__.split('\n')[0])
    parser.add_argument('bags', nargs='+', help='bag directories of one rig (commands, pressures, and encoders '
                        'or both IMUs\' data_raw)')
    parser.add_argument('-o', '--output', required=True, help='directory for the overlay, fit.json and figures')
    parser.add_argument('--load', default='load1', help='the rig\'s load (none, load1, load2)')
    parser.add_argument('--fluid', default='incompressible', choices=('incompressible', 'compressible'))
    parser.add_argument('--platform', default=None, help='nominal platform file (default: platform.yaml)')
    parser.add_argument('--parameters', default=None,
                        help=f'comma-separated parameters to fit (default: {",".join(INCOMPRESSIBLE)}; '
                             f'compressible adds bulk_modulus,dead_volume; a gimbaled rig adds '
                             f'{",".join(ENCODER_OFFSETS)}; any of {",".join((*PARAMETERS, *ENCODER_OFFSETS))})')
    parser.add_argument('--max-iterations', type=int, default=40)
    args = parser.parse_args(argv)
    try:
        platform = load_platform(args.platform)
        platform.load(args.load)
        records = [read_record(b) for b in args.bags]
        names = tuple(args.parameters.split(',')) if args.parameters else None
        if args.max_iterations < 1:
            raise ValueError('--max-iterations must be at least 1')
        t0 = time.monotonic()
        fit = identify(records, platform, args.load, args.fluid, names, max_evaluations=args.max_iterations)
        elapsed = time.monotonic() - t0
    except (OSError, ValueError, ParameterError) as exc:
        print(f'identify: error: {exc}', file=sys.stderr)
        return 2
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    print(format_fit(fit))
    print(f'identification took {elapsed:.1f} s')
    overlay = write_overlay(fit, out / 'platform_overlay.yaml', records)
    load_platform(overlay)          # what we wrote, the strict loader accepts
    (out / 'fit.json').write_text(json.dumps({
        'bags': [str(b) for b in args.bags], 'load': args.load, 'fluid': args.fluid,
        'parameters': {n: {'nominal': fit.nominal[n], 'fitted': fit.values[n], 'ci95': list(fit.interval[n])}
                       for n in fit.names},
        'imu_biases': None if fit.imu_biases is None else {
            c: {'fitted': float(b), 'ci95_half': float(h)}
            for c, b, h in zip(IMU_CHANNELS, fit.imu_biases, fit.imu_biases_ci)},
        'initial_attitudes_rad': {k: [float(v) for v in q] for k, q in fit.initial_attitudes.items()},
        'null_angle_deg': math.degrees(fit.null_angle),
        'transducer_offsets_bar': dict(zip(CHANNELS, (float(o) * 1e-5 for o in fit.offsets))),
        'transducer_offsets_ci95_half_bar': dict(zip(CHANNELS, (float(h) * 1e-5 for h in fit.offsets_ci))),
        'rms_before': fit.rms_before, 'rms_after': fit.rms_after, 'replays': fit.evaluations,
        'seconds': elapsed}, indent=2) + '\n')
    figs = [figure(r, platform, fit, args.load, args.fluid, out) for r in records]
    print(f'overlay: {overlay}')
    print(f'figures: {", ".join(p.name for p in figs)} in {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
