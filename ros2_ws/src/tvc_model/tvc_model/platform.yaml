# The TVC platform: the one source of truth for every package.
# SI units throughout (m, kg, kg m^2, s, rad, Pa, N).  Values from the thesis
# (Table 1, sec. 4.2, 5.3, 6.4, app. B) unless marked "chosen", in which case
# the comment gives the reasoning.  Loaded by tvc_model.params.load_platform,
# which rejects unknown keys, missing keys and out-of-range values.

geometry:
  # Position vectors from the joint centre O (Table 1).
  r_c31_s: [-0.065, 0.0, 0.2079]     # HA1 ball joint, table frame S
  r_c21_f: [-0.135, 0.0, -0.030]     # HA1 base universal joint, base frame F
  r_c32_s: [0.0, -0.065, 0.2079]     # HA2 ball joint, table frame S
  r_c22_f: [0.0, -0.135, -0.030]     # HA2 base universal joint, base frame F
  table_centre_height: 0.3543        # |O C| at rest, F r_C = [0, 0, 354.3 mm]
  imu_lower_height: 0.192            # sec. 5.4.1
  imu_upper_height: 0.302            # sec. 5.4.1
  gravity: [0.0, 0.0, -9.81]         # F g (Table 1)

platform:                            # moving table (Table 1)
  com_height: 0.2600                 # l_P
  mass: 4.52                         # m_P
  inertia_transverse: 75.7e-3        # I_1P, about the CM
  inertia_axial: 16.9e-3             # I_3P

loads:                               # sec. 6.4; load1 is Table 1's load
  none:  {com_height: 0.0,    mass: 0.0,   inertia_transverse: 0.0,      inertia_axial: 0.0}
  load1: {com_height: 0.4211, mass: 17.32, inertia_transverse: 53.6e-3,  inertia_axial: 45.8e-3}
  load2: {com_height: 0.4828, mass: 31.67, inertia_transverse: 234.5e-3, inertia_axial: 80.1e-3}

actuator:                            # Belton APBS032D-Z01 (app. B)
  bore: 0.032                        # embolus diameter
  rod: 0.012
  stroke: 0.100
  # chosen: the thesis does not give the retracted length; the workspace of
  # fig. 6.14 is centred on the vertical, so the vertical attitude is taken at
  # mid-stroke: min length = neutral length - stroke * neutral_stroke_fraction.
  neutral_stroke_fraction: 0.5
  max_pressure: 30.0e+5               # seal limit, gauge
  # chosen (reasoning in tvc_model/seal_leakage.py): above the seal limit each
  # chamber leaks Q = G (p - max_pressure), the pneumatic lip seals lifting off;
  # 6.9e-5 m^3/s (the annulus at 0.1 m/s) at 5 bar over the limit.  0: no bound.
  seal_leakage_conductance: 1.4e-10   # m^3/(s Pa)

valve:                               # PDHV drive (sec. 4.2, 5.2)
  stroke: 0.25132741228718347        # 14.4 deg from null
  max_velocity: 21.0                 # rad/s
  max_acceleration: 1613.0           # rad/s^2
  reversal_dwell: 0.0065             # s at rest before reversing ("inversion time")
  step_angle: 1.2566370614359172e-3  # 0.072 deg: 1.8 deg motor at 1/25 micro-stepping
  min_step_rate: 100.0               # Hz, valve controller
  max_step_rate: 25000.0             # Hz
  null_offset: -1.3962634015954637e-3  # -0.08 deg: null (theta_V = 0) from the geometric centre
  output_full_scale: 200.0           # controller units at full stroke (200 = 14.4 deg)

daq:
  rate: 50.0                         # Hz, acquisition and control frequency (sec. 5.1)

