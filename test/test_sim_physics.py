"""The MuJoCo simulation under PID effort control (hexapod_ros.sim.simulation): standing,
joint tracking, contact forces, accessors and divergence detection."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from hexapod_ros import names
from hexapod_ros.core.kinematics import DEFAULT_BODY_HEIGHT
from hexapod_ros.core.pid import PAPER_GAINS, PIDGains
from hexapod_ros.sim.model import HexapodModel, build_model
from hexapod_ros.sim.simulation import FRICTIONLESS, Simulation
from hexapod_ros.tools.criteria import tilt_deg

pytestmark = pytest.mark.sim

#: A stiffer set for comparison. kd is limited by the 300 Hz sample rate: a held torque
#: -kd * qdot over 1/300 s is stable only while kd < ~2 (I + armature) * 300; with the servo's
#: armature (0.2 kg m^2, hexapod_ros.sim.actuator) that bound is about 120.
STIFF_GAINS = PIDGains(kp=400.0, ki=50.0, kd=4.0)
GAIN_SETS = {'paper': PAPER_GAINS, 'stiff': STIFF_GAINS}
STAND_SECONDS = 3.0


@pytest.fixture(scope='module')
def hm_fixed() -> HexapodModel:
    """The robot on a test stand: base welded 0.5 m above the floor, feet in the air."""
    return build_model(fixed_base_xyz=(0.0, 0.0, 0.5))


@dataclass
class StandResult:
    height: float
    tilt_deg: float
    contacts: np.ndarray
    total_normal: float
    weight: float
    joint_error: np.ndarray
    diverged: str | None
    imu: tuple[np.ndarray, np.ndarray, np.ndarray]


def _stand(hm: HexapodModel, pose: np.ndarray, gains: PIDGains) -> StandResult:
    sim = Simulation(hm, gains.kp, gains.ki, gains.kd)
    sim.reset(joint_angles=pose)
    sim.run(STAND_SECONDS)
    xyz, _ = sim.base_pose()
    contacts = sim.foot_contacts()
    return StandResult(
        height=float(xyz[2]),
        tilt_deg=float(tilt_deg(sim.base_rotation())),
        contacts=contacts,
        total_normal=float(contacts.sum()),
        weight=float(hm.total_mass * -hm.model.opt.gravity[2]),
        joint_error=sim.targets - sim.joint_positions(),
        diverged=sim.divergence_reason(),
        imu=sim.imu(),
    )


@pytest.fixture(scope='module')
def stands(hm: HexapodModel, stand_pose: np.ndarray) -> dict[str, StandResult]:
    out = {name: _stand(hm, stand_pose, g) for name, g in GAIN_SETS.items()}
    for name, r in out.items():
        g = GAIN_SETS[name]
        err = np.degrees(r.joint_error.reshape(6, 3))
        print(
            f'\n[{name} kp={g.kp} ki={g.ki} kd={g.kd}] after {STAND_SECONDS} s: body height '
            f'{r.height:.4f} m (commanded {DEFAULT_BODY_HEIGHT}), sag '
            f'{(DEFAULT_BODY_HEIGHT - r.height) * 1000:.2f} mm; tracking error (target - q) '
            f'coxa {np.abs(err[:, 0]).max():.3f} deg, femur {err[:, 1].mean():+.3f} deg, '
            f'tibia {err[:, 2].mean():+.3f} deg; contact sum {r.total_normal:.2f} N vs weight '
            f'{r.weight:.2f} N'
        )
    return out


@pytest.mark.parametrize('gains', GAIN_SETS)
def test_stand_stays_up_and_level(stands, gains: str) -> None:
    r = stands[gains]
    assert r.diverged is None, f'{gains}: the stand must not diverge ({r.diverged})'
    assert r.height > 0.05, f'{gains}: body height must stay > 0.05 m, got {r.height:.4f}'
    assert r.tilt_deg < 10.0, f'{gains}: tilt must stay < 10 deg, got {r.tilt_deg:.2f}'


@pytest.mark.parametrize('gains', GAIN_SETS)
def test_stand_all_six_feet_carry_the_weight(stands, gains: str) -> None:
    r = stands[gains]
    assert np.all(r.contacts > 0), f'{gains}: all six feet must touch, got {r.contacts}'
    assert abs(r.total_normal - r.weight) < 0.05 * r.weight, (
        f'{gains}: contact normal sum {r.total_normal:.2f} N must be within 5 % of the '
        f'weight {r.weight:.2f} N'
    )


@pytest.mark.parametrize('gains', GAIN_SETS)
def test_stand_height_close_to_commanded(stands, gains: str) -> None:
    r = stands[gains]
    sag = DEFAULT_BODY_HEIGHT - r.height
    # Under load the joints give way by tau / kp; the body must sag, but by centimetres at most.
    assert 0.0 < sag < 0.02, (
        f'{gains}: sag (commanded - measured height) expected in (0, 0.02) m, got {sag:.4f} m'
    )


def test_stiffer_gains_sag_less(stands) -> None:
    paper, stiff = stands['paper'], stands['stiff']
    assert stiff.height > paper.height, (
        f'stiffer gains must sag less: paper {paper.height:.4f} m, stiff {stiff.height:.4f} m'
    )


def test_stand_femur_carries_the_load(stands) -> None:
    # The floor pushes each sole up, outboard of the femur axis: the knee is pushed up relative
    # to the sagging body, so the femur angle (positive lifts the knee) overshoots its target.
    err = stands['paper'].joint_error.reshape(6, 3)[:, 1]
    assert np.all(err < 0), f'femur error (target - q) must be < 0 on all legs, got {err}'


def test_imu_at_rest(stands) -> None:
    quat, gyro, accel = stands['paper'].imu
    g = 9.81
    assert abs(accel[2] - g) < 0.05 * g and np.linalg.norm(accel[:2]) < 0.05 * g, (
        f'at rest the accelerometer must read +g up, got {accel}'
    )
    assert np.linalg.norm(gyro) < 1e-2, f'at rest the gyro must read ~0, got {gyro}'
    assert abs(abs(quat[3]) - 1.0) < 1e-3, f'level stand: quaternion ~ identity, got {quat}'


def test_reset_settles_lowest_sole_on_floor(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm)
    height = sim.settle_height(stand_pose)
    assert abs(height - DEFAULT_BODY_HEIGHT) < 1e-9, (
        f'the stand pose (feet on z = 0 for body z {DEFAULT_BODY_HEIGHT}) must settle at '
        f'{DEFAULT_BODY_HEIGHT} m, got {height}'
    )
    sim.reset(joint_angles=stand_pose)
    feet_z = sim.foot_positions()[:, 2]
    np.testing.assert_allclose(
        feet_z, 0.0, atol=1e-9, err_msg='after reset the neutral stand has all soles on z = 0'
    )


def test_reset_puts_base_where_asked(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm)
    yaw = 0.3
    quat = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    sim.reset([0.1, -0.2, 0.3], quat, stand_pose)
    xyz, q = sim.base_pose()
    np.testing.assert_allclose(xyz, [0.1, -0.2, 0.3], err_msg='base position after reset')
    np.testing.assert_allclose(q, quat, atol=1e-12, err_msg='base quaternion (x y z w)')
    np.testing.assert_allclose(sim.joint_positions(), stand_pose, err_msg='joint angles')
    np.testing.assert_allclose(sim.joint_velocities(), 0.0, atol=0, err_msg='zero velocities')
    np.testing.assert_allclose(sim.targets, stand_pose, err_msg='targets = reset pose')


def test_set_targets_validates(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm)
    sim.reset(joint_angles=stand_pose)
    bad = stand_pose.copy()
    bad[4] = np.nan
    assert sim.set_targets(bad) is False, 'a NaN target must be refused'
    assert sim.set_targets(np.zeros(5)) is False, 'a wrong-length target must be refused'
    np.testing.assert_allclose(sim.targets, stand_pose, err_msg='refused targets change nothing')
    assert sim.set_targets(np.full(names.NUM_JOINTS, 10.0)) is True
    np.testing.assert_allclose(sim.targets, hm.upper, err_msg='targets clip to the joint range')


def test_accessors_return_copies(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm)
    sim.reset(joint_angles=stand_pose)
    arrays = [
        sim.joint_positions(),
        sim.foot_positions(),
        sim.base_pose()[0],
        sim.targets,
        sim.imu()[0],
    ]
    for a in arrays:
        a[...] = 123.0
    np.testing.assert_allclose(sim.joint_positions(), stand_pose, err_msg='joint_positions copy')
    assert sim.base_pose()[0][2] != 123.0, 'base_pose must return a copy'
    assert np.all(sim.foot_positions() != 123.0), 'foot_positions must return a copy'
    np.testing.assert_allclose(sim.targets, stand_pose, err_msg='targets must return a copy')
    assert np.all(sim.imu()[0] != 123.0), 'imu must return a copy'


def test_base_twist_frames(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm)
    yaw = np.pi / 2
    sim.reset([0, 0, 0.5], [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)], stand_pose)
    sim.data.qvel[hm.free_dof_adr : hm.free_dof_adr + 6] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.5]
    lin_w, ang_b = sim.base_twist()
    lin_b, ang_b2 = sim.base_twist_body()
    np.testing.assert_allclose(lin_w, [1, 0, 0], err_msg='linear velocity in the world frame')
    # Body yawed +90 deg: world +x is the body's -y.
    np.testing.assert_allclose(
        lin_b,
        [0, -1, 0],
        atol=1e-12,
        err_msg='world +x velocity must read -y in the yawed body frame',
    )
    np.testing.assert_allclose(ang_b, [0, 0, 0.5], err_msg='angular velocity in the body frame')
    np.testing.assert_allclose(ang_b2, ang_b, err_msg='angular velocity the same in both')


def test_feet_in_the_air_have_no_contact(hm_fixed: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm_fixed)
    sim.reset(joint_angles=stand_pose)
    sim.run(0.1)
    np.testing.assert_allclose(
        sim.foot_contacts(),
        0.0,
        atol=0,
        err_msg='feet 0.38 m above the floor must have zero contact',
    )


STEP = 0.2
STEP_SECONDS = 2.0


@pytest.fixture(scope='module')
def coxa_step(hm_fixed: HexapodModel, stand_pose) -> dict[str, np.ndarray | float]:
    """Paper gains, robot on the stand: a 0.2 rad target step on joint0_1, 2 s of response.

    With the servo's reflected inertia (0.2 kg m^2) the paper's kd = 1 damps the coxa at only
    zeta = kd / (2 sqrt(kp J)) ~ 0.16: it overshoots by about 64 % and rings for ~1.3 s.
    """
    sim = Simulation(hm_fixed, PAPER_GAINS.kp, PAPER_GAINS.ki, PAPER_GAINS.kd)
    sim.reset(joint_angles=stand_pose)
    target = stand_pose.copy()
    target[0] += STEP
    assert sim.set_targets(target)
    n = round(STEP_SECONDS / hm_fixed.control_period)
    trace = np.zeros((n, names.NUM_JOINTS))
    for i in range(n):
        sim.control_step()
        trace[i] = sim.joint_positions()
    t = (np.arange(n) + 1) * hm_fixed.control_period
    resp = trace[:, 0] - stand_pose[0]
    outside = np.flatnonzero(np.abs(resp - STEP) > 0.05 * STEP)
    settle = t[outside[-1] + 1] if len(outside) else t[0]
    rise = t[np.argmax(resp >= 0.95 * STEP)]
    print(
        f'\n[coxa step {STEP} rad, paper gains, in the air] 95 % after {rise * 1000:.0f} ms, '
        f'within 5 % from {settle * 1000:.0f} ms on, overshoot '
        f'{(resp.max() - STEP) / STEP * 100:.1f} %, final error {STEP - resp[-1]:+.2e} rad'
    )
    return {'t': t, 'resp': resp, 'trace': trace, 'settle': settle}


def test_coxa_step_reaches_within_5_percent(coxa_step) -> None:
    # Measured: joint0_1's angle minus its start, over the last 0.4 s of a 2 s response; it
    # stays within 5 % from 1.33 s on (0.14 s with the former 5e-3 kg m^2 armature).
    tail = coxa_step['resp'][coxa_step['t'] > 1.6]
    worst = float(np.abs(tail - STEP).max())
    assert worst <= 0.05 * STEP, (
        f'coxa must be within 5 % of the {STEP} rad step after 1.6 s, '
        f'worst deviation {worst:.4f} rad'
    )
    assert coxa_step['settle'] < 1.5, f'coxa must settle in < 1.5 s, got {coxa_step["settle"]}'


def test_coxa_step_leaves_other_joints(coxa_step, stand_pose) -> None:
    others = coxa_step['trace'][-1, 1:] - stand_pose[1:]
    assert np.abs(others).max() < 0.05, (
        f'other joints must hold their pose within 0.05 rad, got {np.abs(others).max():.4f}'
    )


def test_diverged_false_for_healthy_state(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm)
    sim.reset(joint_angles=stand_pose)
    sim.run(0.1)
    assert not sim.diverged(), (
        f'a quiet stand must not count as diverged: {sim.divergence_reason()}'
    )


@pytest.fixture
def mujoco_messages() -> list[str]:
    """Collect MuJoCo's warning messages instead of letting it write MUJOCO_LOG.TXT."""
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    yield messages
    mujoco.set_mju_user_warning(previous)


