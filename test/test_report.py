"""hexapod_ros.tools.report: the demo's analysis helpers on synthetic data with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_ros.core.geometry import matrix_to_rpy, rot_z, rpy_to_matrix
from hexapod_ros.core.kinematics import Kinematics
from hexapod_ros.core.robot_model import default_geometry
from hexapod_ros.tools import report as rep

DEG = math.pi / 180.0


# --------------------------------------------------------------------------- windows
@pytest.mark.parametrize(
    ('span', 'period', 'skip', 'expected'),
    [
        ((0.0, 10.0), 1.0, 1.5, (2.0, 10.0)),  # 8 whole cycles ending at the end
        ((3.0, 8.2), 1.0, 0.0, (3.2, 8.2)),
        ((0.0, 10.0), 0.75, 1.0, (10.0 - 12 * 0.75, 10.0)),
        ((0.0, 1.2), 1.0, 0.5, (0.5, 1.2)),  # less than one period left: the whole rest
    ],
)
def test_steady_window(span, period, skip, expected):
    got = rep.steady_window(*span, period, skip)
    assert got == pytest.approx(expected), f'expected window {expected}, got {got}'


@pytest.mark.parametrize(('span', 'period'), [((0.0, 1.0), 0.0), ((2.0, 1.0), 1.0)])
def test_steady_window_refuses(span, period):
    with pytest.raises(ValueError):
        rep.steady_window(*span, period, 0.0)


# --------------------------------------------------------------------------- walking
@pytest.mark.parametrize('heading0', [0.0, 0.5 * math.pi, -0.75 * math.pi, 3.0])
@pytest.mark.parametrize('direction', [1.0, -1.0])
def test_walk_metrics(heading0, direction):
    speed, lateral_rate, turn_rate = 0.15, 0.004, 1.5 * DEG  # m/s, m/s sideways, rad/s
    t = np.linspace(0.0, 8.0, 801)
    c, s = math.cos(heading0), math.sin(heading0)
    along = direction * speed * t
    side = lateral_rate * t
    xyz = np.stack([along * c - side * s, along * s + side * c, np.full_like(t, 0.12)], 1)
    heading = np.angle(np.exp(1j * (heading0 + turn_rate * t)))  # wrapped, as odom gives it
    m = rep.walk_metrics(t, xyz, heading, direction)
    dist = speed * 8.0
    assert m.speed == pytest.approx(speed), f'expected speed {speed}, got {m.speed}'
    assert m.distance == pytest.approx(dist), f'expected distance {dist}, got {m.distance}'
    assert m.lateral_per_m == pytest.approx(lateral_rate * 8.0 / dist), (
        f'expected lateral drift {lateral_rate / speed:.4f} m/m, got {m.lateral_per_m:.4f}'
    )
    want = math.degrees(turn_rate * 8.0) / dist
    assert m.heading_per_m_deg == pytest.approx(want), (
        f'expected heading drift {want:.3f} deg/m, got {m.heading_per_m_deg:.3f}'
    )


def test_a_window_keeps_its_bound_samples_whatever_their_last_bit():
    """The stack's times are stamps (k x 10 ms), the reference's sums of time steps: the same
    tick differs in the last bits, and both must keep the samples on a window's bounds."""
    tick = 0.01
    stamps = np.arange(521, 1122) * tick
    summed = np.cumsum(np.full(1121, tick))[520:]  # the same ticks, summed one by one
    t1 = 11.21
    for t in (stamps, summed, stamps * (1 + 1e-15), summed * (1 - 1e-15)):
        mask = rep.window_mask(t, t1 - 6.0, t1)
        assert mask.sum() == 601 and mask[0] and mask[-1], (
            f'the window 5.21 .. 11.21 s must hold 601 ticks, both bounds included: '
            f'{mask.sum()}, first {mask[0]}, last {mask[-1]}')
    assert not rep.window_mask([5.2, 11.22], 5.21, 11.21).any(), 'a tick outside stays out'


