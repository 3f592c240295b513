# tvc_control trajectory node (ros2 run tvc_control trajectory --ros-args --params-file this).
# Defaults: the circle of sec. 6.1.3 (theta = 10 deg, phi from 0 to 2 pi at pi rad/s) after
# 2 s at the vertical.  Other experiments of ch. 6:
#   two points (sec. 6.1.1):  trajectory:=two_point amplitude:=0.2617993877991494 period:=2.0 cycles:=3
#   tricuspoid (sec. 6.1.2):  trajectory:=tricuspoid amplitude:=0.17453292519943295 period:=2.0
#   wider circle (sec. 6.4):  amplitude:=0.2617993877991494
#   step response (fig. 5.4): trajectory:=step
# The publishing rate defaults to the DAQ rate (tvc_model platform.yaml daq.rate).
/**/trajectory:   # any namespace (a plain "trajectory:" key misses /tvc/trajectory)
  ros__parameters:
    trajectory: circle          # hold | step | two_point | circle | tricuspoid
    amplitude: 0.17453292519943295   # rad (10 deg)
    angular_rate: 3.141592653589793  # rad/s, circle
    period: 2.0                 # s, two_point (1 s per point) and tricuspoid
    rest_duration: 2.0          # s at the vertical first
    cycles: 1                   # then hold the final point (0 = repeat forever)
    azimuth: 0.0                # rad
    joint: gimbaled             # gimbaled | homokinetic (reachability check)
    out_of_reach: clip          # clip (AttitudeSetpoint.clipped = true) | reject (not published)
    stroke_margin: 0.001        # m kept from each stroke end
