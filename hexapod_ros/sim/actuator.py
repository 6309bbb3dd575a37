"""The joint actuators: a real servo class, and the sim settings derived from its data.

The URDF gives every joint a 30 N m effort limit and a 3 rad/s velocity limit (the original's
values). That is the class of a geared servo actuator with a reduction of about 100:1, and such a
drive brings two things the bare URDF joint lacks:

1. **Reflected rotor inertia** (MuJoCo's joint ``armature``): the motor's rotor (with encoder and
   the gear's input stage) turns N times faster than the joint, so at the joint it weighs
   ``J_rotor * N^2``. For a 100:1 drive this dominates the link inertia of a leg this size (the
   tibia's own is about 5e-3 kg m^2 about the knee).
2. **A torque-speed limit**: the drive's current loop holds a commanded torque until the back-EMF
   uses up the supply voltage. Modelled as a DC motor at constant voltage: the torque available
   while *motoring* (torque and velocity of the same sign) falls linearly from the stall torque at
   standstill to zero at the no-load speed; *braking* (opposite signs) keeps the full limit.
   With the URDF's numbers, ``tau * sign(qdot) <= effort * (1 - |qdot| / velocity)``, so a joint
   under full effort cannot run past its velocity limit; past it (pulled by gravity) the line
   goes negative, the back-EMF brakes the joint (:func:`torque_bounds`).

The servo class
---------------
Harmonic Drive FHA-14C-100, a hollow-shaft AC servo actuator (brushless motor + 100:1 Harmonic
Drive strain-wave gear), from the manufacturer's *FHA-C mini series AC servo actuator manual*,
section 1-4 "Specifications" (100 V / 200 V AC version, incremental encoder):

- maximum torque 28 N m (the URDF effort: 30 N m); allowable continuous torque 6.8 N m;
- maximum speed 58 r/min = 6.1 rad/s (the URDF velocity: 3 rad/s);
- reduction ratio 100;
- inertia moment at the output shaft J (GD^2/4) 0.20 kg m^2 (2.0 kgf cm s^2);
- mass 1.2 kg.

Its maximum torque matches the URDF effort; its speed is twice the URDF velocity, which stays the
binding limit here (the xacro is the only source of robot numbers: the torque-speed line uses
the URDF's effort and velocity). The inertia is published at the output shaft, i.e. already
``J_rotor * N^2``: the rotor side is ``0.20 / 100^2 = 2.0e-5 kg m^2``.

Joint damping and friction: the manual publishes neither. Viscous damping from the back-EMF is
what the torque-speed limit models (a current-controlled drive cancels it below the no-load
speed), so none is added. A strain-wave gear does have Coulomb friction (identified at 5.6 N m
on the larger eRob80:100 by Rhoban's BAM actuator models, ``bam/params/erob80_100/m1.json``),
but without a published figure for this size the default is 0, as the paper's Gazebo joints;
``joint_friction`` and ``joint_damping`` are there to study it.

Numerical notes: the PID torque is held over a whole control period T (1/300 s), so its
derivative term ``-kd * qdot`` is an explicit update, stable only while ``kd < ~2 (I + armature)
/ T``: about 120 N m s/rad with this servo's 0.20 kg m^2 (about 6 with the former 5e-3 kg m^2,
a numerical setting, not a servo). The torque-speed line is itself a speed-dependent torque of
slope ``effort / velocity`` = 10 N m s/rad; the simulation therefore applies it at every physics
step (0.83 ms), not once per control period.

Pure numpy, no ROS, no MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class ServoData:
    """Published data of a servo actuator (output side).

    :param name: the product.
    :param source: where the numbers come from.
    :param max_torque: peak output torque [N m].
    :param max_speed: maximum output speed [rad/s].
    :param gear_ratio: reduction ratio N (motor turns per output turn).
    :param output_inertia: rotor-side inertia seen at the output, ``J_rotor * N^2`` [kg m^2].
    """

    name: str
    source: str
    max_torque: float
    max_speed: float
    gear_ratio: float
    output_inertia: float

    @property
    def rotor_inertia(self) -> float:
        """Rotor-side inertia at the motor shaft [kg m^2]: ``output_inertia / N^2``."""
        return self.output_inertia / self.gear_ratio**2

    @property
    def reflected_inertia(self) -> float:
        """``rotor_inertia * N^2`` [kg m^2], the joint armature (= ``output_inertia``)."""
        return self.rotor_inertia * self.gear_ratio**2


#: Harmonic Drive FHA-14C-100 (see the module docstring).
FHA_14C_100 = ServoData(
    name='Harmonic Drive FHA-14C-100',
    source='Harmonic Drive LLC, FHA-C mini series AC servo actuator manual, section 1-4 '
    'Specifications (100/200 V AC, incremental encoder)',
    max_torque=28.0,
    max_speed=58.0 * 2.0 * math.pi / 60.0,
    gear_ratio=100.0,
    output_inertia=0.20,
)

#: The servo every joint gets.
SERVO = FHA_14C_100
#: Joint armature [kg m^2]: the servo's reflected rotor inertia.
ARMATURE = SERVO.reflected_inertia
#: Viscous joint damping added to the URDF's [N m s/rad] (see the module docstring: none).
JOINT_DAMPING = 0.0
#: Coulomb joint friction (MuJoCo ``frictionloss``) added to the URDF's [N m] (none published).
JOINT_FRICTION = 0.0
#: The torque-speed limit is on by default.
TORQUE_SPEED_LIMIT = True


@dataclass(frozen=True)
class ActuatorSettings:
    """The sim-only actuator settings of the 18 joints (not robot numbers: not in the URDF).

    :param armature: reflected rotor inertia added to every leg joint [kg m^2].
    :param joint_damping: viscous damping added to the URDF's ``<dynamics damping>``
        [N m s/rad].
    :param joint_friction: Coulomb friction added to the URDF's ``<dynamics friction>`` [N m]
        (MuJoCo ``frictionloss``).
    :raises ValueError: a value is not a finite number >= 0.

    The torque-speed limit is a setting of the :class:`~hexapod_ros.sim.simulation.Simulation`
    (default :data:`TORQUE_SPEED_LIMIT`), not of the model.
    """

    armature: float = ARMATURE
    joint_damping: float = JOINT_DAMPING
    joint_friction: float = JOINT_FRICTION

    def __post_init__(self) -> None:
        for name, unit in (
            ('armature', 'kg m^2'),
            ('joint_damping', 'N m s/rad'),
            ('joint_friction', 'N m'),
        ):
            object.__setattr__(self, name, check_setting(name, getattr(self, name), unit))


def check_setting(name: str, value: float, unit: str) -> float:
    """``value`` as a float if it is a finite number >= 0, else ValueError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a finite number >= 0 [{unit}], got {value!r}') from None
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f'{name} must be a finite number >= 0 [{unit}], got {value!r}')
    return v


