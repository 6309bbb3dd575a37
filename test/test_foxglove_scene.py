"""hexapod_ros.interop.foxglove_scene: the Foxglove messages built from arrays.

The SDK's messages can only be encoded; they are read back by decoding the protobuf bytes
with the schema each message type declares (as the Foxglove app does).
"""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_ros import names
from hexapod_ros.interop import foxglove_scene as scene
from hexapod_ros.interop.foxglove_client import protobuf_decoder
from hexapod_ros.interop.link_frames import LinkFrames


def decoded(msg):
    """The protobuf message of a foxglove SDK message, decoded with its own schema."""
    schema = type(msg).get_schema()
    return protobuf_decoder(schema.name, schema.data)(msg.encode())


@pytest.fixture(scope='module')
def frames():
    return LinkFrames()


def test_frame_transforms_hold_odom_and_every_joint(frames):
    q = np.zeros(18)
    msg = decoded(scene.frame_transforms(1_500_000_000, np.array([1.0, 2.0, 0.1]),
                                         np.array([0.0, 0.0, 0.0, 1.0]), frames, q))
    assert len(msg.transforms) == 1 + len(frames.joint_names)
    odom = msg.transforms[0]
    assert (odom.parent_frame_id, odom.child_frame_id) == (names.ODOM_FRAME, names.BASE_LINK)
    assert (odom.translation.x, odom.translation.y) == (1.0, 2.0)
    assert (odom.timestamp.seconds, odom.timestamp.nanos) == (1, 500_000_000)


def test_robot_scene_has_one_entity_per_link_with_shapes(frames):
    msg = decoded(scene.robot_scene(0, frames))
    ids = [e.id for e in msg.entities]
    assert len(ids) == len(set(ids)) == 25, ids  # base + 6 x (coxa, femur, tibia, foot)
    assert all(e.frame_locked for e in msg.entities)


@pytest.mark.parametrize(('force', 'length'), [(30.0, 0.15), (10.0, 0.05), (0.5, 0.005)])
def test_contact_arrow_length_follows_the_force(force, length):
    msg = decoded(scene.contact_scene(0, np.zeros((6, 3)), np.full(6, force)))
    a = msg.entities[0].arrows[0]
    assert a.shaft_length + a.head_length - 0.004 == pytest.approx(length), (
        f'{force} N should give a {length} m arrow')


def test_joint_tracking_leaves_out_commands_not_received():
    cmd = np.full(18, np.nan)
    cmd[0] = 0.25
    msg = scene.joint_tracking(2_000_000_001, names.JOINT_NAMES, cmd, np.full(18, 0.3))
    assert msg['stamp'] == {'sec': 2, 'nsec': 1}
    assert msg['joint0_1'] == {'measured': 0.3, 'command': 0.25, 'error': pytest.approx(0.05)}
    assert msg['joint0_2'] == {'measured': 0.3}


def test_path_scene_is_one_line_strip():
    pts = np.array([[0.0, 0.0, 0.1], [0.1, 0.0, 0.1], [0.2, 0.01, 0.1]])
    line = decoded(scene.path_scene(0, pts)).entities[0].lines[0]
    np.testing.assert_allclose([(p.x, p.y) for p in line.points], pts[:, :2])
