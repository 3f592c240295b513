"""pytest fixtures for node-level tests: an isolated rclpy context and DDS domain per test, spin-until helpers."""
