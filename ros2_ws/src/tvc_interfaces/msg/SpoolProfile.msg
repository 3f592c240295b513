# Planned motion of one PDHV spool, piecewise constant acceleration, starting
# at the ValveCommand's header.stamp.  The spool angle theta_V is measured
# from the valve's null position (which sits -0.08 deg from the geometric
# centre, sec. 4.2); positive theta_V extends the actuator.
float64 start_angle            # rad, theta_V at the start of the profile
float64 start_velocity         # rad/s
float64 target_angle           # rad, where the profile ends (at rest)
float64[] durations            # s, duration of each segment (same length as accelerations)
float64[] accelerations        # rad/s^2, constant acceleration over each segment
# After the last segment the spool rests at target_angle.
