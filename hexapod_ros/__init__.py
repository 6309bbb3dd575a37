"""hexapod_ros: a six-legged robot that walks, on ROS 2 Jazzy and MuJoCo."""

__version__ = '0.1.0'
