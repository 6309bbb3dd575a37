"""Talking to the ROS 2 tool ecosystem: rosbag2 bags, Foxglove, TF and RViz.

Pure Python (no rclpy) helpers that the recorder and Foxglove nodes wrap:

- :mod:`.bag`: write a rosbag2 bag directory in MCAP storage (``metadata.yaml`` + ``.mcap``)
  from serialized (CDR) messages, with the message definitions embedded (the ``rosbags``
  library does the file formats).
- :mod:`.link_frames`: the transform of every URDF joint from the joint angles, vectorised,
  read from the expanded xacro (the one source of the robot's numbers).
- :mod:`.foxglove_scene`: Foxglove messages (frame transforms, the robot's links as scene
  primitives, contact-force arrows, the body path) from those arrays.
- :mod:`.foxglove_client`: the viewer's side (connect, subscribe every channel, decode with the
  advertised schemas), for the tests and scripts; needs the test extras.
- :mod:`.tf`: the ``odom`` -> ``base_link`` TF message, where ``tf2_msgs`` is installed.
"""
