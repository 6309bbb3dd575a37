"""Build the MuJoCo model of the hexapod from the package's URDF (no ROS).

The robot comes from the same URDF text everything else reads (``robot_model.expand_xacro()``):
MuJoCo's own URDF importer loads it into an :class:`mujoco.MjSpec`, and this module then edits the
spec to make a scene the simulator can drive:

- a ``<mujoco><compiler .../></mujoco>`` element is injected into the URDF before loading, so the
  fixed-joint links survive as bodies (``fusestatic="false"``: the six ``leg{k}_foot`` frames and
  ``imu_link``), visual geoms are kept for the viewer (``discardvisual="false"``), and masses come
  only from the URDF's ``<inertial>`` elements (``inertiafromgeom="false"``, so the massless foot
  links stay massless and the total mass is the URDF's);
- ``base_link`` gets a free joint (``base_free``); a floor plane at z = 0, a light and a sky;
  optionally a terrain course on the floor (:mod:`hexapod_ros.sim.terrain`: boxes with the
  floor's contact class and parameters, visible);
- one torque actuator (``motor``, gear 1) per revolute joint, named after its joint, with
  ``ctrlrange`` = ± the URDF effort limit;
- a site at each foot sole (``leg{k}_foot``: the tibia tip, the bottom of the contact sphere) and
  an IMU site (``imu``) at the URDF's ``imu_link`` with gyro, accelerometer and frame-quaternion
  sensors;
- contacts only between the robot and the floor (no self-collisions), with one set of contact
  parameters (friction, solref, solimp) on the floor and on every robot collision geom; robot
  collision geoms in geom group 3 (hidden in the viewer by default), visuals in group 1.

Angles: a URDF loaded into MuJoCo is in radians (MJCF's degree default does not apply); the
joint ranges are checked against ``robot_model.parse_geometry`` after compiling.

Sim-only settings (not robot numbers, so not in the URDF) are keyword arguments of
:func:`build_model` with documented defaults: control rate and maximum physics step, the joint
actuators' armature, damping and friction (the servo data and their sources are in
:mod:`hexapod_ros.sim.actuator`), integrator, solver, contact parameters.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from hexapod_ros import names
from hexapod_ros.core import robot_model
from hexapod_ros.core.robot_model import RobotGeometry
from hexapod_ros.sim import actuator
from hexapod_ros.sim.actuator import ActuatorSettings
from hexapod_ros.sim.terrain import FLAT, Terrain

#: Name of the free joint that carries ``base_link``.
FREE_JOINT = 'base_free'
#: Name of the floor geom.
FLOOR_GEOM = 'floor'
#: Sensor names on the IMU site.
IMU_GYRO = 'imu_gyro'
IMU_ACCEL = 'imu_accel'
IMU_QUAT = 'imu_quat'

#: Paper: Gazebo default friction mu1 = mu2 = 1.0.
DEFAULT_FRICTION = 1.0
DEFAULT_CONTROL_RATE = 300.0
DEFAULT_MAX_TIMESTEP = 1e-3
#: Reflected rotor inertia added to every leg joint [kg m^2]: the servo's (see
#: :mod:`hexapod_ros.sim.actuator`, Harmonic Drive FHA-14C-100: 0.20 kg m^2 at the output).
DEFAULT_ARMATURE = actuator.ARMATURE
#: Contact softness: time constant 5 ms (>= 2 physics steps), critically damped.
DEFAULT_SOLREF = (0.005, 1.0)
DEFAULT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)

_COMPILER_ATTRS = {
    'discardvisual': 'false',
    'fusestatic': 'false',
    'inertiafromgeom': 'false',
    'strippath': 'false',
    'balanceinertia': 'false',
}

#: Geom groups: the URDF importer puts visuals in group 1; robot collision geoms go to group 3,
#: which the viewer hides by default (as mujoco_menagerie's models do); the floor stays in 0.
_FLOOR_GROUP = 0
_ROBOT_COLLISION_GROUP = 3
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 0, 1
_FLOOR_CONTYPE, _FLOOR_CONAFFINITY = 1, 0


class ModelError(RuntimeError):
    """The URDF could not be turned into the MuJoCo model the simulator expects."""


@dataclass(frozen=True)
class HexapodModel:
    """The compiled MuJoCo model and the ids and addresses the simulator uses every step.

    Joint-indexed arrays are (18,) in ``names.JOINT_NAMES`` order (leg-major); leg-indexed
    arrays are (6,) in leg order k = 0..5.

    Attributes:
        model: the compiled :class:`mujoco.MjModel` (treat its structure as read-only).
        geometry: the :class:`RobotGeometry` parsed from the same URDF text.
        joint_qpos_adr: (18,) addresses of the joint angles in ``qpos``.
        joint_dof_adr: (18,) addresses of the joint velocities in ``qvel``.
        actuator_ids: (18,) motor ids; the motor of joint i is named ``JOINT_NAMES[i]``.
        effort_limit: (18,) the URDF effort limits [N m] (= the motors' ctrlrange).
        lower, upper: (18,) joint ranges [rad].
        free_qpos_adr: ``qpos`` address of the free joint (xyz, then quaternion w x y z); -1
            when the base is fixed.
        free_dof_adr: ``qvel`` address of the free joint (linear world, then angular body); -1
            when the base is fixed.
        base_body_id: body id of ``base_link``.
        foot_site_ids: (6,) ids of the sole sites ``leg{k}_foot``.
        foot_geom_ids: (6,) ids of the foot contact spheres.
        tibia_geom_ids: (6,) ids of the tibia collision cylinders.
        geom_leg: (ngeom,) leg index whose foot a geom counts as for contacts (the foot sphere and
            the tibia cylinder), -1 for every other geom.
        floor_geom_id: id of the floor plane.
        ground_geom_ids: ids of the floor plane and of every terrain geom (what the feet stand
            on: foot contacts count forces from all of them).
        is_ground: (ngeom,) bool, True for the geoms of ``ground_geom_ids``.
        contact_geom_ids: ids of every robot geom that can touch the floor (for friction).
        imu_site_id: id of the ``imu`` site.
        imu_gyro_adr, imu_accel_adr, imu_quat_adr: ``sensordata`` addresses (3, 3, 4 values).
        n_substeps: physics steps per control step.
        control_period: seconds per control step (= timestep * n_substeps).
        actuator: the actuator settings the joints were built with (armature, and the damping
            and friction added to the URDF's).
        terrain: the terrain course on the floor (``flat``: none).
    """

    model: mujoco.MjModel
    geometry: RobotGeometry
    joint_qpos_adr: np.ndarray
    joint_dof_adr: np.ndarray
    actuator_ids: np.ndarray
    effort_limit: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    free_qpos_adr: int
    free_dof_adr: int
    base_body_id: int
    foot_site_ids: np.ndarray
    foot_geom_ids: np.ndarray
    tibia_geom_ids: np.ndarray
    geom_leg: np.ndarray
    floor_geom_id: int
    ground_geom_ids: np.ndarray
    is_ground: np.ndarray
    contact_geom_ids: np.ndarray
    imu_site_id: int
    imu_gyro_adr: int
    imu_accel_adr: int
    imu_quat_adr: int
    n_substeps: int
    control_period: float
    actuator: ActuatorSettings = actuator.DEFAULT_SETTINGS
    terrain: Terrain = FLAT

    @property
    def timestep(self) -> float:
        """Physics step [s]."""
        return float(self.model.opt.timestep)

    @property
    def fixed_base(self) -> bool:
        """True when ``base_link`` is welded to the world (no free joint)."""
        return self.free_qpos_adr < 0

    @property
    def total_mass(self) -> float:
        """Sum of all body masses [kg]."""
        return float(self.model.body_mass.sum())


def substeps_for(control_rate: float, max_timestep: float) -> tuple[int, float]:
    """Physics steps per control step and the physics step [s].

    n = ceil(control_period / max_timestep), timestep = control_period / n, so that n physics
    steps make exactly one control period (300 Hz, 1 ms -> 4 steps of 0.8333 ms).
    """
    if not (math.isfinite(control_rate) and control_rate > 0):
        raise ValueError(f'control_rate must be a positive number [Hz], got {control_rate}')
    if not (math.isfinite(max_timestep) and max_timestep > 0):
        raise ValueError(f'max_timestep must be a positive number [s], got {max_timestep}')
    period = 1.0 / control_rate
    n = max(1, math.ceil(period / max_timestep - 1e-9))
    return n, period / n


def inject_compiler(urdf_xml: str, attrs: dict[str, str] | None = None) -> str:
    """Return ``urdf_xml`` with a ``<mujoco><compiler .../></mujoco>`` element in ``<robot>``.

    An existing ``<mujoco>`` / ``<compiler>`` element is kept and its attributes overridden.
    """
    root = ET.fromstring(urdf_xml)
    if root.tag != 'robot':
        raise ModelError(f'expected a URDF <robot> root element, got <{root.tag}>')
    mj = root.find('mujoco')
    if mj is None:
        mj = ET.Element('mujoco')
        root.insert(0, mj)
    compiler = mj.find('compiler')
    if compiler is None:
        compiler = ET.SubElement(mj, 'compiler')
    for key, value in (attrs or _COMPILER_ATTRS).items():
        compiler.set(key, value)
    return ET.tostring(root, encoding='unicode')


def _add_scene(
    spec: mujoco.MjSpec, friction: float, solref, solimp, condim: int, terrain: Terrain
) -> None:
    spec.add_texture(
        name='sky',
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.55, 0.7, 0.9],
        rgb2=[0.1, 0.15, 0.25],
        width=256,
        height=256,
    )
    spec.add_texture(
        name='grid',
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.25, 0.28, 0.3],
        rgb2=[0.32, 0.35, 0.38],
        width=512,
        height=512,
    )
    mat = spec.add_material(name='grid', texrepeat=[8, 8], reflectance=0.1)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = 'grid'
    world = spec.worldbody
    world.add_light(name='sun', pos=[0, 0, 3], dir=[0, 0, -1], castshadow=True)
    # The floor plane and the terrain's boxes are one ground: the same contact class and
    # parameters (sliding, torsional, rolling friction; MuJoCo solref / solimp).
    ground = dict(
        friction=[friction, 0.005, 0.0001],
        solref=list(solref),
        solimp=list(solimp),
        condim=condim,
        contype=_FLOOR_CONTYPE,
        conaffinity=_FLOOR_CONAFFINITY,
        group=_FLOOR_GROUP,
    )
    world.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        pos=[0, 0, 0],
        material='grid',
        **ground,
    )
    terrain.add_to(world, **ground)


def build_model(
    urdf_xml: str | None = None,
    *,
    control_rate: float = DEFAULT_CONTROL_RATE,
    max_timestep: float = DEFAULT_MAX_TIMESTEP,
    friction: float = DEFAULT_FRICTION,
    armature: float = DEFAULT_ARMATURE,
    joint_damping: float = actuator.JOINT_DAMPING,
    joint_friction: float = actuator.JOINT_FRICTION,
    solref: tuple[float, float] = DEFAULT_SOLREF,
    solimp: tuple[float, ...] = DEFAULT_SOLIMP,
    condim: int = 3,
    integrator: mujoco.mjtIntegrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    solver: mujoco.mjtSolver = mujoco.mjtSolver.mjSOL_NEWTON,
    cone: mujoco.mjtCone = mujoco.mjtCone.mjCONE_PYRAMIDAL,
    iterations: int = 100,
    fixed_base_xyz: tuple[float, float, float] | None = None,
    terrain: Terrain | None = None,
) -> HexapodModel:
    """Compile the hexapod scene from URDF text (default: the package's expanded xacro).

    Args:
        urdf_xml: URDF text; ``None`` uses ``robot_model.expand_xacro()``.
        control_rate: PID control rate [Hz]; the physics step divides its period exactly.
        max_timestep: largest physics step allowed [s].
        friction: sliding friction coefficient of floor and robot geoms (the paper: 1.0).
        armature: reflected rotor inertia of every leg joint [kg m^2] (sim setting, see
            :mod:`hexapod_ros.sim.actuator`).
        joint_damping: viscous damping added to the URDF's [N m s/rad] (sim setting).
        joint_friction: Coulomb friction (``frictionloss``) added to the URDF's [N m] (sim
            setting).
        solref, solimp: MuJoCo contact softness of floor and robot collision geoms.
        condim: contact dimension (3: normal + 2D sliding friction).
        integrator, solver, cone, iterations: MuJoCo ``<option>`` settings.
        fixed_base_xyz: ``None`` (default): ``base_link`` moves freely (free joint). A position
            [m]: ``base_link`` is welded to the world there, level (a robot on a test stand);
            ``HexapodModel.free_qpos_adr`` and ``free_dof_adr`` are then -1.
        terrain: the course on the floor (:class:`hexapod_ros.sim.terrain.Terrain`); ``None``
            = the flat floor.

    Returns:
        A :class:`HexapodModel`.

    Raises:
        ModelError: the URDF lacks a joint, link or limit this package needs, or MuJoCo did not
            read the joint ranges in radians.
    """
    if urdf_xml is None:
        urdf_xml = robot_model.expand_xacro()
    if not (math.isfinite(friction) and friction >= 0):
        raise ValueError(f'friction must be a finite number >= 0, got {friction}')
    settings = ActuatorSettings(armature, joint_damping, joint_friction)
    geometry = robot_model.parse_geometry(urdf_xml)
    n_substeps, timestep = substeps_for(control_rate, max_timestep)

    spec = mujoco.MjSpec.from_string(inject_compiler(urdf_xml))
    spec.modelname = 'hexapod'
    spec.option.timestep = timestep
    spec.option.integrator = integrator
    spec.option.solver = solver
    spec.option.cone = cone
    spec.option.iterations = iterations

    base = spec.body(names.BASE_LINK)
    if base is None:
        raise ModelError(f'the URDF has no link {names.BASE_LINK!r}')
    if fixed_base_xyz is None:
        base.add_freejoint(name=FREE_JOINT)
    else:
        base.pos = [float(v) for v in fixed_base_xyz]

    # Contacts: only robot <-> floor; one set of contact parameters everywhere.
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _ROBOT_CONAFFINITY
            geom.friction = [friction, 0.005, 0.0001]
            geom.solref = list(solref)
            geom.solimp = list(solimp)
            geom.condim = condim
            geom.group = _ROBOT_COLLISION_GROUP
    terrain = Terrain() if terrain is None else terrain
    _add_scene(spec, friction, solref, solimp, condim, terrain)

    effort = geometry.effort.reshape(-1)
    for i, jname in enumerate(names.JOINT_NAMES):
        joint = spec.joint(jname)
        if joint is None:
            raise ModelError(f'the URDF has no joint {jname!r}')
        joint.armature = settings.armature
        damping = np.array(joint.damping, dtype=float).reshape(-1)
        damping[0] += settings.joint_damping
        joint.damping = damping
        joint.frictionloss = joint.frictionloss + settings.joint_friction
        act = spec.add_actuator(name=jname, target=jname)
        act.set_to_motor()
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gear = [1.0, 0, 0, 0, 0, 0]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-effort[i], effort[i]]

    for foot in names.FOOT_LINKS:
        body = spec.body(foot)
        if body is None:
            raise ModelError(f'the URDF link {foot!r} did not survive as a MuJoCo body')
        body.add_site(
            name=foot, pos=[0, 0, 0], size=[0.005, 0, 0], rgba=[0.1, 0.9, 0.2, 1], group=3
        )
    imu_body = spec.body('imu_link') or base
    imu_body.add_site(name=names.IMU_SITE, pos=[0, 0, 0], size=[0.008, 0, 0], group=3)
    for sname, stype in (
        (IMU_GYRO, mujoco.mjtSensor.mjSENS_GYRO),
        (IMU_ACCEL, mujoco.mjtSensor.mjSENS_ACCELEROMETER),
        (IMU_QUAT, mujoco.mjtSensor.mjSENS_FRAMEQUAT),
    ):
        spec.add_sensor(
            name=sname, type=stype, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=names.IMU_SITE
        )

    try:
        model = spec.compile()
    except ValueError as err:
        raise ModelError(f'MuJoCo could not compile the hexapod URDF: {err}') from err
    return _index(model, geometry, n_substeps, timestep * n_substeps, settings, terrain)


def _collision_geom_of(model: mujoco.MjModel, body_id: int) -> int:
    ids = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] == body_id and model.geom_conaffinity[g]
    ]
    if len(ids) != 1:
        raise ModelError(
            f'body {model.body(body_id).name!r}: expected one collision geom, found {len(ids)}'
        )
    return ids[0]


def _index(
    model: mujoco.MjModel,
    geometry: RobotGeometry,
    n_substeps: int,
    control_period: float,
    settings: ActuatorSettings,
    terrain: Terrain,
) -> HexapodModel:
    jids = np.array([model.joint(j).id for j in names.JOINT_NAMES])
    if not np.all(model.jnt_type[jids] == mujoco.mjtJoint.mjJNT_HINGE):
        raise ModelError('all 18 leg joints must compile to hinge joints')
    lower = geometry.lower.reshape(-1)
    upper = geometry.upper.reshape(-1)
    rng = model.jnt_range[jids]
    if not np.allclose(rng, np.stack([lower, upper], axis=1), atol=1e-9):
        raise ModelError(
            f'MuJoCo joint ranges {rng.tolist()} differ from the URDF limits '
            '(degrees read as radians?)'
        )
    free_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, FREE_JOINT)
    tibia_bodies = [model.body(names.link_name(k, 'tibia')).id for k in range(names.NUM_LEGS)]
    foot_bodies = [model.body(f).id for f in names.FOOT_LINKS]
    foot_geoms = np.array([_collision_geom_of(model, b) for b in foot_bodies])
    tibia_geoms = np.array([_collision_geom_of(model, b) for b in tibia_bodies])
    geom_leg = np.full(model.ngeom, -1, dtype=np.int64)
    geom_leg[foot_geoms] = np.arange(names.NUM_LEGS)
    geom_leg[tibia_geoms] = np.arange(names.NUM_LEGS)
    floor = model.geom(FLOOR_GEOM).id
    n_terrain = len(terrain.boxes())
    ground = np.array([floor] + [model.geom(f'terrain{i}').id for i in range(n_terrain)])
    is_ground = np.zeros(model.ngeom, dtype=bool)
    is_ground[ground] = True
    contact_geoms = np.array(
        [g for g in range(model.ngeom) if model.geom_conaffinity[g] or model.geom_contype[g]]
    )
    return HexapodModel(
        model=model,
        geometry=geometry,
        joint_qpos_adr=model.jnt_qposadr[jids].copy(),
        joint_dof_adr=model.jnt_dofadr[jids].copy(),
        actuator_ids=np.array([model.actuator(j).id for j in names.JOINT_NAMES]),
        effort_limit=geometry.effort.reshape(-1).copy(),
        lower=lower.copy(),
        upper=upper.copy(),
        free_qpos_adr=int(model.jnt_qposadr[free_id]) if free_id >= 0 else -1,
        free_dof_adr=int(model.jnt_dofadr[free_id]) if free_id >= 0 else -1,
        base_body_id=model.body(names.BASE_LINK).id,
        foot_site_ids=np.array([model.site(f).id for f in names.FOOT_LINKS]),
        foot_geom_ids=foot_geoms,
        tibia_geom_ids=tibia_geoms,
        geom_leg=geom_leg,
        floor_geom_id=floor,
        ground_geom_ids=ground,
        is_ground=is_ground,
        contact_geom_ids=contact_geoms,
        imu_site_id=model.site(names.IMU_SITE).id,
        imu_gyro_adr=int(model.sensor_adr[model.sensor(IMU_GYRO).id]),
        imu_accel_adr=int(model.sensor_adr[model.sensor(IMU_ACCEL).id]),
        imu_quat_adr=int(model.sensor_adr[model.sensor(IMU_QUAT).id]),
        n_substeps=n_substeps,
        control_period=control_period,
        actuator=settings,
        terrain=terrain,
    )
