"""Swing and stance of the six legs over one sub-step: lift-off, the cycloid swing, touchdown,
and the planted stance.

Swing and stance
----------------
A leg lifts when its local phase crosses 0 (the start of its swing window), or at once if it is
in stance inside the first half of its swing window (``patterns.may_lift_late``: a leg that
skipped its swing, or after a gait switch), with a correspondingly shorter swing; the engine
says which legs may lift at all (idle legs at neutral, or legs during a pending switch, do not).
A swing is timed by its own elapsed phase, which is immune to the wrap of the shared phase, and
ends when its local phase reaches the end of the swing window.

A swing goes from the leg's lift-off point to the touchdown point, the point that the stance
motion of the current twist carries to the neutral point in half a stance (``duty *
cycle_time / 2``, :func:`~hexapod_ros.core.gait.motion.planted_before`); to first order that is
``neutral + (v + w x neutral) duty cycle_time / 2``, and for a constant twist the stance is
centred on the neutral point.  The touchdown point is recomputed every tick, so a change of
twist bends the swing instead of making it jump.  The path is the paper's cycloid (Eq. 11,
:func:`~hexapod_ros.core.trajectory.swing_point`).

A stance foot is planted: it moves in O by the inverse of the body's motion
(:func:`~hexapod_ros.core.gait.motion.planted_after`), for exactly the part of the tick it is
down (before its lift-off, after its touchdown).

Latched at lift-off
-------------------
Step height, smooth factor, the half-stance time of the touchdown point and the neutral point a
swing aims at are latched per leg when it lifts, so a parameter change (or ``set_neutral``)
applies from each leg's next swing on and never bends a swing in the air.

Contact input
-------------
With contact input (:meth:`LegStepper.sense`, once per engine step) a swing may end early, a
foot held back by an obstacle may step over it, a landed foot may reach down for the ground,
and each leg keeps a ground estimate that its next swing aims at; with measured soles the
estimates come from where the soles really are (placed in O by the stance feet), stance feet
keep re-measuring theirs, a lifting leg aims along the slope the footholds lie on, and a target
moved to its real foot is blended in at :data:`BLEND_SPEED`.  The rules are in
:mod:`~hexapod_ros.core.gait.touchdown`.  Without contact input every leg follows the plan, and
the ground estimates (offsets, 0 at first) do not change.

Positions in the ground frame O [m], times [s], phases [cycles].  Pure numpy; vectorised over
the six legs (one ``swing_point`` call per smooth factor in use, normally one;
``np.count_nonzero`` of a six-leg mask stands for its ``any()``: the same answer, a fraction of
the call overhead).
"""

from __future__ import annotations

import numpy as np

from hexapod_ros import names
from hexapod_ros.core.gait.motion import planted_after, planted_before
from hexapod_ros.core.gait.params import GaitParams
from hexapod_ros.core.gait.patterns import PHASE_TOL, GaitPattern, may_lift_late
from hexapod_ros.core.gait.touchdown import (
    Placement,
    early_touchdown,
    ground_plane,
    reach_down,
)
from hexapod_ros.core.trajectory import SwingProfile, swing_point

