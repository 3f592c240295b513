# Attitude estimator (`ros2 run tvc_estimation complementary`), sec. 5.4.
# Also the node's defaults: the node reads this file for every parameter not given.
/**/estimator:
  ros__parameters:
    filter: complementary        # complementary (thesis, eq. 5.2-5.10) | mahony | inclination
    joint: homokinetic           # gimbaled | homokinetic
    imu: lower                   # lower (192 mm, the thesis's best) | upper (302 mm); subscribes imu/<imu>/data_raw
    fixed_frame: base_link       # header.frame_id of attitude (frame F)
    weight: 0.98                 # gyro weight w of eq. 5.10 at the 0.02 s DAQ period
    mahony_kp: 1.0               # 1/s, tilt correction (time constant 1 s, like w = 0.98 at 50 Hz)
    mahony_ki: 0.02              # 1/s^2, gyro-bias tracking
    accel_gate: 1.0              # m/s^2, accelerometer rejected when | |s| - g | is larger (mahony)
    innovation_scale: 0.05236    # rad (3 deg), mahony gain halved at this up-direction innovation
    recovery_time: 1.0           # s, a disagreement this long is not a transient: full gain again
    inclination_kp: 0.7          # 1/s, free-motion filter (tuned on BROAD, see bench_estimation_broad.py)
    inclination_ki: 0.002        # 1/s^2
    inclination_tau: 3.0         # s, accelerometer low-pass in the inertial frame (VQF's default)
    gap_periods: 5.0             # a step longer than this many nominal periods: gyro only
    calibration_duration: 2.0    # s at rest, vertical, before the run (sec. 5.4.1)
    calibration_gyro_std_max: 0.01     # rad/s per axis (MPU-6050 noise at 50 Hz: about 1e-3)
    calibration_accel_std_max: 0.1     # m/s^2 per axis (noise: about 0.03)
    calibration_gyro_bias_max: 0.2     # rad/s, a larger mean rate means turning
    calibration_accel_bias_max: 1.5    # m/s^2, a larger offset from [0, 0, g] means tilted or accelerating
    diagnostics_period: 1.0      # s between /diagnostics messages
