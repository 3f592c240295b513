# Simulator ground truth (topic: sim/ground_truth), stamped with the sim clock.
std_msgs/Header header
tvc_interfaces/Attitude attitude   # exact attitude, source = SOURCE_GROUND_TRUTH
geometry_msgs/Vector3 rotation_vector   # rad, theta * p for the homokinetic joint; (alpha, beta, 0) gimbaled
geometry_msgs/Point table_centre        # m, table centre C in frame F
float64[2] actuator_length     # m, |C2i C3i|
float64[2] actuator_velocity   # m/s
float64[2] actuator_force      # N, along C2i -> C3i, net of friction
float64[2] friction_force      # N
float64[2] spool_angle         # rad, theta_V
float64[2] pressure_a          # Pa gauge
float64[2] pressure_b          # Pa gauge
bool[2] at_end_stop            # actuator at a stroke limit
float64 base_moment_z          # N m, moment of the base on the table about z (fig. 6.28)
float64 kinetic_energy         # J
float64 potential_energy       # J, gravity, zero at O
