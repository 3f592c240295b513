# tvc_control planner node (ros2 run tvc_control planner --ros-args --params-file this).
# The drive limits (stroke, speed, acceleration, reversal dwell, step angle and rates) are
# platform parameters (tvc_model platform.yaml, section valve), not node parameters.
# period defaults to 1 / daq.rate of the platform file (50 Hz -> 0.02 s); set it here only
# to override, e.g.  period: 0.02
/**/planner:   # any namespace
  ros__parameters:
    platform_file: ''           # platform parameter YAML ('' = the packaged one)