#: The default actuator settings (the servo's armature, no added damping or friction).
DEFAULT_SETTINGS = ActuatorSettings()


def torque_bounds(
    qdot: ArrayLike, stall: ArrayLike, no_load: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """The range of torque the drive can give at speed ``qdot``: ``(lower, upper)`` [N m].

    Against the motion (braking) the full ``stall`` torque; along it (motoring) the DC-motor
    line ``stall * (1 - |qdot| / no_load)``, which is zero at the no-load speed and, beyond it,
    negative: a motor driven faster than its no-load speed generates more back-EMF than the
    supply and brakes (down to the full ``-stall``), so gravity cannot run a joint far past it.

    :param qdot: (n,) joint velocities [rad/s].
    :param stall: (n,) stall torques [N m]; :param no_load: (n,) no-load speeds [rad/s], > 0.
    :returns: (n,) lower and (n,) upper bounds, ``-stall <= lower <= upper <= stall``.
    """
    v = np.asarray(qdot, dtype=float)
    s = np.asarray(stall, dtype=float)
    # np.minimum / np.maximum: np.clip's Python wrapper costs more than the arithmetic here
    # (4 times per control step); the same values, NaN included
    along = s * np.minimum(np.maximum(1.0 - np.abs(v) / np.asarray(no_load, dtype=float), -1.0),
                           1.0)
    upper = np.where(v > 0.0, along, s)
    lower = np.where(v < 0.0, -along, -s)
    return lower, upper


def torque_speed_limit(
    tau: ArrayLike, qdot: ArrayLike, stall: ArrayLike, no_load: ArrayLike
) -> np.ndarray:
    """``tau`` clipped to what the drive gives at speed ``qdot`` (:func:`torque_bounds`).

    Vectorised over the joints; all arguments (n,) or scalars. Returns a new array [N m].
    """
    lower, upper = torque_bounds(qdot, stall, no_load)
    return np.minimum(np.maximum(np.asarray(tau, dtype=float), lower), upper)


class TorqueSpeedLimit:
    """:func:`torque_speed_limit` for fixed ``stall`` and ``no_load``, bit for bit the same
    values, computed in preallocated buffers (the simulation calls it at every physics step).

    The two bounds are one (2, n) computation: row 0 the upper bound from the speed along +,
    ``fmax(qdot, 0) / no_load``, row 1 the lower from the speed along -, the same as
    ``fmin(qdot, 0) / -no_load``. A joint moving the other way (or at rest, or NaN: ``fmax`` and
    ``fmin`` drop it) has speed 0 there, so its factor is ``1 - 0 = 1`` and its bound exactly
    ``+stall`` / ``-stall``, as :func:`torque_bounds` selects; negating an operand of a division
    or a product negates the result bit for bit, so ``(-stall) * c`` is ``-(stall * c)``. With
    ``no_load > 0`` the factor is at most 1, so its clip at +1 is left out. For a ``stall``
    that is not finite or a ``no_load`` that is not finite and > 0 (where NaN bounds can arise
    and the sign of a NaN could differ) the call is :func:`torque_speed_limit` itself.

    :param stall: (n,) stall torques [N m]; :param no_load: (n,) no-load speeds [rad/s].
    """

    def __init__(self, stall: ArrayLike, no_load: ArrayLike) -> None:
        self._stall, self._no_load = (
            np.array(a, dtype=float).reshape(-1)
            for a in np.broadcast_arrays(np.asarray(stall, float), np.asarray(no_load, float)))
        # where the identities above hold (and no bound can be NaN)
        self._exact = bool(np.all(np.isfinite(self._stall)) and np.all(self._no_load > 0.0)
                           and np.all(np.isfinite(self._no_load)))
        # The constants as whole (2, n) arrays: a ufunc on same-shape arrays costs less than
        # one that broadcasts a scalar or a row.
        shape = (2, self._stall.size)
        self._zero = np.zeros(self._stall.size)
        self._one, self._minus_one = np.ones(shape), -np.ones(shape)
        self._no_load2 = np.stack([self._no_load, -self._no_load])
        self._stall2 = np.stack([self._stall, -self._stall])
        self._bounds = np.empty(shape)
        self._upper, self._lower = self._bounds  # row views
        self._out = np.empty(self._stall.size)

    def __call__(self, tau: np.ndarray, qdot: np.ndarray, out: np.ndarray | None = None
                 ) -> np.ndarray:
        """``tau`` [N m] clipped at speed ``qdot`` [rad/s], both (n,) float arrays, into
        ``out`` ((n,); default a buffer of this object, overwritten by the next call)."""
        if out is None:
            out = self._out
        if not self._exact:
            out[...] = torque_speed_limit(tau, qdot, self._stall, self._no_load)
            return out
        b, upper, lower = self._bounds, self._upper, self._lower
        np.fmax(qdot, self._zero, out=upper)
        np.fmin(qdot, self._zero, out=lower)
        np.divide(b, self._no_load2, out=b)  # the speeds along + and along -, / no_load
        np.subtract(self._one, b, out=b)
        np.maximum(b, self._minus_one, out=b)
        np.multiply(self._stall2, b, out=b)
        np.maximum(tau, lower, out=out)
        return np.minimum(out, upper, out=out)