def test_walk_metrics_wrong_way_is_negative():
    t = np.array([0.0, 1.0])
    xyz = np.array([[0.0, 0.0, 0.1], [-0.1, 0.0, 0.1]])
    m = rep.walk_metrics(t, xyz, np.zeros(2), direction=1.0)
    assert m.speed == pytest.approx(-0.1), f'walking backward when told forward: {m.speed}'


@pytest.mark.parametrize(
    ('step', 'duty', 'cycle', 'expected'),
    [(0.08, 0.5, 1.0, 0.16), (0.06, 0.75, 2.0, 0.04), (0.1, 5 / 6, 1.2, 0.1)],
)
def test_nominal_speed(step, duty, cycle, expected):
    assert rep.nominal_speed(step, duty, cycle) == pytest.approx(expected)


# --------------------------------------------------------------------------- attitude
ATTITUDES = [
    (0.0, 10.0, 0.0),
    (-10.0, 0.0, 0.0),
    (7.0, -4.0, 0.0),
    (3.0, 5.0, 12.0),
    (-20.0, 15.0, -25.0),
]


@pytest.mark.parametrize('rpy_deg', ATTITUDES)
@pytest.mark.parametrize('heading_deg', [0.0, 5.0, -97.0, 178.0])
def test_attitude_in_frame_undoes_the_heading(rpy_deg, heading_deg):
    rpy = np.radians(rpy_deg)
    world = rot_z(math.radians(heading_deg)) @ rpy_to_matrix(*rpy)
    got = rep.attitude_in_frame(world, math.radians(heading_deg))
    assert np.allclose(got, rpy, atol=1e-12), f'expected {rpy_deg}, got {np.degrees(got)}'


@pytest.mark.parametrize('rpy_deg', ATTITUDES)
@pytest.mark.parametrize('heading_deg', [0.0, 5.0, -97.0, 178.0])
def test_heading_matching_yaw_recovers_the_frame(rpy_deg, heading_deg):
    rpy = np.radians(rpy_deg)
    world = rot_z(math.radians(heading_deg)) @ rpy_to_matrix(*rpy)
    psi = rep.heading_matching_yaw(world, rpy[2])
    err = math.remainder(float(psi) - math.radians(heading_deg), 2 * math.pi)
    assert abs(err) < 1e-9, f'expected heading {heading_deg} deg, got {math.degrees(psi):.6f}'


