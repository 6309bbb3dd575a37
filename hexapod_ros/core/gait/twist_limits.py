"""What the body twist may be: the stride clamp, the acceleration limits and the stride governor.

The commanded twist ``(vx, vy, wz)`` [m/s, m/s, rad/s, body frame] passes three limits before
the feet follow it:

1. **Stride clamp** (:func:`stride_scale`): the command is scaled as a whole so that every
   foot's stride ``|v + w x n_k| duty cycle_time`` (``n_k`` its neutral point in O) fits within
   the step length.  Fastest straight speed: ``step_length / (duty cycle_time)``
   (:func:`max_twist`).
2. **Stride governor** (:func:`governor`): the clamped target is scaled down (never up) while
   some stance foot would otherwise trail more than ``(1/2 + GOVERNOR_MARGIN) step_length``
   behind its neutral point before its next scheduled lift-off.  In steady walking this never
   binds; it slows the body after a gait switch, or when walking resumes while a stop is under
   way, until the lagging feet have stepped.
3. **Acceleration limits** (:func:`ramp`): the twist moves towards the target by at most
   ``max_accel dt`` (linear, as a vector) and ``max_ang_accel dt`` (angular) per tick, and lands
   exactly on it when within reach (so zero is reached exactly).

Along-track distances are measured along each foot's own velocity ``v + w x n_k``
(:func:`foot_velocity`), positive ahead of the neutral point.  Pure numpy; vectorised over the
six legs.
"""

from __future__ import annotations

import math

import numpy as np

#: Extra room behind the neutral point, as a fraction of the step length, that the stride
#: governor allows a stance foot before it lifts (steady walking needs none).
GOVERNOR_MARGIN = 0.25

#: A foot slower than this counts as not moving [m/s].
_MOVING_SPEED = 1e-9


