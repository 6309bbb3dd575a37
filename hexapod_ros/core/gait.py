"""Gait patterns (tripod, ripple, wave) and the :class:`GaitEngine`.

The engine turns a commanded body twist into six foot targets in the ground frame O over time,
with the paper's cycloid swing (Eq. 11, :mod:`hexapod_ros.core.trajectory`) and a stance that
keeps the feet planted on the ground.

Phase conventions
-----------------
One gait cycle lasts ``cycle_time`` seconds; the engine's phase ``phi`` runs from 0 to 1 over a
cycle.  Leg k's local phase is ``lp_k = (phi - offset_k) mod 1``; the leg swings while
``0 <= lp_k < 1 - duty`` (its *swing window*) and stands for the rest of the cycle (the duty
factor is the stance fraction).  A leg enters its swing when its local phase crosses 0.

Leg numbering (``names.LEG_NAMES``, seen from above, x forward, y left)::

        5 ------- 0        0 right-front   5 left-front
        4    O    1        1 right-middle  4 left-middle
        3 ------- 2        2 right-rear    3 left-rear

Frames and motion
-----------------
Foot targets are in the ground frame O, which moves with the body (``base_link``'s nominal pose
over the floor).  The body twist ``(vx, vy, wz)`` is given in the body frame [m/s, m/s, rad/s].
A stance foot is fixed in the world, so in O it moves by the inverse of the body motion; over a
tick of length ``dt`` the body motion is the exact SE(2) motion of the (constant) twist, so
stance feet follow exact straight lines for straight walking and exact arcs for turning.

A swing goes from the leg's lift-off point to the touchdown point, the point that the stance
motion of the current twist carries to the neutral point in half a stance (``duty *
cycle_time / 2``); to first order that is ``neutral + (v + w x neutral) duty cycle_time / 2``,
and for a constant twist the stance is centred on the neutral point.  The touchdown point is
recomputed every tick, so a change of twist bends the swing instead of making it jump.

Standing, starting, stopping
----------------------------
The engine is *standing* when the command and the twist are zero, no leg swings and every foot
is within :data:`NEUTRAL_TOLERANCE` of its neutral point.  While standing, the phase is frozen
and no leg lifts.  A non-zero command from standing resets the phase to 0, so the legs with
offset 0 start their swing on the first tick.  After the command returns to zero the twist ramps
down, and each leg that is not yet at its neutral point steps back to it at its next swing
window (a leg already there skips its swing); all six feet are then down at neutral within
1.5 cycles of the stop command (with the default acceleration limit).  A leg in stance inside
the first half of its swing window (a skipped leg when walking resumes, or after a gait switch)
lifts at once with a correspondingly shorter swing.

Stride governor
---------------
Besides the step-length clamp and the acceleration limits, the twist target is scaled down
(never up) while some stance foot would otherwise trail more than ``(1/2 + GOVERNOR_MARGIN)
step_length`` behind its neutral point before its next scheduled lift-off.  In steady walking
this never binds; it slows the body after a gait switch, or when walking resumes while a stop
is under way, until the lagging feet have stepped.

Gait switches
-------------
:meth:`GaitEngine.request_pattern` switches at once while standing.  While walking, the twist
is first limited to what both patterns allow; then no new swing starts until every foot is
down, and at that instant the new pattern takes over with the phase that keeps the worst
trailing foot closest to neutral.  No foot jumps, and the new pattern's support holds from the
switch on.

Parameter changes
-----------------
:meth:`GaitEngine.set_params` takes effect without a jump: the phase advances by ``dt /
cycle_time`` (a new cycle time changes the rate, not the phase); step height, smooth factor and
the half-stance time used for a swing's touchdown point are latched per leg at lift-off, so they
apply from each leg's next swing on; a new step length changes the speed limit, which the twist
follows with the acceleration limits.  :meth:`GaitEngine.set_neutral` is latched the same way.

Pure numpy; vectorised over the six legs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros import names
from hexapod_ros.core.trajectory import SwingProfile, swing_point, validate_smooth_factor

#: A foot closer than this to its neutral point counts as being at neutral [m].
NEUTRAL_TOLERANCE = 1e-3

#: Largest phase advance of one internal sub-step [cycles]; longer ``dt`` are split.
MAX_PHASE_STEP = 0.02

#: Extra room behind the neutral point, as a fraction of the step length, that the stride
#: governor allows a stance foot before it lifts (steady walking needs none).
GOVERNOR_MARGIN = 0.25

_PHASE_TOL = 1e-9


@dataclass(frozen=True)
class GaitPattern:
    """A periodic gait: which legs swing when.

    :param name: pattern name.
    :param duty: stance fraction of the cycle, ``0 < duty < 1``; each leg swings for
        ``1 - duty`` of the cycle.
    :param offsets: six phase offsets in ``[0, 1)``, one per leg k = 0..5: leg k's swing starts
        when the engine's phase equals ``offsets[k]``.
    """

    name: str
    duty: float
    offsets: tuple[float, ...]

    def __post_init__(self) -> None:
        if not 0.0 < self.duty < 1.0:
            raise ValueError(f'gait {self.name!r}: duty must be in (0, 1), got {self.duty}')
        if len(self.offsets) != names.NUM_LEGS:
            raise ValueError(
                f'gait {self.name!r}: need {names.NUM_LEGS} offsets, got {len(self.offsets)}'
            )
        if not all(0.0 <= o < 1.0 for o in self.offsets):
            raise ValueError(f'gait {self.name!r}: offsets must be in [0, 1), got {self.offsets}')
        offsets = np.asarray(self.offsets, dtype=float)
        offsets.setflags(write=False)
        object.__setattr__(self, '_offsets', offsets)

    @property
    def swing_fraction(self) -> float:
        """Fraction of the cycle a leg spends in swing, ``1 - duty``."""
        return 1.0 - self.duty

    @property
    def offset_array(self) -> np.ndarray:
        """The offsets as a read-only ``(6,)`` float array."""
        return self._offsets

    def local_phase(self, phase: ArrayLike) -> np.ndarray:
        """Local phase of every leg: ``(..., 6)`` for phases of shape ``(...)``, in ``[0, 1)``."""
        return (np.asarray(phase, dtype=float)[..., None] - self._offsets) % 1.0

    def swinging(self, phase: ArrayLike) -> np.ndarray:
        """``(..., 6)`` bool: which legs are in their swing window at ``phase``."""
        return self.local_phase(phase) < self.swing_fraction


_THIRD = 1.0 / 3.0
_SIXTH = 1.0 / 6.0

#: The gait patterns by name.
#:
#: * ``tripod``: duty 1/2; legs {0, 2, 4} swing together, then {1, 3, 5} (names.TRIPODS).
#:   Three feet always down.
#: * ``ripple``: duty 3/4; on each side a back-to-front metachronal wave (rear, middle, front,
#:   one third of a cycle apart), the left side half a cycle after the right, so contralateral
#:   legs are exactly out of phase.  Each swing lasts 1/4 cycle, shorter than the 1/3 cycle
#:   between a side's lift-offs, so a side never has two legs up and hands over with 1/12 cycle
#:   of all three down: at most two legs swing at a time, four or more feet always down, with
#:   slack for the PID's lag at touch-down (with duty 2/3 the hand-over has none).
#: * ``wave``: duty 5/6; one leg at a time, back to front on the right side (2, 1, 0), then
#:   back to front on the left (3, 4, 5), 1/6 cycle apart.  Five feet always down.  (A duty of
#:   7/8 would give each hand-over slack, but its 1/8-cycle swings are too fast for the paper's
#:   gains to track: in MuJoCo 5/6 holds five feet down in 99.7 % of samples, 7/8 in 98.3 %.)
PATTERNS: dict[str, GaitPattern] = {
    'tripod': GaitPattern('tripod', 0.5, (0.0, 0.5, 0.0, 0.5, 0.0, 0.5)),
    'ripple': GaitPattern(
        'ripple', 0.75, (2.0 * _THIRD, _THIRD, 0.0, 0.5, 5.0 * _SIXTH, _SIXTH)
    ),
    'wave': GaitPattern(
        'wave', 5.0 * _SIXTH, (2.0 * _SIXTH, _SIXTH, 0.0, 3.0 * _SIXTH, 4.0 * _SIXTH, 5.0 * _SIXTH)
    ),
}


def pattern_by_name(name: str) -> GaitPattern:
    """The pattern called ``name``; ValueError listing the allowed names if there is none."""
    try:
        return PATTERNS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f'unknown gait pattern {name!r}; allowed: {", ".join(sorted(PATTERNS))}'
        ) from None


def _se2_motion(twist: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body motion of a constant body twist over times ``t`` (per leg), exact (SE(2) exp).

    :returns: ``(cos theta, sin theta, d)``: rotation angle ``theta = wz t`` and the
        displacement ``d`` ``(..., 2)`` of the body, both in the body frame at the start.
    """
    vx, vy, wz = twist
    t = np.asarray(t, dtype=float)
    d = np.empty((*t.shape, 2))
    if wz == 0.0:  # pure translation
        d[..., 0] = t * vx
        d[..., 1] = t * vy
        return np.ones_like(t), np.zeros_like(t), d
    theta = wz * t
    half = theta / 2.0
    sinc_half = np.sinc(half / np.pi)  # sin(theta/2) / (theta/2), exact at 0
    a = np.sinc(theta / np.pi)  # sin(theta) / theta
    b = half * sinc_half * sinc_half  # (1 - cos theta) / theta
    d[..., 0] = t * (a * vx - b * vy)
    d[..., 1] = t * (b * vx + a * vy)
    return np.cos(theta), np.sin(theta), d


