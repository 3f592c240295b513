# Parameters of `ros2 run tvc_sim plant` (tvc_sim/plant_node.py documents each one;
# platform constants live in tvc_model/platform.yaml only).
/**/plant:   # any namespace (a plain "plant:" key misses /tvc/plant)
  ros__parameters:
    joint: gimbaled            # gimbaled | homokinetic
    load: none                 # none | load1 | load2 (platform.yaml loads)
    fluid: incompressible      # incompressible (the thesis's) | compressible
    seed: 0                    # sensor noise and biases
    mode: lockstep             # lockstep (publishes /clock) | realtime (wall-clock timer)
    period: 0.0                # s; 0 = platform.daq rate
    command_timeout: 1.0       # wall s, lockstep: then the valves go to null
    start_timeout: 10.0        # wall s, lockstep: wait for a valves/command publisher
    watchdog_periods: 2        # realtime: periods without a command before null (tolerates one late command)
    duration: 0.0              # sim s; 0 = forever
    initial_theta: 0.0         # rad, tilt at the start
    initial_phi: 0.0           # rad, azimuth of the tilt
    platform_file: ''          # '' = packaged platform.yaml
