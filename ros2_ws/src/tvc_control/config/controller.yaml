# tvc_control controller node (ros2 run tvc_control controller --ros-args --params-file this).
# Output units: valve.output_full_scale (200) = 14.4 deg of spool (sec. 5.2).  output_limit and the
# windup limits default to valve.output_full_scale from tvc_model platform.yaml; the control rate
# (stale detection, nominal dt) defaults to daq.rate.
/**/controller:   # any namespace (a plain "controller:" key misses /tvc/controller)
  ros__parameters:
    controller: p               # p | pi | model_based
    p:
      kp: 1.0e+5                # units/m (sec. 5.2: no overshoot on a step, fig. 5.4)
    pi:
      kp: 1.5e+5                # units/m (sec. 6.5)
      ki: 2.0e+3                # units/(m s) (sec. 6.5)
      # Anti-windup (sec. 6.5): an actuator's integral is reset when |kp e + ki I| exceeds this.
      # Chosen: the valve saturation (200 units).  Integrating while the valve is saturated is what
      # winds the integral up (after a setpoint jump the P part alone saturates), while on the
      # circle of sec. 6.1.3 the tracking output stays below ~100 units (80 mm/s peak actuator
      # speed needs about 50 units with the valve model), so a lower limit would reset the
      # integral exactly where it is meant to remove the tracking lag.
      windup_limit: 200.0
    model_based:                # beyond the thesis (sec. 7.1): valve-model velocity feedforward with
      kp: 1.5e+5                # static gravity compensation, plus this PI feedback
      ki: 2.0e+3
      windup_limit: 200.0
    joint: gimbaled             # gimbaled (actual lengths from alpha/beta) | homokinetic (from theta/phi)
    load: load1                 # none | load1 | load2 (gravity compensation of model_based)
    stale_periods: 5            # periods without attitude or setpoint -> null demand
