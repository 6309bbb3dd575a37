"""Tests of hexapod_ros.core.gait_timing: the tick step, the twist watchdog and the stamp clock
(no ROS)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hexapod_ros.core import gait_timing
from hexapod_ros.core.gait_timing import (
    CMD_VEL_TIMEOUT,
    MAX_DT,
    StampClock,
    StreamPacing,
    StreamSchedule,
    TickClock,
    TwistWatchdog,
)


def test_the_first_tick_only_starts_the_clock() -> None:
    clock = TickClock()
    assert clock.step(5.0) is None
    assert clock.step(5.01) == pytest.approx(0.01)


@pytest.mark.parametrize(('gap', 'dt'), [(0.01, 0.01), (MAX_DT, MAX_DT), (3.0, MAX_DT),
                                         (0.0, None), (-1.0, None)])
def test_the_step_is_the_gap_up_to_max_dt(gap: float, dt: float | None) -> None:
    clock = TickClock()
    clock.step(10.0)
    got = clock.step(10.0 + gap)
    assert (got is None and dt is None) or got == pytest.approx(dt), f'gap {gap}: {got}'


def test_a_clock_that_went_back_keeps_the_last_tick() -> None:
    clock = TickClock()
    clock.step(10.0)
    assert clock.step(9.0) is None
    assert clock.step(10.02) == pytest.approx(0.02), 'measured from the last good tick'


def test_the_watchdog_stops_once_after_the_timeout() -> None:
    dog = TwistWatchdog()
    assert not dog.expired(100.0), 'no command yet: nothing to stop'
    dog.command([0.1, 0.0, 0.0], 1.0)
    assert not dog.expired(1.0 + CMD_VEL_TIMEOUT), 'not before the timeout has passed'
    assert dog.expired(1.0 + CMD_VEL_TIMEOUT + 1e-3)
    np.testing.assert_array_equal(dog.twist, 0.0, err_msg='it holds the zero twist then')
    assert not dog.expired(50.0), 'and expires once'


def test_a_twist_before_the_first_tick_counts_from_the_first_check() -> None:
    # A restarted gait node on sim time gets the teleop's stream before its first /clock (its
    # clock reads 0 until then, while the sim is at 10 s or more); the twist has no tick time
    # yet. Stamped 0 it expired at the first tick: "no cmd_vel for 0.5 s: stopping" and a stop
    # right after the restart (seen in 2 of 35 stack runs of test_faults' gait restart).
    dog = TwistWatchdog()
    dog.command([0.1, 0.0, 0.0], None)
    assert not dog.expired(20.0), 'a twist that came before the first tick expired at once'
    np.testing.assert_array_equal(dog.twist, [0.1, 0.0, 0.0], err_msg='the twist is kept')
    assert not dog.expired(20.0 + CMD_VEL_TIMEOUT), 'not before the timeout from the first check'
    assert dog.expired(20.0 + CMD_VEL_TIMEOUT + 1e-3), (
        'it must still time out, counted from the first check')
    dog.command([0.1, 0.0, 0.0], 30.0)
    assert not dog.expired(30.0 + CMD_VEL_TIMEOUT), 'a stamped twist counts from its stamp'
    assert dog.expired(30.0 + CMD_VEL_TIMEOUT + 1e-3)


def test_a_zero_timeout_never_expires() -> None:
    dog = TwistWatchdog(0.0)
    dog.command([0.1, 0.0, 0.0], 0.0)
    assert not dog.expired(1e6)


@pytest.mark.parametrize(
    ('stamps', 'expected'),
    [
        ([5.0, 5.01, 5.02], 0.02),  # follows the stamps
        ([5.0, 5.01, 4.0, 4.01], 0.02),  # a stamp back in time moves it by nothing
        ([5.0, 1.8e9, 5.02, 5.03], MAX_DT + 0.01),  # a wall-clock stamp: at most MAX_DT
        ([5.0, 5.0, 5.0], 0.0),  # the same stamp again
    ],
)
def test_the_stamp_clock_advances_by_the_stamps_never_back_and_at_most_max_dt(
    stamps: list[float], expected: float
) -> None:
    clock = StampClock()
    times = [clock.update(s) for s in stamps]
    assert times[0] == 0.0, 'the first stamp starts it'
    assert times[-1] == pytest.approx(expected), f'{stamps} -> {times}'
    assert all(b >= a for a, b in itertools.pairwise(times)), f'never back: {times}'


TICK = 10_000_000  # [ns] a 100 Hz clock


def _sends(schedule: StreamSchedule, ticks) -> list[int]:
    return [t for t in ticks if schedule.due(t)]


def test_the_stream_sends_once_per_period_from_one_period_after_the_first_tick() -> None:
    sent = _sends(StreamSchedule(100_000_000), range(5 * TICK, 5 * TICK + 200 * TICK, TICK))
    assert sent == [5 * TICK + k * 100_000_000 for k in range(1, 20)], (
        f'10 Hz on a 100 Hz clock: every 10th tick from one period after the first, got {sent}')


def test_a_late_tick_sends_once_and_the_schedule_goes_on_from_it() -> None:
    s = StreamSchedule(100_000_000)
    ticks = [0, 100_000_000, 550_000_000, 560_000_000, 640_000_000, 650_000_000]
    assert _sends(s, ticks) == [100_000_000, 550_000_000, 650_000_000], (
        'a gap of 4.5 periods sends once at the late tick, then one period after it')


def test_a_clock_that_went_back_starts_the_stream_again() -> None:
    s = StreamSchedule(100_000_000)
    assert _sends(s, [0, 100_000_000, 200_000_000]) == [100_000_000, 200_000_000]
    assert _sends(s, [250_000_000, 300_000_000]) == [300_000_000], 'on schedule'
    assert _sends(s, [0, 50_000_000, 100_000_000]) == [100_000_000], (
        'a tick before the last send (a restarted sim): one period after the new first tick')


@pytest.mark.parametrize('period', [0, -1])
def test_a_stream_period_must_be_positive(period: int) -> None:
    with pytest.raises(ValueError, match='period_ns must be > 0'):
        StreamSchedule(period)


PERIOD = 100_000_000  # [ns] a 10 Hz stream


def test_polls_go_on_while_no_poll_finds_more_than_a_period_gone() -> None:
    pacing = StreamPacing(PERIOD)
    assert pacing.polling and pacing.poll_period_ns == PERIOD // 2, (
        f'starts polling twice a period, got polling={pacing.polling}, every '
        f'{pacing.poll_period_ns} ns')
    assert all(pacing.poll(t) for t in range(0, 3 * PERIOD, PERIOD // 2)), 'real time: polling'
    assert pacing.poll(7 * PERIOD // 2), (
        'exactly one period since the last poll: still every due time seen')
    assert not pacing.poll(9 * PERIOD // 2 + 1) and not pacing.polling, (
        'more than a period between two polls: a due time could be skipped, follow the ticks')


def test_following_the_ticks_it_polls_again_once_the_clock_is_slow_enough() -> None:
    pacing = StreamPacing(PERIOD)
    pacing.poll(0)
    pacing.poll(3 * PERIOD)
    wall = 10**9
    fast = [pacing.tick(wall + k * 2 * TICK // 6, k * TICK) for k in range(0, 400)]  # 3 x
    assert not any(fast) and not pacing.polling, 'three times real time: still every tick'
    t = 400 * TICK
    wall += 400 * 2 * TICK // 6
    slow = [pacing.tick(wall + k * TICK, t + k * TICK) for k in range(0, 250)]  # real time
    again = slow.index(True) if True in slow else None
    window_ticks = round(gait_timing.PACE_WINDOW * 1e9 / TICK)
    assert again is not None and again <= 2 * window_ticks + 1, (
        f'at real time it should poll again within two windows of {window_ticks} ticks, '
        f'got {again}')
    assert pacing.polling and pacing.poll(t) and pacing.poll(t + PERIOD // 2), (
        'polling again, from a fresh start (the gap while following the ticks does not count)')


def test_a_clock_that_went_back_starts_the_pace_window_again() -> None:
    pacing = StreamPacing(PERIOD)
    pacing.poll(0)
    pacing.poll(2 * PERIOD)
    assert not pacing.tick(0, 50 * PERIOD)
    assert not pacing.tick(10**9 + 1, 0), 'the clock went back: a new window, not a pace of -50'
    assert pacing.tick(2 * 10**9 + 2, 10**9), 'then real time over a window: polling again'


@pytest.mark.parametrize('period', [0, -1])
def test_a_pacing_period_must_be_positive(period: int) -> None:
    with pytest.raises(ValueError, match='period_ns must be > 0'):
        StreamPacing(period)
