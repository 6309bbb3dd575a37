r"""Body and leg kinematics of the hexapod, vectorised over the six legs (and over batches).

One leg, in its *mount frame* (origin on the coxa axis in the body's mid-plane, z up,
x outward along the leg at coxa angle 0; see :class:`~hexapod_ros.core.robot_model.RobotGeometry`).

Top view (looking down the coxa axis, z out of the page)::

              y (mount)
              ^          foot (x, y)
              |         *
              |       /
              |     /  r = hypot(x, y)
              |   /
              | /  gamma = coxa angle q1 = atan2(y, x)
     coxa axis o------------------> x (mount): the leg's direction at q1 = 0
                                    q1 > 0 turns the leg counter-clockwise (toward +y)

Side view, in the leg's vertical plane after the coxa turn (r outward from the coxa axis,
z up; z = 0 is the body's mid-plane, which holds the coxa and femur axes)::

      z ^                       knee
        |                       o
        |                 F   /   \   beta = interior knee angle
        |                   /       \
        |                 / q2        \ T
        o------ C ------o - - - - - - - \ - - - - -> r
     coxa axis     femur axis  .          \
                        |          .        \
                        | alpha1       . L    \
                        |                  .    \
                        v h                    .  * foot (sole): r = C + d, z = -h
                  downward vertical     d

    q2 (femur)  angle of the femur above the horizontal, > 0 lifts the knee;
                alpha = q2 + 90 deg is the femur's angle from the downward vertical,
                alpha = alpha1 + alpha2 (alpha1: vertical to the line L, alpha2: L to femur)
    q3 (tibia)  angle of the tibia from the perpendicular to the femur, > 0 swings the foot
                outward; beta = q3 + 90 deg
    L           distance from the femur axis to the foot, hypot(d, h)

Joint zeros (as in the xacro header): coxa 0 = leg along the mount x axis; femur 0 = femur
horizontal, positive lifts the knee; tibia 0 = tibia perpendicular to the femur (vertical when
the femur is horizontal), positive swings the foot outward.  Femur and tibia rotate about the
leg's -y axis.  With the paper's angles (Fig. 9 / Eq. 5-10):

- gamma: the coxa angle, ``coxa = gamma``;
- alpha: the femur angle measured from the downward vertical, ``femur = alpha - 90 deg``;
- beta: the knee's interior angle between femur and tibia, ``tibia = beta - 90 deg``.

Forward kinematics in the leg plane::

    r = C + F cos(q2) + T sin(q2 + q3)
    z =     F sin(q2) - T cos(q2 + q3)

Inverse kinematics (Eq. 5-10 made robust): ``gamma = atan2(y, x)`` (or the opposite direction
for a foot behind the coxa axis, see :meth:`Kinematics.leg_ik`); ``d = r - C`` (signed);
``h = -z``; ``alpha1 = atan2(d, h)`` (the angle of the foot from the downward vertical, with
its sign, unlike ``acos(Z / L)``); ``alpha2`` and ``beta`` from the cosine rule, with the
argument checked first.  The knee-up branch (``alpha = alpha1 + alpha2``) is the only one
solved; it is the branch of every pose with ``|tibia| < 90 deg``.

Body inverse kinematics (Eq. 1-4) poses ``base_link`` at ``p = OO'`` with attitude
``R = Rx(roll) Ry(pitch) Rz(yaw)`` over the ground frame O; a foot target ``OB_n`` in O is
``R^T (OB_n - p)`` in ``base_link`` (Eq. 1 rotated into the body frame, the part the original
code left out).

Shapes: joint angles ``(..., 6, 3)`` [rad] (leg, segment: coxa, femur, tibia); feet
``(..., 6, 3)`` [m] (leg, xyz).  Pure numpy; no ROS.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros import names
from hexapod_ros.core.geometry import rpy_to_matrix
from hexapod_ros.core.robot_model import RobotGeometry

__all__ = [
    'DEFAULT_BODY_HEIGHT',
    'DEFAULT_STANCE_RADIUS',
    'IKResult',
    'Kinematics',
    'Reason',
]

#: Gait setting, not a robot number: the default horizontal distance from each coxa axis to
#: its neutral foot, along the mount direction [m] (0.18 m puts the middle feet 0.24 m from
#: the body centre line, as the original code's neutral stance).
DEFAULT_STANCE_RADIUS = 0.18
#: Gait setting, not a robot number: the default height of ``base_link`` above the ground [m]
#: (the paper's p_z, the original's default posture).
DEFAULT_BODY_HEIGHT = 0.12

#: A target closer than this to the coxa axis [m] has no defined coxa angle.
AXIS_TOLERANCE = 1e-9
#: Slack on the reach limits [m], so a target computed on the boundary is not refused.
REACH_TOLERANCE = 1e-12
#: Slack on the joint limits [rad], for the same reason: the IK's trigonometry gives a joint
#: exactly at its limit back with round-off of ~1e-12 rad either way (hypothesis found one at
#: +1.3e-12 with the tibia at +1.570 rad); 1e-9 rad is 1e-10 m at the foot, nothing physical.
LIMIT_TOLERANCE = 1e-9


class Reason(enum.IntEnum):
    """Why a leg's inverse kinematics failed (``OK`` when it did not)."""

    OK = 0
    #: The target is farther from the femur axis than femur + tibia.
    TOO_FAR = 1
    #: The target is closer to the femur axis than |femur - tibia|, or on the coxa axis.
    TOO_CLOSE = 2
    #: The solution needs a joint beyond its URDF limit.
    JOINT_LIMIT = 3
    #: The target has a NaN or infinite coordinate.
    NOT_FINITE = 4


