"""QoS profiles shared by the nodes."""

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: Latched state (last value kept for late joiners): posture, gait pattern, limits, URDF.
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
#: Streams of commands and states: keep only the newest few.
STREAM = 10
