"""Real-time pacing of the physics, and the timing figures the sim reports.

:class:`Pacer` says how many control steps are due at a wall-clock time. The simulation runs
``real_time_factor`` sim seconds per wall second against a fixed anchor (a wall time and the
sim time then): every call computes what is due from the anchor, so timer jitter never adds up
(a sleep per step drifts). A control step of period T is due when its midpoint is::

    due = sim_anchor + (wall - wall_anchor) * real_time_factor
    run steps while  sim_time + T / 2 <= due

Pacing is from above: a step never runs before it is due, so the sim is never faster than
asked; when the loop is late (a busy machine, or a lockstep wait for commands) the steps that
fell due run at once. When more than ``max_catch_up`` steps are due at once
(:meth:`Pacer.behind`), the loop restarts the pacing (:meth:`Pacer.restart`) instead: lost time
is not made up in a burst.

:class:`PeriodRing` records the wall-clock period between paced steps (the loop's jitter) or
other durations, and :class:`RealTimeFactorMeter` the achieved real-time factor, for
``/diagnostics``. :class:`hexapod_ros.sim.lockstep.SimLoop` puts them together with a
simulation, its reset policy and the lockstep gate: the sim node's loop without ROS.

Wall times are passed in (seconds, monotonic); nothing here picks a clock. Pure numpy; no ROS.
"""

from __future__ import annotations

import math

import numpy as np

#: Default sim seconds per wall second (``/mujoco_sim real_time_factor``; 0 = as fast as the
#: control pipeline allows, only in lockstep: :mod:`hexapod_ros.sim.lockstep`).
REAL_TIME_FACTOR = 1.0
#: Control steps that may fall due at once before the pacer gives up catching up and restarts.
MAX_CATCH_UP = 30
#: Wall-clock seconds of paced steps (at the control rate) that :class:`PeriodRing` covers.
LOOP_WINDOW = 10.0
#: Default real-time (``SCHED_FIFO``) priority of the sim's loop thread (``/mujoco_sim
#: thread_priority``; ros2_control's controller manager asks for the same 50), 0 = normal.
THREAD_PRIORITY = 50
#: Highest ``SCHED_FIFO`` priority on Linux.
MAX_THREAD_PRIORITY = 99


def loop_priority(thread_priority: int, real_time_factor: float) -> int:
    """The ``SCHED_FIFO`` priority the loop thread runs at (0: normal scheduling).

    A real-time priority lets the loop's timer preempt the other processes at once when a step
    falls due, instead of after the scheduler's slice: on this project's two-core machine the
    period jitter p99 with ``command_delay`` 1 fell from 1.1 - 1.2 to 0.37 - 0.42 ms. It is
    asked for only while the loop is paced at real time or slower (``0 < real_time_factor <=
    1``): then it sleeps between steps. Faster (a free-running factor above 1 runs the physics
    flat out; factor 0 in one process runs the whole pipeline in the loop's thread), a
    real-time thread that never sleeps would starve every other process on its core.

    :param thread_priority: the priority asked for, 0 (normal) to :data:`MAX_THREAD_PRIORITY`.
    :param real_time_factor: the pacing factor (>= 0; 0 = as fast as the commands come).
    """
    p = int(thread_priority)
    if p != thread_priority or not 0 <= p <= MAX_THREAD_PRIORITY:
        raise ValueError(f'thread_priority must be a whole number 0..{MAX_THREAD_PRIORITY}, '
                         f'got {thread_priority}')
    return p if 0.0 < real_time_factor <= 1.0 else 0


