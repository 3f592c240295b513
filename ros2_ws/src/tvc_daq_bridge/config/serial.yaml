# Parameters of `ros2 run tvc_daq_bridge serial` (node name daq_bridge), for
#   tools/ros2run tvc_daq_bridge serial --ros-args --params-file config/serial.yaml
# Nominal scales (counts -> SI) come from tvc_model/platform.yaml through
# tvc_model.sensor_scaling; this file only holds the port and the per-rig
# corrections:  si = gain * (nominal(counts) - offset)  (docs/PROTOCOL.md sec. 6).
/**/daq_bridge:   # any namespace (a plain "daq_bridge:" key misses /tvc/daq_bridge of the hardware graph)
  ros__parameters:
    port: /tmp/tvc_daq              # the DAQ's USB CDC device, e.g. /dev/ttyACM0; the emulator's --link
    baud: 115200                    # 8N1
    platform_file: ''               # '' = packaged tvc_model/platform.yaml
    autostart: true                 # configure + activate at start-up (no lifecycle manager needed)
    reconnect_backoff_min: 0.05     # s, doubled after each failed reopening ...
    reconnect_backoff_max: 2.0      # s ... up to this
    clock_drift_ppm: 200.0          # DAQ crystal slower than the host by at most this
    diagnostics_period: 1.0         # s
    imu_lower_frame: imu_lower_link
    imu_upper_frame: imu_upper_link
    calibration:
      imu_lower:                    # MPU-6050 at 192 mm
        axes: ['+x', '+y', '+z']    # S axes as signed sensor axes (sensor mounted aligned with S)
        accel_offset: [0.0, 0.0, 0.0]   # m/s^2 per sensor axis (reading at zero specific force)
        accel_gain: [1.0, 1.0, 1.0]
        gyro_offset: [0.0, 0.0, 0.0]    # rad/s per sensor axis; the estimator removes the run bias
        gyro_gain: [1.0, 1.0, 1.0]
      imu_upper:                    # MPU-6050 at 302 mm
        axes: ['+x', '+y', '+z']
        accel_offset: [0.0, 0.0, 0.0]
        accel_gain: [1.0, 1.0, 1.0]
        gyro_offset: [0.0, 0.0, 0.0]
        gyro_gain: [1.0, 1.0, 1.0]
      encoder_zero: [0, 0]          # gimbal counts at the vertical (alpha, beta); the DAQ zeroes at power-up
      encoder_sign: [1, 1]
      pressure_offset: [0.0, 0.0, 0.0, 0.0, 0.0]   # Pa: HA1 A, HA1 B, HA2 A, HA2 B, supply
      pressure_gain: [1.0, 1.0, 1.0, 1.0, 1.0]
      load_cell_offset: [0.0, 0.0]  # N: HA1, HA2 (reading unloaded)
      load_cell_gain: [1.0, 1.0]
      spool_zero: [0, 0]            # spool encoder counts at the valve null (test benches)
      spool_counts_per_rev: 4000    # Autonics E40S6-1000: 1000 PPR in quadrature (sec. 5.3)