def _check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        bound = '>= 0' if allow_zero else '> 0'
        raise ValueError(f'{name} must be finite and {bound}, got {value!r}')
    return v


class GaitEngine:
    """Stateful gait generator: body twist in, six foot targets in the ground frame O out.

    :param neutral_feet: ``(6, 3)`` neutral foot points in O [m] (on the ground, z = 0).
    :param pattern: gait pattern name, one of :data:`PATTERNS`.
    :param cycle_time: duration of one gait cycle [s].
    :param step_length: maximum stride [m]: a foot travels at most this far in one stance.
    :param step_height: swing apex height above the ground [m].
    :param smooth_factor: the paper's ``s``, keyframes per swing (integer >= 2; even reaches
        the full step height).
    :param max_accel: linear acceleration limit of the twist [m/s^2]; ``None`` (default)
        means: full forward speed in half a cycle, ``vx_max / (cycle_time / 2)``, recomputed
        from the current parameters.
    :param max_ang_accel: angular acceleration limit [rad/s^2]; ``None``: full turning speed
        in half a cycle.
    :param initial_feet: ``(6, 3)`` foot points to start from [m]; default the neutral points.
        Feet off their neutral point are stepped back to it.
    """

    def __init__(
        self,
        neutral_feet: ArrayLike,
        pattern: str = 'tripod',
        cycle_time: float = 1.0,
        step_length: float = 0.08,
        step_height: float = 0.04,
        smooth_factor: int = 4,
        max_accel: float | None = None,
        max_ang_accel: float | None = None,
        initial_feet: ArrayLike | None = None,
    ) -> None:
        self._neutral = self._check_feet('neutral_feet', neutral_feet)
        self._r_max = float(np.max(np.hypot(self._neutral[:, 0], self._neutral[:, 1])))
        self._pattern = pattern_by_name(pattern)
        self._pending: GaitPattern | None = None
        self._cycle_time = _check_positive('cycle_time', cycle_time)
        self._step_length = _check_positive('step_length', step_length)
        self._step_height = _check_positive('step_height', step_height, allow_zero=True)
        self._profile = SwingProfile(smooth_factor)
        self._profiles: dict[int, SwingProfile] = {self._profile.s: self._profile}
        self._max_accel = None if max_accel is None else _check_positive('max_accel', max_accel)
        self._max_ang_accel = (
            None if max_ang_accel is None else _check_positive('max_ang_accel', max_ang_accel)
        )
        n = names.NUM_LEGS
        self._phase = 0.0
        self._feet = (
            self._neutral.copy()
            if initial_feet is None
            else self._check_feet('initial_feet', initial_feet)
        )
        self._in_swing = np.zeros(n, dtype=bool)
        self._lift = self._feet.copy()
        self._lift_lp = np.zeros(n)
        self._elapsed = np.zeros(n)  # phase elapsed since lift-off [cycles]
        self._tau = np.zeros(n)
        self._swing_height = np.zeros(n)
        self._swing_s = np.full(n, self._profile.s, dtype=int)
        self._swing_t_half = np.zeros(n)
        self._swing_neutral = self._neutral.copy()  # neutral point each swing aims at
        self._cmd = np.zeros(3)
        self._twist = np.zeros(3)
        self._standing = self._at_rest()

    # ------------------------------------------------------------------ validation helpers
    @staticmethod
    def _check_feet(what: str, feet: ArrayLike) -> np.ndarray:
        a = np.array(feet, dtype=float)
        if a.shape != (names.NUM_LEGS, 3) or not np.all(np.isfinite(a)):
            raise ValueError(
                f'{what} must be a finite ({names.NUM_LEGS}, 3) array [m], got shape {a.shape}'
            )
        return a

    # ------------------------------------------------------------------ read-only state
    @property
    def phase(self) -> float:
        """Gait phase in ``[0, 1)`` [cycles]."""
        return self._phase

    @property
    def in_swing(self) -> np.ndarray:
        """``(6,)`` bool: which legs are swinging."""
        return self._in_swing.copy()

    @property
    def swing_progress(self) -> np.ndarray:
        """``(6,)`` swing progress tau in ``[0, 1]`` of swinging legs, 0 for legs in stance."""
        return np.where(self._in_swing, self._tau, 0.0)

    @property
    def twist(self) -> tuple[float, float, float]:
        """The smoothed body twist ``(vx, vy, wz)`` used over the last tick [m/s, m/s, rad/s]."""
        return (float(self._twist[0]), float(self._twist[1]), float(self._twist[2]))

    @property
    def command(self) -> tuple[float, float, float]:
        """The commanded twist after clamping to the current limits [m/s, m/s, rad/s]."""
        c = self._clamp(self._cmd)
        return (float(c[0]), float(c[1]), float(c[2]))

    @property
    def standing(self) -> bool:
        """True when idle with all six feet down at their neutral points (phase frozen)."""
        return self._standing

    @property
    def feet(self) -> np.ndarray:
        """``(6, 3)`` current foot targets in O [m]."""
        return self._feet.copy()

    @property
    def neutral_feet(self) -> np.ndarray:
        """``(6, 3)`` neutral foot points in O [m]."""
        return self._neutral.copy()

    @property
    def pattern(self) -> GaitPattern:
        """The active gait pattern."""
        return self._pattern

    @property
    def pattern_name(self) -> str:
        """Name of the active gait pattern."""
        return self._pattern.name

    @property
    def pending_pattern(self) -> str | None:
        """Name of a requested pattern not yet switched to, else ``None``."""
        return None if self._pending is None else self._pending.name

    @property
    def cycle_time(self) -> float:
        """Duration of one gait cycle [s]."""
        return self._cycle_time

    @property
    def step_length(self) -> float:
        """Maximum stride [m]."""
        return self._step_length

    @property
    def step_height(self) -> float:
        """Swing apex height [m] (for swings that start from now on)."""
        return self._step_height

    @property
    def smooth_factor(self) -> int:
        """The paper's smooth factor s (for swings that start from now on)."""
        return self._profile.s

    @property
    def max_accel(self) -> float:
        """Linear acceleration limit in effect [m/s^2]."""
        if self._max_accel is not None:
            return self._max_accel
        return self.max_twist()[0] / (0.5 * self._cycle_time)

    @property
    def max_ang_accel(self) -> float:
        """Angular acceleration limit in effect [rad/s^2]."""
        if self._max_ang_accel is not None:
            return self._max_ang_accel
        return self.max_twist()[2] / (0.5 * self._cycle_time)

    # ------------------------------------------------------------------ commands
    def max_twist(self) -> tuple[float, float, float]:
        """Fastest pure forward, pure sideways and pure turning twist of the active pattern.

        Forward and sideways: ``step_length / (duty * cycle_time)`` [m/s] (tripod defaults:
        0.16 m/s, two step lengths per 1 s cycle); turning: the same divided by the largest
        distance of a neutral foot from the body's z axis [rad/s].
        """
        t_stance = self._pattern.duty * self._cycle_time
        v = self._step_length / t_stance
        r = self._r_max
        return (v, v, v / r if r > 0.0 else math.inf)

    def _stride_scale(self, twist: np.ndarray, duty: float) -> float:
        """Factor (<= 1) that makes every foot's stride fit within the step length."""
        vx, vy, wz = twist
        n = self._neutral
        sx = vx - wz * n[:, 1]
        sy = vy + wz * n[:, 0]
        stride = float(np.max(np.hypot(sx, sy))) * duty * self._cycle_time
        if stride <= self._step_length:
            return 1.0
        return self._step_length / stride

    def _clamp_duty(self) -> float:
        duty = self._pattern.duty
        if self._pending is not None:
            duty = max(duty, self._pending.duty)
        return duty

    def _clamp(self, twist: np.ndarray) -> np.ndarray:
        return twist * self._stride_scale(twist, self._clamp_duty())

    def set_twist(self, vx: float, vy: float, wz: float) -> tuple[float, float, float]:
        """Command a body twist in the body frame [m/s, m/s, rad/s].

        The command is scaled as a whole so that every foot's stride
        ``|v + w x r_k| duty cycle_time`` (``r_k`` its neutral point) fits within the step
        length; the actual twist follows it with the acceleration limits.

        :returns: the clamped command.
        :raises ValueError: on a non-finite component.
        """
        cmd = np.array([vx, vy, wz], dtype=float)
        if not np.all(np.isfinite(cmd)):
            raise ValueError(f'twist must be finite, got {(vx, vy, wz)}')
        self._cmd = cmd
        return self.command

    def set_params(
        self,
        *,
        cycle_time: float | None = None,
        step_length: float | None = None,
        step_height: float | None = None,
        smooth_factor: int | None = None,
        max_accel: float | None = None,
        max_ang_accel: float | None = None,
    ) -> None:
        """Change parameters at any time, also while walking, without a jump of any foot.

        ``None`` leaves a parameter unchanged.  All values are validated before any is
        applied (ValueError, nothing changed, on a bad one).  Cycle time changes the phase
        rate; step height and smooth factor apply from each leg's next swing; step length
        changes the speed limit, which the twist follows smoothly.
        """
        new_t = (
            self._cycle_time if cycle_time is None else _check_positive('cycle_time', cycle_time)
        )
        new_l = (
            self._step_length
            if step_length is None
            else _check_positive('step_length', step_length)
        )
        new_h = (
            self._step_height
            if step_height is None
            else _check_positive('step_height', step_height, allow_zero=True)
        )
        new_profile = self._profile
        if smooth_factor is not None:
            s = validate_smooth_factor(smooth_factor)
            new_profile = self._profiles.get(s) or SwingProfile(s)
        new_a = self._max_accel if max_accel is None else _check_positive('max_accel', max_accel)
        new_aa = (
            self._max_ang_accel
            if max_ang_accel is None
            else _check_positive('max_ang_accel', max_ang_accel)
        )
        self._cycle_time, self._step_length, self._step_height = new_t, new_l, new_h
        self._max_accel, self._max_ang_accel = new_a, new_aa
        self._profile = new_profile
        self._profiles.setdefault(new_profile.s, new_profile)

    def set_neutral(self, neutral_feet: ArrayLike) -> None:
        """Move the neutral foot points [m, O]; feet reach them with their next steps.

        Swings already in the air keep aiming at the old points (no jump); a standing engine
        steps each foot that is now off its neutral point.
        """
        self._neutral = self._check_feet('neutral_feet', neutral_feet)
        self._r_max = float(np.max(np.hypot(self._neutral[:, 0], self._neutral[:, 1])))
        if self._standing and not self._at_rest():
            self._standing = False

    def request_pattern(self, name: str) -> None:
        """Switch to gait ``name`` at the next safe instant.

        While standing the switch is immediate.  While walking the twist is first limited to
        what both patterns allow; then no new swing starts until every foot is down, and at that
        instant the new pattern takes over with the phase that best matches each foot's place
        in its stance.  Every foot stays continuous.

        :raises ValueError: for an unknown name (the message lists the allowed names).
        """
        new = pattern_by_name(name)
        if new == self._pattern:
            self._pending = None
            return
        self._pending = new
        if self._standing:
            self._switch_standing()

    # ------------------------------------------------------------------ stepping
    def step(self, dt: float) -> np.ndarray:
        """Advance the gait by ``dt`` seconds and return the ``(6, 3)`` foot targets in O [m].

        A ``dt`` longer than ``MAX_PHASE_STEP`` cycles is split into equal sub-steps.
        """
        dt = _check_positive('dt', dt)
        max_step = MAX_PHASE_STEP * self._cycle_time
        n_sub = max(1, math.ceil(dt / max_step - 1e-9))
        h = dt / n_sub
        for _ in range(n_sub):
            self._substep(h)
        return self._feet.copy()

    def _at_rest(self) -> bool:
        return bool(
            not self._in_swing.any()
            and not self._cmd.any()
            and not self._twist.any()
            and np.all(np.linalg.norm(self._feet - self._neutral, axis=1) <= NEUTRAL_TOLERANCE)
        )

    def _foot_velocity(self, twist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(sx, sy)``: ``v + w x n_k`` of each neutral point, (6,) each [m/s]."""
        vx, vy, wz = twist
        return vx - wz * self._neutral[:, 1], vy + wz * self._neutral[:, 0]

    def _wait_times(self, pattern: GaitPattern, phase: float) -> np.ndarray:
        """``(6,)`` time until each leg may next lift off under ``pattern`` at ``phase`` [s]."""
        lp = pattern.local_phase(phase)
        sw = pattern.swing_fraction
        now = (lp < sw) & (lp <= sw / 2.0 + _PHASE_TOL)
        return np.where(now, 0.0, (1.0 - lp) * self._cycle_time)

    def _trailing(self, twist: np.ndarray, wait: np.ndarray) -> np.ndarray:
        """``(6,)`` how far behind its neutral point each stance foot will be at its next lift
        off if the body keeps ``twist`` [m] (negative: still ahead); ``-inf`` for legs that
        swing or do not move."""
        sx, sy = self._foot_velocity(twist)
        speed = np.hypot(sx, sy)
        moving = (speed > 1e-9) & ~self._in_swing
        off = self._feet - self._neutral
        pos = (off[:, 0] * sx + off[:, 1] * sy) / np.where(moving, speed, 1.0)
        return np.where(moving, speed * wait - pos, -np.inf)

    def _governor(self, target: np.ndarray) -> float:
        """Factor in ``[0, 1]`` for the target twist so that no stance foot trails more than
        ``(1/2 + GOVERNOR_MARGIN) step_length`` behind its neutral point before its scheduled
        lift-off (binding only after a start, a stop that is cut short or a gait switch)."""
        if not target.any():
            return 1.0
        sx, sy = self._foot_velocity(target)
        speed = np.hypot(sx, sy)
        moving = (speed > 1e-9) & ~self._in_swing
        if not moving.any():
            return 1.0
        wait = self._wait_times(self._pattern, self._phase)
        off = self._feet - self._neutral
        pos = (off[:, 0] * sx + off[:, 1] * sy) / np.where(moving, speed, 1.0)
        room = pos + (0.5 + GOVERNOR_MARGIN) * self._step_length
        need = speed * wait
        bound = np.where(moving & (need > 0.0), room / np.where(need > 0.0, need, 1.0), np.inf)
        return min(max(float(np.min(bound)), 0.0), 1.0)

    def _update_twist(self, h: float) -> None:
        target = self._clamp(self._cmd)
        if not self._standing:
            target = target * self._governor(target)
        dv = target[:2] - self._twist[:2]
        lim = self.max_accel * h
        norm = float(np.hypot(dv[0], dv[1]))
        if norm > lim:
            dv = dv * (lim / norm)
        lim_w = self.max_ang_accel * h
        dw = min(max(float(target[2] - self._twist[2]), -lim_w), lim_w)
        new = np.array([self._twist[0] + dv[0], self._twist[1] + dv[1], self._twist[2] + dw])
        # Land exactly on the target when within the limit (so zero is reached exactly).
        self._twist = np.where(np.abs(new - target) < 1e-15, target, new)

    def _twist_fits(self, pattern: GaitPattern) -> bool:
        return self._stride_scale(self._twist, pattern.duty) >= 1.0 - 1e-9

    def _touchdown_points(self, t_half: np.ndarray) -> np.ndarray:
        """``(6, 3)``: the points the stance motion carries to each swing's neutral point in
        ``t_half`` [s]."""
        c, s, d = _se2_motion(self._twist, t_half)
        n = self._swing_neutral
        p = n.copy()
        p[:, 0] = c * n[:, 0] - s * n[:, 1] + d[:, 0]
        p[:, 1] = s * n[:, 0] + c * n[:, 1] + d[:, 1]
        return p

    def _stance_motion(self, t: np.ndarray) -> None:
        """Move every foot by the inverse body motion over its own time ``t`` (0: not at all)."""
        c, s, d = _se2_motion(self._twist, t)
        x = self._feet[:, 0] - d[:, 0]
        y = self._feet[:, 1] - d[:, 1]
        self._feet[:, 0] = c * x + s * y
        self._feet[:, 1] = -s * x + c * y

    def _switch_standing(self) -> None:
        self._pattern, self._pending = self._pending, None
        self._phase = 0.0

    def _switch_walking(self) -> None:
        """Switch to the pending pattern now (no leg swings).

        The new phase is the candidate (a fine grid plus the pattern's lift-off instants) that
        keeps the worst trailing foot closest to its neutral point, ties broken by how well each
        leg's new local phase matches its place in the stance.  Candidates that would put a leg
        in the second half of its swing window (it could not lift in time) are excluded.
        """
        new = self._pending
        sw, duty = new.swing_fraction, new.duty
        sx, sy = self._foot_velocity(self._twist)
        speed2 = sx * sx + sy * sy
        moving = speed2 > 1e-12
        t_half = duty * self._cycle_time / 2.0
        off = self._feet - self._neutral
        # Place in the stance: a = +1 just after touchdown, -1 due to lift off.
        a = (off[:, 0] * sx + off[:, 1] * sy) / np.where(moving, speed2 * t_half, 1.0)
        away = np.linalg.norm(off, axis=1) > NEUTRAL_TOLERANCE
        sigma = np.where(moving, np.clip((1.0 - a) / 2.0, 0.0, 1.0), np.where(away, 1.0, 0.5))
        desired = (sw + sigma * duty) % 1.0
        cand = np.unique(np.concatenate([np.arange(240) / 240.0, new.offset_array]))
        lp = new.local_phase(cand)  # (N, 6)
        valid = np.all((lp >= sw - _PHASE_TOL) | (lp <= sw / 2.0 + _PHASE_TOL), axis=1)
        diff = np.abs(lp - desired)
        diff = np.minimum(diff, 1.0 - diff)
        match = np.sum(diff * diff, axis=1)
        wait = np.where(
            (lp < sw) & (lp <= sw / 2.0 + _PHASE_TOL), 0.0, (1.0 - lp) * self._cycle_time
        )
        trailing = np.max(self._trailing(self._twist, wait), axis=1)  # (N,)
        trailing = np.where(np.isfinite(trailing), trailing, 0.0)
        cost = np.where(valid, trailing + 1e-3 * match, np.inf)
        self._phase = float(cand[int(np.argmin(cost))])
        self._pattern, self._pending = new, None

    def _substep(self, h: float) -> None:
        self._update_twist(h)
        walk = bool(self._cmd.any() or self._twist.any())
        if self._standing:
            if self._pending is not None:
                self._switch_standing()
            if not walk:
                return
            self._phase = 0.0  # restart: the legs with offset 0 lift on this tick
            self._standing = False
        elif (
            self._pending is not None
            and not self._in_swing.any()
            and self._twist_fits(self._pending)
        ):
            self._switch_walking()

        pat = self._pattern
        sw = pat.swing_fraction
        t_cycle = self._cycle_time
        dphase = h / t_cycle
        lp_old = pat.local_phase(self._phase)
        lp_adv = lp_old + dphase  # unwrapped
        swinging = self._in_swing
        stance0 = ~swinging

        # Swings that end in this tick, and the stance time left after touchdown.  Swings are
        # timed by their own elapsed phase, which is immune to the wrap of the shared phase.
        elapsed = self._elapsed + dphase
        over = self._lift_lp + elapsed - sw
        touchdown = swinging & (over >= -_PHASE_TOL)
        # Stance legs that enter their swing window in this tick (lift at the crossing), or
        # are in the first half of it (lift now, with a shorter swing).
        crossed = stance0 & (lp_old >= sw) & (lp_adv >= 1.0 - _PHASE_TOL)
        late = stance0 & (lp_old < sw) & (lp_old <= sw / 2.0 + _PHASE_TOL)
        if walk:
            needed = True
        else:  # idle: only legs away from their neutral point step
            off = self._feet - self._neutral
            needed = np.einsum('ij,ij->i', off, off) > NEUTRAL_TOLERANCE**2
        blocked = self._pending is not None and self._twist_fits(self._pending)
        lift = (crossed | late) & needed & (not blocked)
        any_lift = bool(lift.any())

        # Stance time of every leg within this tick [s]: all of it for legs that stay down,
        # the part before the crossing for lifting legs (0 for a late lift), the part after
        # the touchdown for landing legs, 0 for legs in the air throughout.
        t_stance = np.where(stance0, h, np.maximum(over, 0.0) * t_cycle)
        if any_lift:
            t_stance = np.where(lift, np.where(crossed, (1.0 - lp_old) * t_cycle, 0.0), t_stance)
            self._lift_lp = np.where(lift, np.where(crossed, 0.0, lp_old), self._lift_lp)
            elapsed = np.where(
                lift, np.where(crossed, np.maximum(lp_adv - 1.0, 0.0), dphase), elapsed
            )
            self._swing_height[lift] = self._step_height
            self._swing_s[lift] = self._profile.s
            self._swing_t_half[lift] = pat.duty * t_cycle / 2.0
            self._swing_neutral[lift] = self._neutral[lift]
        self._in_swing = (swinging & ~touchdown) | lift
        if not (touchdown.any() or self._in_swing.any()):
            self._stance_motion(np.minimum(t_stance, h))
            self._tau[:] = 0.0
            self._elapsed[:] = 0.0
            self._phase = (self._phase + dphase) % 1.0
            self._standing = self._at_rest()
            return

        touch = self._touchdown_points(self._swing_t_half)
        self._feet[touchdown] = touch[touchdown]
        self._stance_motion(np.minimum(t_stance, h))
        if any_lift:
            self._lift[lift] = self._feet[lift]

        sw_legs = self._in_swing
        self._elapsed = np.where(sw_legs, elapsed, 0.0)
        self._tau = np.where(sw_legs, np.minimum(self._elapsed / (sw - self._lift_lp), 1.0), 0.0)
        if sw_legs.any():
            used = self._swing_s[sw_legs]
            groups = [int(used[0])] if np.all(used == used[0]) else np.unique(used).tolist()
            for s in groups:
                m = sw_legs & (self._swing_s == s)
                self._feet[m] = swing_point(
                    self._lift[m], touch[m], self._tau[m], self._swing_height[m], self._profiles[s]
                )
            if len(self._profiles) > 1:  # forget profiles no swing uses any more
                keep = set(groups) | {self._profile.s}
                self._profiles = {s: p for s, p in self._profiles.items() if s in keep}

        self._phase = (self._phase + dphase) % 1.0
        self._standing = self._at_rest()
