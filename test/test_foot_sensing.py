"""Tests of where the feet really are: hexapod_ros.core.gait.touchdown.sole_positions and
Placement (measured soles -> the ground frame O) and hexapod_ros.core.foot_sensing (what the
gait node gives the engine, and when it gives nothing).

``sole_positions`` is checked against MuJoCo's own sole sites on a tilted, turned robot: the
forward kinematics of the measured joint angles with the IMU's attitude must put every sole
where the simulation has it.
"""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_ros import names
from hexapod_ros.core.foot_sensing import MAX_AGE, FootSensing
from hexapod_ros.core.gait.touchdown import Placement, sole_positions
from hexapod_ros.core.geometry import quat_from_rpy
from hexapod_ros.core.kinematics import Kinematics
from hexapod_ros.core.robot_model import default_geometry

KIN = Kinematics(default_geometry())


@pytest.mark.parametrize('rpy', [(0.0, 0.0, 0.0), (0.2, -0.1, 0.0), (-0.1, 0.25, 1.3)])
def test_sole_positions_are_where_the_simulation_has_the_soles(hm, stand_pose, rpy) -> None:
    from hexapod_ros.sim.simulation import Simulation

    sim = Simulation(hm)
    q = stand_pose + np.random.default_rng(1).uniform(-0.2, 0.2, 18)
    sim.reset(base_xyz=[0.3, -0.2, 0.5], base_quat=quat_from_rpy(*rpy), joint_angles=q)
    base = sim.base_pose()[0]
    got = sole_positions(KIN.fk(sim.joint_positions().reshape(6, 3)), sim.imu()[0])
    rel = sim.foot_positions() - base  # world axes
    heading = np.arctan2(sim.base_rotation()[1, 0], sim.base_rotation()[0, 0])
    c, s = np.cos(heading), np.sin(heading)
    want = rel @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> level
    err = np.abs(got - want).max()
    assert err < 1e-6, f'expected the soles of the simulation within 1e-6 m, off by {err:.2e}'
    assert np.allclose(got[:, 2], rel[:, 2], atol=1e-6), 'expected z along world up'


def test_placement_maps_measured_soles_onto_the_stance_targets() -> None:
    rng = np.random.default_rng(2)
    targets = KIN.neutral_feet() + rng.uniform(-0.02, 0.02, (6, 3))
    ground = targets[:, 2].copy()
    theta, shift = 0.3, np.array([0.05, -0.02, 0.11])
    c, s = np.cos(-theta), np.sin(-theta)
    # The soles as measured from a body turned by theta and 0.11 m up: O -> body.
    soles = targets.copy()
    soles[:, :2] = (targets[:, :2] - shift[:2]) @ np.array([[c, s], [-s, c]])
    soles[:, 2] = targets[:, 2] - shift[2]
    p = Placement()
    stance = np.array([True, False, True, False, True, False])
    assert p.fit(soles, targets, ground, stance)
    assert p.theta == pytest.approx(theta) and p.shift == pytest.approx(shift)
    assert np.allclose(p.apply(soles), targets), 'expected every sole back on its target'
    assert not p.fit(soles, targets, ground, np.zeros(6, bool)), 'expected no fit without legs'
    assert p.valid and p.theta == pytest.approx(theta), 'expected the last fit kept'


def test_foot_sensing_gives_contacts_and_soles_while_fresh_and_nothing_when_stale() -> None:
    fs = FootSensing(KIN)
    assert fs.read(0.0, 2.0) == (None, None), 'expected nothing before any data'
    forces = np.array([0.0, 30.0, 1.0, 40.0, 2.5, 0.0])
    fs.forces(1.0, forces)
    contacts, soles = fs.read(1.0, 2.0)
    assert contacts.tolist() == [False, True, False, True, True, False] and soles is None, (
        'expected contacts alone without joint angles and attitude')
    order = list(reversed(names.JOINT_NAMES))
    q = np.zeros(18)
    fs.joints(1.02, order, q)
    fs.attitude(1.03, [0.0, 0.0, 0.0, 1.0])
    contacts, soles = fs.read(1.05, 2.0)
    assert soles is not None and np.allclose(soles, KIN.fk(np.zeros((6, 3)))), (
        'expected the soles of the joint angles, level body')
    assert fs.read(1.0 + MAX_AGE + 0.01, 2.0) == (None, None), (
        'expected no contact input once the forces are stale: the plan takes over')
    fs.forces(1.2, forces)
    assert fs.read(1.2, 2.0)[1] is None, 'expected no soles once the joint angles are stale'


@pytest.mark.parametrize(('what', 'args', 'reason'), [
    ('forces', ([1.0] * 5,), 'foot forces must be 6 finite numbers'),
    ('forces', ([0.0, np.nan, 0, 0, 0, 0],), 'foot forces must be 6 finite numbers'),
    ('joints', (['a'], [0.0]), 'joint states lack 18 joints'),
    ('joints', (list(names.JOINT_NAMES), [0.0] * 17), 'one position per name'),
    ('joints', (list(names.JOINT_NAMES), [np.inf] * 18), 'non-finite angle'),
    ('attitude', ([0.0, 0.0, 0.0, 0.0],), 'orientation must be four finite numbers'),
])
def test_malformed_sensor_data_is_refused_and_nothing_changes(what, args, reason) -> None:
    fs = FootSensing(KIN)
    fs.forces(0.0, np.zeros(6))
    fs.joints(0.0, list(names.JOINT_NAMES), np.zeros(18))
    fs.attitude(0.0, [0.0, 0.0, 0.0, 1.0])
    before = fs.read(0.0, 2.0)
    with pytest.raises(ValueError, match=reason):
        getattr(fs, what)(0.01, *args)
    after = fs.read(0.0, 2.0)
    assert np.array_equal(before[0], after[0]) and np.array_equal(before[1], after[1])


def test_joint_angles_are_reordered_by_the_names_of_each_message() -> None:
    """The name -> index mapping is cached per name tuple: a message with other names (or
    names lacking a joint) must not reuse or spoil the mapping of the last good one."""
    fs = FootSensing(KIN)
    q = np.arange(18.0) / 100
    rev = tuple(reversed(names.JOINT_NAMES))
    for joint_names, positions in ((names.JOINT_NAMES, q), (rev, q[::-1]),
                                   (list(names.JOINT_NAMES), q)):
        fs.joints(0.0, joint_names, positions)
        assert np.array_equal(fs._joints[1], q), f'expected the URDF order for {joint_names[0]}'
    with pytest.raises(ValueError, match='joint states lack 1 joints'):
        fs.joints(0.0, ('x', *names.JOINT_NAMES[1:]), q)
    fs.joints(0.0, names.JOINT_NAMES, q + 1.0)
    assert np.array_equal(fs._joints[1], q + 1.0), 'expected the last good mapping to stand'
