"""Trajectory, inverse-kinematics actuator-length controller and PDHV stepper planner of the TVC platform."""