hydraulics:                          # ch. 4
  supply_pressure: 15.0e+5            # gauge (sec. 4.3): the constant-supply model's value; the pump supply gives it with no draw
  tank_pressure: 0.0                 # gauge
  atmospheric_pressure: 1.01325e+5    # absolute pressure of gauge 0
  discharge_coefficient: 0.35        # every orifice, eq. 4.7
  oil_density: 870.0                 # Castrol Hyspin AWS 32 at 15 C (data sheet 0.87 kg/l)
  spool_diameter: 0.032              # rotary spool (sec. 4)
  port_diameter: 0.0095              # connection holes (sec. 4)
  # chosen (reasoning in tvc_model/hydraulics.py): each land edge of the rotary
  # spool uncovers a circular port as a circular segment (arc travel = R theta);
  # at the geometric centre every metering edge is already open by one
  # micro-step (0.072 deg = 20 um of edge travel), a small underlap that keeps
  # the flow gain near null low.  port_area_factor (0.2 of the segment meters)
  # comes from a closed-loop sweep (P, kp = 1e5, load 1: the stable band is
  # 0.15-0.3), not from a measurement; with the two pumps (supply section) 0.4
  # would be as consistent with the supply's 0.5 bar drop, so it is the first
  # parameter `tvc_bringup identify` fits on a real rig.  leakage_area (a 3 um
  # radial clearance along the 30 mm port rim) is the value that puts the
  # no-load null at valve.null_offset = -0.08 deg from the centre (sec. 4.2).
  underlap: 1.2566370614359172e-3    # rad of spool at each metering edge
  port_area_factor: 0.2              # metered fraction of the geometric segment
  leakage_area: 9.1185e-8            # m^2 added to every orifice (never zero)
  # compressible fluid model only
  bulk_modulus: 1.0e+9                # Pa, effective (oil with some entrained air and hose compliance)
  hose_volume: 2.0e-5                # m^3 per chamber line (about 1 m of 5 mm bore hose)
  dead_volume: 5.0e-6                # m^3 per chamber at the stroke end
  vapour_pressure: 2.0e+3             # Pa absolute, floor of the chamber pressure (no negative absolute pressure)
  # chosen: below this pressure drop the orifice law of the compressible model
  # turns from sqrt(dp) to linear (laminar), removing the infinite slope of
  # eq. 4.2 at dp = 0 that would stall the implicit solver; 0.01 bar is 0.07 %
  # of the supply, so flows above 0.1 bar are unchanged to better than 0.3 %.
  transition_pressure: 1.0e+3         # Pa
  # chosen: cylinder end stops (piston on the cap or the rod-side head) as a
  # stiff, damped, one-sided contact along the actuator: 2.5 kN (twice the
  # largest hydraulic force, 15 bar on A_e) indents 25 um, and load 2 hitting
  # the stop at full speed (about 4 J) about 0.4 mm; the damping is about
  # critical for the no-load platform (~10 kg reflected to the rod).
  end_stop_stiffness: 1.0e+8          # N/m
  end_stop_damping: 6.0e+4            # N s/m; contact force max(0, k x + c v), never pulls

supply:                              # power unit and supply line (sec. 4.3, 7.1, app. B); model in tvc_model/supply.py
  # Two Eaton V10-1P3P-1A-20 vane pumps, each on its own WEG 1.1 kW 6-pole AC
  # motor (app. B), both delivering into one supply line.
  pumps: 2
  pump_displacement: 9.4635e-6       # m^3/rev: the V10-1P3 rating, 3 gpm at 1200 rpm
  motor_synchronous_speed: 125.664   # rad/s: 1200 rpm, 6 poles at 60 Hz
  # chosen: a 6-pole 1.1 kW induction motor turns about 1140 rpm at its rated
  # torque (5 % slip, 1100 W / 119.4 rad/s = 9.21 N m); the slip is taken
  # linear in the load torque D p / (2 pi), so at 15 bar (2.3 N m) the pump
  # turns 1185 rpm and each delivers 11.2 l/min.
  motor_rated_slip: 0.05
  motor_rated_torque: 9.2142         # N m
  # chosen: internal leakage of a vane pump, about 1 % of the delivery at
  # 15 bar (its catalogue rating already holds the leakage at 100 psi).
  pump_leakage: 1.0e-12              # m^3/(s Pa) per pump
  # CT-06-B-50 relief valves (app. B, 125-1000 psi), balanced-piston reliefs,
  # one per pump at the same setting and in parallel at the pump node, so taken
  # together: they pass relief_conductance * (p - cracking) above their
  # cracking pressure (the override characteristic, linear).  Chosen so that the model
  # reproduces the thesis's two supply figures: 15.0 bar with no draw
  # (sec. 4.3) and a 0.5 bar fall at the maximum actuator speed in the no-load
  # test (sec. 4.3, fig. 4.11), taken as both actuators extending at full
  # stroke (2 x 5.47 l/min from the supply with the nominal valve); 0.2 bar of
  # that fall is the supply line (below), 0.3 bar the relief's override.
  relief_cracking_pressure: 14.389e+5   # Pa gauge
  relief_conductance: 6.0701e-9      # m^3/(s Pa), both valves: they pass 22.7 l/min at 0.62 bar over cracking
  # Supply line from the power unit to the valves: a laminar resistance (the
  # thesis's Moody-chart estimate: at most 0.2 bar in the supply pipeline,
  # "proportional to the actuator speed", sec. 4.3; Hagen-Poiseuille of 2 m
  # of 1/2-in hose at 40 cSt gives the same 1.1e8 Pa s/m^3) followed by the
  # line's oil volume at the valves, whose compliance line_volume /
  # hydraulics.bulk_modulus makes the valve-side supply pressure a state.
  # That state is what removes the algebraic loop (line loss in series with
  # the valve orifices) that stopped the thesis's solver (sec. 7.1).
  line_resistance: 1.0974e+8         # Pa s/m^3
  line_volume: 2.5e-4                # m^3: 2 m of 12.7 mm bore hose