def test_heading_matching_yaw_batches():
    rpy = np.radians(np.array(ATTITUDES))
    headings = np.radians([10.0, -30.0, 100.0, 0.0, -170.0])
    world = rot_z(headings) @ rpy_to_matrix(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    psi = rep.heading_matching_yaw(world, rpy[:, 2])
    assert np.allclose(np.angle(np.exp(1j * (psi - headings))), 0.0, atol=1e-9), (
        f'expected {np.degrees(headings)}, got {np.degrees(psi)}'
    )


def test_world_rpy_mixes_heading_into_roll():
    """Why the heading is taken out: a 10 deg pitch seen after a 5 deg turn is not pure pitch."""
    world = rot_z(5 * DEG) @ rpy_to_matrix(0.0, 10 * DEG, 0.0)
    naive_roll = math.degrees(matrix_to_rpy(world)[0])
    assert abs(naive_roll) > 0.5, f'expected the naive roll to be spoiled, got {naive_roll}'
    fixed = rep.attitude_in_frame(world, rep.heading_matching_yaw(world, 0.0))
    assert np.allclose(np.degrees(fixed), [0.0, 10.0, 0.0], atol=1e-9), np.degrees(fixed)


# --------------------------------------------------------------------------- body pose
NEUTRAL = Kinematics(default_geometry()).neutral_feet()


@pytest.mark.parametrize(
    ('origin', 'heading_deg'), [((0.0, 0.0), 0.0), ((1.2, -0.4), 30.0), ((-3.0, 2.0), -170.0)]
)
def test_fit_planar_pose(origin, heading_deg):
    h = math.radians(heading_deg)
    world = (rot_z(h) @ NEUTRAL.T).T + np.array([*origin, 0.0])
    world[:, 2] = -0.001  # soles slightly in the floor: z plays no part
    o, psi = rep.fit_planar_pose(world, NEUTRAL)
    assert np.allclose(o, origin, atol=1e-12), f'expected origin {origin}, got {o}'
    assert abs(math.remainder(float(psi) - h, 2 * math.pi)) < 1e-12, (
        f'expected heading {heading_deg}, got {math.degrees(psi)}'
    )


def test_fit_planar_pose_batches_and_averages_noise():
    rng = np.random.default_rng(3)
    n = 200
    h = np.full(n, 0.3)
    world = np.einsum('nij,kj->nki', rot_z(h), NEUTRAL) + np.array([0.5, 0.2, 0.0])
    world[..., :2] += rng.normal(0.0, 0.002, (n, 6, 2))
    o, psi = rep.fit_planar_pose(world, NEUTRAL)
    assert o.shape == (n, 2) and psi.shape == (n,)
    assert np.allclose(o.mean(axis=0), [0.5, 0.2], atol=5e-4), o.mean(axis=0)
    assert abs(psi.mean() - 0.3) < 1e-3, psi.mean()


@pytest.mark.parametrize(
    ('base', 'origin', 'heading_deg', 'expected'),
    [
        ((1.0, 2.0, 0.12), (1.0, 2.0), 0.0, (0.0, 0.0, 0.12)),
        ((1.0, 2.03, 0.11), (1.0, 2.0), 90.0, (0.03, 0.0, 0.11)),  # 3 cm to the world's +y = ahead
        ((0.0, 0.0, 0.12), (0.05, 0.0), 180.0, (0.05, 0.0, 0.12)),
    ],
)
def test_body_in_frame(base, origin, heading_deg, expected):
    got = rep.body_in_frame(np.array(base), np.array(origin), math.radians(heading_deg))
    assert np.allclose(got, expected, atol=1e-12), f'expected {expected}, got {got}'


def test_feet_world():
    rot = rot_z(0.5 * math.pi)
    got = rep.feet_world(np.array([1.0, 0.0, 0.1]), rot, np.array([[0.2, 0.0, -0.1]]))
    assert np.allclose(got, [[1.0, 0.2, 0.0]], atol=1e-12), got


# --------------------------------------------------------------------------- swing apex
def _foot_series(heights, ground=-0.0008, swing=0.5, stance=0.5, dt=0.01, lead=0.3):
    """A foot that stands, then swings cycloid-high arcs of the given heights."""
    t, z, now = [], [], 0.0
    for h in heights:
        ts = np.arange(0.0, stance, dt)
        t.append(now + ts)
        z.append(np.full(ts.size, ground))
        now += stance
        tw = np.arange(0.0, swing, dt)
        t.append(now + tw)
        z.append(ground + h / 2 * (1 - np.cos(2 * np.pi * tw / swing)))
        now += swing
    ts = np.arange(0.0, lead, dt)
    t.append(now + ts)
    z.append(np.full(ts.size, ground))
    return np.concatenate(t), np.concatenate(z)


@pytest.mark.parametrize('heights', [[0.04, 0.04, 0.04], [0.03, 0.035, 0.041, 0.02]])
def test_swing_apexes(heights):
    t, z = _foot_series(heights)
    got = rep.swing_apexes(t, z, threshold=0.01)
    assert len(got) == len(heights), f'expected {len(heights)} swings, found {len(got)}'
    for a, h in zip(got, heights, strict=True):
        assert a.height == pytest.approx(h, abs=2e-4), f'expected apex {h}, got {a.height}'
        assert a.t_lift < a.t_apex < a.t_touch


def test_swing_apexes_leaves_out_cut_swings():
    t, z = _foot_series([0.04, 0.04])
    cut = t < 1.25  # ends half way through the second swing
    got = rep.swing_apexes(t[cut], z[cut], threshold=0.01)
    assert len(got) == 1, f'expected only the complete swing, got {len(got)}'


def test_cycloid_path():
    x, z = rep.cycloid_path(0.08, 0.04, n=201)
    assert (x[0], z[0]) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert (x[-1], z[-1]) == pytest.approx((0.08, 0.0), abs=1e-12)
    assert (x[100], z[100]) == pytest.approx((0.04, 0.04), abs=1e-12), 'apex mid-stride'


# --------------------------------------------------------------------------- tracking
def test_hold_resample():
    got = rep.hold_resample([1.0, 2.0, 3.0], [10.0, 20.0, 30.0], [0.5, 1.0, 1.9, 2.0, 9.0])
    assert np.isnan(got[0]), 'no command before the first one'
    assert got[1:].tolist() == [10.0, 10.0, 20.0, 30.0], got


@pytest.mark.parametrize('delay', [0.0, 0.02, 0.05])
def test_rms_tracking_error_and_lag(delay):
    t_cmd = np.arange(0.0, 4.0, 0.01)  # 100 Hz commands
    q_cmd = 0.3 * np.sin(2 * np.pi * t_cmd)
    t_meas = np.arange(0.2, 4.0, 1 / 300)  # 300 Hz measurements
    q_meas = 0.3 * np.sin(2 * np.pi * (t_meas - delay))
    lag = rep.estimate_lag(t_cmd, q_cmd, t_meas, q_meas, max_lag=0.1, step=0.005)
    # The hold itself delays the command by half a command period on average.
    assert abs(lag - (delay - 0.005)) <= 0.0051, f'expected lag ~{delay - 0.005}, got {lag}'
    rms0 = float(rep.rms_tracking_error(t_cmd, q_cmd, t_meas, q_meas))
    # A sine delayed by d is off by 2 A sin(pi f d) in RMS / sqrt 2 (plus the hold's share).
    want = 0.3 * math.sqrt(2) * abs(math.sin(math.pi * (delay - 0.005)))
    assert rms0 == pytest.approx(want, abs=0.004), f'expected RMS {want:.4f}, got {rms0:.4f}'


def test_rms_tracking_error_constant_offset_per_joint():
    t = np.arange(0.0, 1.0, 0.01)
    cmd = np.stack([np.zeros_like(t), np.ones_like(t)], axis=1)
    meas = cmd + np.array([0.05, -0.02])
    got = rep.rms_tracking_error(t, cmd, t, meas)
    assert np.allclose(got, [0.05, 0.02]), f'expected [0.05, 0.02], got {got}'


# --------------------------------------------------------------------------- falls
def test_detect_falls():
    t = np.arange(0.0, 10.0, 0.1)
    z = np.full_like(t, 0.12)
    tilt = np.zeros_like(t)
    z[(t > 2.0) & (t < 3.0)] = 0.03  # sits down
    tilt[(t > 6.0) & (t < 6.5)] = 45.0  # tips over
    falls = rep.detect_falls(t, z, tilt)
    assert len(falls) == 2, f'expected two falls, got {falls}'
    assert falls[0].min_height == pytest.approx(0.03) and falls[0].t_start == pytest.approx(2.1)
    assert falls[1].max_tilt_deg == pytest.approx(45.0)


@pytest.mark.parametrize(('z', 'tilt', 'n'), [(0.051, 29.9, 0), (0.049, 0.0, 1), (0.12, 30.1, 1)])
def test_detect_falls_thresholds(z, tilt, n):
    falls = rep.detect_falls([0.0, 1.0], [z, z], [tilt, tilt])
    assert len(falls) == n, f'z {z} m, tilt {tilt} deg: expected {n} falls, got {falls}'


# --------------------------------------------------------------------------- clocks
@pytest.mark.parametrize(
    ('stamps', 'expected'),
    [
        ([8.98, 8.99, 8.0, 9.01], [8.98, 8.99, 9.0, 9.01]),  # 8.9999999 published as (8, 0)
        ([1.0, 1.77, 1.78], [2.0, 1.77, 1.78]),  # the first sample itself
        ([7.99, 8.0, 8.01], [7.99, 8.0, 8.01]),  # a genuine whole second stays
        ([3.0, 2.5], [3.0, 2.5]),  # out of order but not a lost second
    ],
)
def test_repair_whole_second_stamps(stamps, expected):
    got = rep.repair_whole_second_stamps(stamps)
    assert np.allclose(got, expected), f'expected {expected}, got {got}'


@pytest.mark.parametrize(
    ('query', 'expected'),
    [(1_000_000_000, 5.0), (3_000_000_000, 6.0), (0, 4.5), (7_000_000_000, 8.0)],
)
def test_wall_to_sim(query, expected):
    wall = np.array([1, 2, 3, 4, 5]) * 1_000_000_000  # [ns]
    sim = 5.0 + 0.5 * (np.arange(5))  # half real time
    got = float(rep.wall_to_sim(np.array([query]), wall[::-1], sim[::-1])[0])
    assert got == pytest.approx(expected), f'expected sim time {expected}, got {got}'


# --------------------------------------------------------------------------- output
def _is_png(path) -> bool:
    with open(path, 'rb') as f:
        return f.read(8) == b'\x89PNG\r\n\x1a\n'


def test_plots(tmp_path):
    x, z = rep.cycloid_path(0.08, 0.04)
    p = rep.plot_foot_path(
        str(tmp_path / 'f.png'),
        [('m', x + 0.2, z * 0.9)],
        0.08,
        0.04,
        0.2,
        np.array([[0, 0], [0.5, 1], [1, 0]]),
    )
    t = np.linspace(0, 3, 300)
    q = np.stack([np.sin(t), np.cos(t), t], 1)
    p2 = rep.plot_joint_tracking(str(tmp_path / 'j.png'), t, q, q + 0.01, ['a', 'b', 'c'])
    p3 = rep.plot_attitude(
        str(tmp_path / 'a.png'),
        t,
        np.zeros_like(q),
        [('one', t, np.degrees(q)), ('two', t[::2], np.degrees(q[::2]))],
        spans=[(0, 1, 'stand')],
        walking=[(1, 2)],
    )
    for path in (p, p2, p3):
        assert _is_png(path), f'{path} should be a PNG'


def test_stance_displacements():
    n = 100
    down = np.zeros(n, bool)
    down[10:40] = True  # a stance sliding 5 mm forward
    down[60:90] = True  # a stance sliding 2 mm backward
    down[95:] = True  # cut by the end of the window
    x = np.zeros(n)
    x[10:40] = np.linspace(0.0, 0.005, 30)
    x[40:60] = 0.1
    x[60:90] = 0.1 - np.linspace(0.0, 0.002, 30)
    xy = np.stack([x, np.zeros(n)], axis=1)
    got = rep.stance_displacements(down, xy, np.zeros(n))
    assert np.allclose(got, [0.005, -0.002]), f'expected [0.005, -0.002] m, got {got}'
    xy_left = np.stack([np.zeros(n), x], axis=1)
    side = rep.stance_displacements(down, xy_left, np.full(n, np.pi / 2))
    assert np.allclose(side, [0.005, -0.002]), f'along a heading of 90 deg: {side}'


def test_stance_slides_are_distances_that_do_not_cancel():
    n = 100
    down = np.zeros(n, bool)
    down[10:40] = True  # slides 4 mm forward
    down[60:90] = True  # slides 3 mm backward and 4 mm to the left: 5 mm
    down[95:] = True  # cut by the end of the window
    xy = np.zeros((n, 2))
    xy[10:40, 0] = np.linspace(0.0, 0.004, 30)
    xy[40:, 0] = 0.004
    xy[60:90, 0] = 0.004 - np.linspace(0.0, 0.003, 30)
    xy[60:90, 1] = np.linspace(0.0, 0.004, 30)
    xy[90:] = xy[89]
    got = rep.stance_slides(down, xy)
    assert np.allclose(got, [0.004, 0.005]), f'expected [0.004, 0.005] m, got {got}'
    along = rep.stance_displacements(down, xy, np.zeros(n))
    assert np.allclose(along, [0.004, -0.003]), f'the signed slips cancel in a mean: {along}'
    assert rep.stance_slides(np.zeros(5, bool), np.zeros((5, 2))).size == 0, 'no stance'


@pytest.mark.parametrize(
    ('seq', 'expected'),
    [([1, 2, 3, 4], 0.0), ([5, 6, 8, 9], 0.2), ([3, 1, 2, 10], 0.6), ([7], 0.0)],
)
def test_missed_fraction(seq, expected):
    got = rep.missed_fraction(seq)
    assert got == pytest.approx(expected), f'{seq}: expected {expected} missed, got {got}'