def test_nan_qvel_is_diverged_and_stays_so_until_reset(
    hm: HexapodModel, stand_pose, mujoco_messages: list[str]
) -> None:
    sim = Simulation(hm)
    sim.reset(joint_angles=stand_pose)
    sim.data.qvel[hm.joint_dof_adr[4]] = np.nan
    assert sim.diverged(), 'NaN in qvel must count as diverged'
    # MuJoCo then resets the state itself and raises a warning; that must still count.
    sim.control_step()
    assert np.all(np.isfinite(sim.data.qvel)), 'MuJoCo is expected to have reset the state'
    assert sim.diverged(), (
        f'after MuJoCo auto-reset, diverged() must stay True (warnings: {sim.warnings()})'
    )
    assert 'mjWARN_BADQVEL' in sim.warnings(), f'expected a BADQVEL warning: {sim.warnings()}'
    assert any('QVEL' in m for m in mujoco_messages), f'MuJoCo said {mujoco_messages}'
    sim.reset(joint_angles=stand_pose)
    assert not sim.diverged(), f'reset() must clear it, got {sim.divergence_reason()}'


def test_runaway_speed_is_diverged(hm: HexapodModel, stand_pose) -> None:
    sim = Simulation(hm, max_speed=50.0)
    sim.reset(joint_angles=stand_pose)
    sim.data.qvel[hm.joint_dof_adr[7]] = 60.0
    reason = sim.divergence_reason()
    assert reason is not None and 'speed' in reason, f'60 rad/s > 50 must diverge, got {reason}'


