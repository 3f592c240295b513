# Attitude of the moving table, measured (encoders) or estimated (IMU filter)
# (topic: attitude).  Frame F is the fixed base (header.frame_id), S the table.
uint8 SOURCE_ENCODERS = 0
uint8 SOURCE_COMPLEMENTARY = 1
uint8 SOURCE_ESTIMATOR = 2
uint8 SOURCE_GROUND_TRUTH = 3

uint16 STATUS_INITIALISING = 1      # still collecting the at-rest calibration window
uint16 STATUS_CALIBRATED = 2        # biases estimated from the rest window
uint16 STATUS_ACCEL_REJECTED = 4    # accelerometer not used this step (non-gravitational or saturated)
uint16 STATUS_GYRO_ONLY = 8         # propagated on the gyro alone across a data gap
uint16 STATUS_MOVING_AT_START = 16  # refused to calibrate: the platform moved during the rest window
uint16 STATUS_ACCEL_SATURATED = 32  # an accelerometer axis is at its range limit
uint16 STATUS_DEGRADED = 64         # the estimate is not trustworthy (e.g. never calibrated)

std_msgs/Header header
float64 theta                # rad, tilt of z'' from vertical (fig. 6.1)
float64 phi                  # rad, azimuth of the tilt from -y towards +x (fig. 6.1)
float64 alpha                # rad, gimbal angle about x' (eq. 3.2)
float64 beta                 # rad, gimbal angle about y (eq. 3.1)
geometry_msgs/Quaternion orientation    # rotation F <- S
geometry_msgs/Vector3 angular_velocity  # rad/s, of S relative to F, in frame S
float64 spin_rate            # rad/s, angular velocity component along z'' (sec. 6.3.1)
uint8 source
uint16 status
tvc_interfaces/Auth auth            # sender, counter, tag (Auth.msg); all zero when not signed