class Pacer:
    """Control steps due against a fixed anchor (see the module docstring).

    :param period: control period [s of sim time].
    :param real_time_factor: sim seconds per wall second, > 0.
    :param max_catch_up: most steps that may fall due at once before the loop restarts the
        pacing (:meth:`behind`, :meth:`restart`).
    """

    def __init__(self, period: float, real_time_factor: float = REAL_TIME_FACTOR,
                 max_catch_up: int = MAX_CATCH_UP) -> None:
        if not (period > 0 and real_time_factor > 0 and max_catch_up >= 1):
            raise ValueError('period and real_time_factor must be > 0, max_catch_up >= 1')
        self.period = float(period)
        self.real_time_factor = float(real_time_factor)
        self.max_catch_up = int(max_catch_up)
        self._wall_anchor = 0.0
        self._sim_anchor = 0.0

    def anchor(self, wall: float, sim_time: float) -> None:
        """Pace from here on: ``sim_time`` [s] corresponds to wall time ``wall`` [s]."""
        self._wall_anchor = float(wall)
        self._sim_anchor = float(sim_time)

    def set_real_time_factor(self, real_time_factor: float, wall: float, sim_time: float) -> None:
        """Change the factor (> 0) and re-anchor at (``wall``, ``sim_time``)."""
        if not real_time_factor > 0:
            raise ValueError(f'real_time_factor must be > 0, got {real_time_factor}')
        self.real_time_factor = float(real_time_factor)
        self.anchor(wall, sim_time)

    @property
    def wall_period(self) -> float:
        """Wall-clock time per control step at this factor [s]."""
        return self.period / self.real_time_factor

    def restart(self, wall: float, sim_time: float) -> None:
        """Anchor so that the step from ``sim_time`` is due at ``wall`` and the ones after it
        at their period: the time lost before is dropped."""
        self.anchor(wall - 0.5 * self.wall_period, sim_time)

    def due(self, wall: float, sim_time: float) -> int:
        """How many control steps are due at wall time ``wall`` with the sim at ``sim_time``."""
        due = self._sim_anchor + (wall - self._wall_anchor) * self.real_time_factor
        # + 1e-9: a midpoint reached up to rounding counts (restart() puts it exactly at wall)
        return max(0, math.floor((due - sim_time) / self.period + 0.5 + 1e-9))

    def behind(self, wall: float, sim_time: float) -> bool:
        """More than ``max_catch_up`` steps are due: too far behind to catch up."""
        return self.due(wall, sim_time) > self.max_catch_up

    def wait(self, wall: float, sim_time: float) -> float:
        """Wall seconds from ``wall`` until the step from ``sim_time`` is due (0 if it is)."""
        due_at = self._wall_anchor + (sim_time + 0.5 * self.period - self._sim_anchor) / (
            self.real_time_factor)
        return max(0.0, due_at - wall)


class PeriodRing:
    """Wall-clock periods between events [s] (or other durations), the last ``size`` of them.

    :meth:`mark` and :meth:`record` (the hot path) write one float into a preallocated numpy
    ring; the statistics are computed only when asked (:meth:`stats_ms`, :meth:`jitter_ms`,
    from the 1 Hz diagnostics).
    """

    def __init__(self, size: int) -> None:
        self._periods = np.zeros(max(1, int(size)))
        self._count = 0
        self._last: float | None = None

    def mark(self, now: float) -> None:
        """An event at wall time ``now`` [s, monotonic]."""
        if self._last is not None:
            self.record(now - self._last)
        self._last = now

    def restart(self) -> None:
        """The next :meth:`mark` starts a new period (a pause in between is not one)."""
        self._last = None

    def clear(self) -> None:
        """Forget every recorded period."""
        self._count = 0
        self._last = None

    def record(self, duration: float) -> None:
        """One duration [s]."""
        self._periods[self._count % self._periods.size] = duration
        self._count += 1

    def _recorded(self) -> np.ndarray:
        return self._periods[: min(self._count, self._periods.size)]

    def stats_ms(self) -> tuple[float, float, float, int]:
        """(p50, p99, max) of the recorded periods [ms] and how many there are (NaN if none)."""
        return _percentiles_ms(self._recorded())

    def jitter_ms(self, target: float) -> tuple[float, float, float, int]:
        """(p50, p99, max) of ``|period - target|`` [ms] (``target`` in s) and the count."""
        return _percentiles_ms(np.abs(self._recorded() - target))


def _percentiles_ms(values: np.ndarray) -> tuple[float, float, float, int]:
    if values.size == 0:
        return math.nan, math.nan, math.nan, 0
    p50, p99 = np.percentile(values, [50.0, 99.0])
    return float(p50 * 1e3), float(p99 * 1e3), float(values.max() * 1e3), int(values.size)


class RealTimeFactorMeter:
    """Sim seconds per wall second achieved between calls of :meth:`update`.

    :param wall: wall time of the start [s, monotonic].
    :param sim_time: sim time then [s].
    """

    def __init__(self, wall: float, sim_time: float) -> None:
        self._window = (float(wall), float(sim_time))
        self.value = 0.0

    def update(self, wall: float, sim_time: float) -> float:
        """The factor over the time since the last call (the last value if no wall time
        passed), and start a new window."""
        w0, s0 = self._window
        if wall > w0:
            self.value = (sim_time - s0) / (wall - w0)
        self._window = (float(wall), float(sim_time))
        return self.value
