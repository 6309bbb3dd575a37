"""Contact-driven touchdown: the rules that let measured foot contacts end a swing early, make a
foot without contact reach down for the ground, and keep a per-leg ground estimate.

Input
-----
Per-leg contact booleans, one per leg k = 0..5, each the state *at the start* of the engine's
``step`` (the feet at their last targets): :func:`contacts_from_forces` makes them from the
foot normal forces [N] (``Simulation.foot_contacts()``, the ``/hexapod/foot_contacts`` topic)
with the ``contact_threshold``.  ``None`` (no contact data) means the plan's own timing and
heights, exactly the engine without this feature; so does ``adaptive_touchdown = False``,
which also forgets the ground estimates.

With the contacts, where the soles really are (``soles``, :func:`sole_positions`: the forward
kinematics of the measured joint angles, ``/joint_states``, turned level by the IMU's attitude,
``/hexapod/imu``; what the gait node passes).  They are placed in O by the legs in stance and in
contact (:class:`Placement`: those stand on their ground estimates, at their targets' x, y), so
every other sole's height in O is measured, not assumed: a compliant leg's sag moves the body,
not the feet relative to each other, and drops out.  Without ``soles`` the feet are taken to be
at their targets (exact for an ideal robot, as the tests without physics model it).

Rules (``h``: the planned touchdown height, the leg's ground estimate; ``tol``: the
``touchdown_tolerance``; "the foot" is its measured sole when ``soles`` are given, else its
target)
-----------------------------------------------------------------------------------------------
- **Early contact.**  A swinging foot in the descending half of its swing (progress tau > 1/2)
  that reports contact, after it has been seen off the ground in this swing (a foot that
  drags, or a body that sinks onto it, keeps its contact from lift-off on), more than ``tol``
  above ``h`` touches down: it stops descending and is in stance from then on, where it is.
  That height is remembered as the leg's ground, and the leg's next swing aims at it.  A contact
  less than ``tol`` above ``h`` is *on plan*: the swing goes on to ``h`` as planned.  With
  ``soles`` the target then moves to the measured sole (horizontally, so it does not push on
  into what it met; vertically to the measured ground at ``reach_speed``), without a jump
  (the stepper blends a moved target in at 0.3 m/s).
- **Elevator (with soles).**  A swinging foot that meets something more than ``tol`` above
  ``h`` while its sole is held back more than 1.5 cm behind its target, in the first half of
  its swing, has hit the face of an obstacle: it starts its swing again from where it is, over
  the rest of its window, aimed at the height it hit and rising a step height above it.  Held
  back like that later in the swing (too late to step over), the contact is no touchdown
  either: a face is no top to stand on, and the swing goes on to its planned end (down the
  face, to the ground before it).  Measured on the 4 cm step (``hexapod_course``): the first
  right-front swing met the step's face at sole z 26.6 mm (x 0.539 m, the edge at 0.55 m; held
  back 11 mm at tau 0.46, 21 mm at tau 0.54); taken as a touchdown there, the foot slid down
  the face to the floor, its stance lay 4 cm short, and the stride governor held the body to
  0.012 m/s for 0.6 s: 65 % of the flat-ground speed over the step, 85 % without it.
- **Confirmation.**  A swing that reaches ``h`` without having felt contact lands as planned;
  the contact of the next ``step`` confirms it.  (The contact can only be seen one step after
  the foot arrives: it is measured before the step.)  With ``soles``, a landed foot whose sole
  is still above ``h`` lags its target (the paper-gain legs lag by 2-6 mm): it waits in stance,
  up to 0.2 s, before it counts as landed without contact.
- **Reach down.**  A landed foot whose confirmation finds no contact reaches down, at
  ``reach_speed`` [m/s], for at most ``max_reach_down`` below ``h``, moving with the ground
  horizontally (planted in x and y).  Its stance begins at the first contact, and that height
  is remembered as the leg's ground (with ``soles``: if more than ``tol`` off ``h``; its target
  then goes to the estimate), or at the limit, with the ground estimate unchanged: without a
  contact there is no evidence of where the ground is, and a foot that never finds the ground
  (a robot lifted up) cannot wander off.
- **Timing while a foot reaches down.**  The gait clock stops (with ``soles``: only once the
  foot is more than ``tol`` below ``h``; a shallower reach is part of an ordinary landing): the
  phase and every swing in the air hold (a swing that has just lifted stays just above the
  ground), no new swing starts, and the stance feet keep following the body's twist, which the
  stride governor slows if a stance foot would trail too far.  So the support pattern holds,
  nothing deadlocks, and a reach stops the clock for at most ``max_reach_down / reach_speed``
  (0.4 s by default) plus one step.
- **Stance feet keep measuring (with soles).**  A foot in stance and in contact for 0.1 s whose
  sole stands more than ``tol`` off its estimate (it slid off a block, or the estimate was
  wrong) takes the measured height as its ground.
- **Aiming along a slope (with soles).**  A leg that lifts aims at its foothold's ground plus
  the rise to its touchdown point on the plane through all six ground estimates, while that
  plane fits every estimate to 3 mm RMS (on a ramp; not on rough ground or at a step).

Why a band: without ``soles`` a contact is judged by the foot's *target*, and with the paper's
gains a loaded leg gives way, the body sits lower than commanded, and a swinging foot meets flat
ground while its target is still some millimetres above ``h`` (up to 19 mm with the tripod):
taking each such contact as ground would ratchet the estimates up by the sag.  Judged on the
measured sole the band only has to cover the measurement (within 1 mm of the floor on flat
ground), so the default is 5 mm (``params.DEFAULT_TOUCHDOWN_TOLERANCE``): flat ground stays on
plan, exactly, and the walk is the walk without contact input (MuJoCo, paper gains with and
without load compensation, tripod / ripple / wave: speed within 0.6 %, no estimate changes).

Closed loop: the body needs levelling
-------------------------------------
A stance foot held at its touchdown height changes the height and attitude of the body, which
these rules cannot see (O moves with the body).  Give the engine contacts together with body
levelling and height control from the IMU and :attr:`GaitEngine.ground_height`
(:mod:`hexapod_ros.core.body_level`, the IK node's ``level_body``): without them, on a ramp the
body sinks onto the slope as the estimates climb (``hexapod_course --abilities touchdown``).

Heights are z in the ground frame O [m].  Ground estimates are kept per leg as an offset from
the height of the neutral point the swing aimed at (0 until a contact says otherwise), so that
:attr:`GaitEngine.ground_height <hexapod_ros.core.gait.engine.GaitEngine.ground_height>` can
serve body-height and levelling work.  Pure numpy; vectorised over the six legs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros import names
from hexapod_ros.core.checks import float_array, is_array, is_numeric
from hexapod_ros.core.geometry import unit_quaternion

#: Swing progress after which a swing is in its descending half (the apex is at 1/2).
DESCENDING_FROM = 0.5


def contacts_from_forces(forces: ArrayLike, threshold: float) -> np.ndarray:
    """``(6,)`` bool: which feet press on the ground harder than ``threshold`` [N].

    :param forces: ``(6,)`` foot normal forces [N], leg k at index k.
    :raises ValueError: unless ``forces`` is six finite numbers.
    """
    f = float_array(forces)
    if f is None or f.shape != (names.NUM_LEGS,) or not np.isfinite(f).all():
        raise ValueError(
            f'foot forces must be {names.NUM_LEGS} finite numbers [N], one per leg, got '
            f'{_describe(forces)}'
        )
    return f > threshold


def sole_positions(feet_base: ArrayLike, body_quat: ArrayLike) -> np.ndarray:
    """``(6, 3)`` where each sole really is relative to ``base_link`` [m], in the body's *level*
    frame: z along world up (negative: below the body), x and y horizontal, x along the body's
    heading.  From ``feet_base``, the soles in ``base_link`` (forward kinematics of the measured
    joint angles, ``Kinematics.fk`` of ``/joint_states``), and ``body_quat``, the body's attitude
    in the world (the IMU's orientation, ROS order ``(x, y, z, w)``; its heading drops out).

    :raises ValueError: unless ``feet_base`` is ``(6, 3)`` finite and ``body_quat`` four finite
        numbers of non-zero length.
    """
    f = float_array(feet_base)
    if f is None or f.shape != (names.NUM_LEGS, 3) or not np.isfinite(f).all():
        raise ValueError(f'feet_base must be a finite ({names.NUM_LEGS}, 3) array [m], got '
                         f'{_describe(feet_base)}')
    q = unit_quaternion(body_quat)
    if q is None:
        raise ValueError(f'body_quat must be four finite numbers (x, y, z, w), not all 0, got '
                         f'{_describe(body_quat)}')
    x, y, z, w = q.tolist()  # Python floats: the same arithmetic, less overhead
    r00, r10 = 1 - 2 * (y * y + z * z), 2 * (x * y + z * w)
    r = np.array([  # body -> world; built flat and reshaped: cheaper than nested lists
        r00, 2 * (x * y - z * w), 2 * (x * z + y * w),
        r10, 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
        2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
    ]).reshape(3, 3)
    heading = np.arctan2(r10, r00)  # = np.arctan2(r[1, 0], r[0, 0]), the same float64s
    c, s = np.cos(heading), np.sin(heading)
    level = np.array([c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0]).reshape(3, 3) @ r  # body -> level
    return f @ level.T


def check_soles(soles: ArrayLike) -> np.ndarray:
    """``soles`` (measured sole positions, :func:`sole_positions`) as a new ``(6, 3)`` float
    array [m].

    :raises ValueError: unless it is a finite ``(6, 3)`` array.
    """
    a = float_array(soles)
    if a is None or a.shape != (names.NUM_LEGS, 3) or not np.isfinite(a).all():
        raise ValueError(
            f'sole positions must be a finite ({names.NUM_LEGS}, 3) array [m], one row per leg '
            f'(or None), got {_describe(soles)}'
        )
    return a.copy()


def ground_plane(feet_xy: ArrayLike, ground: ArrayLike) -> tuple[float, float, float]:
    """The plane ``z = a + b x + c y`` fitted (least squares) through each leg's ground estimate
    ``ground`` (6,) [m] at its foot ``feet_xy`` (6, 2) [m] (frame O): ``(a, b, c)``.

    Six points that never lie on one line (the feet span the body): always defined.
    """
    p = np.asarray(feet_xy, dtype=float)
    a = np.empty((len(p), 3))  # [1, x, y] per foot: column_stack's matrix, without its calls
    a[:, 0] = 1.0
    a[:, 1:] = p[:, :2]
    coef = np.linalg.lstsq(a, np.asarray(ground, dtype=float), rcond=None)[0]
    return float(coef[0]), float(coef[1]), float(coef[2])


class Placement:
    """The map from measured soles (:func:`sole_positions`, relative to the body) to the ground
    frame O: a turn ``theta`` about z [rad] and a shift ``(dx, dy, dz)`` [m].

    Fitted on the *reference* legs (stance feet in contact, standing where their targets and
    ground estimates say): ``dz`` is the mean of their ground estimate minus their measured
    height, the turn and the horizontal shift the least-squares fit of their measured x, y onto
    their targets' (with two legs or more; with one, the last turn is kept).  The sag of
    compliant legs moves the body, not the feet relative to each other, so it drops out: a
    swinging foot that meets flat ground is measured on the floor, however low the body sits.
    """

    def __init__(self) -> None:
        self.theta = 0.0
        self.shift = np.zeros(3)
        self.valid = False
        self._rot_theta: str | None = None  # the turn ``_rot`` was made for (float.hex: -0 is
        self._rot = np.eye(2)  # not 0 there)

    def fit(self, soles: np.ndarray, targets: np.ndarray, ground: np.ndarray,
            reference: np.ndarray) -> bool:
        """Refit on the ``reference`` legs (``(6,)`` bool); returns whether there were any (the
        last fit holds otherwise)."""
        n = np.count_nonzero(reference)
        if n == 0:
            return False
        m, t = soles[reference], targets[reference]
        # (``sum / n`` is ``mean`` without its overhead: the same sum, the same division.)
        if n >= 2:
            m_xy, t_xy = m[:, :2], t[:, :2]
            mc, tc = m_xy - m_xy.sum(0) / n, t_xy - t_xy.sum(0) / n
            # Per leg mc x tc (cross) and mc . tc (dot), from two products of the pairs:
            # (mx ty, my tx) and (mx tx, my ty); the same products, differences and sums.
            cross, dot = mc * tc[:, ::-1], mc * tc
            self.theta = float(np.arctan2((cross[:, 0] - cross[:, 1]).sum(),
                                          (dot[:, 0] + dot[:, 1]).sum()))
        xy = (t[:, :2] - self._turn(m[:, :2])).sum(0) / n
        self.shift = np.array([xy[0], xy[1], _median(ground[reference] - m[:, 2])])
        self.valid = True
        return True

    def _turn(self, xy: np.ndarray) -> np.ndarray:
        key = float(self.theta).hex()
        if self._rot_theta != key:  # the turn's matrix, once per new turn
            c, s = np.cos(self.theta), np.sin(self.theta)
            self._rot, self._rot_theta = np.array([[c, s], [-s, c]]), key
        return xy @ self._rot

    def apply(self, soles: np.ndarray) -> np.ndarray:
        """``(6, 3)`` the measured soles in O [m]."""
        out = np.empty_like(soles)
        out[:, :2] = self._turn(soles[:, :2]) + self.shift[:2]
        out[:, 2] = soles[:, 2] + self.shift[2]
        return out


def _median(x: np.ndarray) -> np.floating:
    """``np.median`` of a short 1-d float array without NaNs, without its overhead: the same
    partition and the same mean of the middle one or two values (a sum, as ``mean``: -0 is
    summed to 0)."""
    n = len(x)
    k = n // 2
    if n % 2:
        return np.partition(x, [k, -1])[k : k + 1].sum()
    return np.partition(x, [k - 1, k, -1])[k - 1 : k + 1].sum() / 2


def check_contacts(contacts: ArrayLike) -> np.ndarray:
    """``contacts`` as a new ``(6,)`` bool array.

    :raises ValueError: unless it is six booleans (or six 0 / 1), one per leg.
    """
    if is_array(contacts, np.bool_, (names.NUM_LEGS,)):
        return contacts.copy()  # the common case, without the generic checks' overhead
    c = np.asarray(contacts) if is_numeric(contacts) else None
    ok = c is not None and c.shape == (names.NUM_LEGS,)
    if ok and c.dtype != bool:
        ok = c.dtype.kind in 'iuf' and bool(np.all((c == 0) | (c == 1)))
    if not ok:
        raise ValueError(
            f'contacts must be {names.NUM_LEGS} booleans, one per leg (or None for no contact '
            f'data), got {_describe(contacts)}'
        )
    return c.astype(bool)


def early_touchdown(
    contacts: np.ndarray, tau: np.ndarray, z: np.ndarray, planned: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """Classify the contacts of swinging feet.

    :param contacts: ``(6,)`` bool, contact of swinging legs (False for the others).
    :param tau: ``(6,)`` swing progress.
    :param z: ``(6,)`` foot target heights now [m].
    :param planned: ``(6,)`` planned touchdown heights [m].
    :param tolerance: on-plan band [m].
    :returns: ``(early, on_plan)``: ``early`` touch down now (more than ``tolerance`` above
        plan), ``on_plan`` felt the ground within the band (the swing goes on).
    """
    felt = contacts & (tau > DESCENDING_FROM)
    early = felt & (z - planned > tolerance)
    return early, felt & ~early


def reach_down(
    z: np.ndarray, planned: np.ndarray, h: float, speed: float, max_reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """Heights of reaching feet after ``h`` seconds, and which have reached the limit.

    :param z, planned: ``(6,)`` current and planned touchdown heights [m].
    :param h: time [s]; ``speed``: descent speed [m/s]; ``max_reach``: depth limit below the
        planned height [m].
    :returns: ``(z_new, at_limit)``.
    """
    limit = planned - max_reach
    z_new = np.maximum(z - speed * h, limit)
    return z_new, z_new <= limit


def _describe(value: object) -> str:
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        return repr(value)
    return f'{value!r}' if a.size <= names.NUM_LEGS else f'an array of shape {a.shape}'
