"""Shared test set-up: DDS stays on loopback, with a domain id of this run's own."""

from hexapod_ros.ros_env import localhost_only

# Before anything imports rclpy, and inherited by every subprocess the tests start.
localhost_only()
