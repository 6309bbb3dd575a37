r"""Body levelling from the IMU, and the body height kept over the ground under it.

The IK's body pose (``base_link`` in the ground frame O, :mod:`hexapod_ros.core.kinematics`)
is the command from ``/teleop`` (offset, roll, pitch, yaw) plus what :class:`BodyLeveler` adds
when the IK node's ``level_body`` is on:

1. **Attitude: level with gravity**, with the commanded ``body_roll`` / ``body_pitch`` on top.
   The IMU gives the body's tilt from gravity (:func:`tilt_from_quat`: roll and pitch in the
   paper's convention R = Rx Ry Rz, heading removed); the error between the wanted tilt and
   the measured one drives a PI correction that the IK adds to the commanded roll and pitch,
   ``correction = level_kp * error + level_ki * (integral of error dt)`` (the integral clamped
   to what the legs can reach).  The integral takes what the ground estimates leave over:
   where the gait's ground estimates of each leg
   (:attr:`hexapod_ros.core.gait.GaitEngine.ground_height`) describe the terrain, the feet
   already carry the slope and it stays near zero; where they do not (no contact input, an
   estimate off, the legs' own sag), it takes the body level.  The proportional part turns
   the body against the rocking of each step at once, on sloped or uneven ground only: on
   level ground (the estimates' plane within 1 deg, the estimates within 5 mm of each other)
   the tilt is the compliant legs' own rocking, and the leveler leaves it to a slow integral
   (:data:`LEVEL_GROUND_SLOPE`), so walking on the flat floor is as without levelling.

   Level with gravity rather than parallel to the mean plane of the stance feet: the goal is a
   level body (tilt from gravity is what the course measures, and a level body keeps the
   centre of mass over the middle of the support on a slope), the IMU measures it directly at
   every tick, and on rough ground the plane of the three feet of a tripod rocks with every
   block it lands on; a body parallel to it would rock too.
2. **Height over the local ground**: the commanded ``body_z`` is the height above the ground
   under the body: the plane fitted through the six legs' ground estimates at their feet
   (:func:`~hexapod_ros.core.gait.touchdown.ground_plane`), evaluated under ``base_link``, is
   added to ``z``, rate-limited to ``height_rate`` [m/s] so that a foot landing on a block
   lifts the body smoothly.  On a ramp the body climbs with the ground; on flat ground the
   estimates stay at 0 and nothing changes.

What the legs can reach: a level body over a slope needs the uphill legs bent and the downhill
legs stretched; :func:`level_reach` is the steepest slope (along x and along y) on which every
foot of the walking envelope (the neutral points, each end of the stride, the swing apex) is
reachable under a level body at the commanded height.  A ground plane steeper than that cannot
be met: the leveler levels as far as the legs reach and lets the body follow the rest of the
slope (:attr:`BodyLeveler.limited`, with :meth:`BodyLeveler.limit_message` saying by how much);
the attitude correction is clamped to the same reach.

Frames and units: the ground frame O (z up, level with gravity when the leveler does its job),
attitudes in the paper's convention with REP 103 signs (positive roll lifts the left side,
positive pitch lowers the nose) [rad], heights [m], times [s].  Pure numpy; vectorised over the
six legs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros import names
from hexapod_ros.core.gait.touchdown import ground_plane
from hexapod_ros.core.geometry import unit_quaternion
from hexapod_ros.core.kinematics import DEFAULT_STANCE_RADIUS, Kinematics

__all__ = [
    'DEFAULT_HEIGHT_RATE',
    'DEFAULT_LEVEL',
    'DEFAULT_LEVEL_KI',
    'DEFAULT_LEVEL_KP',
    'HEIGHT_RATE_RANGE',
    'LEVEL_GROUND_KI',
    'LEVEL_GROUND_SLOPE',
    'LEVEL_GROUND_SPREAD',
    'LEVEL_KI_RANGE',
    'LEVEL_KP_RANGE',
    'MIN_LEVEL_HEIGHT',
    'BodyLeveler',
    'LevelParams',
    'LevelReach',
    'ground_plane',
    'level_reach',
    'tilt_from_quat',
]

#: Default of the IK node's ``level_body``: keep the body level and over the local ground.
DEFAULT_LEVEL = True
#: Default proportional gain of the attitude correction (rad of correction per rad of tilt
#: error): the IK turns the body against a measured tilt at once, which takes much of the
#: rocking of each step out on sloped or uneven ground (on level ground it is off, see
#: :data:`LEVEL_GROUND_SLOPE`; the figures below are from before that rule).  Chosen on the
#: course (``hexapod_course``: paper gains with load compensation; 95th percentile of the tilt
#: on the ramp / rough field seeds 0, 1, 2 / step):
#: kp 0 (integral only) 3.2 / 2.3, 1.8, 2.1 / 2.4 deg; kp 1.5: 1.9 / 1.6, 1.4, 1.6 / 2.0 deg,
#: every course at 80 % of the flat-ground speed or more; kp 4: 1.3 / 1.2 / 1.4 deg in that
#: chain, but the ROS stack (its sensor data a few ticks older than the core chain's) then
#: rocks and stalls on the ramp (0.55 m in 9 s; kp 1.5: 1.9 m in 12 s, tilt 2.4 deg).
DEFAULT_LEVEL_KP = 1.5
#: Accepted ``level_kp`` (0: integral only).
LEVEL_KP_RANGE = (0.0, 5.0)
#: Default integral gain of the attitude correction [1/s]: what the ground estimates leave of a
#: slope (and the legs' own sag) closes with a time constant of 1 / gain (0.25 s).
DEFAULT_LEVEL_KI = 4.0
#: Accepted ``level_ki`` [1/s] (0: proportional only).
LEVEL_KI_RANGE = (0.0, 20.0)
#: Default fastest change of the body's height over the ground [m/s] (the posture blend's
#: default linear rate, :data:`hexapod_ros.core.posture_blend.POSTURE_RATE_LINEAR`: twice the
#: 0.028 m/s a 10 deg ramp climbs at full tripod speed).
DEFAULT_HEIGHT_RATE = 0.05
#: Accepted ``height_rate`` [m/s] (low end excluded).
HEIGHT_RATE_RANGE = (0.0, 1.0)
#: Below this commanded height over the ground the body sits (``/teleop sit_height`` 0.045 m,
#: the ``low`` posture 0.09 m): it rests on the floor, the legs cannot tilt it, and the leveler
#: neither corrects nor integrates (an integral would wind up and tilt the body on standing) [m].
MIN_LEVEL_HEIGHT = 0.07
#: Level ground, for the leveler: the plane through the ground estimates sloped less than
#: :data:`LEVEL_GROUND_SLOPE` [rad] and the estimates within :data:`LEVEL_GROUND_SPREAD` [m] (the
#: touchdown band) of each other. There the body's tilt is the legs' own rocking (the paper's
#: compliant gains rock it by degrees with every step), not the ground's: the proportional part
#: is off and the integral closes at most at :data:`LEVEL_GROUND_KI`, trimming the legs' mean
#: sag. Fighting the rocking cost the paper-gain tripod 5 % of its flat-ground speed and turned
#: it 2.7 deg in 7 s (kp 1.5, ki 4, core-only; kp 0 with ki 2: 0.0 % and 0.03 deg).
LEVEL_GROUND_SLOPE = math.radians(1.0)
LEVEL_GROUND_SPREAD = 0.005
LEVEL_GROUND_KI = 2.0
#: :class:`LevelReach` computes the reach once per this much body height [m].
REACH_HEIGHT_STEP = 0.005
#: Resolution of :func:`level_reach` [rad].
REACH_RESOLUTION = math.radians(0.05)


def _clip(x: float, low: float, high: float) -> float:
    """``np.clip`` of one finite float (what the levelling clips: its inputs are checked
    finite), without its call overhead: ``max`` then ``min``, a tie keeping ``x`` as numpy's
    does (signed zeros included)."""
    return min(max(x, low), high)


def _check(name: str, value: object, bounds: tuple[float, float], unit: str,
           open_low: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number [{unit}], got {value!r}') from None
    low, high = bounds
    if not (math.isfinite(v) and (v > low if open_low else v >= low) and v <= high):
        left = '(' if open_low else '['
        raise ValueError(f'{name} must be in {left}{low:g}, {high:g}] {unit}, got {value!r}')
    return v


@dataclass(frozen=True)
class LevelParams:
    """The leveler's settings, validated (ValueError, with what is allowed, on a bad one).

    :param level_kp: proportional gain of the attitude correction [rad/rad], in
        :data:`LEVEL_KP_RANGE`.
    :param level_ki: integral gain of the attitude correction [1/s], in :data:`LEVEL_KI_RANGE`.
    :param height_rate: fastest change of the body's height over the ground [m/s], in
        :data:`HEIGHT_RATE_RANGE` (low end excluded).
    """

    level_kp: float = DEFAULT_LEVEL_KP
    level_ki: float = DEFAULT_LEVEL_KI
    height_rate: float = DEFAULT_HEIGHT_RATE

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, 'level_kp', _check('level_kp', self.level_kp, LEVEL_KP_RANGE, 'rad/rad'))
        put(self, 'level_ki', _check('level_ki', self.level_ki, LEVEL_KI_RANGE, '1/s'))
        put(self, 'height_rate',
            _check('height_rate', self.height_rate, HEIGHT_RATE_RANGE, 'm/s', open_low=True))

    def replace(self, **changes: object) -> LevelParams:
        """A new set with the given settings changed (``None`` keeps one); ValueError on a bad
        value or an unknown name."""
        known = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ValueError(f'unknown levelling setting(s) {unknown}; allowed: {sorted(known)}')
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})


def tilt_from_quat(quat: ArrayLike, yaw: float = 0.0) -> tuple[float, float]:
    """The body's roll and pitch from gravity [rad], paper convention (R = Rx Ry Rz over a
    level frame whose heading makes the body's yaw ``yaw``), from its orientation ``quat``
    (x, y, z, w) in any frame with z up (the IMU's world frame).

    Only the body's up direction is used (the heading drifts; roll and pitch do not depend on
    it): for ``R = Rx(r) Ry(p) Rz(y)``, world up in the body frame is
    ``Rz(y)^T (-sin p cos r, sin r, cos p cos r)``.

    :raises ValueError: unless four finite numbers of non-zero length.
    """
    unit = unit_quaternion(quat)
    if unit is None:
        raise ValueError(f'quat must be four finite numbers (x, y, z, w), not all 0, got {quat!r}')
    # Python floats from here on: the same IEEE products as numpy scalars, without their cost.
    x, y, z, w = unit.tolist()
    up = (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y))
    c, s = math.cos(yaw), math.sin(yaw)
    v = (c * up[0] - s * up[1], s * up[0] + c * up[1], up[2])  # Rz(yaw) up
    pitch = math.atan2(-v[0], v[2])
    roll = math.atan2(v[1], math.hypot(v[0], v[2]))
    return roll, pitch


def level_reach(
    kin: Kinematics,
    body_height: float,
    stance_radius: float = DEFAULT_STANCE_RADIUS,
    step_length: float = 0.08,
    step_height: float = 0.04,
) -> tuple[float, float]:
    """The steepest slopes [rad] a level body at ``body_height`` [m] over the ground can walk
    on, along x (uphill ahead) and along y (uphill to the left): every foot of the walking
    envelope reachable: each neutral point (``stance_radius`` [m]), each end of a stride of
    ``step_length`` [m] along x, and the swing apex ``step_height`` [m] above the ground, all
    on a plane through the ground under the body.  (The slopes downhill are the same by the
    robot's symmetry.)  Bisection to :data:`REACH_RESOLUTION`; 0 when even flat ground is out
    of reach.
    """
    neutral = kin.neutral_feet(stance_radius)
    body = np.array([0.0, 0.0, float(body_height)])
    envelope = []
    for dx, dz in ((0.0, 0.0), (-step_length / 2, 0.0), (step_length / 2, 0.0),
                   (0.0, step_height)):
        f = neutral.copy()
        f[:, 0] += dx
        envelope.append((f, dz))

    def reachable(slope: float, axis: int) -> bool:
        t = math.tan(slope)
        for f, dz in envelope:
            g = f.copy()
            g[:, 2] = t * f[:, axis] + dz
            if not kin.solve(g, body, np.zeros(3)).all_ok:
                return False
        return True

    out = []
    for axis in (0, 1):
        lo, hi = 0.0, math.radians(45.0)
        if not reachable(lo, axis):
            out.append(0.0)
            continue
        while hi - lo > REACH_RESOLUTION:
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if reachable(mid, axis) else (lo, mid)
        out.append(lo)
    return out[0], out[1]


class LevelReach:
    """:func:`level_reach` by body height, computed once per :data:`REACH_HEIGHT_STEP` of
    height (the commanded height changes with the posture).

    :param kin, stance_radius, step_length, step_height: as :func:`level_reach`.
    """

    def __init__(
        self,
        kin: Kinematics,
        stance_radius: float = DEFAULT_STANCE_RADIUS,
        step_length: float = 0.08,
        step_height: float = 0.04,
    ) -> None:
        self._args = (kin, stance_radius, step_length, step_height)
        self._cache: dict[int, tuple[float, float]] = {}

    def __call__(self, body_height: float) -> tuple[float, float]:
        """``(along x, along y)`` [rad] at ``body_height`` [m] (rounded to the step)."""
        key = round(float(body_height) / REACH_HEIGHT_STEP)
        if key not in self._cache:
            kin, radius, length, height = self._args
            self._cache[key] = level_reach(kin, key * REACH_HEIGHT_STEP, radius, length, height)
        return self._cache[key]


class BodyLeveler:
    """Adds the levelling correction and the ground under the body to the commanded pose.

    One :meth:`update` per IK solve.  State: the attitude correction (roll, pitch) [rad] and the
    body's height offset over O [m]; :meth:`reset` clears both.

    :param reach: ``(along x, along y)`` steepest slopes the legs can level on [rad]
        (:func:`level_reach`), or a function of the commanded body height that gives them
        (:class:`LevelReach`); the correction is clamped to them and a steeper ground plane is
        followed by the body beyond them.
    :param params: :class:`LevelParams`.
    """

    def __init__(
        self,
        reach: tuple[float, float] | Callable[[float], tuple[float, float]],
        params: LevelParams | None = None,
    ) -> None:
        self._reach_at = reach if callable(reach) else None
        self.reach = (0.0, 0.0)
        self._reach_in: object = None  # what _set_reach last took
        if self._reach_at is None:
            self._set_reach(reach)
        self.params = LevelParams() if params is None else params
        self._correction = np.zeros(2)  # roll, pitch [rad]
        self._height = 0.0  # ground under the body, rate-limited [m]
        self._started = False
        self._slope = (0.0, 0.0)  # the ground plane's slope (roll, pitch sense) [rad]
        self._follow = np.zeros(2)  # what the body follows beyond the reach [rad]

    def _set_reach(self, reach: tuple[float, float]) -> None:
        if reach is self._reach_in:  # LevelReach gives its same tuple again: checked already
            return
        r = (float(reach[0]), float(reach[1]))
        if not all(math.isfinite(v) and v >= 0 for v in r):
            raise ValueError(f'reach must be two finite slopes >= 0 [rad], got {reach!r}')
        self.reach = r
        self._reach_in = reach if isinstance(reach, tuple) else None

    # ------------------------------------------------------------------ state
    @property
    def correction(self) -> np.ndarray:
        """``(roll, pitch)`` attitude correction added to the command [rad] (a copy)."""
        return self._correction.copy()

    @property
    def ground_height(self) -> float:
        """The (rate-limited) height of the ground under the body in O [m]."""
        return self._height

    @property
    def slope(self) -> tuple[float, float]:
        """The ground plane's slope last seen: ``(along x, along y)`` [rad], positive uphill
        ahead / to the left."""
        return self._slope

    @property
    def limited(self) -> bool:
        """True when the last ground plane was steeper than the legs can level on (the body
        follows the excess) or the correction sits at its clamp."""
        rx, ry = self.reach
        roll, pitch = self._correction.tolist()
        at_clamp = abs(roll) >= ry - 1e-12 or abs(pitch) >= rx - 1e-12
        return bool(self._follow.any() or (at_clamp and max(self.reach) > 0))

    def limit_message(self) -> str | None:
        """Why the body cannot be kept level, for a log line; ``None`` when it can."""
        if not self.limited:
            return None
        sx, sy = (math.degrees(s) for s in self._slope)
        rx, ry = (math.degrees(r) for r in self.reach)
        return (f'cannot keep the body level: the ground under the feet slopes {sx:+.1f} deg '
                f'along x and {sy:+.1f} deg along y (the legs level at most {rx:.1f} / '
                f'{ry:.1f} deg at this height), correction at {self._tilt_text()}; the body '
                f'follows the rest of the slope')

    def _tilt_text(self) -> str:
        r, p = (math.degrees(c) for c in self._correction)
        return f'roll {r:+.1f} / pitch {p:+.1f} deg'

    def reset(self) -> None:
        """Forget the correction and the ground under the body."""
        self._correction[:] = 0.0
        self._height = 0.0
        self._started = False
        self._slope = (0.0, 0.0)
        self._follow[:] = 0.0

    # ------------------------------------------------------------------ one call per solve
    def update(
        self,
        dt: float,
        pose: ArrayLike,
        body_quat: ArrayLike | None,
        feet: ArrayLike,
        ground: ArrayLike,
    ) -> np.ndarray:
        """The pose for the IK: ``pose`` (x, y, z, roll, pitch, yaw) [m, rad], the commanded
        (blended) body pose in O, with the ground under the body added to z and the levelling
        correction (and any slope beyond the reach) added to roll and pitch.

        :param dt: time since the last update [s]; ``<= 0`` starts afresh (the height jumps to
            the ground under the body, the correction is kept).
        :param body_quat: the IMU's orientation (x, y, z, w); ``None`` (no IMU data yet): the
            correction holds.
        :param feet: ``(6, 3)`` the foot targets in O [m] (their x, y place the plane's points).
        :param ground: ``(6,)`` each leg's ground estimate in O [m].
        :raises ValueError: a non-finite pose, feet or ground, or a bad quaternion.
        """
        p = np.array(pose, dtype=float)
        f = np.asarray(feet, dtype=float)
        g = np.asarray(ground, dtype=float)
        if p.shape != (6,) or f.shape != (names.NUM_LEGS, 3) or g.shape != (names.NUM_LEGS,):
            raise ValueError(f'expected pose (6,), feet (6, 3), ground (6,); got {p.shape}, '
                             f'{f.shape}, {g.shape}')
        if not (np.isfinite(p).all() and np.isfinite(f).all() and np.isfinite(g).all()):
            raise ValueError('pose, feet and ground must be finite')
        if self._reach_at is not None:
            self._set_reach(self._reach_at(float(p[2])))
        a, bx, cy = ground_plane(f[:, :2], g)
        under = a + bx * p[0] + cy * p[1]
        dt = float(dt)
        if dt <= 0.0 or not self._started:
            self._height = under
            self._started = True
        else:
            step = self.params.height_rate * dt
            self._height = float(_clip(under, self._height - step, self._height + step))
        # The ground's slope, and the part of it beyond the reach that the body follows:
        # rising ahead (bx > 0) pitches the nose up (negative pitch), rising to the left
        # (cy > 0) lifts the left side (positive roll).
        sx, sy = math.atan(bx), math.atan(cy)
        self._slope = (sx, sy)
        rx, ry = self.reach
        self._follow = np.array([sy - _clip(sy, -ry, ry), -(sx - _clip(sx, -rx, rx))])
        wanted = p[3:5] + self._follow
        error = np.zeros(2)
        level = (max(abs(sx), abs(sy)) < LEVEL_GROUND_SLOPE
                 and g.max() - g.min() < LEVEL_GROUND_SPREAD)  # np.ptp(g), without its wrapper
        kp, ki = self.params.level_kp, self.params.level_ki
        if level:
            kp, ki = 0.0, min(ki, LEVEL_GROUND_KI)
        if p[2] < MIN_LEVEL_HEIGHT:  # sitting: the body rests on the floor, nothing to level
            self._correction[:] = 0.0
        elif body_quat is not None:
            error = wanted - np.array(tilt_from_quat(body_quat, float(p[5])))
            if dt > 0.0:
                self._correction += ki * error * dt
                limit = np.array([ry, rx])
                self._correction = self._correction.clip(-limit, limit)
        out = p.copy()
        out[2] += self._height
        out[3:5] = wanted + self._correction + kp * error
        return out
