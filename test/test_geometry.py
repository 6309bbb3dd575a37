"""Tests of hexapod_ros.core.geometry: rpy / matrix / quaternion conversions and REP 103 signs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexapod_ros.core import geometry as g

HALF_PI = np.pi / 2
angle = st.floats(-np.pi, np.pi, allow_nan=False)
# |pitch| < 90 deg with a margin, where the decomposition is unique.
pitch_angle = st.floats(-HALF_PI + 1e-3, HALF_PI - 1e-3, allow_nan=False)
quat = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(
    lambda q: np.linalg.norm(q) > 1e-3
)


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@settings(max_examples=300, deadline=None)
@given(roll=angle, pitch=pitch_angle, yaw=angle)
def test_rpy_matrix_round_trip(roll: float, pitch: float, yaw: float) -> None:
    r = g.rpy_to_matrix(roll, pitch, yaw)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12), f'not orthonormal: {r @ r.T}'
    assert np.isclose(np.linalg.det(r), 1.0), f'det {np.linalg.det(r)}, expected 1'
    back = np.array(g.matrix_to_rpy(r))
    err = _angle_diff(back, [roll, pitch, yaw])
    assert np.all(err < 1e-9), f'rpy {roll, pitch, yaw} came back as {back} (error {err})'


@settings(max_examples=300, deadline=None)
@given(roll=angle, pitch=angle, yaw=angle)
def test_matrix_rpy_matrix_round_trip_any_pitch(roll: float, pitch: float, yaw: float) -> None:
    """Even for |pitch| > 90 deg the decomposition gives the same rotation."""
    r = g.rpy_to_matrix(roll, pitch, yaw)
    again = g.rpy_to_matrix(*g.matrix_to_rpy(r))
    assert np.allclose(again, r, atol=1e-9), f'R -> rpy -> R changed R:\n{r}\nvs\n{again}'


@settings(max_examples=300, deadline=None)
@given(roll=angle, pitch=pitch_angle, yaw=angle)
def test_quaternion_round_trips(roll: float, pitch: float, yaw: float) -> None:
    r = g.rpy_to_matrix(roll, pitch, yaw)
    q = g.quat_from_matrix(r)
    assert np.isclose(np.linalg.norm(q), 1.0), f'|q| = {np.linalg.norm(q)}, expected 1'
    assert q[3] >= 0, f'expected w >= 0, got {q}'
    assert np.allclose(g.matrix_from_quat(q), r, atol=1e-12), 'matrix -> quat -> matrix differs'
    q2 = g.quat_from_rpy(roll, pitch, yaw)
    assert np.allclose(q2, q, atol=1e-12), f'quat_from_rpy {q2} != quat_from_matrix {q}'
    back = np.array(g.rpy_from_quat(q))
    err = _angle_diff(back, [roll, pitch, yaw])
    assert np.all(err < 1e-9), f'rpy {roll, pitch, yaw} -> quat -> {back}'


@settings(max_examples=300, deadline=None)
@given(q=quat)
def test_quat_matrix_quat_round_trip(q: tuple[float, float, float, float]) -> None:
    qn = np.array(q) / np.linalg.norm(q)
    back = g.quat_from_matrix(g.matrix_from_quat(q))
    # q and -q are the same rotation.
    assert min(np.abs(back - qn).max(), np.abs(back + qn).max()) < 1e-9, f'{qn} -> {back}'


@pytest.mark.parametrize(
    ('q', 'expected'),
    [
        ((0, 0, 0, 1), np.eye(3)),
        ((1, 0, 0, 0), np.diag([1.0, -1.0, -1.0])),  # 180 deg about x
        ((0, 1, 0, 0), np.diag([-1.0, 1.0, -1.0])),  # 180 deg about y
        ((0, 0, 1, 0), np.diag([-1.0, -1.0, 1.0])),  # 180 deg about z
    ],
)
def test_quaternion_half_turns(q: tuple[int, ...], expected: np.ndarray) -> None:
    assert np.allclose(g.matrix_from_quat(q), expected), f'matrix of {q} should be {expected}'
    back = g.quat_from_matrix(expected)
    assert np.allclose(np.abs(back), np.abs(q)), f'quaternion of a half turn: {back}, expected {q}'


@pytest.mark.parametrize(
    ('rpy', 'body_axis', 'component', 'sign', 'meaning'),
    [
        ((0.2, 0, 0), (0, 1, 0), 2, +1, 'positive roll raises +y (left side up)'),
        ((-0.2, 0, 0), (0, 1, 0), 2, -1, 'negative roll lowers +y'),
        ((0, 0.2, 0), (1, 0, 0), 2, -1, 'positive pitch lowers +x (nose down)'),
        ((0, -0.2, 0), (1, 0, 0), 2, +1, 'negative pitch raises +x'),
        ((0, 0, 0.2), (1, 0, 0), 1, +1, 'positive yaw turns +x toward +y (left)'),
        ((0, 0, -0.2), (1, 0, 0), 1, -1, 'negative yaw turns +x toward -y'),
    ],
)
def test_rep103_signs(
    rpy: tuple[float, float, float],
    body_axis: tuple[int, int, int],
    component: int,
    sign: int,
    meaning: str,
) -> None:
    moved = g.rpy_to_matrix(*rpy) @ np.array(body_axis, float)
    assert np.sign(moved[component]) == sign, f'{meaning}: axis {body_axis} went to {moved}'
    assert np.isclose(abs(moved[component]), np.sin(0.2)), f'{meaning}: expected sin(0.2) tilt'


@pytest.mark.parametrize(
    ('rpy', 'axis'),
    [((0.3, 0, 0), (1, 0, 0)), ((0, 0.3, 0), (0, 1, 0)), ((0, 0, 0.3), (0, 0, 1))],
)
def test_single_axis_quaternion_matches_ros(rpy: tuple[float, ...], axis: tuple[int, ...]) -> None:
    """For one axis the paper's convention and ROS's agree: q = (sin(a/2) axis, cos(a/2))."""
    q = g.quat_from_rpy(*rpy)
    expected = np.array([*(np.sin(0.15) * np.array(axis)), np.cos(0.15)])
    assert np.allclose(q, expected), f'quaternion of {rpy}: {q}, expected {expected}'


def test_order_is_rx_ry_rz_not_ros_fixed_axis() -> None:
    roll, pitch, yaw = 0.3, 0.4, 0.5
    r = g.rpy_to_matrix(roll, pitch, yaw)
    paper = g.rot_x(roll) @ g.rot_y(pitch) @ g.rot_z(yaw)
    ros = g.rot_z(yaw) @ g.rot_y(pitch) @ g.rot_x(roll)
    assert np.allclose(r, paper), 'rpy_to_matrix must be Rx @ Ry @ Rz (paper Eq. 4)'
    assert not np.allclose(r, ros), 'with two or more angles the ROS order must differ'


def test_broadcasting_over_leading_dims() -> None:
    rng = np.random.default_rng(1)
    rpy = rng.uniform(-1, 1, size=(4, 5, 3))
    r = g.rpy_to_matrix(rpy[..., 0], rpy[..., 1], rpy[..., 2])
    assert r.shape == (4, 5, 3, 3), f'expected (4, 5, 3, 3), got {r.shape}'
    q = g.quat_from_matrix(r)
    assert q.shape == (4, 5, 4), f'expected (4, 5, 4), got {q.shape}'
    single = g.rpy_to_matrix(*rpy[2, 3])
    assert np.allclose(r[2, 3], single), 'a batched matrix differs from the single call'
    assert np.allclose(g.quat_from_matrix(single), q[2, 3]), 'batched quaternion differs'
    back = np.stack(g.matrix_to_rpy(r), axis=-1)
    assert np.allclose(back, rpy), 'batched round trip failed'
    # Scalars broadcast against arrays.
    assert g.rpy_to_matrix(0.1, np.zeros(7), 0.0).shape == (7, 3, 3), 'scalar/array broadcast'


@given(st.tuples(*[st.floats(-1e150, 1e150, allow_nan=False)] * 4))
@settings(max_examples=300, deadline=None)
def test_unit_quaternion_is_the_quaternion_over_np_linalg_norm(q: tuple[float, ...]) -> None:
    """Bit for bit ``q / np.linalg.norm(q)`` for every quaternion long enough, None for the
    others (the attitude check of the gait, the levelling and the sim)."""
    a = np.array(q)
    norm = np.linalg.norm(a)
    got = g.unit_quaternion(a)
    if norm < g.MIN_QUAT_NORM:
        assert got is None, f'{q}: length {norm} < {g.MIN_QUAT_NORM} should be refused'
    else:
        assert got is not None and got.tobytes() == (a / norm).tobytes(), (
            f'{q}: expected {a / norm}, got {got}')
        assert got is not a, "a new array, not the caller's"


@pytest.mark.parametrize('value', [
    [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0], [[0.0, 0.0], [0.0, 1.0]], [0.0, 0.0, np.nan, 1.0],
    [0.0, np.inf, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1e-10], ['0', '0', '0', '1'],
    'abcd', None, [0.0, 0.0, [0.0], 1.0],
])
def test_unit_quaternion_refuses_what_is_no_attitude(value) -> None:
    assert g.unit_quaternion(value) is None, f'{value!r} is not four finite numbers, not all 0'


def test_unit_quaternion_takes_any_four_numbers() -> None:
    for value in ([0, 0, 0, 2], (0.0, 0.0, 0.0, 2.0), np.array([0, 0, 0, 2], np.int32),
                  np.array([0.0, 0.0, 0.0, 2.0], np.float32), [False, False, False, True]):
        got = g.unit_quaternion(value)
        assert got is not None and got.dtype == np.float64 and got.tolist() == [0, 0, 0, 1], (
            f'{value!r} should give (0, 0, 0, 1), got {got}')
