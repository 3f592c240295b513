"""MCAP recording and replay in rosbag2's format, reports and replay evaluation for the TVC platform."""
