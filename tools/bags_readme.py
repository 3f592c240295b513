"""Write bags/README.md from the experiment table and the bags' metadata.

Usage (after regenerating the bags): python tools/bags_readme.py > bags/README.md
"""
from pathlib import Path

from tvc_bags.reader import BagReader
from tvc_bringup.experiments import EXPERIMENTS
from tvc_bringup.findings import all_findings, format_findings

ROOT = Path(__file__).resolve().parents[1]

HEAD = """# Reference bags of the thesis experiments

Each directory is a rosbag2-format bag (`metadata.yaml` + one zstd-compressed MCAP file) of one
experiment of the thesis (ch. 6, SYSTEM.md section 4), made by lock-step simulation through the
whole node graph (plant, attitude source, trajectory, controller, planner, recorder: all topics).
They are meant for `ros2 bag info/play`, Foxglove, `mcap-ros2-support` and `rosbags` (the tests
decode every one with the last two); here: `tools/ros2run tvc_bags info|play|report BAG`.

Regenerate them (about 2.5 minutes; a private DDS domain keeps other runs out of the bags):

```sh
source tools/env.sh
ROS_DOMAIN_ID=220 tools/ros2run tvc_bringup experiment --all -o bags
python tools/bags_readme.py > bags/README.md
tools/ros2run tvc_bringup findings bags      # the thesis's findings measured on them
```

One of them: `tools/ros2run tvc_bringup experiment NAME -o bags`; the launch arguments of each
are in `ros2_ws/src/tvc_bringup/tvc_bringup/experiments.py` and below.

| bag | thesis | what it holds (launch arguments) | sim time | messages | size |
|---|---|---|---|---|---|"""

TAIL = """
Every bag holds, under the namespace `/tvc`: `imu/lower/data_raw`, `imu/upper/data_raw`,
`gimbal/joint_states` (gimbaled runs), `actuators/state`, `sim/ground_truth`, `attitude`,
`attitude/setpoint`, `valves/demand`, `valves/command`, `imu/data` (IMU filter runs),
`rig/markers` (the rig in 3-D: open a bag in Foxglove with `docs/foxglove_layout.json`), plus
`/clock`, `/diagnostics`, `/rosout` and `/parameter_events`; `estimator_validation_gimbaled`
also holds the IMU filter's `attitude/estimate` and `imu/estimate` beside the encoders'
`attitude`.  The `identify_*_gimbaled` bags are inputs of `tools/ros2run tvc_bringup identify BAG -o DIR`
(the excitation controller on the vertical: steps, chirp or PRBS on HA1 then HA2).

## The thesis's findings on these bags

`tools/ros2run tvc_bringup findings bags` (the plant with the pump supply, relief valves and
supply line, the seals' leakage above their 30 bar rating, the MPU-6050 low-pass filter,
encoders as built):

```"""

