"""The ROS 2 nodes: thin layers that convert messages to arrays and call the core."""
