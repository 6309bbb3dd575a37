"""``teleop``: the user's commands as parameters, turned into commands for the gait and IK nodes.

The paper's ``move_teleop`` / ``body_teleop`` wrote global parameters that the joint publisher
polled; here the user's choices are this node's parameters (``ros2 param set /teleop ...``),
validated when set, and published as messages:

- ``motion`` -> ``/hexapod/cmd_vel`` (geometry_msgs/Twist), streamed at ``rate`` while not idle
  and one zero twist when it becomes idle, so other tools can drive the same topic when the
  teleop is idle;
- ``gait`` -> ``/hexapod/gait_pattern`` (std_msgs/String, latched);
- ``posture`` and ``body_*`` -> ``/hexapod/body_pose_cmd`` (geometry_msgs/PoseStamped, latched):
  the pose of ``base_link`` in the ground frame, attitude in the paper's convention
  R = Rx(roll) Ry(pitch) Rz(yaw) (REP 103 signs).

A posture whose neutral stance the legs cannot reach is refused, naming the legs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from geometry_msgs.msg import PoseStamped, Twist
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from hexapod_ros import names
from hexapod_ros.core import postures
from hexapod_ros.core.geometry import quat_from_rpy
from hexapod_ros.core.kinematics import (
    DEFAULT_BODY_HEIGHT,
    DEFAULT_STANCE_RADIUS,
    Kinematics,
)
from hexapod_ros.core.robot_model import default_geometry
from hexapod_ros.nodes.params import ParameterGuard, ParamSpec, Value, declare
from hexapod_ros.nodes.qos import LATCHED, STREAM
from hexapod_ros.nodes.runner import run

#: motion -> unit twist direction (vx, vy, wz), scaled by the gait's fastest twist.
MOTIONS: dict[str, tuple[float, float, float]] = {
    'idle': (0.0, 0.0, 0.0),
    'forward': (1.0, 0.0, 0.0),
    'backward': (-1.0, 0.0, 0.0),
    'left': (0.0, 1.0, 0.0),
    'right': (0.0, -1.0, 0.0),
    'turn_left': (0.0, 0.0, 1.0),
    'turn_right': (0.0, 0.0, -1.0),
}
GAITS = ('tripod', 'ripple', 'wave')
POSE_PARAMS = ('body_x', 'body_y', 'body_z', 'body_roll', 'body_pitch', 'body_yaw')

SPECS = (
    ParamSpec('motion', 'idle', "what the robot does: the paper's w / i / s and more",
              choices=tuple(MOTIONS)),
    ParamSpec('gait', 'tripod', 'gait pattern', choices=GAITS),
    ParamSpec('posture', 'default', 'posture preset; setting it sets body_x .. body_yaw',
              choices=tuple(postures.PRESETS)),
    ParamSpec('body_x', 0.0, 'body offset forward', 'm', -0.08, 0.08),
    ParamSpec('body_y', 0.0, 'body offset to the left', 'm', -0.08, 0.08),
    ParamSpec('body_z', DEFAULT_BODY_HEIGHT, 'height of base_link above the ground', 'm',
              0.04, 0.22),
    ParamSpec('body_roll', 0.0, 'body roll, positive lifts the left side', 'deg', -30.0, 30.0),
    ParamSpec('body_pitch', 0.0, 'body pitch, positive lowers the nose', 'deg', -30.0, 30.0),
    ParamSpec('body_yaw', 0.0, 'body yaw, positive turns left', 'deg', -30.0, 30.0),
    ParamSpec('stand', True, 'true: stand on the legs; false: sit down (the body is lowered to '
              'sit_height and stays there); change it only while motion is idle'),
    ParamSpec('sit_height', 0.045, 'base_link height above the ground when sitting', 'm',
              0.03, 0.1),
    ParamSpec('speed', 1.0, "fraction of the gait's fastest twist that motion commands", '',
              0.0, 1.0),
    ParamSpec('rate', 10.0, 'cmd_vel stream rate while moving', 'Hz', 1.0, 100.0),
    ParamSpec('stance_radius', DEFAULT_STANCE_RADIUS,
              'neutral foot distance from the coxa axis (for reachability checks)', 'm',
              0.05, 0.5, read_only=True),
)


class TeleopNode(Node):
    """Owns the user's commands (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(names.TELEOP_NODE, **kwargs)
        self._values = declare(self, SPECS)
        self._kin = Kinematics(default_geometry())
        self._neutral = self._kin.neutral_feet(float(self._values['stance_radius']))
        self._max_twist = np.zeros(3)
        self._pose_pub = self.create_publisher(PoseStamped, names.BODY_POSE_TOPIC, LATCHED)
        self._gait_pub = self.create_publisher(String, names.GAIT_PATTERN_TOPIC, LATCHED)
        self._cmd_pub = self.create_publisher(Twist, names.CMD_VEL_TOPIC, STREAM)
        self.create_subscription(Twist, names.MAX_VELOCITY_TOPIC, self._on_max_twist, LATCHED)
        preset = str(self._values['posture'])
        if preset != 'default' and all(
                self._values[n] == s.default for n in POSE_PARAMS for s in SPECS if s.name == n):
            self._values.update(self._preset_values(preset))
        reason = self._reachability(self._values)
        if reason:
            raise ValueError(f'start-up posture refused: {reason}')
        self._guard = ParameterGuard(self, SPECS, self._apply, self._cross_check)
        self._timer = self.create_timer(1.0 / float(self._values['rate']), self._tick)
        self._publish_pose()
        self._publish_gait()
        self.get_logger().info(
            f'motion={self._values["motion"]} gait={self._values["gait"]} '
            f'posture={self._values["posture"]}')

    # -- validation -------------------------------------------------------------------------
    @staticmethod
    def _preset_values(name: str) -> dict[str, float]:
        p = postures.PRESETS[name]
        return dict(zip(POSE_PARAMS, (p.x, p.y, p.z, p.roll, p.pitch, p.yaw), strict=True))

    def _pose_arrays(self, v: Mapping[str, Value]) -> tuple[np.ndarray, np.ndarray]:
        """The body pose to command: the user's posture, or the sit pose while not standing."""
        if not v['stand']:
            return np.array([0.0, 0.0, float(v['sit_height'])]), np.zeros(3)
        xyz = np.array([v['body_x'], v['body_y'], v['body_z']], float)
        rpy = np.radians([v['body_roll'], v['body_pitch'], v['body_yaw']])
        return xyz, rpy

    def _reachability(self, v: Mapping[str, Value]) -> str | None:
        xyz, rpy = self._pose_arrays(v)
        result = self._kin.solve(self._neutral, xyz, rpy)
        if result.all_ok:
            return None
        return ('posture not reachable from the neutral stance: ' + '; '.join(result.describe())
                + '; allowed: a body pose for which every foot stays within reach')

    def _cross_check(self, proposed: dict[str, Value], changing: set[str]) -> str | None:
        if 'stand' in changing and proposed['stand'] != self._values['stand'] and (
                self._values['motion'] != 'idle' or proposed['motion'] != 'idle'):
            return 'stand can change only while motion is idle: set motion idle first'
        if not proposed['stand'] and proposed['motion'] != 'idle':
            return ('the robot is sitting: motion must stay idle; set stand true to stand up '
                    'first')
        if 'sit_height' in changing:
            reason = self._reachability({**proposed, 'stand': False})
            if reason:
                return reason
        if 'posture' in changing:
            proposed.update(self._preset_values(str(proposed['posture'])))
        if 'posture' in changing or changing & set(POSE_PARAMS):
            # Against the standing pose also while sitting: standing up must reach it.
            return self._reachability({**proposed, 'stand': True})
        return None

    # -- applying ---------------------------------------------------------------------------
    def _apply(self, changed: Mapping[str, Value]) -> None:
        self._values.update(changed)
        if 'posture' in changed:
            preset = self._preset_values(str(changed['posture']))
            # Mirror the preset into the body_* parameters so `ros2 param get` tells the truth.
            # Atomically: one by one, a mix of old and new values may be unreachable and refused.
            self._values.update(preset)
            self.set_parameters_atomically([
                Parameter(n, Parameter.Type.DOUBLE, float(val)) for n, val in preset.items()
            ])
        if any(n in changed for n in (*POSE_PARAMS, 'posture', 'stand', 'sit_height')):
            self._publish_pose()
        if 'gait' in changed:
            self._publish_gait()
        if 'rate' in changed:
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / float(self._values['rate']), self._tick)
        if 'motion' in changed or 'speed' in changed:
            self._tick(force=True)

    def _publish_pose(self) -> None:
        xyz, rpy = self._pose_arrays(self._values)
        msg = PoseStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = names.GROUND_FRAME
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(a) for a in xyz)
        q = quat_from_rpy(*rpy)
        (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
         msg.pose.orientation.w) = (float(a) for a in q)
        self._pose_pub.publish(msg)

    def _publish_gait(self) -> None:
        self._gait_pub.publish(String(data=str(self._values['gait'])))

    def _on_max_twist(self, msg: Twist) -> None:
        twist = np.array([msg.linear.x, msg.linear.y, msg.angular.z], float)
        if not np.all(np.isfinite(twist)) or np.any(twist < 0):
            self.get_logger().warning(f'ignoring bad max twist {twist}')
            return
        self._max_twist = twist
        self._tick(force=True)

    def twist_command(self) -> np.ndarray:
        """(vx [m/s], vy [m/s], wz [rad/s]) for the current motion and speed."""
        direction = np.array(MOTIONS[str(self._values['motion'])])
        return direction * self._max_twist * float(self._values['speed'])

    def _tick(self, force: bool = False) -> None:
        moving = self._values['motion'] != 'idle'
        if not (moving or force):
            return
        if moving and not np.any(self._max_twist > 0) and not force:
            self.get_logger().warning(
                f'waiting for {names.MAX_VELOCITY_TOPIC} from the gait node',
                throttle_duration_sec=5.0)
        vx, vy, wz = (float(a) for a in self.twist_command())
        msg = Twist()
        msg.linear.x, msg.linear.y, msg.angular.z = vx, vy, wz
        if all(math.isfinite(a) for a in (vx, vy, wz)):
            self._cmd_pub.publish(msg)


def main(args=None) -> None:
    run(TeleopNode, args)


if __name__ == '__main__':
    main()