@pytest.mark.parametrize('array, value', [
    ('qpos', np.nan), ('qpos', np.inf), ('qpos', 1e300), ('qpos', -np.finfo(float).max),
    ('qpos', 1e-310), ('qvel', -np.inf), ('qvel', 50.0), ('qvel', np.finfo(float).max),
    ('qvel', -50.000000000000014), ('qvel', 49.99999999999999), ('qvel', 1e200),
    ('qacc', np.nan), ('qacc', -1e300), ('qacc', 1e6),
])
@pytest.mark.parametrize('max_speed', [50.0, np.inf])
def test_divergence_reason_is_the_exact_checks(hm: HexapodModel, stand_pose, array: str,
                                               value: float, max_speed: float) -> None:
    """The cheap first test of divergence_reason never hides a reason the exact checks give
    (NaN, inf, overflowing values, speeds at the bound), and the reason is theirs."""
    sim = Simulation(hm, max_speed=max_speed)
    sim.reset(joint_angles=stand_pose)
    sim.run(0.05)
    assert sim.divergence_reason() is None, 'a robot standing for 0.05 s has not diverged'
    getattr(sim.data, array)[3] = value
    getattr(sim.data, array)[5] = value  # two of them: their sum can overflow
    with warnings.catch_warnings():
        warnings.simplefilter('error')  # none from the cheap test
        reason = sim.divergence_reason()
    assert reason == sim._divergence_reason_exact(), (
        f'the cheap test gave {reason!r}, the exact checks {sim._divergence_reason_exact()!r}')
    bad = not math.isfinite(value) or (array == 'qvel' and abs(value) > max_speed)
    assert (reason is not None) == bad, (
        f'{array} = {value!r} with max_speed {max_speed}: expected '
        f'{"a reason" if bad else "none"}, got {reason!r}')
    sim.reset(joint_angles=stand_pose)
    sim.data.warning[mujoco.mjtWarning.mjWARN_BADCTRL].number = 2
    assert sim.divergence_reason() == 'MuJoCo warning mjWARN_BADCTRL (2x)', (
        f'a bad-control warning should be the reason, got {sim.divergence_reason()!r}')


