"""Tests of the cycloid swing (the paper's Eq. 11) and the straight stance."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_ros.core.trajectory import (
    SwingProfile,
    cycloid_keyframes,
    stance_point,
    swing_point,
)

EVEN_S = [2, 4, 6, 8, 12]
ODD_S = [3, 5, 7]
ALL_S = sorted(EVEN_S + ODD_S)
FINE = np.linspace(0.0, 1.0, 20001)


def _ground_points(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    p0 = np.zeros((6, 3))
    p1 = np.zeros((6, 3))
    p0[:, :2] = rng.uniform(-0.3, 0.3, (6, 2))
    p1[:, :2] = p0[:, :2] + rng.uniform(-0.08, 0.08, (6, 2))
    return p0, p1


# ---------------------------------------------------------------------------- keyframes
@pytest.mark.parametrize('s', ALL_S)
def test_keyframes_shape_and_ends(s: int) -> None:
    kf = cycloid_keyframes(s)
    assert kf.shape == (s + 1, 2), f'expected {s + 1} keyframes (n = 0..s), got shape {kf.shape}'
    assert tuple(kf[0]) == (0.0, 0.0), (
        f'expected the swing to start at (u, w) = (0, 0), got {kf[0]}'
    )
    assert tuple(kf[-1]) == (1.0, 0.0), (
        f'expected the swing to end at (u, w) = (1, 0), got {kf[-1]}'
    )


@pytest.mark.parametrize('s', ALL_S)
def test_keyframes_follow_eq_11(s: int) -> None:
    # Eq. (11) with stride L = 1 and height H = 1, start at the origin.
    n = np.arange(s + 1)
    t = n * 2.0 * np.pi / s
    x = 1.0 / (2.0 * np.pi) * (t - np.sin(t))
    z = 1.0 / 2.0 * (1.0 - np.cos(t))
    kf = cycloid_keyframes(s)
    assert np.allclose(kf[:, 0], x, atol=1e-15), f'expected u = (t - sin t)/2pi, got {kf[:, 0]}'
    assert np.allclose(kf[:, 1], z, atol=1e-15), f'expected w = (1 - cos t)/2, got {kf[:, 1]}'


@pytest.mark.parametrize('s', EVEN_S)
def test_keyframe_apex_reaches_full_height(s: int) -> None:
    kf = cycloid_keyframes(s)
    assert kf[s // 2, 1] == 1.0, (
        f'expected w = 1 exactly at n = s/2 = {s // 2}, got {kf[s // 2, 1]}'
    )
    assert kf[s // 2, 0] == 0.5, f'expected u = 0.5 at the apex, got {kf[s // 2, 0]}'
    assert int(np.argmax(kf[:, 1])) == s // 2, f'expected the highest keyframe at n = {s // 2}'


@pytest.mark.parametrize('s', ODD_S)
def test_odd_s_does_not_sample_the_apex(s: int) -> None:
    kf = cycloid_keyframes(s)
    expected = (1.0 - np.cos(np.pi * (s - 1) / s)) / 2.0
    assert kf[:, 1].max() == pytest.approx(expected, abs=1e-15), (
        f'expected the highest keyframe of odd s = {s} at w = {expected}, got {kf[:, 1].max()}'
    )
    assert kf[:, 1].max() < 1.0, 'expected an odd s to miss the apex'


@pytest.mark.parametrize('s', ALL_S)
def test_keyframe_progress_is_monotone(s: int) -> None:
    du = np.diff(cycloid_keyframes(s)[:, 0])
    assert np.all(du > 0.0), f'expected u strictly increasing over the keyframes, got steps {du}'


@pytest.mark.parametrize('s', [0, 1, -4, 2.5, 'four', None, True])
def test_invalid_smooth_factor_raises(s: object) -> None:
    with pytest.raises(ValueError, match='>= 2'):
        cycloid_keyframes(s)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match='>= 2'):
        SwingProfile(s)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- profile
@pytest.mark.parametrize('s', ALL_S)
def test_profile_passes_through_every_keyframe(s: int) -> None:
    prof = SwingProfile(s)
    u, w = prof(np.arange(s + 1) / s)
    kf = cycloid_keyframes(s)
    assert np.max(np.abs(u - kf[:, 0])) < 1e-15, f'expected u(n/s) = keyframes, got {u}'
    assert np.max(np.abs(w - kf[:, 1])) < 1e-15, f'expected w(n/s) = keyframes, got {w}'


@pytest.mark.parametrize('s', ALL_S)
def test_profile_does_not_overshoot(s: int) -> None:
    u, w = SwingProfile(s)(FINE)
    kf = cycloid_keyframes(s)
    assert np.all(np.diff(u) >= 0.0), f'expected u monotone, min step {np.diff(u).min()}'
    assert u.min() >= 0.0 and u.max() <= 1.0, f'expected 0 <= u <= 1, got [{u.min()}, {u.max()}]'
    assert w.min() >= 0.0, f'expected w >= 0 (the foot never dips below ground), got {w.min()}'
    assert w.max() <= kf[:, 1].max() + 1e-15, (
        f'expected no overshoot above the highest keyframe {kf[:, 1].max()}, got {w.max()}'
    )


@pytest.mark.parametrize('s', EVEN_S)
def test_profile_rises_then_falls(s: int) -> None:
    _, w = SwingProfile(s)(FINE)
    mid = len(FINE) // 2
    assert np.all(np.diff(w[: mid + 1]) >= 0.0), 'expected w non-decreasing up to the apex'
    assert np.all(np.diff(w[mid:]) <= 0.0), 'expected w non-increasing after the apex'
    assert w[mid] == 1.0, f'expected w(0.5) = 1 exactly, got {w[mid]}'


@pytest.mark.parametrize('s', ALL_S)
def test_profile_is_smooth_at_keyframes(s: int) -> None:
    # C1: the slope just left and just right of each inner keyframe agree.
    prof = SwingProfile(s)
    eps = 1e-7
    knots = np.arange(1, s) / s
    ul, wl = prof(knots - eps)
    u0, w0 = prof(knots)
    ur, wr = prof(knots + eps)
    for name, left, mid, right in (('u', ul, u0, ur), ('w', wl, w0, wr)):
        d_left = (mid - left) / eps
        d_right = (right - mid) / eps
        assert np.allclose(d_left, d_right, atol=1e-4), (
            f'expected a continuous slope of {name} at the keyframes, got left {d_left} vs '
            f'right {d_right}'
        )


@pytest.mark.parametrize('s', ALL_S)
def test_profile_starts_and_ends_at_rest(s: int) -> None:
    prof = SwingProfile(s)
    assert np.all(prof.slopes[[0, -1]] == 0.0), (
        f'expected zero end slopes (lift-off and touchdown at rest), got {prof.slopes[[0, -1]]}'
    )


def test_profile_clips_and_keeps_shape() -> None:
    prof = SwingProfile(4)
    u, w = prof(np.array([-0.5, 1.5]))
    assert list(u) == [0.0, 1.0] and list(w) == [0.0, 0.0], (
        f'expected tau clipped to [0, 1], got u {u}, w {w}'
    )
    u, w = prof(np.full((3, 6), 0.3))
    assert u.shape == (3, 6) and w.shape == (3, 6), f'expected shape (3, 6), got {u.shape}'
    u, w = prof(0.25)
    assert np.ndim(u) == 0, f'expected a scalar in, a scalar out, got shape {np.shape(u)}'


# ---------------------------------------------------------------------------- swing and stance
@pytest.mark.parametrize('s', ALL_S)
def test_swing_starts_and_ends_at_the_given_points(s: int) -> None:
    p0, p1 = _ground_points(s)
    prof = SwingProfile(s)
    start = swing_point(p0, p1, np.zeros(6), 0.04, prof)
    end = swing_point(p0, p1, np.ones(6), 0.04, prof)
    assert np.array_equal(start, p0), f'expected the swing to start at p_lift, got {start - p0}'
    assert np.allclose(end, p1, atol=1e-15), f'expected the swing to end at p_touch, {end - p1}'


@pytest.mark.parametrize('s', EVEN_S)
@pytest.mark.parametrize('height', [0.02, 0.04, 0.07])
def test_swing_apex_is_exactly_the_step_height(s: int, height: float) -> None:
    p0, p1 = _ground_points(s)
    prof = SwingProfile(s)
    apex = swing_point(p0, p1, np.full(6, 0.5), height, prof)
    assert np.all(apex[:, 2] == height), f'expected z = {height} at tau = 0.5, got {apex[:, 2]}'
    assert np.allclose(apex[:, :2], (p0[:, :2] + p1[:, :2]) / 2.0, atol=1e-15), (
        'expected the apex above the middle of the stride'
    )
    z = swing_point(p0[:1], p1[:1], FINE[:, None], height, prof)[:, 0, 2]
    assert z.max() == height, f'expected the highest point = {height}, got {z.max()}'


def test_swing_stays_in_the_vertical_plane_of_the_step() -> None:
    # Straight walking along x: y constant (Eq. 11), x monotone from start to end.
    p0 = np.array([[0.25, -0.19, 0.0]])
    p1 = np.array([[0.33, -0.19, 0.0]])
    path = swing_point(p0, p1, FINE[:, None], 0.04, SwingProfile(4))[:, 0]
    assert np.all(path[:, 1] == -0.19), 'expected y constant during a straight swing'
    assert np.all(np.diff(path[:, 0]) >= 0.0), 'expected x monotone during the swing'
    assert path[0, 0] == 0.25 and path[-1, 0] == pytest.approx(0.33, abs=1e-15), (
        f'expected x from 0.25 to 0.33, got {path[0, 0]} .. {path[-1, 0]}'
    )


def test_swing_height_per_leg_broadcasts() -> None:
    p0, p1 = _ground_points(1)
    heights = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    apex = swing_point(p0, p1, np.full(6, 0.5), heights, SwingProfile(4))
    assert np.array_equal(apex[:, 2], heights), f'expected per-leg apex {heights}, {apex[:, 2]}'


def test_swing_interpolates_ground_height() -> None:
    p0 = np.array([0.0, 0.0, 0.01])
    p1 = np.array([0.1, 0.0, 0.03])
    mid = swing_point(p0, p1, 0.5, 0.04, SwingProfile(4))
    assert mid[2] == pytest.approx(0.02 + 0.04, abs=1e-15), (
        f'expected ground z midway (0.02) plus the step height, got {mid[2]}'
    )


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_stance_is_a_straight_line(seed: int) -> None:
    p0, p1 = _ground_points(seed)
    tau = np.linspace(0.0, 1.0, 11)
    pts = stance_point(p0[None], p1[None], tau[:, None])  # (11, 6, 3)
    assert np.array_equal(pts[0], p0), 'expected the stance to start at p_start'
    assert np.allclose(pts[-1], p1, atol=1e-15), 'expected the stance to end at p_end'
    steps = np.diff(pts, axis=0)
    assert np.allclose(steps, steps[0], atol=1e-15), 'expected equal steps on a straight line'
    assert np.all(pts[..., 2] == 0.0), 'expected a stance foot to stay on the ground'
