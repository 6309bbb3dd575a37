"""Tests of hexapod_ros.core.postures: presets reachable, named as REP 103 says."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_ros.core.geometry import rpy_to_matrix
from hexapod_ros.core.kinematics import DEFAULT_BODY_HEIGHT, DEFAULT_STANCE_RADIUS, Kinematics
from hexapod_ros.core.postures import PRESETS, Posture, posture_reachable
from hexapod_ros.core.robot_model import default_geometry

GEOM = default_geometry()
KIN = Kinematics(GEOM)
FEET = KIN.neutral_feet(DEFAULT_STANCE_RADIUS)
LEFT, RIGHT = [3, 4, 5], [0, 1, 2]
FRONT, REAR = [0, 5], [2, 3]

EXPECTED_NAMES = {
    'default',
    'shift_forward',
    'shift_backward',
    'shift_left',
    'shift_right',
    'pitch_up',
    'pitch_down',
    'roll_left',
    'roll_right',
    'low',
    'high',
}


def mounts_in_ground(posture: Posture) -> np.ndarray:
    """(6, 3) coxa joint positions in the ground frame O for a posture."""
    xyz, rpy = posture.to_arrays()
    return xyz + GEOM.mount_xyz @ rpy_to_matrix(*rpy).T


def test_preset_names() -> None:
    assert set(PRESETS) == EXPECTED_NAMES, f'presets {sorted(PRESETS)}'


@pytest.mark.parametrize('name', sorted(PRESETS))
def test_preset_reachable_from_neutral_stance(name: str) -> None:
    xyz, rpy = PRESETS[name].to_arrays()
    res = posture_reachable(KIN, xyz, rpy, FEET)
    assert res.all_ok, f'posture {name} unreachable from stance radius 0.18 m: {res.describe()}'
    err = np.abs(KIN.fk(res.angles) - KIN.body_ik(FEET, xyz, rpy)).max()
    assert err < 1e-9, f'posture {name}: feet off by {err:.3g} m'


@pytest.mark.parametrize(
    ('name', 'field', 'value'),
    [
        ('default', 'z', DEFAULT_BODY_HEIGHT),
        ('shift_forward', 'x', 0.05),
        ('shift_backward', 'x', -0.05),
        ('shift_left', 'y', 0.03),
        ('shift_right', 'y', -0.03),
        ('pitch_up', 'pitch', -10.0),
        ('pitch_down', 'pitch', 10.0),
        ('roll_left', 'roll', -10.0),
        ('roll_right', 'roll', 10.0),
        ('low', 'z', 0.09),
        ('high', 'z', 0.15),
    ],
)
def test_preset_values(name: str, field: str, value: float) -> None:
    """One field differs from the default per preset (the original code's values, REP 103)."""
    preset = PRESETS[name]
    assert getattr(preset, field) == value, f'{name}.{field}: expected {value}'
    default = PRESETS['default']
    for other in ('x', 'y', 'z', 'roll', 'pitch', 'yaw'):
        if other != field:
            assert getattr(preset, other) == getattr(default, other), (
                f'{name}.{other} should be the default {getattr(default, other)}'
            )


@pytest.mark.parametrize(
    ('name', 'low_side', 'high_side', 'meaning'),
    [
        ('roll_left', LEFT, RIGHT, 'roll_left lowers the left mounts'),
        ('roll_right', RIGHT, LEFT, 'roll_right lowers the right mounts'),
        ('pitch_down', FRONT, REAR, 'pitch_down lowers the front mounts (nose down)'),
        ('pitch_up', REAR, FRONT, 'pitch_up lowers the rear mounts (nose up)'),
    ],
)
def test_attitude_signs(name: str, low_side: list, high_side: list, meaning: str) -> None:
    m = mounts_in_ground(PRESETS[name])
    lo, hi = m[low_side, 2].mean(), m[high_side, 2].mean()
    assert lo < DEFAULT_BODY_HEIGHT < hi, f'{meaning}: low side {lo:.4f} m, high side {hi:.4f} m'


@pytest.mark.parametrize(
    ('name', 'axis', 'sign'),
    [
        ('shift_forward', 0, +1),
        ('shift_backward', 0, -1),
        ('shift_left', 1, +1),
        ('shift_right', 1, -1),
        ('low', 2, -1),
        ('high', 2, +1),
    ],
)
def test_shift_signs(name: str, axis: int, sign: int) -> None:
    moved = mounts_in_ground(PRESETS[name]) - mounts_in_ground(PRESETS['default'])
    assert np.all(np.sign(moved[:, axis]) == sign), (
        f'{name} should move every mount {"+-"[sign < 0]}{"xyz"[axis]}, moved {moved[:, axis]}'
    )


def test_to_arrays_units() -> None:
    xyz, rpy = Posture(x=0.01, y=0.02, z=0.1, roll=90.0, pitch=-45.0, yaw=180.0).to_arrays()
    assert xyz.shape == (3,) and np.allclose(xyz, [0.01, 0.02, 0.1]), f'xyz {xyz}'
    assert rpy.shape == (3,) and np.allclose(rpy, [np.pi / 2, -np.pi / 4, np.pi]), f'rpy {rpy}'


def test_unreachable_posture_is_reported() -> None:
    """A body far too high cannot reach the feet; the convenience reports which legs."""
    res = posture_reachable(KIN, [0.0, 0.0, 1.0], np.zeros(3), FEET)
    assert not res.ok.any(), f'a body 1 m up must leave every foot out of reach, ok={res.ok}'
    assert len(res.describe()) == 6, f'one sentence per leg expected: {res.describe()}'
