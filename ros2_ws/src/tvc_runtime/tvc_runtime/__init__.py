"""What every TVC node executable shares: start, spin and shut down one rclpy node."""
