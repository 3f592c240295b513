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
sec. 6.1.3, gimbaled, load 1, encoders as built, second lap; `docs/controller_evaluation.md`),
with the seals' leakage above their 30 bar rating in the plant: robust inverse dynamics
(`controller:=robust_id`), with 0.122 deg max error on the nominal plant (85 % below P's
0.822 deg, 30 % below the model-based 0.174 deg) and, over 64 plants drawn from the stated
parameter spreads (`evaluate controllers.yaml --draws 64 --seed 1 --workers 1`), a median
0.238 deg and a 95th percentile 0.335 deg, 25 % and 42 % below the model-based controller
(0.316 / 0.581 deg) and 74 % and 67 % below P (0.916 / 1.021 deg).  It is best on 86 % of the
plants (55 of 64; computed torque on 8), ahead of the model-based law on 63, and its worst
plant (0.349 deg) is better than the model-based median; 91 % of the pairs of controllers are
ordered on each plant as the medians order them: the top and bottom of the ranking hold,
model-based against computed torque (medians 0.316, 0.337 deg, model-based ahead on 53 % of
the plants) and P against P with gravity compensation (50 %) swap from plant to plant.  The
drawn valve gain moves every law's error most.  Gravity compensation alone does not help on
the circle (P's error is lag, not droop).  At valve reversals P and PI take the chambers to the
30 bar seal rating, where the seals' leakage holds them (95th percentiles 30.7 and 32.2 bar;
PI above the rating for 0.2 s of the lap); the model-based law stays near the supply (18.4
bar), computed torque and the robust law reach 28.6 and 30.7 bar.
"""

ESTIMATORS = """## The estimators now (sec. 5.4, 7.1)

Free motion, BROAD (six trials, `bench_estimation_broad.py`; the project's filter's motion bias
gain and gate chosen leave-one-out, every trial scored with the pair chosen on the other five
from ki 0.02, 0.05 /s and gate 0.6, 1.0 m/s^2, VQF 2.1.2 with its defaults on the same
samples): the `inertial` filter (`tvc_estimation/inertial_inclination.py`: VQF's structure, an
accelerometer low-passed in the almost-inertial frame, with a two-sample coning-corrected
strapdown, the gyro bias learnt at rest and, in motion, while the specific force is within the
gate of gravity along the estimated up direction) holds a mean inclination RMSE of 0.561 deg
against VQF's 0.626 deg at the decimated 47.6 Hz (10 % lower; the fast-rotation trial 1.121
against 1.477 deg: block-mean gyro samples do not commute over a fast rotation, and `exp(w dt)`
misses the coning), and 0.532 deg against VQF's 0.533 deg at the native 285.7 Hz, where the
coning is six times smaller: a tie, not a lead (per trial ours / VQF: slow rotation 0.415 / 0.429,
fast rotation 1.034 / 1.023, slow translation 0.309 / 0.299, fast translation 0.461 / 0.470,
tapping 0.614 / 0.607, vibration 0.360 / 0.370 deg; per-trial lines in `make bench`).  The
native-rate gap was the bias learning in motion: gated by `| |s| - g | < 0.3 m/s^2`, blind at
first order to a horizontal acceleration, it learnt from the slow translation (0.295 deg without
learning in motion, 0.308 and 0.327 at ki 0.02 and 0.05 /s); the vector gate `|s - g u|` keeps
it to 0.297 and 0.301 while the rotation trials still gain (slow rotation 0.444 without learning
in motion, 0.396 at ki 0.05, gate 0.6).  The held-out lead is lost where the fold's choice falls
on the wider gate (trial 10: 0.309 with gate 1.0, 0.301 with 0.6); with the gate fixed at 0.6 (a
choice made on all six trials, so not held out) the held-out mean is 0.529 deg.  What is left is
the fast-rotation trial, 0.003 to 0.016 deg behind VQF with or without learning in motion;
neither VQF's motion-bias measurement through the low-passed rotation matrix (in-sample at ki
0.05 /s, gate 0.6: a 0.526 deg mean as without it, 1.034 deg on that trial) nor a slower rest
low-pass (rest_tau 1 or 2 s) or a tighter rest threshold (1 deg/s) moved it by more than 0.003 deg.
Weighting the accelerometer itself by `| |s| - g |` (a Cauchy weight of scale 1 m/s^2 on the
low-pass input) biases the inertial-frame average on translations: the fast-translation trial
went from 0.5 to 16 deg.  The same test gating only the bias learning in motion (the gate before
the vector one) helped the rotation trials (slow rotation at 47.6 Hz 0.529 to 0.502 deg, at
285.7 Hz 0.442 to 0.417 deg) and cost the slow-translation trial less than ungated learning
(47.6 Hz: 0.288 deg without learning in motion, 0.299 gated, 0.334 ungated at ki = 0.02 /s).

On the joint, the simulated closed-loop circle of the homokinetic platform
(`bench_bringup_estimation_sim.py`, the estimator out of the loop, lower IMU, seed 7): the
mahony filter with its correction gain now 0.5 /s (time constant 2 s, was 1 /s) errs by
alpha 0.066 / 0.283 deg and beta 0.072 / 0.220 deg (mean / max) through the MPU-6050's low-pass
filter, and 0.066 / 0.179 and 0.045 / 0.100 deg with instantaneous samples (was 0.181 / 0.386
and 0.150 / 0.313 deg): inside the 0.1 deg mean and 0.5 deg max of issue 17 on seeds 1 to 5 as
well (alpha mean 0.058 to 0.072 deg, max at most 0.287 deg).  The error at kp = 1 was a
steady offset (alpha +0.11 deg on average), not a lag: the gyro, calibrated at rest, is the better
sensor over the circle, and the lever-arm-compensated accelerometer (its tangential term from a
backward difference of the gyro, half a period late) is the noisier one, so a longer time
constant wins; predicting the 4.9 ms low-pass delay from the gyro made the errors larger
(alpha 0.183 / 0.393 deg), because the accelerometer and the gyro are delayed alike and the
estimate is already consistent with the delayed samples.  The price on the gimbal: the mahony
closed-loop circle's means rise from 0.084 / 0.088 to 0.107 / 0.120 deg (alpha / beta; max 0.28 /
0.30 deg), the two points' stay within 0.02 deg.  The thesis's complementary filter,
still the graph's default estimator, errs by alpha 0.105 / 0.618 and beta 0.237 / 0.683 deg on
the same run: pass `estimator:=mahony` to meet the target on the homokinetic platform.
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
    print(ESTIMATORS)


if __name__ == '__main__':
    main()
