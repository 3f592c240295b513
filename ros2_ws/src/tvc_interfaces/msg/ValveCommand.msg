# What the valve controllers execute over the next period (topic: valves/command).
# The profile fully determines each spool's motion from header.stamp on, so the
# plant simulator and the real valve controllers perform the same motion.
std_msgs/Header header
uint64 step                    # lock-step index of the sensor set this command answers
tvc_interfaces/SpoolProfile[2] valves   # 0: HA1, 1: HA2
bool null                      # true when this is a fail-safe null command
tvc_interfaces/Auth auth            # sender, counter, tag (Auth.msg); all zero when not signed
