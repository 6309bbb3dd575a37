"""Blending the body pose toward its command: a posture change moves the body, never jumps it.

A body pose here is the 6-vector ``(x, y, z [m], roll, pitch, yaw [rad])`` of ``base_link`` in
the ground frame O (attitude R = Rx(roll) Ry(pitch) Rz(yaw), REP 103 signs), as the IK solves
for it. When the command changes, all six coordinates move together along the straight line to
it, as fast as the slower of two limits allows: ``rate_linear`` [m/s] on the offset and
``rate_angular`` [rad/s] on the attitude, and arrive exactly. The feet stay where the gait puts
them, so planted feet stay planted while the body moves.

:class:`PoseBlend` keeps the blended pose between foot-target messages and steps it by the time
between their stamps (times are passed in: no clock is read here).

Pure numpy; no ROS.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros.core.kinematics import DEFAULT_BODY_HEIGHT

#: Default fastest body translation while a posture changes [m/s].
POSTURE_RATE_LINEAR = 0.05
#: Default fastest body rotation while a posture changes [deg/s] (a user setting, in degrees).
POSTURE_RATE_ANGULAR = 20.0
#: Longest time step blended at once [s]: a longer gap between stamps (a paused sim, a late
#: message) moves the body no further than this much time would.
MAX_STEP = 0.1
#: The standing pose (level body at the default height over the ground frame's origin).
STANDING_POSE = np.array([0.0, 0.0, DEFAULT_BODY_HEIGHT, 0.0, 0.0, 0.0])


def stamp_step(last: float | None, t: float) -> float:
    """The time step from the stamp ``last`` to the stamp ``t`` [s], clipped to 0 ..
    :data:`MAX_STEP`; 0 when there is no ``last`` (a first stamp). The IK's posture blend and
    its body levelling both take their steps so."""
    return 0.0 if last is None else min(max(t - last, 0.0), MAX_STEP)


def blend_pose(current: ArrayLike, target: ArrayLike, dt: float, rate_linear: float,
               rate_angular: float) -> np.ndarray:
    """Move a pose (x, y, z [m], roll, pitch, yaw [rad]) toward ``target`` for ``dt`` seconds.

    All six coordinates move together along the straight line to the target, as fast as the
    slower of the two rate limits allows [m/s, rad/s], and arrive exactly.
    """
    current = np.asarray(current, float)
    target = np.asarray(target, float)
    delta = target - current
    need = max(np.linalg.norm(delta[:3]) / rate_linear, np.linalg.norm(delta[3:]) / rate_angular)
    if need <= dt or need == 0.0:
        return target.copy()
    return current + delta * (dt / need)


class PoseBlend:
    """The blended body pose: follows the commanded pose at limited rates.

    :param target: the first commanded pose (6,) [m, rad]; default :data:`STANDING_POSE`.
    """

    def __init__(self, target: ArrayLike = STANDING_POSE) -> None:
        self.target = np.array(target, float)
        self._pose: np.ndarray | None = None
        self._last_t: float | None = None

    @property
    def pose(self) -> np.ndarray | None:
        """The blended pose (6,) [m, rad] last stepped to (None before the first step)."""
        return None if self._pose is None else self._pose.copy()

    def command(self, target: ArrayLike) -> None:
        """A new commanded pose (6,) [m, rad]; the blend moves toward it from where it is."""
        self.target = np.array(target, float)

    def step(self, t: float, rate_linear: float, rate_angular: float) -> np.ndarray:
        """The pose at time ``t`` [s] (the stamp of the foot targets it is for): the first step
        starts at the command; later ones move toward it by the time since the last step
        (clipped to 0 .. :data:`MAX_STEP`) at ``rate_linear`` [m/s] and ``rate_angular``
        [rad/s]. Returns a copy."""
        if self._pose is None or self._last_t is None:
            self._pose = self.target.copy()
            dt = 0.0
        else:
            dt = stamp_step(self._last_t, t)
        self._last_t = t
        if self._pose.tobytes() == self.target.tobytes():
            # Settled: blend_pose would return the target (no offset, no time needed).
            self._pose = self.target.copy()
        else:
            self._pose = blend_pose(self._pose, self.target, dt, rate_linear, rate_angular)
        return self._pose.copy()
