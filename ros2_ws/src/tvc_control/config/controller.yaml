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
      # circle of sec. 6.1.3 the tracking output stays below ~100 units (its 66 mm/s peak actuator
      # speed needs about 45 units with the valve model), so a lower limit would reset the
      # integral exactly where it is meant to remove the tracking lag.
      windup_limit: 200.0
    model_based:                # beyond the thesis (sec. 7.1): speed-space control through the inverse
      # valve model (tvc_model.hydraulics.ValveHydraulics.spool_angle_for) with the setpoint's velocity
      # feedforward (J_l q_d_dot) and static gravity compensation.  Gains chosen (controllers.MODEL_BASED_GAINS):
      kv: 15.0                  # 1/s, speed per length error (kv T = 0.3 with T = 20 ms)
      ki: 0.0                   # 1/s^2 (gravity feedforward removes the static load)
      windup_limit: 200.0       # units
    joint: gimbaled             # gimbaled (actual lengths from alpha/beta) | homokinetic (from theta/phi)
    load: load1                 # none | load1 | load2 (gravity compensation of model_based)
    stale_periods: 5            # periods without attitude -> null demand
    setpoint_stale_periods: 2   # periods the setpoint used may lag the attitude -> null demand
    # Lock-step only (the bring-up graph sets it there): an attitude that arrives before its setpoint
    # waits for it, at most setpoint_wait wall seconds: longer than the plant's re-offer of set 0
    # (0.5 s: a setpoint lost while the nodes match comes again), shorter than its command_timeout (1 s).
    await_setpoint: false
    setpoint_wait: 0.75         # wall s