friction:                            # Stribeck curve (sec. 4.1, fig. 4.4); chosen, reasoning in tvc_model/hydraulics.py
  coulomb: 40.0                      # N, kinetic
  static: 60.0                       # N, breakaway
  stribeck_velocity: 0.005           # m/s
  viscous: 400.0                     # N s/m
  smoothing_velocity: 1.0e-3         # m/s, tanh width that regularises the sign at zero speed

sensors:
  imu:                               # InvenSense MPU-6050 (sec. 5.3, data sheet)
    accel_range: 19.6133             # m/s^2, +-2 g
    gyro_range: 4.363323129985824    # rad/s, +-250 deg/s
    bits: 16
    accel_noise_density: 3.9e-3      # m/s^2/sqrt(Hz): 400 ug/sqrt(Hz)
    gyro_noise_density: 8.7e-5       # rad/s/sqrt(Hz): 0.005 deg/s/sqrt(Hz)
    bandwidth: 50.0                  # Hz, internal low-pass filter setting (sec. 5.3)
    # chosen: per-sample noise sigma = density * sqrt(factor * bandwidth).  The
    # equivalent noise bandwidth of a first-order low-pass is pi/2 times its
    # -3 dB frequency; the MPU-6050's DLPF is of higher order (ENBW between 1
    # and pi/2 times), so pi/2 is the conservative bound.  The filter's
    # response (dlpf_* below, about 5 ms) is far shorter than the 20 ms sample
    # period, so the noise samples are taken as uncorrelated (white at 50 Hz).
    noise_bandwidth_factor: 1.5707963267948966
    accel_bias_sigma: 0.3            # m/s^2, per-run bias (data sheet zero-g offset +-50 mg after trim)
    gyro_bias_sigma: 0.035           # rad/s, per-run bias (+-20 deg/s initial, trimmed)
    # Digital low-pass filter (tvc_sim/imu_filter.py): the thesis's "50 Hz"
    # (sec. 5.3) is the register map's DLPF_CFG = 3, the setting nearest 50 Hz
    # (MPU-6000/6050 register map rev. 4.2, register 26): bandwidth and delay.
    dlpf_accel_bandwidth: 44.0       # Hz
    dlpf_accel_delay: 4.9e-3         # s
    dlpf_gyro_bandwidth: 42.0        # Hz
    dlpf_gyro_delay: 4.8e-3          # s
    # chosen: the DAQ reads the IMU registers, which hold the latest of the
    # filter's 1 kHz outputs, so a reading is on average half an internal
    # period older than the frame's sample instant (PROTOCOL.md t_us).
    sample_lead: 0.5e-3              # s
    # the rig's constant IMU biases (lower x y z, upper x y z) in S, on top of the
    # per-run draws above: zero for the nominal model; `tvc_bringup identify`
    # writes them into an overlay (an accelerometer's mounting tilt is part of them)
    accel_bias: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]     # m/s^2
    gyro_bias: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]      # rad/s
  encoder:                           # gimbal crosshead, Cytron B-106-23983
    ppr: 500
    quadrature: 4                    # counts per pulse period
    count_bits: 32                   # DAQ counter width (int32, app. C / CONTRACTS.md)
    # encoder reading minus the true (alpha, beta): zero for the nominal model
    # (the counters zeroed at the vertical); `tvc_bringup identify` fits it
    zero_offset: [0.0, 0.0]          # rad
  pressure:                          # Sensata 100CP2-74, 62.5 psi/V
    range: 1.7236893e+6               # Pa, 250 psi full scale
    volts_at_zero: 0.5               # V
    volts_per_pascal: 2.3206e-6      # V/Pa: 1/62.5 V/psi
    adc_bits: 10
    adc_reference: 5.0               # V
  load_cell:                         # pancake load cell, 24-bit ADC (sec. 5.3)
    range: 2500.0                    # N, design load
    adc_bits: 24
    noise: 0.5                       # N rms
