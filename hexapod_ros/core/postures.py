"""Body posture presets: the original code's ten keys plus the default, in REP 103 axes.

A :class:`Posture` is the commanded pose of ``base_link`` over the ground frame O: offset
``(x, y, z)`` [m] (``z`` is the body height above the ground, the paper's p_z) and attitude
``(roll, pitch, yaw)`` [deg], ``R = Rx(roll) Ry(pitch) Rz(yaw)`` with REP 103 signs (positive
roll lifts the left side, positive pitch lowers the nose, positive yaw turns left).

The values are the original code's.  Its IK frame had x lateral and y forward, so its "x/y"
and "roll/pitch" names are swapped relative to REP 103; the presets below are renamed so that
each does what its name says in a REP 103 body frame: ``shift_forward`` moves the body +x
0.05 m, ``shift_left`` +y 0.03 m, ``pitch_down`` lowers the nose 10 deg (the paper's
"Pitch -10 deg" walk), ``roll_left`` lowers the left side 10 deg.

Pure Python + numpy; no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros.core.kinematics import DEFAULT_BODY_HEIGHT, IKResult, Kinematics

__all__ = ['PRESETS', 'Posture', 'posture_reachable']


@dataclass(frozen=True)
class Posture:
    """A commanded body pose over the ground frame O.

    Attributes:
        x, y, z: offset of ``base_link`` in O [m] (x forward, y left, z up; z = body height).
        roll, pitch, yaw: attitude [deg], paper's ``Rx Ry Rz`` order, REP 103 signs.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = DEFAULT_BODY_HEIGHT
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def to_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(xyz (3,) [m], rpy (3,) [rad])``, the arguments of ``Kinematics.solve``."""
        xyz = np.array([self.x, self.y, self.z], dtype=float)
        rpy = np.radians(np.array([self.roll, self.pitch, self.yaw], dtype=float))
        return xyz, rpy


_DEFAULT = Posture()

#: The presets by name (the ``posture`` parameter of the teleop node).
PRESETS: dict[str, Posture] = {
    'default': _DEFAULT,
    'shift_forward': replace(_DEFAULT, x=0.05),
    'shift_backward': replace(_DEFAULT, x=-0.05),
    'shift_left': replace(_DEFAULT, y=0.03),
    'shift_right': replace(_DEFAULT, y=-0.03),
    'pitch_up': replace(_DEFAULT, pitch=-10.0),
    'pitch_down': replace(_DEFAULT, pitch=10.0),
    'roll_left': replace(_DEFAULT, roll=-10.0),
    'roll_right': replace(_DEFAULT, roll=10.0),
    'low': replace(_DEFAULT, z=0.09),
    'high': replace(_DEFAULT, z=0.15),
}


def posture_reachable(
    kin: Kinematics, posture_xyz: ArrayLike, rpy_rad: ArrayLike, feet_ground: ArrayLike
) -> IKResult:
    """Solve the legs for a body pose over fixed feet; check ``.all_ok`` / ``.describe()``.

    :param kin: the robot's kinematics.
    :param posture_xyz: (..., 3) body offset in the ground frame O [m].
    :param rpy_rad: (..., 3) body attitude (roll, pitch, yaw) [rad].
    :param feet_ground: (..., 6, 3) feet in O [m], e.g. ``kin.neutral_feet(0.18)``.
    """
    return kin.solve(feet_ground, posture_xyz, rpy_rad)
