"""The body's exact planar motion under a constant twist, and what it does to planted feet.

Frames and motion
-----------------
Foot targets are in the ground frame O, which moves with the body (``base_link``'s nominal pose
over the floor, see ``docs/design.md``).  The body twist ``(vx, vy, wz)`` is given in the body
frame [m/s, m/s, rad/s].  A stance foot is fixed in the world, so in O it moves by the inverse
of the body motion; over a tick of length ``dt`` the body motion is the exact SE(2) motion of
the (constant) twist, so stance feet follow exact straight lines for straight walking and exact
arcs for turning.

Only x and y change: the body moves in the ground plane, and a planted foot keeps its height.
Pure numpy; vectorised over the six legs (one time per leg).
"""

from __future__ import annotations

import numpy as np


def se2_motion(twist: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body motion of a constant body twist over times ``t`` (per leg), exact (SE(2) exp).

    :param twist: ``(3,)`` body twist ``(vx, vy, wz)`` [m/s, m/s, rad/s], body frame.
    :param t: times [s], any shape (``(6,)``: one per leg).
    :returns: ``(cos theta, sin theta, d)``: rotation angle ``theta = wz t`` [rad] and the
        displacement ``d`` ``(..., 2)`` [m] of the body, both in the body frame at the start.
    """
    vx, vy, wz = twist
    t = np.asarray(t, dtype=float)
    if wz == 0.0:  # pure translation
        return np.ones(t.shape), np.zeros(t.shape), np.multiply.outer(t, twist[:2])
    d = np.empty((*t.shape, 2))
    theta = wz * t
    half = theta / 2.0
    sinc_half = _sinc(half / np.pi)  # sin(theta/2) / (theta/2), exact at 0
    a = _sinc(theta / np.pi)  # sin(theta) / theta
    b = half * sinc_half * sinc_half  # (1 - cos theta) / theta
    d[..., 0] = t * (a * vx - b * vy)
    d[..., 1] = t * (b * vx + a * vy)
    return np.cos(theta), np.sin(theta), d


_EPS = np.finfo(float).eps


def _sinc(x: np.ndarray) -> np.ndarray:
    """``np.sinc`` of a float array, the same operations without its overhead."""
    y = np.pi * x
    y = np.where(y, y, _EPS)
    return np.sin(y) / y


def planted_after(points: np.ndarray, twist: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Where world-fixed (planted) points are in O after the body moved with ``twist`` for
    ``t``: the inverse body motion, ``R(theta)^T (p - d)``.

    :param points: ``(6, 3)`` points in O now [m].
    :param twist: ``(3,)`` body twist [m/s, m/s, rad/s].
    :param t: ``(6,)`` time per point [s] (0: the point does not move).
    :returns: ``(6, 3)`` the points in O after their time; z unchanged.
    """
    c, s, d = se2_motion(twist, t)
    out = points.copy()
    x = points[:, 0] - d[:, 0]
    y = points[:, 1] - d[:, 1]
    out[:, 0] = c * x + s * y
    out[:, 1] = -s * x + c * y
    return out


def planted_before(points: np.ndarray, twist: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Where a planted point must be in O now so that the body's motion with ``twist`` brings it
    to ``points`` after ``t``: the inverse of :func:`planted_after`, ``R(theta) p + d``.

    A swing's touchdown point is ``planted_before(neutral, twist, half_stance_time)``: the
    stance then passes its neutral point half-way through.

    :param points: ``(6, 3)`` points in O after the time [m].
    :param twist: ``(3,)`` body twist [m/s, m/s, rad/s].
    :param t: ``(6,)`` time per point [s].
    :returns: ``(6, 3)`` the points in O now; z unchanged.
    """
    c, s, d = se2_motion(twist, t)
    out = points.copy()
    out[:, 0] = c * points[:, 0] - s * points[:, 1] + d[:, 0]
    out[:, 1] = s * points[:, 0] + c * points[:, 1] + d[:, 1]
    return out
