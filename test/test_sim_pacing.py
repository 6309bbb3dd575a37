"""Tests of hexapod_ros.sim.pacing: steps due against a fixed anchor, the wait until the next
one, restarting after falling behind, and the timing figures (the loop that uses them, on the
real model: test_lockstep.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_ros.sim.pacing import (
    MAX_CATCH_UP,
    THREAD_PRIORITY,
    Pacer,
    PeriodRing,
    RealTimeFactorMeter,
    loop_priority,
)

PERIOD = 1.0 / 300.0


@pytest.mark.parametrize(
    ('wall', 'rtf', 'due'),
    [(0.0, 1.0, 0), (0.49 * PERIOD, 1.0, 0), (0.51 * PERIOD, 1.0, 1), (PERIOD, 1.0, 1),
     (10.4 * PERIOD, 1.0, 10), (10.6 * PERIOD, 1.0, 11), (PERIOD, 2.0, 2), (4 * PERIOD, 0.5, 2)],
)
def test_a_step_is_due_when_its_midpoint_is(wall: float, rtf: float, due: int) -> None:
    pacer = Pacer(PERIOD, rtf)
    pacer.anchor(100.0, 5.0)
    assert pacer.due(100.0 + wall, 5.0) == due, f'{wall / PERIOD:g} periods at x{rtf}'


def test_due_counts_from_the_anchor_so_jitter_does_not_add_up() -> None:
    pacer = Pacer(PERIOD)
    pacer.anchor(0.0, 0.0)
    sim_time, rng = 0.0, np.random.default_rng(3)
    wall = 0.0
    for _ in range(3000):
        wall += PERIOD * rng.uniform(0.2, 1.8)  # a jittery timer
        n = pacer.due(wall, sim_time)
        sim_time += n * PERIOD
    assert abs(sim_time - wall) <= PERIOD, f'after {wall:.2f} s the sim is at {sim_time:.4f} s'


def test_set_real_time_factor_re_anchors() -> None:
    pacer = Pacer(PERIOD)
    pacer.anchor(0.0, 0.0)
    pacer.set_real_time_factor(2.0, 1.0, 0.5)
    assert pacer.due(1.0, 0.5) == 0 and pacer.due(1.0 + PERIOD, 0.5) == 2
    assert pacer.wall_period == pytest.approx(PERIOD / 2)
    with pytest.raises(ValueError, match='real_time_factor'):
        pacer.set_real_time_factor(0.0, 1.0, 0.5)


@pytest.mark.parametrize(('wall', 'rtf', 'wait'), [
    (0.0, 1.0, 0.5 * PERIOD), (0.3 * PERIOD, 1.0, 0.2 * PERIOD), (0.6 * PERIOD, 1.0, 0.0),
    (0.0, 2.0, 0.25 * PERIOD), (0.0, 0.5, PERIOD)])
def test_wait_is_the_wall_time_until_the_next_step_is_due(wall, rtf, wait) -> None:
    pacer = Pacer(PERIOD, rtf)
    pacer.anchor(100.0, 5.0)
    assert pacer.wait(100.0 + wall, 5.0) == pytest.approx(wait, abs=1e-12), (
        f'{wall / PERIOD:g} periods at x{rtf}: expected to wait {wait / PERIOD:g} periods')
    if wait > 0:
        assert pacer.due(100.0 + wall + wait + 1e-9, 5.0) == 1, 'due once the wait is over'


def test_restart_makes_the_next_step_due_now_and_drops_the_lost_time() -> None:
    pacer = Pacer(PERIOD)
    pacer.anchor(0.0, 0.0)
    assert pacer.due(100 * PERIOD, 0.0) > MAX_CATCH_UP, 'fell behind'
    pacer.restart(100 * PERIOD, 0.0)
    assert pacer.due(100 * PERIOD, 0.0) == 1 and pacer.wait(100 * PERIOD, 0.0) == 0.0
    assert pacer.wait(100 * PERIOD, PERIOD) == pytest.approx(PERIOD), 'then one per period'


def test_jitter_is_the_deviation_from_the_target() -> None:
    ring = PeriodRing(10)
    for d in (0.003, 0.004, 0.002, 0.0033):
        ring.record(d)
    p50, p99, worst, n = ring.jitter_ms(0.003)
    assert n == 4 and worst == pytest.approx(1.0) and p50 == pytest.approx(0.65), (p50, worst)
    assert p50 <= p99 <= worst, (p50, p99, worst)
    ring.restart()
    ring.mark(1.0)
    assert ring.stats_ms()[3] == 4, 'a mark after restart() starts a new period, records none'


def test_period_ring_keeps_the_last_periods() -> None:
    ring = PeriodRing(4)
    assert math.isnan(ring.stats_ms()[0]) and ring.stats_ms()[3] == 0
    for t in [0.0, 0.001, 0.003, 0.006, 0.010, 0.015]:  # periods 1, 2, 3, 4, 5 ms
        ring.mark(t)
    p50, p99, worst, n = ring.stats_ms()
    assert n == 4 and worst == pytest.approx(5.0) and p50 == pytest.approx(3.5), (p50, worst, n)
    assert p50 <= p99 <= worst


def test_real_time_factor_meter() -> None:
    meter = RealTimeFactorMeter(10.0, 0.0)
    assert meter.update(12.0, 1.0) == pytest.approx(0.5)
    assert meter.update(12.0, 5.0) == pytest.approx(0.5), 'no wall time passed: last value'


@pytest.mark.parametrize(('rtf', 'priority'), [
    (1.0, THREAD_PRIORITY), (0.5, THREAD_PRIORITY), (0.01, THREAD_PRIORITY),
    (1.0001, 0), (2.0, 0), (50.0, 0), (0.0, 0)])
def test_the_loop_is_real_time_only_while_it_sleeps_between_steps(rtf, priority) -> None:
    assert loop_priority(THREAD_PRIORITY, rtf) == priority, (
        f'at real_time_factor {rtf} the loop should run at SCHED_FIFO {priority} (0: normal): '
        'real-time only while paced at real time or slower')
    assert loop_priority(0, rtf) == 0, 'thread_priority 0 is normal scheduling at any factor'


@pytest.mark.parametrize('bad', [-1, 100, 2.5])
def test_a_thread_priority_outside_0_to_99_is_refused(bad) -> None:
    with pytest.raises(ValueError, match=r'thread_priority must be a whole number 0\.\.99'):
        loop_priority(bad, 1.0)