def test_efforts_are_the_clamped_pid_output(hm: HexapodModel, stand_pose) -> None:
    # Without the torque-speed limit (test_sim_actuator.py covers it): with it, the joint's
    # speed within the control period lowers what the drive gives (26.6 N m by its end here).
    sim = Simulation(hm, kp=1e4, ki=0.0, kd=0.0, torque_speed_limit=False)
    sim.reset(joint_angles=stand_pose)
    target = stand_pose.copy()
    target[1] += 0.5
    sim.set_targets(target)
    sim.control_step()
    tau = sim.joint_efforts()
    limit = hm.effort_limit[1]
    assert abs(tau[1] - limit) < 1e-9, f'a huge error must saturate at +{limit} N m, got {tau[1]}'
    np.testing.assert_allclose(
        tau,
        sim.commanded_efforts(),
        atol=1e-9,
        err_msg='applied torques equal the (clamped) PID output',
    )


@pytest.mark.parametrize('mu', [0.0, 1e-6, 1e-4, 5e-4, 0.01])
def test_a_floor_without_friction_still_carries_the_standing_robot(stand_pose, mu) -> None:
    # Held joints make the standing robot one rigid body on six points: vertical forces alone
    # carry it. Without the frictionless contacts below FRICTIONLESS, MuJoCo's pyramidal cone
    # threw it on its back at 1e-4 and launched it 60 m up at 1e-6 and 0.
    hm = build_model()  # its own: set_friction changes the model
    sim = Simulation(hm)
    sim.reset(joint_angles=stand_pose)
    sim.run(1.0)
    z0 = float(sim.base_pose()[0][2])
    for friction, seconds in ((mu, 2.0), (1.0, 1.0)):
        sim.set_friction(friction)
        heights, tilts = [], []
        for _ in range(round(seconds * 300)):
            sim.control_step()
            heights.append(float(sim.base_pose()[0][2]))
            tilts.append(float(tilt_deg(sim.base_rotation())))
        assert sim.divergence_reason() is None, (
            f'friction {friction:g}: the sim diverged ({sim.divergence_reason()})')
        dz = max(abs(h - z0) for h in heights)
        assert dz < 0.005 and max(tilts) < 1.0, (
            f'friction {friction:g} (after {mu:g}): the robot should stand as on a rough floor, '
            f'base height within 5 mm of {z0:.3f} m and tilt under 1 deg; moved {dz * 1e3:.1f} '
            f'mm, tilted {max(tilts):.1f} deg')


def test_contacts_are_frictionless_below_the_threshold_and_as_built_above() -> None:
    hm = build_model(friction=0.0)
    ids = hm.contact_geom_ids
    sim = Simulation(hm)
    assert np.all(hm.model.geom_condim[ids] == 1), (
        f'built with friction 0, the contacts should be frictionless (condim 1), got '
        f'{sorted(set(hm.model.geom_condim[ids].tolist()))}')
    sim.set_friction(FRICTIONLESS)
    assert np.all(hm.model.geom_condim[ids] == 3), (
        f"at friction {FRICTIONLESS:g} the model's condim 3 should be back, got "
        f'{sorted(set(hm.model.geom_condim[ids].tolist()))}')
    sim.set_friction(0.5 * FRICTIONLESS)
    assert np.all(hm.model.geom_condim[ids] == 1), 'below the threshold: condim 1 again'
