"""Tests of the gait patterns and the GaitEngine, simulated at 100 Hz.

The neutral feet are built from the URDF geometry: each foot 0.18 m out from its coxa mount
along the mount direction, on the ground.  The body motion is integrated in the test (exact
constant-twist motion per tick) to check that stance feet stay planted in the world.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pytest

from hexapod_ros import names
from hexapod_ros.core.gait import (
    GOVERNOR_MARGIN,
    NEUTRAL_TOLERANCE,
    PATTERNS,
    GaitEngine,
    GaitPattern,
)
from hexapod_ros.core.robot_model import default_geometry

DT = 0.01  # 100 Hz
#: Cycle time of the standard runs: 0.96 s puts every lift-off, touchdown and apex of all three
#: patterns exactly on a 100 Hz tick (the patterns' events are at multiples of 1/24 cycle).
T_ALIGNED = 0.96
MIN_SUPPORT = {'tripod': 3, 'ripple': 4, 'wave': 5}
PATTERN_NAMES = sorted(PATTERNS)


def _neutral() -> np.ndarray:
    g = default_geometry()
    feet = np.zeros((names.NUM_LEGS, 3))
    feet[:, 0] = g.mount_xyz[:, 0] + 0.18 * np.cos(g.mount_yaw)
    feet[:, 1] = g.mount_xyz[:, 1] + 0.18 * np.sin(g.mount_yaw)
    return feet


NEUTRAL = _neutral()
RADIUS = np.hypot(NEUTRAL[:, 0], NEUTRAL[:, 1])


def _body_step(pose: np.ndarray, twist: tuple[float, float, float], dt: float) -> np.ndarray:
    """World pose (x, y, yaw) after moving with a constant body twist for dt (exact)."""
    x, y, yaw = pose
    vx, vy, wz = twist
    th = wz * dt
    if abs(th) < 1e-9:
        a, b = 1.0, th / 2.0
    else:
        a, b = np.sin(th) / th, (1.0 - np.cos(th)) / th
    dx, dy = dt * (a * vx - b * vy), dt * (b * vx + a * vy)
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([x + c * dx - s * dy, y + s * dx + c * dy, yaw + th])


def _to_world(pose: np.ndarray, feet: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    out = feet.copy()
    out[..., 0] = pose[..., 0, None] + c[..., None] * feet[..., 0] - s[..., None] * feet[..., 1]
    out[..., 1] = pose[..., 1, None] + s[..., None] * feet[..., 0] + c[..., None] * feet[..., 1]
    return out


@dataclass
class Run:
    """A recorded simulation; index 0 is the state before the first tick."""

    feet: np.ndarray  # (N + 1, 6, 3) in O
    swing: np.ndarray  # (N + 1, 6)
    tau: np.ndarray  # (N + 1, 6)
    pose: np.ndarray  # (N + 1, 3) body pose in the world
    standing: np.ndarray  # (N + 1,)
    phase: np.ndarray  # (N + 1,)
    pattern: list[str]
    dt: float

    @property
    def world(self) -> np.ndarray:
        return _to_world(self.pose, self.feet)


def simulate(engine: GaitEngine, ticks: int, dt: float = DT, events=None) -> Run:
    """Step ``engine`` ``ticks`` times; ``events[i](engine)`` runs before tick i."""
    events = events or {}
    feet, swing, tau, pose, standing, phase, pattern = [], [], [], [], [], [], []
    p = np.zeros(3)

    def record() -> None:
        feet.append(engine.feet)
        swing.append(engine.in_swing)
        tau.append(engine.swing_progress)
        pose.append(p)
        standing.append(engine.standing)
        phase.append(engine.phase)
        pattern.append(engine.pattern_name)

    record()
    for i in range(ticks):
        if i in events:
            events[i](engine)
        engine.step(dt)
        p = _body_step(p, engine.twist, dt)
        record()
    return Run(
        np.array(feet),
        np.array(swing),
        np.array(tau),
        np.array(pose),
        np.array(standing),
        np.array(phase),
        pattern,
        dt,
    )


def _twist_of(engine: GaitEngine, kind: str) -> tuple[float, float, float]:
    vx, vy, wz = engine.max_twist()
    return {
        'forward': (vx, 0.0, 0.0),
        'backward': (-vx, 0.0, 0.0),
        'sideways': (0.0, vy, 0.0),
        'turning': (0.0, 0.0, -wz),
        'arc': (0.7 * vx, 0.0, 0.7 * wz),  # clamped: the outer feet limit it
    }[kind]


KINDS = ['forward', 'backward', 'sideways', 'turning', 'arc']
STEADY = 2  # cycles of walking before the steady-state checks (start-up settles in ~1.4)
CYCLES = 6  # length of the standard runs


@functools.cache
def standard_run(pattern: str, kind: str) -> Run:
    """Walk from standing at the pattern's full speed for CYCLES cycles (T = 1.2 s)."""
    e = GaitEngine(NEUTRAL, pattern=pattern, cycle_time=T_ALIGNED)
    e.set_twist(*_twist_of(e, kind))
    return simulate(e, round(CYCLES * T_ALIGNED / DT))


