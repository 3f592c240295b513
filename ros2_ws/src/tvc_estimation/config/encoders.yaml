# Encoder attitude (`ros2 run tvc_estimation encoders`): gimbal/joint_states -> attitude.
# Also the node's defaults.
/**/encoders:
  ros__parameters:
    joint: gimbaled              # only the gimbaled platform has encoders (sec. 5.2)
    fixed_frame: base_link       # header.frame_id of attitude (frame F)
    diagnostics_period: 1.0      # s between /diagnostics messages
