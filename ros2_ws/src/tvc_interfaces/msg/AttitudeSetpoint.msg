# Desired attitude of the moving table (topic: attitude/setpoint).
# theta: tilt of the table axis z'' from the base's vertical; phi: azimuth of
# the tilt measured from -y towards +x (thesis fig. 6.1), so that the table
# axis is [sin(theta) sin(phi), -sin(theta) cos(phi), cos(theta)] in frame F.
std_msgs/Header header
float64 theta        # rad
float64 phi          # rad
float64 theta_rate   # rad/s, feedforward (0 when unknown)
float64 phi_rate     # rad/s, feedforward (0 when unknown)
bool clipped         # true when the trajectory node clipped the request to the reachable set
