"""What the offline replay writes and prints: CSV, JSON, figures and the text summary (no rclpy)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from .estimator import ANGLES, Series4, THESIS_ENCODER_ERROR


def write_estimator_outputs(result: dict, out: Path) -> list[Path]:
    """CSV (per sample), JSON (summary) and the alpha/beta figure (thesis fig. 5.7)."""
    rows = result['_rows']
    replay: Series4 = rows['replay']
    t0 = int(replay.stamps[0])
    t = (replay.stamps - t0) * 1e-9
    columns = {'t_s': t, 'stamp_ns': replay.stamps, 'status': replay.status}
    columns.update({f'replay_{a}_rad': replay.angles[:, k] for k, a in enumerate(ANGLES)})
    for name in ('recorded', 'ground_truth', 'encoders'):
        if name not in rows:
            continue
        ref, i, j = rows[name]
        for k, a in enumerate(ANGLES):
            col = np.full(len(t), np.nan)
            col[i] = ref.angles[j, k]
            columns[f'{name}_{a}_rad'] = col
    paths = [_write_csv(out / 'replay_estimator.csv', columns), out / 'replay_estimator.json',
             out / 'replay_estimator_alpha_beta.png']
    _write_json(paths[1], result)
    _figure_estimator(result, columns, paths[2])
    return paths


def write_controller_outputs(result: dict, out: Path) -> list[Path]:
    """CSV (per period), JSON (summary) and the output figure (recorded vs replayed, per valve)."""
    rows = result['_rows']
    columns: dict[str, Any] = {'t_s': np.array([r[0] for r in rows]), 'stamp_ns': np.array([r[1] for r in rows])}
    for i in range(2):
        columns[f'recorded_output_{i + 1}'] = np.array([r[4].output[i] for r in rows], dtype=float)
        columns[f'replay_output_{i + 1}'] = np.array([r[2].output[i] for r in rows])
        columns[f'resolved_output_{i + 1}'] = np.array([r[3].output[i] for r in rows])
    columns['recorded_status'] = np.array([r[4].status for r in rows])
    columns['replay_status'] = np.array([r[2].status for r in rows])
    paths = [_write_csv(out / 'replay_controller.csv', columns), out / 'replay_controller.json',
             out / 'replay_controller_output.png']
    _write_json(paths[1], result)
    _figure_controller(columns, paths[2])
    return paths


def write_planner_outputs(result: dict, out: Path) -> list[Path]:
    """CSV (per command: stamp, step, null and targets replayed and recorded) and JSON (summary)."""
    rows = result['_rows']
    columns: dict[str, Any] = {'stamp_ns': np.array([r[0] for r in rows]),
                               'replay_step': np.array([r[1].step for r in rows]),
                               'recorded_step': np.array([r[2].step for r in rows]),
                               'replay_null': np.array([r[1].null for r in rows]),
                               'recorded_null': np.array([r[2].null for r in rows])}
    for i in range(2):
        columns[f'replay_target_{i + 1}_rad'] = np.array([r[1].valves[i].target_angle for r in rows])
        columns[f'recorded_target_{i + 1}_rad'] = np.array([r[2].valves[i].target_angle for r in rows])
    paths = [_write_csv(out / 'replay_planner.csv', columns), out / 'replay_planner.json']
    _write_json(paths[1], result)
    return paths


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='') as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in zip(*columns.values()):
            w.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else int(v) for v in row])
    return path


def _write_json(path: Path, result: dict) -> None:
    path.write_text(json.dumps({k: v for k, v in result.items() if not k.startswith('_')}, indent=2) + '\n')


def _pyplot():
    """matplotlib.pyplot on the Agg backend (imported on first use: the text report needs none)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _figure_estimator(result: dict, c: dict, path: Path) -> None:
    plt = _pyplot()
    fig, axs = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    labels = {'encoders': 'Encoders', 'ground_truth': 'Sim (ground truth)', 'recorded': 'Recorded estimate'}
    for ax, a in zip(axs, ('alpha', 'beta')):
        for name, style, width in (('encoders', '-', 1.5), ('ground_truth', '-', 1.5), ('recorded', '-', 4.0)):
            if f'{name}_{a}_rad' in c:
                ax.plot(c['t_s'], np.degrees(c[f'{name}_{a}_rad']), style, lw=width,
                        alpha=0.4 if name == 'recorded' else 1.0, label=labels[name])
        ax.plot(c['t_s'], np.degrees(c[f'replay_{a}_rad']), '--', label=f'Replay ({result["settings"]["filter"]})')
        ax.set_ylabel(f'{a} [deg]')
        ax.grid(True)
        ax.legend(loc='best', fontsize=8)
    axs[0].set_title(f'Estimator replay vs reference (thesis fig. 5.7), IMU {result["settings"]["imu"]}')
    axs[-1].set_xlabel('time [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _figure_controller(c: dict, path: Path) -> None:
    plt = _pyplot()
    fig, axs = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for i, ax in enumerate(axs):
        ax.plot(c['t_s'], c[f'recorded_output_{i + 1}'], label='Recorded')
        ax.plot(c['t_s'], c[f'replay_output_{i + 1}'], '--', label='Replay (bag order)')
        ax.plot(c['t_s'], c[f'replay_output_{i + 1}'] - c[f'recorded_output_{i + 1}'], ':',
                label='Replay (bag order) - recorded')
        ax.plot(c['t_s'], c[f'resolved_output_{i + 1}'] - c[f'recorded_output_{i + 1}'], '-', lw=0.8,
                label='Replay (setpoint resolved) - recorded')
        ax.set_ylabel(f'HA{i + 1} output [units]')
        ax.grid(True)
        ax.legend(loc='best', fontsize=8)
    axs[0].set_title('Controller replay vs recorded valves/demand')
    axs[-1].set_xlabel('time [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def format_estimator(r: dict) -> str:
    """The estimator summary as text."""
    s = r['settings']
    lines = [f'estimator replay of {r["bag"]}: {s["filter"]} filter, {s["joint"]} joint, IMU {s["imu"]} '
             f'({r["imu_topic"]}, {r["samples"]} samples; settings from '
             f'{", ".join(f"{k}: {v}" for k, v in r["settings_origin"].items())})',
             f'  platform (sensor calibrations taken off the readings): {r["platform_file"]["file"]} '
             f'({r["platform_file"]["origin"]})']
    lines += _run_differences(r)
    if not r['calibrated']:
        lines.append('  the replayed filter never calibrated (no rest window): no error figures')
    rec = r.get('recorded')
    if rec:
        d = rec['max_abs_diff_rad']
        lines.append(f'replay of {rec["replayed"]} vs recorded {rec["topic"]}: {rec["matched"]} of '
                     f'{rec["messages"]} estimates matched; '
                     f'max |diff| ' + ', '.join(f'{a} {d[a]:.3g}' for a in ANGLES) +
                     f' rad; status differs {rec["status_differs"]}; '
                     f'{"REPRODUCED" if rec["reproduced"] else "not reproduced"}')
        if 'note' in rec:
            lines.append(f'  note: {rec["note"]}')
    for name, e in r['errors'].items():
        lines.append(f'error vs {name.replace("_", " ")} ({e["topic"]}), {e["samples"]} samples from '
                     f't = {r["window_start_s"]:.2f} s (after calibration):')
        lines.append(f'  {"angle":6s} {"mean [deg]":>11s} {"max [deg]":>10s}' +
                     ('   thesis vs encoders mean / max' if name == 'encoders' else ''))
        for a in ANGLES:
            th = THESIS_ENCODER_ERROR.get(a) if name == 'encoders' else None
            lines.append(f'  {a:6s} {e[a]["mean"]:11.3f} {e[a]["max"]:10.3f}' +
                         (f'   {th[0]:.1f} / {th[1]:.1f}' if th else ''))
    return '\n'.join(lines)


def _run_differences(r: dict) -> list[str]:
    d = r.get('differs_from_run') or {}
    return [f'  note: the run used {k} = {v["run"]!r}, this replay {v["replay"]!r}' for k, v in d.items()]


def format_controller(r: dict) -> str:
    """The controller summary as text."""
    s = r['settings']
    a, b = r['bag_order'], r['resolved']
    lines = [f'controller replay of {r["bag"]}: {s["controller"]} controller {s["gains"]}, {s["joint"]} joint, '
             f'load {s["load"]} (settings from '
             f'{", ".join(f"{k}: {v}" for k, v in r["settings_origin"].items())})',
             *_run_differences(r),
             f'{r["periods"]} periods compared with {r["topics"]["demand"]} '
             f'({r["watchdog_demands"]} watchdog demands, {r["attitudes_without_demand"]} attitudes without a '
             f'recorded demand, {r["repeated_attitudes"]} repeated attitudes: set 0 re-offered)',
             f'bag order: max |output diff| HA1 {a["max_abs_output_diff"][0]:.3g}, HA2 '
             f'{a["max_abs_output_diff"][1]:.3g} units; {a["periods_differing"]} periods differ '
             f'({a["status_differs"]} in status)',
             f'resolved:  max |output diff| HA1 {b["max_abs_output_diff"][0]:.3g}, HA2 '
             f'{b["max_abs_output_diff"][1]:.3g} units; {b["periods_differing"]} periods differ; '
             f'{b["explained_by_setpoint_order"]} explained by the setpoint arrival order']
    for e in r['differences'][:10]:
        lines.append(f'  t = {e["t_s"]:.3f} s: {e["reason"]}')
    if len(r['differences']) > 10:
        lines.append(f'  ... {len(r["differences"]) - 10} more in replay_controller.json')
    return '\n'.join(lines)


def format_planner(r: dict) -> str:
    lines = [f'{r["compared"]} commands compared with the recorded valves/command '
             f'(period {r["settings"]["period"]:g} s, {r["origin"]["period"]}); '
             f'{r["differing"]} differ, {r["commands_without_recording"]} not recorded',
             'counts: ' + ', '.join(f'{k} {v}' for k, v in r['counts'].items())]
    lines += [f'  {d["stamp_s"]:.6f} s: {", ".join(d["fields"])}' for d in r['differences'][:10]]
    if len(r['differences']) > 10:
        lines.append(f'  ... {len(r["differences"]) - 10} more in replay_planner.json')
    return '\n'.join(lines)