WHY = """```

## Why the differing findings differ

Measured with `python ros2_ws/src/tvc_bringup/bench/bench_bringup_findings_model.py` (the
graph's loop offline: encoders, controller, stepper planner, plant; gimbaled, load 1), one
model change at a time:

| variant | P max error | PI max error | PI vs P | 10 deg step overshoot (P) |
|---|---|---|---|---|
| nominal (pump supply, seal leakage, f = 0.2) | 0.82 deg | 1.13 deg | -38 % | 1.23 mm |
| constant 15 bar supply | 0.89 deg | 1.08 deg | -22 % | 1.39 mm |
| loop on the true angles (no 0.18 deg counts) | 0.76 deg | 0.50 deg | +34 % | 1.27 mm |
| metering factor 0.15 | 1.00 deg | 0.79 deg | +22 % | 0.56 mm |
| metering factor 0.4 (leakage x2) | 2.28 deg | 3.61 deg | -59 % | 4.46 mm |
| friction x2 | 0.88 deg | 0.99 deg | -12 % | 1.22 mm |
| compressible oil | 0.90 deg | 1.21 deg | -35 % | 1.19 mm |

The fitted model is the nominal one on these bags: they are simulated with platform.yaml, and
`tools/ros2run tvc_bringup identify bags/identify_steps_gimbaled bags/identify_chirp_gimbaled -o DIR`
gives it back: metering factor 0.19999 (nominal 0.2), leakage 9.111e-8 m^2 (9.1185e-8), static,
Coulomb and viscous friction and Stribeck velocity within 2 %, no-load null -0.0799 deg (the
thesis's -0.08), transducer offsets within 0.005 bar, encoder offsets +0.04 and -0.08 deg (the
bags have none: under half a 0.18 deg count, where the intervals, which take the quantized
residuals as independent, are too narrow).  So the findings above are those of the fitted
model.  On a rig's bags the same command gives the overlay to run this table's loop with.

* PI against P (thesis: about 30 % smaller maximum error): the encoders' 0.18 deg counts
  (0.6 mm of actuator length) put the loop at the edge of a limit cycle, which the integral
  feeds; on the true angles the PI is 34 % better, as in the thesis.  The supply model and the
  friction do not change this; the seals' leakage deepens the PI's deficit with the encoders
  (max error 0.86 / 0.98 deg, -13 %, with the leak's conductance at 0; 0.82 / 1.13 deg, -38 %,
  with it) and leaves its advantage on the true angles (0.76 / 0.50 deg either way).  A lower
  valve gain (metering factor 0.15) also gives the PI its advantage (22 %) with the encoders.
* The overshoot at kp = 1e5 (thesis: none, fig. 5.4): it comes from the valve's gain at large
  openings with one period of delay; it does not depend on the supply, the sensing, friction
  (x8 still leaves 1.07 mm) or the oil model, and falls with the metering factor (0.56 mm at
  0.15, 0.03 mm at 0.1) or the gain (none at kp = 5e4).  Both findings point to a metering
  factor below 0.2 on the thesis's rig; the two pumps' delivery does not favour 0.4, which makes
  the P loop chatter (2.3 deg, 4.5 mm).  Fitting the rig's bags (`identify`) settles it.
* Where the largest circle error falls (thesis: near the actuators' minimum length, fig. 6.14):
  in none of the variants; the largest error falls with both actuators 26-70 mm above their
  minimum (mid-stroke is 50 mm).
* Chamber pressures: meter-out braking at full-opening valve reversals (the spool crossing its
  null while the load still moves) takes the chambers past the 30 bar seal rating on the load-2
  15 deg circle and for a few ms on the load-1 circles (the plant's seal monitor, every
  integration step); the seals' leakage above the rating (`tvc_model/seal_leakage.py`, the only
  limit the thesis names: app. B has no cross-port relief) holds them to about 33 bar, where
  without it the load-2 circle reached 124 bar.  The transducers (0-250 psi, 17.2 bar) saturate
  there and hide it.
"""


CONTROLLERS = """## Which controller the thesis's method picks now (sec. 6.5, 7.1)

With the future-work controllers of sec. 7.1 beside P, PI and the model-based one (circle of
sec. 6.1.3, gimbaled, load 1, encoders as built, second lap; `docs/controller_evaluation.md`):
robust inverse dynamics (`controller:=robust_id`), with 0.122 deg max error on the nominal plant
(86 % below P's 0.864 deg, 30 % below the model-based 0.174 deg) and, over 64 plants drawn from
the stated parameter spreads (`evaluate --draws 64 --seed 1`), a median 0.243 deg and a 95th
percentile 0.335 deg, 23 % and 42 % below the model-based controller.  It is best on 86 % of the
plants, and 91 % of the pairs of controllers are ordered on each plant as the medians order
them: the top and bottom of the ranking hold, model-based against computed torque (medians
0.317, 0.337 deg) and P against P with gravity compensation swap from plant to plant.  Gravity
compensation alone does not help on the circle (P's error is lag, not droop).  At valve reversals
P and PI take the chambers to the 30 bar seal rating, where the seals' leakage holds them (30.4
and 30.5 bar on the nominal plant, offline loop); the speed-feedforward laws stay below it (24 to
29 bar).
"""


def main() -> None:
    print(HEAD)
    for e in EXPERIMENTS.values():
        path = ROOT / 'bags' / e.name
        meta = BagReader(path).metadata
        size = sum(f.stat().st_size for f in path.iterdir()) / 1024
        print(f'| `{e.name}` | {e.section} | {e.description}; `{" ".join(e.arguments)}` | '
              f'{meta.duration * 1e-9:.2f} s | {meta.message_count} | {size:.0f} KiB |')
    print(TAIL)
    print(format_findings(all_findings(ROOT / 'bags')))
    print(WHY)
    print(CONTROLLERS)


if __name__ == '__main__':
    main()
