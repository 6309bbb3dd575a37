"""The one joint-limit policy: which joint position commands are taken, clipped, or dropped.

Every joint has its URDF range ``[lower, upper]`` [rad] (``RobotGeometry.lower`` / ``upper``,
the xacro's limits). A position command ``q`` for it is

- **dropped** (and counted by whoever received it) when it is not finite, or lies more than the
  slack outside the range: a sender that far out is confused (degrees sent as radians, a wrong
  joint order), and following it part of the way would be worse than holding the last command;
- **taken and clipped** to the range when it lies within the slack: a command that rounding or
  another IK puts just past a limit is driven to the limit, as ros_control's position
  controllers enforce the URDF limits.

:data:`COMMAND_SLACK` is the one tolerance. Where the policy is applied:

- ``joint_publisher`` (``/hexapod/joint_targets``, 18 angles at once): a message with any angle
  to drop is dropped whole (the 18 angles are one solution), the others are clipped;
- ``mujoco_sim`` (the 18 command topics, one joint each): per command, with the slack of its
  ``command_slack`` parameter (default :data:`COMMAND_SLACK`);
- :meth:`hexapod_ros.sim.simulation.Simulation.set_targets` (the core API, no messages): every
  finite target is clipped (the actuator's range); the message gates above drop what is far out.

The IK never leaves the ranges (``IKResult.angles`` are clipped to them), so the standard
pipeline neither drops nor clips anything.

Pure numpy; no ROS.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros.core.robot_model import RobotGeometry

#: How far outside its URDF range a joint command may lie and still be taken (clipped) [rad].
COMMAND_SLACK = 0.5


class JointLimits:
    """The joint ranges and the policy of this module's docstring.

    :param lower: (n,) or (6, 3) lower joint limits [rad].
    :param upper: same shape, upper limits [rad].
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        self.lower = np.asarray(lower, float).reshape(-1).copy()
        self.upper = np.asarray(upper, float).reshape(-1).copy()
        if self.lower.shape != self.upper.shape or np.any(self.lower > self.upper):
            raise ValueError('lower and upper must have one shape and lower <= upper')

    @classmethod
    def from_geometry(cls, geometry: RobotGeometry) -> JointLimits:
        """The 18 ranges of the robot, in ``names.JOINT_NAMES`` order."""
        return cls(geometry.lower, geometry.upper)

    def accepts(self, q: ArrayLike, slack: float = COMMAND_SLACK) -> np.ndarray:
        """(n,) bool: which commands ``q`` [rad] (n,) are taken (finite and within ``slack``
        [rad] of the range); the others are to be dropped."""
        q = np.asarray(q, float)
        finite = np.isfinite(q)
        if finite.all():  # nothing to compare with NaN: no warning to silence (errstate is dear)
            return (q >= self.lower - slack) & (q <= self.upper + slack)
        with np.errstate(invalid='ignore'):
            return finite & (q >= self.lower - slack) & (q <= self.upper + slack)

    def accepts_joint(self, i: int, value: float, slack: float = COMMAND_SLACK) -> bool:
        """Whether the command ``value`` [rad] for joint ``i`` is taken."""
        # math and Python floats (item): numpy's scalar calls cost more (18 commands a tick)
        return bool(math.isfinite(value)
                    and self.lower.item(i) - slack <= value <= self.upper.item(i) + slack)

    def clip(self, q: ArrayLike, out: np.ndarray | None = None) -> np.ndarray:
        """(n,) the commands ``q`` [rad] clipped to the ranges (into ``out`` if given)."""
        # np.minimum(np.maximum(...)): np.clip's values (NaN included) without its Python wrapper
        clipped = np.maximum(np.asarray(q, float), self.lower, out=out)
        return np.minimum(clipped, self.upper, out=clipped)

    def allowed(self, i: int, slack: float = COMMAND_SLACK) -> str:
        """What joint ``i`` takes, in words (for the reason a command was dropped)."""
        return (f'finite, within [{self.lower[i]:.2f}, {self.upper[i]:.2f}] rad '
                f'+ {slack:g} rad slack')