def foot_velocity(twist: np.ndarray, neutral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(sx, sy)``: the body velocity ``v + w x n_k`` at each neutral point, ``(6,)`` each
    [m/s] (a planted foot moves in O by the opposite)."""
    vx, vy, wz = twist
    return vx - wz * neutral[:, 1], vy + wz * neutral[:, 0]


def max_twist(
    step_length: float, duty: float, cycle_time: float, r_max: float
) -> tuple[float, float, float]:
    """Fastest pure forward, pure sideways and pure turning twist of a pattern.

    Forward and sideways: ``step_length / (duty * cycle_time)`` [m/s] (tripod defaults:
    0.16 m/s, two step lengths per 1 s cycle); turning: the same divided by ``r_max``, the
    largest distance of a neutral foot from the body's z axis [rad/s].
    """
    t_stance = duty * cycle_time
    v = step_length / t_stance
    return (v, v, v / r_max if r_max > 0.0 else math.inf)


def stride_scale(
    twist: np.ndarray, neutral: np.ndarray, duty: float, cycle_time: float, step_length: float
) -> float:
    """Factor (<= 1) that makes every foot's stride ``|v + w x n_k| duty cycle_time`` fit
    within ``step_length`` [m]."""
    vx, vy, wz = twist
    n = neutral
    sx = vx - wz * n[:, 1]
    sy = vy + wz * n[:, 0]
    stride = float(np.hypot(sx, sy).max()) * duty * cycle_time
    if stride <= step_length:
        return 1.0
    return step_length / stride


def twist_fits(
    twist: np.ndarray, neutral: np.ndarray, duty: float, cycle_time: float, step_length: float
) -> bool:
    """True when ``twist`` needs no stride clamp under a pattern of stance fraction ``duty``."""
    return stride_scale(twist, neutral, duty, cycle_time, step_length) >= 1.0 - 1e-9


def along_track(
    feet: np.ndarray,
    neutral: np.ndarray,
    sx: np.ndarray,
    sy: np.ndarray,
    moving: np.ndarray,
    speed: np.ndarray | None = None,
) -> np.ndarray:
    """``(...)`` how far each foot is ahead of its neutral point along its velocity
    ``(sx, sy)`` [m] (0 where not ``moving``); ``speed``: ``np.hypot(sx, sy)`` if known."""
    off = feet - neutral
    if speed is None:
        speed = np.hypot(sx, sy)
    return (off[:, 0] * sx + off[:, 1] * sy) / np.where(moving, speed, 1.0)


def trailing(
    twist: np.ndarray,
    feet: np.ndarray,
    neutral: np.ndarray,
    in_swing: np.ndarray,
    wait: np.ndarray,
) -> np.ndarray:
    """How far behind its neutral point each stance foot will be at its next lift-off if the
    body keeps ``twist`` [m] (negative: still ahead); ``-inf`` for legs that swing or do not
    move.

    :param wait: ``(..., 6)`` time until each leg's next lift-off [s].
    :returns: array of the shape of ``wait``.
    """
    sx, sy = foot_velocity(twist, neutral)
    speed = np.hypot(sx, sy)
    moving = (speed > _MOVING_SPEED) & ~in_swing
    pos = along_track(feet, neutral, sx, sy, moving, speed)
    return np.where(moving, speed * wait - pos, -np.inf)


def governor(
    target: np.ndarray,
    feet: np.ndarray,
    neutral: np.ndarray,
    in_swing: np.ndarray,
    wait: np.ndarray,
    step_length: float,
    velocity: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> float:
    """Factor in ``[0, 1]`` for the target twist so that no stance foot trails more than
    ``(1/2 + GOVERNOR_MARGIN) step_length`` behind its neutral point before its scheduled
    lift-off (binding only after a start, a stop that is cut short or a gait switch).

    :param target: ``(3,)`` clamped target twist [m/s, m/s, rad/s].
    :param feet, neutral: ``(6, 3)`` current feet and neutral points in O [m].
    :param in_swing: ``(6,)`` bool, legs in the air (not limited).
    :param wait: ``(6,)`` time until each leg's next lift-off [s].
    :param step_length: [m].
    :param velocity: ``(sx, sy, speed)``, :func:`foot_velocity` of ``target`` and ``neutral``
        and its ``np.hypot``, if the caller has them (they change only with the target).
    """
    if not np.count_nonzero(target):
        return 1.0
    if velocity is None:
        sx, sy = foot_velocity(target, neutral)
        velocity = (sx, sy, np.hypot(sx, sy))
    sx, sy, speed = velocity
    moving = (speed > _MOVING_SPEED) & ~in_swing
    if not np.count_nonzero(moving):
        return 1.0
    pos = along_track(feet, neutral, sx, sy, moving, speed)
    room = pos + (0.5 + GOVERNOR_MARGIN) * step_length
    need = speed * wait
    due = need > 0.0
    bound = np.where(moving & due, room / np.where(due, need, 1.0), np.inf)
    return min(max(float(bound.min()), 0.0), 1.0)


def ramp(twist: np.ndarray, target: np.ndarray, max_dv: float, max_dw: float) -> np.ndarray:
    """The twist one tick later: ``twist`` moved towards ``target`` by at most ``max_dv``
    [m/s] (linear part, as a vector) and ``max_dw`` [rad/s] (angular part); exactly ``target``
    when within reach.

    :param twist, target: ``(3,)`` [m/s, m/s, rad/s].
    :returns: a new ``(3,)`` array.
    """
    if max_dv >= 0.0 and max_dw >= 0.0 and not np.count_nonzero(twist != target):
        return target.copy()  # steady: what the steps below return then
    dv = target[:2] - twist[:2]
    norm = float(np.hypot(dv[0], dv[1]))
    if norm > max_dv:
        dv = dv * (max_dv / norm)
    dw = min(max(float(target[2] - twist[2]), -max_dw), max_dw)
    new = np.array([twist[0] + dv[0], twist[1] + dv[1], twist[2] + dw])
    # Land exactly on the target when within the limit (so zero is reached exactly).
    return np.where(np.abs(new - target) < 1e-15, target, new)