@dataclass(frozen=True)
class IKResult:
    """Joint angles for a set of foot targets, and which legs can really reach theirs.

    Attributes:
        angles: (..., 6, 3) joint angles [rad], always finite and always within the joint
            limits.  For a leg that is not ``ok`` they are a best effort, not a solution: the
            target is projected onto the reachable shell around the femur axis (same
            direction, distance clipped to ``[|femur - tibia|, femur + tibia]``), solved, and
            the angles clipped to the limits; a target on the coxa axis gets coxa angle 0; a
            non-finite target gets the zero pose.  Callers must check ``ok``.
        ok: (..., 6) bool, True where the leg reaches its target within the limits.
        reason: (..., 6) int, a :class:`Reason` per leg (the first that applies, in the order
            NOT_FINITE, TOO_CLOSE on the coxa axis, TOO_FAR, TOO_CLOSE, JOINT_LIMIT).
        excess: (..., 6) float, how far outside: [m] beyond the reach for TOO_FAR, [m] inside
            the minimum reach for TOO_CLOSE (for a target on the coxa axis, the distance it
            lacks to the axis tolerance), [rad] beyond the limit of the worst joint for
            JOINT_LIMIT, ``inf`` for NOT_FINITE, 0 when ok.
        segment: (..., 6) int, the joint the failure concerns: 1 coxa, 2 femur, 3 tibia for
            JOINT_LIMIT (the worst one); 1 for TOO_CLOSE on the coxa axis; else 0.
        bound: (..., 6) float, the bound that was crossed: the maximum reach [m] (TOO_FAR),
            the minimum reach [m] (TOO_CLOSE), the joint limit [rad] (JOINT_LIMIT); else 0.
    """

    angles: np.ndarray
    ok: np.ndarray
    reason: np.ndarray
    excess: np.ndarray
    segment: np.ndarray
    bound: np.ndarray

    @property
    def all_ok(self) -> bool:
        """True when every leg (of every pose in a batch) reaches its target."""
        return bool(np.asarray(self.ok).all())

    def angles_or(self, previous: ArrayLike) -> np.ndarray:
        """(..., 6, 3) the solved angles of the legs that reach their targets, and
        ``previous`` [rad] for the others: a leg that cannot reach keeps its last valid angles."""
        return np.where(self.ok[..., None], self.angles, np.asarray(previous, float))

    def describe(self) -> list[str]:
        """One sentence per failing leg, e.g. ``'leg 2 (right_rear): target 0.031 m beyond
        reach (0.26 m max)'``; in a batch prefixed by the pose index, ``'pose (3,): ...'``."""
        out = []
        for idx in zip(*np.nonzero(~self.ok), strict=True):
            *pose, leg = (int(i) for i in idx)
            reason = Reason(int(self.reason[idx]))
            excess, bound, seg = float(self.excess[idx]), float(self.bound[idx]), self.segment[idx]
            if reason == Reason.TOO_FAR:
                what = f'target {excess:.3f} m beyond reach ({bound:.3g} m max)'
            elif reason == Reason.TOO_CLOSE and seg == 1:
                what = 'target on the coxa axis, where the coxa angle is undefined'
            elif reason == Reason.TOO_CLOSE:
                what = f'target {excess:.3f} m inside the minimum reach ({bound:.3g} m min)'
            elif reason == Reason.JOINT_LIMIT:
                side = 'upper' if bound > 0 else 'lower'
                what = (
                    f'{names.joint_name(leg, int(seg))} ({names.SEGMENTS[int(seg) - 1]}) '
                    f'needs {np.degrees(excess):.1f} deg beyond its {side} limit '
                    f'({bound:+.3f} rad = {np.degrees(bound):+.2f} deg)'
                )
            else:
                what = 'target is not finite (NaN or inf)'
            prefix = f'pose {tuple(pose)}, ' if pose else ''
            out.append(f'{prefix}leg {leg} ({names.LEG_NAMES[leg]}): {what}')
        return out


