"""The pure core: robot geometry, kinematics, trajectories, gaits and PID (numpy only, no ROS)."""
