"""ROS-free shared model of the TVC platform: parameters (one YAML), kinematics of the gimbaled and homokinetic joints, the PDHV stepper profile."""