def _check_feet(feet: ArrayLike, what: str) -> np.ndarray:
    a = np.asarray(feet, dtype=float)
    if a.shape[-2:] != (names.NUM_LEGS, 3):
        raise ValueError(f'{what} must have shape (..., {names.NUM_LEGS}, 3), got {a.shape}')
    return a


class Kinematics:
    """Forward and inverse kinematics of the six legs and the body, from a :class:`RobotGeometry`.

    Every method takes and returns arrays with any number of leading (batch) dimensions and
    solves all six legs in one numpy pass.
    """

    def __init__(self, geometry: RobotGeometry) -> None:
        """:param geometry: the robot, from ``default_geometry()`` or ``parse_geometry()``."""
        self.geometry = geometry
        self._c = float(geometry.coxa_length)
        self._f = float(geometry.femur_length)
        self._t = float(geometry.tibia_length)
        self._mount_xyz = np.asarray(geometry.mount_xyz, float)  # (6, 3) in base_link
        self._mount_rot = np.asarray(geometry.mount_rotation, float)  # (6, 3, 3) mount -> base
        self._lower = np.asarray(geometry.lower, float)  # (6, 3)
        self._upper = np.asarray(geometry.upper, float)
        #: Reach of the femur-tibia pair from the femur axis [m].
        self.max_reach = self._f + self._t
        self.min_reach = abs(self._f - self._t)
        self._shell_min = max(self.min_reach, 1e-300)  # inner radius of the projection [m]

    # ----------------------------------------------------------------- forward kinematics
    def leg_fk(self, angles: ArrayLike) -> np.ndarray:
        """Feet (soles) in each leg's mount frame (..., 6, 3) [m] from angles (..., 6, 3) [rad]."""
        return self._leg_fk(_check_feet(angles, 'angles'))

    def _leg_fk(self, q: np.ndarray) -> np.ndarray:
        """:meth:`leg_fk` of angles already checked (a float array of shape (..., 6, 3))."""
        q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
        q23 = q2 + q3
        r = self._c + self._f * np.cos(q2) + self._t * np.sin(q23)
        out = np.empty(q.shape)  # = np.stack([r cos q1, r sin q1, z], -1), cheaper
        np.multiply(self._f, np.sin(q2), out=out[..., 2])
        out[..., 2] -= self._t * np.cos(q23)
        np.multiply(r, np.cos(q1), out=out[..., 0])
        np.multiply(r, np.sin(q1), out=out[..., 1])
        return out

    def mount_to_base(self, feet_mount: ArrayLike) -> np.ndarray:
        """Points (..., 6, 3) in each leg's mount frame -> ``base_link`` [m]."""
        return self._mount_to_base(_check_feet(feet_mount, 'feet_mount'))

    def _mount_to_base(self, p: np.ndarray) -> np.ndarray:
        """:meth:`mount_to_base` of points already checked."""
        out = np.einsum('kij,...kj->...ki', self._mount_rot, p)
        out += self._mount_xyz  # in place: the same sum, one array fewer
        return out

    def base_to_mount(self, feet_base: ArrayLike) -> np.ndarray:
        """Points (..., 6, 3) in ``base_link`` -> each leg's mount frame [m]."""
        p = _check_feet(feet_base, 'feet_base')
        return np.einsum('kji,...kj->...ki', self._mount_rot, p - self._mount_xyz)

    def fk(self, angles: ArrayLike) -> np.ndarray:
        """Feet (sole = foot frame origin) in ``base_link`` [m], (..., 6, 3), from angles [rad]."""
        # Checked once: leg_fk's output needs no second check.
        return self._mount_to_base(self._leg_fk(_check_feet(angles, 'angles')))

    # ----------------------------------------------------------------- inverse kinematics
    def leg_ik(self, feet_mount: ArrayLike) -> IKResult:
        """Joint angles for feet given in each leg's mount frame (..., 6, 3) [m].

        The coxa angle is ``gamma = atan2(y, x)`` (foot in front of the coxa axis, leg-plane
        ``r = hypot(x, y) > 0``).  A foot can also be reached *behind* the coxa axis (r < 0,
        e.g. femur pointing down and tibia tucked in), with the opposite coxa angle
        ``gamma -+ 180 deg``; that branch is used only where the first one fails and it
        succeeds, so every in-limit pose is recovered.  The knee is always up (|tibia| <= 90
        deg).  Never raises for a bad target: unreachable, out-of-limit and non-finite targets
        are reported per leg in the result (see :class:`IKResult`).
        """
        p = _check_feet(feet_mount, 'feet_mount')
        c, f, t = self._c, self._f, self._t
        finite = np.isfinite(p).all(axis=-1)
        if not finite.all():
            # A non-finite target is replaced by the foot of the zero pose (solves to zeros).
            p = np.where(finite[..., None], p, np.array([c + f, 0.0, -t]))
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        # Eq. (5), top view.
        rho = np.hypot(x, y)
        on_axis = rho < AXIS_TOLERANCE
        gamma = np.arctan2(y, x)
        if on_axis.any():
            gamma = np.where(on_axis, 0.0, gamma)
        front = self._solve_branch(gamma, rho, z, rho, on_axis, finite)
        if front.all_ok:
            return front
        # Some leg failed: try the foot behind the coxa axis, opposite coxa direction.
        back = self._solve_branch(
            np.where(gamma > 0, gamma - np.pi, gamma + np.pi), -rho, z, rho, on_axis, finite
        )
        use = ~front.ok & back.ok
        if not use.any():
            return front
        return IKResult(
            angles=np.where(use[..., None], back.angles, front.angles),
            ok=front.ok | use,
            reason=np.where(use, back.reason, front.reason),
            excess=np.where(use, back.excess, front.excess),
            segment=np.where(use, back.segment, front.segment),
            bound=np.where(use, back.bound, front.bound),
        )

    def _solve_branch(
        self,
        gamma: np.ndarray,
        r: np.ndarray,
        z: np.ndarray,
        rho: np.ndarray,
        on_axis: np.ndarray,
        finite: np.ndarray,
    ) -> IKResult:
        """Leg-plane IK for a chosen coxa angle ``gamma`` and signed leg-plane distance ``r``.

        All arrays (..., 6); ``rho``, ``on_axis`` and ``finite`` describe the original target
        and only feed the failure report.
        """
        f, t = self._f, self._t
        # Eq. (6), side view: signed horizontal offset from the femur axis, depth below it.
        d = r - self._c
        h = -z
        dist = np.hypot(d, h)
        too_far = dist > self.max_reach + REACH_TOLERANCE
        too_close = dist < self.min_reach - REACH_TOLERANCE
        # Project onto the reachable shell so the cosine rule always sees |arg| <= 1.
        reach = np.maximum(np.minimum(dist, self.max_reach), self._shell_min)
        # Eq. (7) with atan2 (keeps the sign), Eq. (8)-(10).
        alpha1 = np.arctan2(d, h)
        reach2 = reach * reach
        cos_a2 = (f * f - t * t + reach2) / (2.0 * f * reach)
        cos_b = (f * f + t * t - reach2) / (2.0 * f * t)
        alpha = alpha1 + np.arccos(np.minimum(np.maximum(cos_a2, -1.0), 1.0))
        beta = np.arccos(np.minimum(np.maximum(cos_b, -1.0), 1.0))
        femur = np.mod(alpha + np.pi / 2, 2 * np.pi) - np.pi  # alpha - 90 deg, in [-pi, pi)
        tibia = beta - np.pi / 2
        q = np.empty((*dist.shape, 3))  # = np.stack([gamma, femur, tibia], -1), cheaper
        q[..., 0] = gamma
        q[..., 1] = femur
        q[..., 2] = tibia
        # Joint limits.
        above = q - self._upper
        below = self._lower - q
        over = np.maximum(np.maximum(above, below), 0.0)  # (..., 6, 3) [rad]
        worst_over = over.max(axis=-1)
        limit_hit = worst_over > LIMIT_TOLERANCE
        q = np.minimum(np.maximum(q, self._lower), self._upper)  # only rounding when ok
        any_fail = too_far | too_close | limit_hit | on_axis | ~finite
        if not any_fail.any():  # the common case: every leg reaches its target
            zeros = np.zeros(dist.shape)
            return IKResult(
                angles=q,
                ok=~any_fail,
                reason=np.zeros(dist.shape, int),
                excess=zeros,
                segment=np.zeros(dist.shape, int),
                bound=zeros,
            )

        worst = over.argmax(axis=-1)
        pick = np.arange(3) == worst[..., None]  # one-hot of the worst joint
        limit = np.where(above > 0, self._upper, self._lower)
        limit_value = np.where(pick, limit, 0.0).sum(axis=-1)
        # Reasons: the first that applies wins, so the cases are applied last-first.
        shape = dist.shape
        reason = np.zeros(shape, dtype=int)
        excess = np.zeros(shape)
        segment = np.zeros(shape, dtype=int)
        bound = np.zeros(shape)
        cases = [
            (limit_hit, Reason.JOINT_LIMIT, worst_over, worst + 1, limit_value),
            (too_close, Reason.TOO_CLOSE, self.min_reach - dist, 0, self.min_reach),
            (too_far, Reason.TOO_FAR, dist - self.max_reach, 0, self.max_reach),
            (on_axis, Reason.TOO_CLOSE, AXIS_TOLERANCE - rho, 1, 0.0),
            (~finite, Reason.NOT_FINITE, np.inf, 0, 0.0),
        ]
        for mask, why, exc, seg, bnd in cases:  # five fixed cases, not a loop over legs
            reason = np.where(mask, int(why), reason)
            excess = np.where(mask, exc, excess)
            segment = np.where(mask, seg, segment)
            bound = np.where(mask, bnd, bound)
        return IKResult(
            angles=q,
            ok=reason == int(Reason.OK),
            reason=reason,
            excess=excess,
            segment=segment,
            bound=bound,
        )

    def ik(self, feet_base: ArrayLike) -> IKResult:
        """Joint angles for feet given in ``base_link`` (..., 6, 3) [m]."""
        return self.leg_ik(self.base_to_mount(feet_base))

    # ----------------------------------------------------------------- body kinematics
    def body_ik(self, feet_ground: ArrayLike, body_xyz: ArrayLike, rpy: ArrayLike) -> np.ndarray:
        """Eq. (1)-(4): feet in ``base_link`` for a posed body, (..., 6, 3) [m].

        :param feet_ground: (..., 6, 3) foot targets ``OB_n`` in the ground frame O [m].
        :param body_xyz: (..., 3) ``p = OO'``, the position of ``base_link`` in O [m].
        :param rpy: (..., 3) body attitude (roll, pitch, yaw) [rad], ``R = Rx Ry Rz``
            (REP 103 signs; see :mod:`hexapod_ros.core.geometry`).
        :returns: ``R^T (OB_n - p)``; subtracting the mount position gives Eq. (1)'s leg
            vector ``A_nB_n`` expressed in the body frame.
        """
        feet = _check_feet(feet_ground, 'feet_ground')
        p = np.asarray(body_xyz, dtype=float)
        a = np.asarray(rpy, dtype=float)
        if p.shape[-1:] != (3,) or a.shape[-1:] != (3,):
            raise ValueError(
                f'body_xyz and rpy must have shape (..., 3), got {p.shape}, {a.shape}'
            )
        rot = rpy_to_matrix(a[..., 0], a[..., 1], a[..., 2])  # (..., 3, 3) body -> ground
        return np.einsum('...ji,...kj->...ki', rot, feet - p[..., None, :])

    def solve(self, feet_ground: ArrayLike, body_xyz: ArrayLike, rpy: ArrayLike) -> IKResult:
        """Body IK then leg IK: joint angles for foot targets in O and a body pose (see
        :meth:`body_ik` for the arguments)."""
        return self.ik(self.body_ik(feet_ground, body_xyz, rpy))

    def neutral_feet(self, stance_radius: float = DEFAULT_STANCE_RADIUS) -> np.ndarray:
        """(6, 3) neutral feet in the ground frame O [m], for the body at zero offset/attitude.

        Each foot lies ``stance_radius`` [m] beyond its coxa axis along the mount direction,
        on the ground: ``mount_xy + stance_radius * (cos mount_yaw, sin mount_yaw)``, z = 0.
        """
        yaw = np.asarray(self.geometry.mount_yaw, float)
        feet = np.zeros((names.NUM_LEGS, 3))
        feet[:, 0] = self._mount_xyz[:, 0] + stance_radius * np.cos(yaw)
        feet[:, 1] = self._mount_xyz[:, 1] + stance_radius * np.sin(yaw)
        return feet