#: A landed foot without contact whose measured sole is more than this above its planned height
#: has not arrived yet (its leg lags the target): it waits in stance instead of reaching down [m]
#: (measured soles are within 0.5 mm of the true ones in MuJoCo; a landing tripod foot lags by
#: 2-6 mm with the paper's gains).
ARRIVAL_MARGIN = 0.0
#: The footholds are taken to lie on a slope (which the next swings aim along) only while the
#: plane through them fits every one to this RMS [m]; on rough ground and steps they do not.
PLANE_FIT_TOLERANCE = 0.003
#: A swinging foot that meets something while its measured sole is more than this behind its
#: target horizontally is held back by an obstacle's face [m] (a swinging foot lags its target
#: by up to about 1 cm in free air with the paper's gains; a touchdown comes at the swing's end,
#: where the target slows down and the lag vanishes).
BLOCKED_LAG = 0.015
#: Such a foot steps over (restarts its swing higher) only up to this swing progress.
STEP_OVER_UNTIL = 0.5
#: ... and at most this many times per swing.
MAX_STEP_OVERS = 2
#: A target moved to where its foot really is (a touchdown held back, a step-over) gets there at
#: this speed [m/s] (3 mm per 10 ms tick: no command jump for the joint publisher to ramp over).
BLEND_SPEED = 0.3
#: A stance foot re-measures its ground after it has been down this long [s].
SETTLED_CONTACT = 0.1
#: Longest wait for a landed foot whose measured sole is still above its planned height before
#: it reaches down anyway [s] (a lagging leg arrives within a few ticks).
LAG_TIMEOUT = 0.2


