"""``joint_publisher``: each of the 18 joint angles on its own command topic.

Subscribes ``/hexapod/joint_targets`` (sensor_msgs/JointState from the IK node) and publishes
every angle [rad] as std_msgs/Float64 on ``/hexapod/joint{k}_{j}_position_controller/command``,
the topics the paper's Gazebo controllers (and the MuJoCo sim node here) listen to.

Safe start-up: the first ``ramp_time`` seconds blend from where the joints are (measured on
``/joint_states``; zero if nothing is measured within ``state_wait``) to the live targets with
a smoothstep, so the robot never jumps to its first pose (the original ramped from zero over
50 frames at 50 Hz). The same ramp starts from the last command whenever the targets jump by more
than ``jump_threshold`` (a restarted gait or IK node begins from its own start pose).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from hexapod_ros import names
from hexapod_ros.core.robot_model import default_geometry
from hexapod_ros.nodes.params import ParameterGuard, ParamSpec, Value, declare
from hexapod_ros.nodes.qos import STREAM
from hexapod_ros.nodes.runner import run

RANGE_SLACK = 0.05  # [rad] the IK never leaves the joint ranges; more than this is malformed

SPECS = (
    ParamSpec('ramp_time', 1.0, 'start-up blend from the measured pose to the targets', 's',
              0.0, 30.0),
    ParamSpec('jump_threshold', 0.15, 'a target this far from the last command (any joint) is '
              'not followed at once but ramped to over ramp_time, e.g. after a node restarted',
              'rad', 0.01, 10.0),
    ParamSpec('state_wait', 2.0, 'how long to wait for /joint_states before ramping from zero',
              's', 0.0, 60.0),
)


def smoothstep(x: float) -> float:
    """0 at x <= 0, 1 at x >= 1, 3x^2 - 2x^3 between (zero slope at both ends)."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def reorder(msg: JointState, order: tuple[str, ...]) -> np.ndarray | None:
    """Positions of ``msg`` in ``order`` (None if a name is missing or lengths disagree)."""
    if len(msg.name) != len(msg.position):
        return None
    index = {n: i for i, n in enumerate(msg.name)}
    try:
        return np.array([msg.position[index[n]] for n in order], float)
    except KeyError:
        return None


class JointPublisherNode(Node):
    """Fans the 18 joint targets out to 18 Float64 topics (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(names.JOINT_PUBLISHER_NODE, **kwargs)
        self._values = declare(self, SPECS)
        geometry = default_geometry()
        self._lower, self._upper = geometry.lower.reshape(-1), geometry.upper.reshape(-1)
        self._pubs = [self.create_publisher(Float64, t, STREAM) for t in names.COMMAND_TOPICS]
        self._measured: np.ndarray | None = None
        self._ramp_from: np.ndarray | None = None
        self._ramp_start = None
        self._first_target_time = None
        self._last_command: np.ndarray | None = None
        self.jumps = 0
        self.bad_messages = 0
        self.published = 0
        self.create_subscription(JointState, names.JOINT_TARGETS_TOPIC, self._on_targets, STREAM)
        self._state_sub = self.create_subscription(
            JointState, names.JOINT_STATES_TOPIC, self._on_state, STREAM)
        self._guard = ParameterGuard(self, SPECS, self._apply)

    def _drop(self, why: str) -> None:
        self.bad_messages += 1
        self.get_logger().warning(
            f'dropped joint targets {why} ({self.bad_messages} bad messages so far)',
            throttle_duration_sec=2.0)

    def _apply(self, changed: Mapping[str, Value]) -> None:
        self._values.update(changed)

    @property
    def ramping(self) -> bool:
        return self._ramp_start is None or self._ramp_from is not None

    def _on_state(self, msg: JointState) -> None:
        q = reorder(msg, names.JOINT_NAMES)
        if q is not None and np.all(np.isfinite(q)):
            self._measured = q

    def _on_targets(self, msg: JointState) -> None:
        target = reorder(msg, names.JOINT_NAMES)
        if target is None or not np.all(np.isfinite(target)):
            self._drop('that are incomplete or not finite')
            return
        if np.any((target < self._lower - RANGE_SLACK) | (target > self._upper + RANGE_SLACK)):
            self._drop(f'outside the joint ranges (allowed: the URDF limits + {RANGE_SLACK} rad)')
            return
        now = self.get_clock().now()
        if self._ramp_start is None:
            if self._first_target_time is None:
                self._first_target_time = now
            waited = (now - self._first_target_time).nanoseconds * 1e-9
            if self._measured is None and waited < float(self._values['state_wait']):
                return  # wait for the measured pose to ramp from
            self._ramp_from = (self._measured if self._measured is not None
                               else np.zeros(names.NUM_JOINTS))
            self._ramp_start = now
            self.get_logger().info(
                f'ramping to the targets over {float(self._values["ramp_time"]):g} s from the '
                + ('measured pose' if self._measured is not None else 'zero pose'))
        elif (self._ramp_from is None and self._last_command is not None and np.max(
                np.abs(target - self._last_command)) > float(self._values['jump_threshold'])):
            self.jumps += 1
            self.get_logger().warning(
                f'targets jumped by {np.max(np.abs(target - self._last_command)):.2f} rad: '
                f'ramping over {float(self._values["ramp_time"]):g} s (jump #{self.jumps})')
            self._ramp_from = self._last_command
            self._ramp_start = now
        command = target
        if self._ramp_from is not None:
            ramp_time = float(self._values['ramp_time'])
            elapsed = (now - self._ramp_start).nanoseconds * 1e-9
            s = 1.0 if ramp_time <= 0 else smoothstep(elapsed / ramp_time)
            command = self._ramp_from + s * (target - self._ramp_from)
            if s >= 1.0:
                self._ramp_from = None
                if self._state_sub is not None:
                    self.destroy_subscription(self._state_sub)
                    self._state_sub = None
        self._last_command = command
        for pub, value in zip(self._pubs, command.tolist(), strict=True):
            pub.publish(Float64(data=value))
        self.published += 1


def main(args=None) -> None:
    run(JointPublisherNode, args)


if __name__ == '__main__':
    main()
