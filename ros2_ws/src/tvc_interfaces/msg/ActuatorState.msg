# Hydraulic and actuator measurements (topic: actuators/state).  Index 0 is
# HA1, 1 is HA2.  NaN marks a quantity not measured on this rig.
std_msgs/Header header
float64[2] pressure_a          # Pa gauge, cap-side chamber A
float64[2] pressure_b          # Pa gauge, rod-side chamber B
float64 supply_pressure        # Pa gauge
float64[2] force               # N, load cell on the rod (positive pushes, extends)
float64[2] spool_angle         # rad, measured theta_V where a spool encoder is fitted, else NaN