class LegStepper:
    """The six legs' swing / stance state and its integration over one sub-step.

    Each leg is in one of three states: in stance (planted), swinging (on its cycloid), or
    reaching down for the ground after a swing that found none (planted in x and y).

    :param feet: ``(6, 3)`` initial foot points in O [m] (all in stance).
    :param neutral: ``(6, 3)`` neutral points in O [m] (what a swing aims at until latched).
    :param profile: the swing profile of the current smooth factor.
    """

    def __init__(self, feet: np.ndarray, neutral: np.ndarray, profile: SwingProfile) -> None:
        n = names.NUM_LEGS
        self._feet = np.array(feet, dtype=float)
        self._in_swing = np.zeros(n, dtype=bool)
        self._lift = self._feet.copy()  # lift-off point of each swing
        self._lift_lp = np.zeros(n)  # local phase at lift-off [cycles]
        self._elapsed = np.zeros(n)  # phase elapsed since lift-off [cycles]
        self._tau = np.zeros(n)  # swing progress, 0 .. 1
        # Latched at lift-off:
        self._swing_height = np.zeros(n)
        self._swing_s = np.full(n, profile.s, dtype=int)
        self._swing_t_half = np.zeros(n)
        self._swing_neutral = np.array(neutral, dtype=float)  # neutral point each swing aims at
        self._profiles: dict[int, SwingProfile] = {profile.s: profile}  # by smooth factor
        # Contact-driven touchdown:
        self._ground = np.zeros(n)  # ground estimate, offset from the swing's neutral z [m]
        self._reaching = np.zeros(n, dtype=bool)  # reaching down for the ground
        self._hanging = np.zeros(n, dtype=bool)  # stance began at the reach limit, no contact
        self._unconfirmed = np.zeros(n, dtype=bool)  # landed by plan, contact not yet seen
        self._felt = np.zeros(n, dtype=bool)  # this swing felt the ground within tolerance
        self._airborne = np.zeros(n, dtype=bool)  # this swing has been seen off the ground
        self._landed_early = np.zeros(n, dtype=bool)  # touched down early, still in its window
        self._sensing = False  # contact input was given to the current engine step
        self._settling = np.zeros(n, dtype=bool)  # stance target moving to the measured ground
        self._lag_time = np.zeros(n)  # how long a landed foot's sole has lagged its target [s]
        self._placement = Placement()  # measured soles -> O
        self._tol = 0.0  # the touchdown tolerance of the last sensing [m]
        self._down_time = np.zeros(n)  # how long each stance foot has been down [s]
        self._step_overs = np.zeros(n, dtype=int)  # restarts of the current swing
        self._blend = np.zeros((n, 3))  # offset of moved targets, shrinking to 0 [m]
        self._measuring = False  # the last sensing had measured sole heights
        # (twist bytes, ground bytes) the touchdown points ``_touch_points`` were made for; None
        # after a lift-off (which latches new neutral points and half-stance times)
        self._touch_key: tuple[bytes, bytes] | None = None
        self._touch_points = np.zeros((n, 3))

    # ------------------------------------------------------------------ state
    @property
    def feet(self) -> np.ndarray:
        """``(6, 3)`` current foot targets in O [m] (the stepper's own array: do not modify)."""
        return self._feet

    @property
    def output(self) -> np.ndarray:
        """``(6, 3)`` the foot targets to command [m, O]: :attr:`feet` plus what is left of a
        moved target's offset (a new copy)."""
        return self._feet + self._blend

    @property
    def in_swing(self) -> np.ndarray:
        """``(6,)`` bool, legs on their swing path (the stepper's own array: do not modify)."""
        return self._in_swing

    @property
    def reaching(self) -> np.ndarray:
        """``(6,)`` bool, legs reaching down for the ground (the stepper's own array)."""
        return self._reaching

    @property
    def holding(self) -> np.ndarray:
        """``(6,)`` bool, legs the gait clock waits for: every leg reaching down, or, when the
        soles are measured, those reaching more than the touchdown tolerance below their planned
        height (the ground is missing; a reach within the band is part of an ordinary landing
        of a leg that lags its target)."""
        if not self._measuring:
            return self._reaching
        return self._reaching & (self._feet[:, 2] < self.planned_height() - self._tol)

    @property
    def in_air(self) -> np.ndarray:
        """``(6,)`` bool, legs not in stance: swinging or reaching down."""
        return self._in_swing | self._reaching

    @property
    def hanging(self) -> np.ndarray:
        """``(6,)`` bool, legs whose stance began at the reach limit without contact."""
        return self._hanging

    @property
    def swing_progress(self) -> np.ndarray:
        """``(6,)`` swing progress tau in ``[0, 1]``: of swinging legs, 1 for legs reaching
        down, 0 for legs in stance."""
        return np.where(self._in_swing, self._tau, np.where(self._reaching, 1.0, 0.0))

    @property
    def ground_offset(self) -> np.ndarray:
        """``(6,)`` each leg's ground estimate as an offset from the height of the neutral point
        its swings aim at [m] (a copy; 0 until an off-plan touchdown)."""
        return self._ground.copy()

    def planned_height(self) -> np.ndarray:
        """``(6,)`` the touchdown height each leg's current or next swing aims at [m]."""
        return self._swing_neutral[:, 2] + self._ground

    # ------------------------------------------------------------------ contacts
    def sense(
        self,
        contacts: np.ndarray | None,
        params: GaitParams,
        soles: np.ndarray | None = None,
        dt: float = 0.0,
    ) -> None:
        """Take the contacts measured before this engine step (see
        :mod:`~hexapod_ros.core.gait.touchdown`).

        :param contacts: ``(6,)`` bool, or ``None`` for no contact data (the plan's timing: a
            landing counts as confirmed and a reach ends where the foot is).
        :param params: ``adaptive_touchdown`` off acts as ``None``.
        :param soles: ``(6, 3)`` measured sole positions relative to the body in its level
            frame [m] (:func:`~hexapod_ros.core.gait.touchdown.sole_positions`), measured with
            the contacts; ``None``: each foot is taken to be at its target.
        :param dt: the engine step this sensing starts [s] (times a lagging foot's wait).
        """
        if contacts is None or not params.adaptive_touchdown:
            self._sensing = self._measuring = False
            self._unconfirmed[:] = False
            self._reaching[:] = False
            return
        self._sensing = True
        tol = self._tol = params.touchdown_tolerance
        planned = self.planned_height()
        z = self._feet[:, 2]
        measured = None  # (6, 3) the real soles in O
        self._measuring = soles is not None
        if soles is not None:  # where the feet really are, in O
            stance = contacts & ~(self._in_swing | self._reaching | self._hanging)
            refit = self._placement.fit(soles, self._feet, planned, stance)
            if self._placement.valid:  # no foot in stance and down: the last fit holds
                measured = self._placement.apply(soles)
            # A foot down for a while that stands more than the band off its estimate: its
            # ground is where it stands (a foot that met an obstacle's face and slid off it
            # is in contact for a few ticks only, and its next swing lifts from the hit).
            self._down_time = np.where(stance, self._down_time + dt, 0.0)
            if refit:
                drift = (
                    stance
                    & (self._down_time >= SETTLED_CONTACT)
                    & (np.abs(measured[:, 2] - planned) > tol)
                )
                if np.count_nonzero(drift):
                    self._ground[drift] = measured[drift, 2] - self._swing_neutral[drift, 2]
                    self._settling |= drift
                    planned = self.planned_height()
        at = z if measured is None else measured[:, 2]
        # Only a contact after the foot has been seen off the ground is a touchdown (a foot that
        # drags, or a body that sinks onto it, keeps its contact from the lift-off on).
        self._airborne |= self._in_swing & ~contacts
        new = contacts & self._in_swing & self._airborne
        if np.count_nonzero(new):  # a swinging foot met something (on most ticks none did)
            self._touch(new, measured, at, planned, tol, params)
        found = self._reaching & contacts
        if np.count_nonzero(found):  # a reaching foot found the ground: stance on that ground
            if measured is None:
                self._ground[found] = z[found] - self._swing_neutral[found, 2]
            else:  # measured: off plan beyond the band is new ground, within it the plan's
                off = found & (np.abs(at - planned) > tol)
                self._ground[off] = at[off] - self._swing_neutral[off, 2]
                self._settling |= found
            self._reaching &= ~found
        if not np.count_nonzero(self._unconfirmed):  # no landing waits (most ticks): what the
            # steps below give then, without their arrays
            if measured is not None:
                self._lag_time[:] = 0.0
            return
        waiting = self._unconfirmed & ~contacts
        if measured is not None:  # a sole still above the plan lags its target: wait for it
            self._lag_time = np.where(waiting, self._lag_time + dt, 0.0)
            arrived = (at <= planned + ARRIVAL_MARGIN) | (self._lag_time > LAG_TIMEOUT)
            lagging = waiting & ~arrived
            waiting &= arrived
        else:
            lagging = np.zeros_like(waiting)
        if params.max_reach_down > 0.0:  # a landing without contact: reach down
            self._reaching |= waiting
        self._unconfirmed = lagging

    def _touch(
        self,
        new: np.ndarray,
        measured: np.ndarray | None,
        at: np.ndarray,
        planned: np.ndarray,
        tol: float,
        params: GaitParams,
    ) -> None:
        """The ``new`` contacts of swinging feet (``(6,)`` bool): a step-over, an early
        touchdown, or contact on plan (:meth:`sense`; ``at``: the feet's heights in O [m])."""
        if measured is not None:  # a foot held back by what it met: lift it over
            held = self._held_back(measured, planned, tol)
            new &= ~self._step_over(new, held, measured, params)
            # ... and one held back too late to step over stands on no top: what it meets is
            # a face, so the contact is no touchdown (the swing goes on, down the face).  (A
            # foot that stepped over is no longer held back: its target is at its sole.)
            new &= ~held
        early, on_plan = early_touchdown(new, self._tau, at, planned, tol)
        self._felt |= on_plan
        if np.count_nonzero(early):  # stop descending: stance from here, on the leg's ground
            self._in_swing &= ~early
            self._tau[early] = 0.0
            self._elapsed[early] = 0.0
            self._landed_early |= early
            self._ground[early] = at[early] - self._swing_neutral[early, 2]
            if measured is not None:  # the foot stays where it touched (not pushing on into
                # what it met), and its target goes to the ground the sole measured
                moved = self._feet[early].copy()
                moved[:, :2] = measured[early, :2]
                self._snap(early, moved)
                self._settling |= early

    def forget_ground(self) -> None:
        """Drop every ground estimate and contact state: back to the plan's heights (feet in
        stance stay where they are; their next swings aim at the plan)."""
        self._ground[:] = 0.0
        for flags in (
            self._reaching,
            self._hanging,
            self._unconfirmed,
            self._felt,
            self._airborne,
            self._settling,
        ):
            flags[:] = False
        self._lag_time[:] = 0.0
        self._down_time[:] = 0.0
        self._placement = Placement()
        self._blend[:] = 0.0

    def new_pattern(self) -> None:
        """Forget which legs touched down early in their current swing window: a pattern
        switch moves every window."""
        self._landed_early[:] = False

    # ------------------------------------------------------------------ stepping
    def advance(
        self,
        h: float,
        dphase: float,
        pattern: GaitPattern,
        phase: float,
        twist: np.ndarray,
        allowed: np.ndarray | bool,
        params: GaitParams,
        profile: SwingProfile,
        neutral: np.ndarray,
        local_phase: np.ndarray | None = None,
    ) -> None:
        """Move the six feet over one sub-step of ``h`` seconds from ``phase``.

        :param h: sub-step length [s] (at most ``MAX_PHASE_STEP`` cycles).
        :param dphase: phase advance over the sub-step [cycles]: ``h / cycle_time``, or 0
            while the gait clock is stopped (a foot reaches down).
        :param pattern: the active pattern.
        :param phase: the shared phase at the start of the sub-step [cycles].
        :param twist: ``(3,)`` body twist over the sub-step [m/s, m/s, rad/s].
        :param allowed: ``(6,)`` bool (or one bool): which legs may lift in this sub-step.
        :param params: the parameters; ``cycle_time`` [s] times the phases, ``step_height``
            is latched by legs that lift now, the reach settings move reaching feet.
        :param profile, neutral: latched by legs that lift now: swing profile, ``(6, 3)``
            neutral points [m].
        :param local_phase: ``pattern.local_phase(phase)`` if the caller has it (not modified).
        """
        cycle_time = params.cycle_time
        sw = pattern.swing_fraction
        lp_old = pattern.local_phase(phase) if local_phase is None else local_phase
        lp_adv = lp_old + dphase  # unwrapped
        swinging = self._in_swing
        stance0 = ~swinging

        # Swings that end in this sub-step, and the stance time left after touchdown.
        elapsed = self._elapsed + dphase
        over = self._lift_lp + elapsed - sw
        touchdown = swinging & (over >= -PHASE_TOL)
        # Stance legs that enter their swing window in this sub-step (lift at the crossing), or
        # are in the first half of it (lift now, with a shorter swing; not a leg that has
        # touched down early in this window).
        self._landed_early &= lp_old < sw
        crossed = stance0 & (lp_old >= sw) & (lp_adv >= 1.0 - PHASE_TOL)
        late = stance0 & may_lift_late(lp_old, sw) & ~self._landed_early
        lift = crossed | late
        if allowed is not True:
            lift &= allowed
        any_lift = bool(np.count_nonzero(lift))

        # Stance time of every leg within this sub-step [s]: all of it for legs that stay down,
        # the part before the crossing for lifting legs (0 for a late lift), the part after
        # the touchdown for landing legs, 0 for legs in the air throughout.
        t_stance = np.where(stance0, h, np.maximum(over, 0.0) * cycle_time)
        if any_lift:
            before = np.where(crossed, (1.0 - lp_old) * cycle_time, 0.0)
            t_stance = np.where(lift, before, t_stance)
            self._lift_lp = np.where(lift, np.where(crossed, 0.0, lp_old), self._lift_lp)
            elapsed = np.where(
                lift, np.where(crossed, np.maximum(lp_adv - 1.0, 0.0), dphase), elapsed
            )
            self._swing_height[lift] = params.step_height
            self._swing_s[lift] = profile.s
            self._swing_t_half[lift] = pattern.duty * cycle_time / 2.0
            self._swing_neutral[lift] = neutral[lift]
            self._profiles[profile.s] = profile
            self._touch_key = None  # new neutral points and half-stance times latched
            self._felt &= ~lift
            self._airborne &= ~lift
            self._hanging &= ~lift
            self._settling &= ~lift
            self._step_overs[lift] = 0
            if self._measuring:  # aim along the slope the feet have found
                self._ground[lift] += self._slope_rise(lift, twist)
        any_touchdown = bool(np.count_nonzero(touchdown))
        if self._sensing and any_touchdown:  # a landing by plan that felt no contact waits
            self._unconfirmed |= touchdown & ~self._felt
        self._in_swing = (swinging & ~touchdown) | lift
        if any_touchdown or np.count_nonzero(self._in_swing):
            touch = self._touchdown_points(twist)
            if any_touchdown:
                self._feet[touchdown] = touch[touchdown]
            self._feet = planted_after(self._feet, twist, np.minimum(t_stance, h))
            if any_lift:
                self._lift[lift] = self._feet[lift]
            sw_legs = self._in_swing
            self._elapsed = np.where(sw_legs, elapsed, 0.0)
            self._tau = np.where(
                sw_legs, np.minimum(self._elapsed / (sw - self._lift_lp), 1.0), 0.0
            )
            if np.count_nonzero(sw_legs):
                self._swing(sw_legs, touch)
        else:
            self._feet = planted_after(self._feet, twist, np.minimum(t_stance, h))
            self._tau[:] = 0.0
            self._elapsed[:] = 0.0
        if np.count_nonzero(self._reaching):
            self._reach(h, params)
        if np.count_nonzero(self._settling):
            self._settle(h, params)
        if np.count_nonzero(self._blend):
            size = np.linalg.norm(self._blend, axis=1, keepdims=True)
            keep = np.maximum(size - BLEND_SPEED * h, 0.0)
            self._blend *= np.divide(keep, size, out=np.zeros_like(size), where=size > 0)

    def _touchdown_points(self, twist: np.ndarray) -> np.ndarray:
        """``(6, 3)`` each leg's touchdown point [m, O]: its latched neutral point carried back
        by ``twist`` over its latched half-stance time, on the leg's ground estimate (made again
        only when the twist, the estimates or the latched values have changed; do not modify).
        """
        key = (twist.tobytes(), self._ground.tobytes())
        if key != self._touch_key:
            touch = planted_before(self._swing_neutral, twist, self._swing_t_half)
            touch[:, 2] += self._ground
            self._touch_points, self._touch_key = touch, key
        return self._touch_points

    def _swing(self, legs: np.ndarray, touch: np.ndarray) -> None:
        """Put the swinging ``legs`` on their cycloid from lift-off to ``touch`` at their tau."""
        if len(self._profiles) == 1:  # every swing in the air uses the one profile kept
            single, groups = True, list(self._profiles)
        else:
            used = self._swing_s[legs]
            single = not np.count_nonzero(used != used[0])
            groups = [int(used[0])] if single else np.unique(used).tolist()
        for s in groups:  # one group per smooth factor in the air (normally one)
            m = legs if single else legs & (self._swing_s == s)
            # Evaluated for all six legs, kept for ``m`` (elementwise: the same values, fewer
            # index operations).
            at = swing_point(self._lift, touch, self._tau, self._swing_height, self._profiles[s])
            np.copyto(self._feet, at, where=m[:, None])
        if len(self._profiles) > len(groups):  # forget profiles no swing uses any more
            self._profiles = {s: self._profiles[s] for s in groups}

    def _held_back(self, measured: np.ndarray, planned: np.ndarray, tol: float) -> np.ndarray:
        """``(6,)`` bool: swinging feet whose measured sole is more than ``tol`` [m] above its
        planned ground and more than :data:`BLOCKED_LAG` behind its target horizontally: held
        back by the face of an obstacle (a foot that lands on a top stands where its target is,
        within the lag of an ordinary landing)."""
        lag = np.hypot(*(self._feet[:, :2] - measured[:, :2]).T)
        return self._in_swing & (lag > BLOCKED_LAG) & (measured[:, 2] - planned > tol)

    def _step_over(
        self,
        new: np.ndarray,
        held: np.ndarray,
        measured: np.ndarray,
        params: GaitParams,
    ) -> np.ndarray:
        """The elevator reflex: a swinging foot that meets something above its planned ground
        while it is still held back from its target (more than :data:`BLOCKED_LAG` behind it
        horizontally: it hit the face of an obstacle, not a top to stand on), early enough in
        its swing, starts its swing again from where it is, over the rest of its window, aimed
        at the height it hit (what it met reaches at least that high) and rising a step height
        above it.  Returns the legs that did (at most :data:`MAX_STEP_OVERS` per swing).
        ``held``: :meth:`_held_back` with ``params.touchdown_tolerance``."""
        blocked = (
            new
            & held
            & (self._tau <= STEP_OVER_UNTIL)
            & (self._step_overs < MAX_STEP_OVERS)
        )
        if np.count_nonzero(blocked):
            b = blocked
            self._lift[b, :2] = measured[b, :2]  # back to the real foot: stop pushing on
            self._lift[b, 2] = self._feet[b, 2]
            self._snap(b, self._lift[b])
            self._lift_lp[b] += self._elapsed[b]  # the rest of the window
            self._elapsed[b] = 0.0
            self._tau[b] = 0.0
            # What it met reaches at least as high as the hit: aim there, a step height over it.
            self._ground[b] = measured[b, 2] - self._swing_neutral[b, 2]
            self._swing_height[b] = params.step_height
            self._step_overs[b] += 1
            self._airborne[b] = False
        return blocked

    def _snap(self, legs: np.ndarray, to: np.ndarray) -> None:
        """Move the ``legs``' targets to ``to`` ``(n, 3)`` [m] without a jump in the output:
        the difference is kept as an offset that shrinks at :data:`BLEND_SPEED`."""
        self._blend[legs] += self._feet[legs] - to
        self._feet[legs] = to

    def _slope_rise(self, lift: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """How much higher than their footholds the lifting legs' next touchdown points lie on
        the plane through every leg's ground estimate [m] (0 on flat ground)."""
        ground = self.planned_height()
        a, bx, cy = ground_plane(self._feet[:, :2], ground)
        fit = a + self._feet[:, :2] @ np.array([bx, cy])
        if np.sqrt(np.mean((ground - fit) ** 2)) > PLANE_FIT_TOLERANCE:
            return np.zeros(int(lift.sum()))  # the footholds lie on no plane: no slope to follow
        touch = planted_before(self._swing_neutral, twist, self._swing_t_half)
        d = touch[lift, :2] - self._feet[lift, :2]
        return bx * d[:, 0] + cy * d[:, 1]

    def _settle(self, h: float, params: GaitParams) -> None:
        """Move the settling stance targets toward their leg's ground estimate at
        ``reach_speed`` for ``h`` seconds (done when there)."""
        m = self._settling & ~self.in_air
        goal = self.planned_height()
        z = self._feet[:, 2]
        step = params.reach_speed * h
        self._feet[m, 2] = np.clip(goal[m], z[m] - step, z[m] + step)
        self._settling &= ~(m & (self._feet[:, 2] == goal))

    def _reach(self, h: float, params: GaitParams) -> None:
        """Lower the reaching feet for ``h`` seconds; at the limit their stance begins (the
        ground estimate unchanged: no contact, no evidence)."""
        r = self._reaching
        z, at_limit = reach_down(
            self._feet[:, 2], self.planned_height(), h, params.reach_speed, params.max_reach_down
        )
        self._feet[r, 2] = z[r]
        done = r & at_limit
        self._hanging |= done
        self._reaching &= ~done
