# Controller output per valve (topic: valves/demand).  Index 0 is HA1, 1 is HA2.
uint8 STATUS_OK = 0
uint8 STATUS_STALE_FEEDBACK = 1     # no attitude for too many periods: null demand
uint8 STATUS_STALE_SETPOINT = 2     # no setpoint for too many periods: null demand
uint8 STATUS_INVALID_INPUT = 3      # NaN/inf input rejected: null demand
uint8 STATUS_NOT_READY = 4          # waiting for the first attitude and setpoint

std_msgs/Header header
float64[2] output              # controller units (200 units = 14.4 deg of spool, sec. 5.2)
float64[2] spool_angle         # rad, demanded theta_V (output converted, saturated)
float64[2] length_desired      # m, actuator length from the setpoint by inverse kinematics
float64[2] length_actual       # m, actuator length from the measured attitude
float64[2] length_error        # m, desired - actual
bool[2] saturated              # output at the +-limit
uint8 status
string reason                  # human-readable cause when status != STATUS_OK
tvc_interfaces/Auth auth            # sender, counter, tag (Auth.msg); all zero when not signed