def _stance_segments(swing: np.ndarray) -> list[tuple[int, int, int]]:
    """(leg, first, last) index ranges where the leg is in stance (inclusive)."""
    out = []
    for k in range(swing.shape[1]):
        st = ~swing[:, k]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], st.astype(int), [0]])))
        out += [(k, a, b - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]
    return out


# ---------------------------------------------------------------------------- patterns
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_support_pattern_holds_at_every_phase(name: str) -> None:
    # The number of legs in swing is constant between consecutive window edges, and the windows
    # are half-open [start, end), so at an edge the count is that of the interval to its right:
    # checking the midpoint of every interval between edges covers every phase (a proof).
    pat = PATTERNS[name]
    starts = pat.offset_array
    ends = (starts + pat.swing_fraction) % 1.0
    edges = np.unique(np.round(np.concatenate([starts, ends, [0.0, 1.0]]), 12))
    probe = (edges[:-1] + edges[1:]) / 2.0
    down = names.NUM_LEGS - pat.swinging(probe).sum(axis=1)
    assert down.min() >= MIN_SUPPORT[name], (
        f'{name}: expected >= {MIN_SUPPORT[name]} feet down at every phase, got {down.min()} '
        f'at phase {probe[np.argmin(down)]}'
    )
    # Every leg swings, for exactly 1 - duty of the cycle.
    grid = (np.arange(12000) + 0.5) / 12000
    frac = pat.swinging(grid).mean(axis=0)
    assert np.allclose(frac, pat.swing_fraction, atol=1e-3), (
        f'{name}: expected each leg to swing {pat.swing_fraction:.3f} of the cycle, got {frac}'
    )


def test_tripod_swings_the_tripods_together() -> None:
    pat = PATTERNS['tripod']
    assert pat.duty == 0.5, f'expected tripod duty 0.5, got {pat.duty}'
    for group in names.TRIPODS:
        offs = {pat.offsets[k] for k in group}
        assert len(offs) == 1, f'expected tripod {group} to share one offset, got {offs}'
    a, b = (pat.offsets[g[0]] for g in names.TRIPODS)
    assert abs(a - b) == 0.5, f'expected the two tripods half a cycle apart, got {a}, {b}'


@pytest.mark.parametrize('pair', [(0, 5), (1, 4), (2, 3)])
def test_ripple_contralateral_legs_never_swing_together(pair: tuple[int, int]) -> None:
    pat = PATTERNS['ripple']
    grid = (np.arange(6000) + 0.5) / 6000
    both = pat.swinging(grid)[:, list(pair)].all(axis=1)
    assert not both.any(), (
        f'expected legs {pair} never in swing together, both at {grid[both][:3]}'
    )
    assert abs((pat.offsets[pair[0]] - pat.offsets[pair[1]]) % 1.0 - 0.5) < 1e-12, (
        f'expected legs {pair} exactly half a cycle apart, got offsets '
        f'{pat.offsets[pair[0]]}, {pat.offsets[pair[1]]}'
    )


@pytest.mark.parametrize('side', [(2, 1, 0), (3, 4, 5)])
def test_ripple_is_a_back_to_front_wave_on_each_side(side: tuple[int, int, int]) -> None:
    pat = PATTERNS['ripple']
    rear, mid, front = (pat.offsets[k] for k in side)
    steps = [(mid - rear) % 1.0, (front - mid) % 1.0]
    assert np.allclose(steps, 1.0 / 3.0), f'expected rear, middle, front 1/3 cycle apart, {steps}'
    per_side = pat.swinging((np.arange(6000) + 0.5) / 6000)[:, list(side)].sum(axis=1)
    assert per_side.max() == 1, 'expected at most one leg per side in swing at any phase'
    gap = np.mean(per_side == 0)
    assert abs(gap - (1.0 - 3 * pat.swing_fraction)) < 1e-3, (
        f'expected all three feet of a side down for 1 - 3 x swing = '
        f'{1.0 - 3 * pat.swing_fraction:.4f} of the cycle (hand-over slack), got {gap:.4f}')


def test_wave_order_is_back_to_front_right_then_left() -> None:
    pat = PATTERNS['wave']
    order = [int(k) for k in np.argsort(pat.offset_array)]
    assert order == [2, 1, 0, 3, 4, 5], f'expected wave order 2,1,0,3,4,5, got {order}'


def test_pattern_validation() -> None:
    with pytest.raises(ValueError, match='duty'):
        GaitPattern('bad', 1.0, (0.0,) * 6)
    with pytest.raises(ValueError, match='6 offsets'):
        GaitPattern('bad', 0.5, (0.0,) * 5)


# ---------------------------------------------------------------------------- walking
@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_feet_down_at_every_tick(name: str, kind: str) -> None:
    run = standard_run(name, kind)
    down = (~run.swing).sum(axis=1)
    assert down.min() >= MIN_SUPPORT[name], (
        f'{name} {kind}: expected >= {MIN_SUPPORT[name]} feet down at every tick, got '
        f'{down.min()} at tick {np.argmin(down)}'
    )
    assert run.swing.any(axis=0).all(), f'{name} {kind}: expected every leg to step'


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_stance_feet_are_planted(name: str, kind: str) -> None:
    run = standard_run(name, kind)
    stance = ~run.swing
    z = run.feet[..., 2][stance]
    assert np.max(np.abs(z)) < 1e-12, f'expected stance feet at z = 0, got {np.abs(z).max()}'
    world = run.world
    worst = 0.0
    for k, a, b in _stance_segments(run.swing):
        worst = max(
            worst, float(np.max(np.linalg.norm(world[a : b + 1, k] - world[a, k], axis=1)))
        )
    assert worst < 1e-6, (
        f'{name} {kind}: expected stance feet fixed in the world to 1e-6 m, slipped {worst:.2e} m'
    )


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_feet_stay_within_half_a_step_of_neutral(name: str, kind: str) -> None:
    run = standard_run(name, kind)
    i0 = round(STEADY * T_ALIGNED / DT)
    d = np.hypot(*(run.feet[i0:, :, :2] - NEUTRAL[:, :2]).transpose(2, 0, 1))
    limit = 0.08 / 2.0
    assert d.max() <= limit + 1e-6, (
        f'{name} {kind}: expected feet within step_length/2 = {limit} m of neutral in steady '
        f'walking, got {d.max():.5f} m'
    )


@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_swing_apex_equals_step_height(name: str) -> None:
    run = standard_run(name, 'forward')
    z = run.feet[..., 2]
    apexes = []
    for k in range(names.NUM_LEGS):
        sw = np.concatenate([[0], run.swing[:, k].astype(int), [0]])
        edges = np.flatnonzero(np.diff(sw))
        apexes += [
            z[a:b, k].max()
            for a, b in zip(edges[::2], edges[1::2], strict=True)
            if b < len(z)  # complete swings only
        ]
    assert len(apexes) >= 4 * names.NUM_LEGS, f'expected >= 4 swings per leg, got {len(apexes)}'
    assert np.allclose(apexes, 0.04, atol=1e-9), (
        f'{name}: expected every swing to peak at step_height 0.04 m, got {sorted(apexes)[:3]} ..'
    )
    assert z.min() >= 0.0, f'expected no foot below the ground, got z = {z.min()}'


@pytest.mark.parametrize('kind', ['forward', 'backward', 'sideways'])
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_stance_foot_travels_one_step_length(name: str, kind: str) -> None:
    run = standard_run(name, kind)
    i0 = round(STEADY * T_ALIGNED / DT)
    travels = [
        np.linalg.norm(
            run.feet[b + 1, k] - run.feet[a, k]
        )  # the lift tick starts at the lift point
        for k, a, b in _stance_segments(run.swing)
        if a >= i0 and b + 1 < len(run.feet)
    ]
    assert len(travels) >= names.NUM_LEGS, f'expected complete stances, got {len(travels)}'
    assert np.allclose(travels, 0.08, atol=1e-9), (
        f'{name} {kind}: expected each stance to travel step_length 0.08 m, got '
        f'{min(travels):.6f} .. {max(travels):.6f}'
    )


def test_tripod_full_speed_is_two_steps_per_cycle() -> None:
    e = GaitEngine(NEUTRAL)  # paper defaults: tripod, 1 s cycle, 0.08 m step
    vx, vy, wz = e.max_twist()
    assert vx == pytest.approx(0.16, abs=1e-15), f'expected 0.16 m/s (2 x 0.08 m per s), {vx}'
    assert vy == pytest.approx(0.16, abs=1e-15), f'expected 0.16 m/s sideways, got {vy}'
    assert wz == pytest.approx(0.08 / (0.5 * RADIUS.max()), rel=1e-12), (
        f'expected wz_max = step / (duty T r_max) = {0.08 / (0.5 * RADIUS.max())}, got {wz}'
    )
    e.set_twist(vx, 0.0, 0.0)
    run = simulate(e, 400)
    moved = run.pose[400, 0] - run.pose[200, 0]
    assert moved == pytest.approx(4 * 0.08, abs=1e-9), (
        f'expected 2 step lengths per cycle (0.32 m in 2 cycles), got {moved:.6f} m'
    )
    assert np.max(np.abs(run.pose[200:, 1:])) < 1e-12, 'expected straight walking'


@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_full_speed_forward_walk_speed(name: str) -> None:
    run = standard_run(name, 'forward')
    pat = PATTERNS[name]
    i0, i1 = round(STEADY * T_ALIGNED / DT), round(CYCLES * T_ALIGNED / DT)
    speed = (run.pose[i1, 0] - run.pose[i0, 0]) / ((i1 - i0) * DT)
    expected = 0.08 / (pat.duty * T_ALIGNED)
    assert speed == pytest.approx(expected, rel=1e-9), (
        f'{name}: expected step_length / (duty T) = {expected:.5f} m/s, got {speed:.5f}'
    )


# ---------------------------------------------------------------------------- twist limits
@pytest.mark.parametrize(
    'cmd', [(1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 3.0), (0.3, 0.2, -1.0), (-0.5, 0.5, 2.0)]
)
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_twist_is_scaled_to_fit_the_step(name: str, cmd: tuple[float, float, float]) -> None:
    e = GaitEngine(NEUTRAL, pattern=name)
    got = np.array(e.set_twist(*cmd))
    nz = np.array(cmd) != 0.0
    ratio = got[nz] / np.array(cmd)[nz]
    assert ratio[0] < 1.0, f'expected {cmd} to be too fast and scaled down, got {got}'
    assert np.allclose(ratio, ratio[0], rtol=1e-12), (
        f'expected the whole twist scaled by one factor, got ratios {ratio}'
    )
    vx, vy, wz = got
    stride = np.hypot(vx - wz * NEUTRAL[:, 1], vy + wz * NEUTRAL[:, 0]) * PATTERNS[name].duty
    assert stride.max() == pytest.approx(0.08, rel=1e-12), (
        f'expected the longest stride = step_length 0.08 m, got {stride.max()}'
    )


def test_small_twist_is_not_scaled() -> None:
    e = GaitEngine(NEUTRAL)
    assert e.set_twist(0.05, -0.02, 0.1) == (0.05, -0.02, 0.1), 'expected a slow twist kept as is'
    with pytest.raises(ValueError, match='finite'):
        e.set_twist(float('nan'), 0.0, 0.0)


def test_twist_ramps_with_the_acceleration_limit() -> None:
    e = GaitEngine(NEUTRAL)
    vmax = e.max_twist()[0]
    e.set_twist(vmax, 0.0, 0.0)
    run = simulate(e, 100)
    speed = np.diff(run.pose[:, 0]) / DT
    accel = np.diff(speed) / DT
    assert accel.max() <= e.max_accel * (1 + 1e-9), (
        f'expected acceleration <= {e.max_accel} m/s^2, got {accel.max()}'
    )
    assert e.max_accel == pytest.approx(vmax / 0.5, rel=1e-12), 'expected full speed in 1/2 cycle'
    reached = int(np.argmax(speed >= vmax - 1e-12))
    assert 45 <= reached <= 55, f'expected full speed after about half a cycle, at tick {reached}'


# ---------------------------------------------------------------------------- start and stop
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_idle_engine_never_lifts_a_leg(name: str) -> None:
    e = GaitEngine(NEUTRAL, pattern=name)
    assert e.standing, 'expected a new engine at neutral to be standing'
    run = simulate(e, 300)
    assert not run.swing.any(), 'expected no leg to lift while idle'
    assert np.array_equal(run.feet[-1], NEUTRAL), 'expected the feet to stay at neutral'
    assert run.standing.all(), 'expected standing throughout'


@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_start_from_standing_lifts_feet_first(name: str) -> None:
    e = GaitEngine(NEUTRAL, pattern=name)
    e.set_twist(*_twist_of(e, 'forward'))
    run = simulate(e, 150)
    first = np.flatnonzero(PATTERNS[name].offset_array == 0.0)
    assert run.swing[1, first].all(), (
        f'expected legs {first.tolist()} to lift on the first tick, swing = {run.swing[1]}'
    )
    assert run.swing.any(axis=0).all(), 'expected every leg to step within the first cycle'
    for k in range(names.NUM_LEGS):
        before = run.feet[: int(np.argmax(run.swing[:, k])), k]
        slide = np.hypot(*(before[:, :2] - NEUTRAL[k, :2]).T).max(initial=0.0)
        assert slide <= 0.08, (
            f'{name}: expected leg {k} to slide at most step_length before its first swing, '
            f'got {slide:.4f} m'
        )


#: (twist, tick at which the command goes to zero): during the start-up, and at several
#: phases of steady walking (which settles after about 1.4 cycles).
STOPS = [('forward', 53), ('forward', 150), ('forward', 177), ('forward', 227), ('turning', 187)]


@pytest.mark.parametrize(('kind', 'stop'), STOPS)
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_stop_sets_all_feet_down_at_neutral(name: str, kind: str, stop: int) -> None:
    e = GaitEngine(NEUTRAL, pattern=name)
    e.set_twist(*_twist_of(e, kind))
    run = simulate(e, stop + 250, events={stop: lambda g: g.set_twist(0.0, 0.0, 0.0)})
    after = run.standing[stop + 1 :]
    assert after.any(), f'{name}: expected standing after the stop, never reached'
    t_stop = (int(np.argmax(after)) + 1) * DT
    assert t_stop <= 1.5 * e.cycle_time, (
        f'{name} {kind}: expected six feet down at neutral within 1.5 cycles of the stop, '
        f'took {t_stop:.2f} s'
    )
    i = stop + 1 + int(np.argmax(after))
    assert run.standing[i:].all(), 'expected to stay standing'
    assert not run.swing[i:].any(), 'expected no leg to lift once standing'
    assert np.all(run.feet[i:] == run.feet[i]), 'expected the feet to stay put once standing'
    off = np.linalg.norm(run.feet[i] - NEUTRAL, axis=1)
    assert off.max() <= NEUTRAL_TOLERANCE, f'expected feet at neutral within 1 mm, got {off}'
    assert np.all(run.phase[i + 1 :] == run.phase[i]), 'expected the phase frozen while standing'


@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_restart_after_a_stop_lifts_feet_first(name: str) -> None:
    e = GaitEngine(NEUTRAL, pattern=name)
    vx = e.max_twist()[0]
    e.set_twist(vx, 0.0, 0.0)
    simulate(e, 200, events={37: lambda g: g.set_twist(0.0, 0.0, 0.0)})
    assert e.standing, 'expected to be standing after the stop'
    frozen = e.phase
    e.set_twist(vx, 0.0, 0.0)
    e.step(DT)
    # Phase 0: the legs with offset 0 start their swing, and a leg already in the first half
    # of its swing window (the ripple's other side) lifts with it.
    pat = PATTERNS[name]
    first = pat.local_phase(0.0) <= pat.swing_fraction / 2.0 + 1e-9
    assert first[pat.offset_array == 0.0].all(), 'expected the offset-0 legs among the first'
    assert np.array_equal(e.in_swing, first), (
        f'expected legs {np.flatnonzero(first).tolist()} to lift on the first tick after '
        f'standing (phase was frozen at {frozen:.3f}), got swing {e.in_swing.astype(int)}'
    )


@pytest.mark.parametrize('leg', [0, 3])
@pytest.mark.parametrize('name', PATTERN_NAMES)
def test_a_foot_off_neutral_is_stepped_back(name: str, leg: int) -> None:
    start = NEUTRAL.copy()
    start[leg, 0] += 0.03
    e = GaitEngine(NEUTRAL, pattern=name, initial_feet=start)
    assert not e.standing, 'expected a foot off neutral not to count as standing'
    run = simulate(e, 150)
    lifts = np.diff(run.swing.astype(int), axis=0) == 1
    assert lifts[:, leg].sum() == 1, f'expected leg {leg} to step once, {lifts[:, leg].sum()}'
    others = np.delete(np.arange(names.NUM_LEGS), leg)
    assert not run.swing[:, others].any(), 'expected the legs at neutral to stay down'
    assert run.standing[-1], 'expected standing after the step'
    assert np.allclose(run.feet[-1], NEUTRAL, atol=1e-12), 'expected the foot back at neutral'


def test_resuming_during_a_stop_keeps_feet_close() -> None:
    # Stop, then walk again before all feet are down: no stance foot trails more than
    # (1/2 + margin) step behind neutral (small tolerance for the twist's deceleration lag).
    e = GaitEngine(NEUTRAL, pattern='ripple')
    e.set_twist(*_twist_of(e, 'forward'))
    vx = e.max_twist()[0]
    run = simulate(
        e,
        600,
        events={
            200: lambda g: g.set_twist(0.0, 0.0, 0.0),
            290: lambda g: g.set_twist(vx, 0.0, 0.0),
        },
    )
    behind = NEUTRAL[:, 0] - run.feet[..., 0]
    limit = (0.5 + GOVERNOR_MARGIN) * 0.08
    assert behind.max() <= limit + 0.005, f'expected <= {limit} m behind, got {behind.max():.4f}'
    assert (~run.swing).sum(axis=1).min() >= 4, 'expected four feet down throughout (ripple)'


# ---------------------------------------------------------------------------- parameters
PARAM_CHANGES = [
    {'cycle_time': 0.6},
    {'cycle_time': 1.7},
    {'step_length': 0.05},
    {'step_length': 0.11},
    {'step_height': 0.06},
    {'step_height': 0.02},
    {'smooth_factor': 8},
    {'smooth_factor': 2},
]


def _max_tick_motion(run: Run) -> float:
    return float(np.linalg.norm(np.diff(run.feet, axis=0), axis=2).max())


@functools.cache
def _steady_tick_motion(name: str, change: tuple[tuple[str, float], ...]) -> float:
    """Largest per-tick foot motion of full-speed walking with fixed parameters [m]."""
    e = GaitEngine(NEUTRAL, pattern=name, **dict(change))
    e.set_twist(*_twist_of(e, 'forward'))
    return _max_tick_motion(simulate(e, 200))


SET_PARAMS_CASES = [('tripod', c) for c in PARAM_CHANGES] + [
    ('wave', {'cycle_time': 0.6}),
    ('wave', {'smooth_factor': 8}),
]


@pytest.mark.parametrize(
    ('name', 'change'),
    SET_PARAMS_CASES,
    ids=[f'{n}-' + '-'.join(f'{k}={v}' for k, v in c.items()) for n, c in SET_PARAMS_CASES],
)
def test_set_params_while_walking_has_no_jump(name: str, change: dict) -> None:
    e = GaitEngine(NEUTRAL, pattern=name)
    e.set_twist(*_twist_of(e, 'forward'))
    simulate(e, 183)
    before = e.feet
    e.set_params(**change)
    e.step(1e-5)  # a jump would show in a 10 microsecond step
    moved = np.linalg.norm(e.feet - before, axis=1).max()
    assert moved < 1e-4, f'expected no jump on {change}, feet moved {moved:.2e} m in 10 us'
    e.set_twist(*_twist_of(e, 'forward'))  # full speed with the new limits
    after = simulate(e, 160)
    # Compare with engines that had the old and the new parameters all along.  Swings in the
    # air at the change keep their latched half-stance time, so they may land a little off and
    # move somewhat faster than either steady gait: allow 25 %.
    bound = max(_steady_tick_motion(name, ()), _steady_tick_motion(name, tuple(change.items())))
    assert _max_tick_motion(after) <= 1.25 * bound, (
        f'expected per-tick foot motion within 1.25 x {bound * 1e3:.2f} mm after {change}, got '
        f'{_max_tick_motion(after) * 1e3:.2f} mm'
    )
    assert (~after.swing).sum(axis=1).min() >= MIN_SUPPORT[name], 'expected support kept'
    key, value = next(iter(change.items()))
    assert getattr(e, key) == value, f'expected {key} = {value}, got {getattr(e, key)}'


def test_new_cycle_time_changes_the_rate_not_the_phase() -> None:
    e = GaitEngine(NEUTRAL)
    e.set_twist(0.1, 0.0, 0.0)
    simulate(e, 37)
    phase = e.phase
    e.set_params(cycle_time=2.0)
    assert e.phase == phase, 'expected set_params to keep the phase'
    e.step(DT)
    assert e.phase == pytest.approx(phase + DT / 2.0, abs=1e-12), (
        f'expected the phase to advance by dt / 2 s, got {e.phase - phase}'
    )


def test_new_step_height_applies_from_the_next_swing() -> None:
    e = GaitEngine(NEUTRAL, cycle_time=T_ALIGNED)
    e.set_twist(*_twist_of(e, 'forward'))
    simulate(e, 130)
    e.set_params(step_height=0.06)
    run = simulate(e, 240)
    late = run.feet[round(T_ALIGNED / DT) :, :, 2]
    assert late.max() == pytest.approx(0.06, abs=1e-9), f'expected new apex 0.06, {late.max()}'


@pytest.mark.parametrize(
    'bad',
    [
        {'cycle_time': 0.0},
        {'step_length': -0.1},
        {'step_height': float('nan')},
        {'smooth_factor': 1},
        {'cycle_time': 2.0, 'smooth_factor': 0},  # one bad value refuses the whole call
    ],
)
def test_invalid_params_are_refused_and_nothing_changes(bad: dict) -> None:
    e = GaitEngine(NEUTRAL)
    with pytest.raises(ValueError, match='must be'):
        e.set_params(**bad)
    got = (e.cycle_time, e.step_length, e.step_height, e.smooth_factor)
    assert got == (1.0, 0.08, 0.04, 4), f'expected a refused set_params to change nothing, {got}'


# ---------------------------------------------------------------------------- switching
SWITCHES = [(a, b) for a in PATTERN_NAMES for b in PATTERN_NAMES if a != b]


@pytest.mark.parametrize(('old', 'new'), SWITCHES)
def test_pattern_switch_while_walking_is_smooth(old: str, new: str) -> None:
    dt = 0.005  # finer ticks: a jump stands out against continuous motion
    e = GaitEngine(NEUTRAL, pattern=old)
    e.set_twist(1.0, 0.0, 0.0)  # clamped to the old pattern's full speed
    request = 354  # 1.77 s: a switch instant after which some feet must wait to lift
    run = simulate(e, request + 500, dt=dt, events={request: lambda g: g.request_pattern(new)})
    switched = [i for i, p in enumerate(run.pattern) if p == new]
    assert switched, f'expected the switch {old} -> {new} to happen'
    i_sw = switched[0]
    assert (i_sw - request) * dt <= 1.0, f'expected the switch within a cycle, {i_sw - request}'
    down = (~run.swing).sum(axis=1)
    assert down[:i_sw].min() >= MIN_SUPPORT[old], f'expected {old} support before the switch'
    assert down[i_sw:].min() >= MIN_SUPPORT[new], (
        f'expected {new} support (>= {MIN_SUPPORT[new]} down) after the switch, got '
        f'{down[i_sw:].min()}'
    )
    speed = np.linalg.norm(np.diff(run.feet, axis=0), axis=2).max() / dt
    assert speed < 3.0, f'expected continuous feet (< 3 m/s), got a step of {speed * dt:.4f} m'
    world = run.world
    slip = max(
        float(np.max(np.linalg.norm(world[a : b + 1, k] - world[a, k], axis=1)))
        for k, a, b in _stance_segments(run.swing)
    )
    assert slip < 1e-6, f'expected stance feet planted through the switch, slipped {slip:.2e}'
    # The stride governor keeps waiting feet within (1/2 + margin) step of neutral, plus what
    # the twist covers while it decelerates (3 mm).
    d = np.hypot(*(run.feet[..., :2] - NEUTRAL[:, :2]).transpose(2, 0, 1))
    limit = (0.5 + GOVERNOR_MARGIN) * 0.08 + 0.003
    assert d.max() <= limit, f'expected feet within {limit} m of neutral, got {d.max():.4f} m'


def test_switch_while_standing_is_immediate() -> None:
    e = GaitEngine(NEUTRAL)
    e.request_pattern('wave')
    assert e.pattern_name == 'wave' and e.pending_pattern is None, 'expected an immediate switch'
    e.set_twist(*_twist_of(e, 'forward'))
    run = simulate(e, 240)
    assert (~run.swing).sum(axis=1).min() >= 5, 'expected the wave support after the switch'


def test_unknown_pattern_is_refused() -> None:
    e = GaitEngine(NEUTRAL)
    with pytest.raises(ValueError, match='ripple, tripod, wave'):
        e.request_pattern('gallop')
    assert e.pattern_name == 'tripod', 'expected the active pattern unchanged'
    with pytest.raises(ValueError, match='allowed'):
        GaitEngine(NEUTRAL, pattern='gallop')


# ---------------------------------------------------------------------------- misc
def test_long_step_equals_many_short_steps() -> None:
    a, b = GaitEngine(NEUTRAL), GaitEngine(NEUTRAL)
    a.set_twist(0.12, 0.02, 0.1)
    b.set_twist(0.12, 0.02, 0.1)
    for _ in range(30):
        fa = a.step(0.2)
        for _ in range(10):
            fb = b.step(0.02)
    assert np.allclose(fa, fb, atol=1e-12), f'expected sub-stepping, diff {np.abs(fa - fb).max()}'


def test_swing_progress_is_finite_and_zero_in_stance() -> None:
    run = standard_run('ripple', 'arc')
    assert np.all(np.isfinite(run.tau)), 'expected no nan in swing_progress'
    assert np.all(run.tau[~run.swing] == 0.0), 'expected 0 progress for stance legs'
    assert run.tau.min() >= 0.0 and run.tau.max() <= 1.0, 'expected progress in [0, 1]'
    assert run.tau[run.swing].max() > 0.9, 'expected swings to run to completion'


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match=r'\(6, 3\)'):
        GaitEngine(NEUTRAL[:5])
    e = GaitEngine(NEUTRAL)
    with pytest.raises(ValueError, match='dt'):
        e.step(0.0)
