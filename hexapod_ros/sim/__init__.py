"""MuJoCo model building and stepping, usable without ROS."""
