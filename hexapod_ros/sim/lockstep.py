"""Lockstep: the simulation never steps past a time whose commands have not arrived.

The sim node's loop without ROS (:class:`SimLoop`). Sim time is an integer count of control
steps (:class:`StepClock`: stamps in integer nanoseconds, every ``/clock`` tick an exact
multiple of the command period; no float drift). Time advances in ticks of ``clock_every``
control steps (the ``/clock`` period, 10 ms at the defaults: the command period). At each tick
``t`` the node publishes the state of ``t`` and then ``/clock(t)``; the control pipeline (gait
-> IK -> joint publisher) answers with the 18 joint commands for ``t`` and, after them, a
companion stamp ``t`` on ``hexapod/command_sync``. In lockstep the loop steps the physics from
``t`` to the next tick only once the commands of ``t`` are complete (:class:`CommandGate`):

- a companion stamped ``>= t`` arrived, and
- each of the 18 command topics delivered a value since the last complete set (DDS keeps the
  order within a topic, not across topics, so the companion alone does not prove that the 18
  values before it have been received).

Modes:

- *free-running* (``lockstep`` off; before the pipeline is up; after a stall): the loop steps
  when the pacing says so and the PID holds whatever targets it has (the start pose at first);
- *synced*: once a companion has arrived and every one of the 18 command topics has delivered
  (since the start, or since the last stall), the loop synchronises at its next tick; from
  then on every tick waits for its commands. (A companion alone is not enough: DDS matches the
  19 topics one by one, and a tick synchronised on while one of them is still unmatched
  never completes: it stalled at start-up.)

A *stall* is a wait longer than ``stall_timeout`` wall seconds (the pipeline stopped: a node
died): it is counted (``stalls``), reported through ``after_stall``, and the loop free-runs
holding the last targets until the pipeline is up again (a restarted node: a companion and
every command topic again). A stall is not an
error of the sim: the robot holds, and resumes when commands come.

Pacing (:class:`~hexapod_ros.sim.pacing.Pacer`) is from above: a step never runs before its
wall time at ``real_time_factor``. ``real_time_factor`` 0 means as fast as the pipeline allows,
only while synced (free-running at 0 is paced at 1: without commands to wait for it would
otherwise spin the physics as fast as the CPU allows).

Wall time comes from the clock passed in (seconds, monotonic); sim time is the loop's own.
Pure numpy; no ROS.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

from hexapod_ros import names
from hexapod_ros.sim.pacing import (
    LOOP_WINDOW,
    REAL_TIME_FACTOR,
    Pacer,
    PeriodRing,
    RealTimeFactorMeter,
)
from hexapod_ros.sim.simulation import Simulation
from hexapod_ros.sim.start_pose import StartPose

#: Default: lockstep on (``/mujoco_sim lockstep``).
LOCKSTEP = True
#: Default longest wall-clock wait for a tick's commands before the loop free-runs [s].
STALL_TIMEOUT = 0.5
#: Pacing factor while free-running with ``real_time_factor`` 0.
FREE_RUN_FACTOR = 1.0


class StepClock:
    """Sim time as an integer count of control steps, and its stamps in nanoseconds.

    :param control_rate: control steps per second of sim time [Hz] (as the nearest fraction
        with a denominator up to a million: ``1 / control_period`` = 300.00000000000006 is 300).
    """

    def __init__(self, control_rate: float) -> None:
        if not control_rate > 0:
            raise ValueError(f'control_rate must be > 0 [Hz], got {control_rate}')
        rate = Fraction(control_rate).limit_denominator(10**6)
        per_step = Fraction(10**9) / rate  # [ns] as a fraction num / den
        self._num, self._den = per_step.numerator, per_step.denominator
        self.period = float(1 / rate)

    def ns(self, steps: int) -> int:
        """Time after ``steps`` control steps [ns], rounded to the nearest nanosecond (exact
        whenever the time is a whole number of nanoseconds, e.g. every 10 ms tick at 300 Hz);
        integer arithmetic only."""
        return (2 * steps * self._num + self._den) // (2 * self._den)

    def seconds(self, steps: int) -> float:
        """Time after ``steps`` control steps [s]."""
        return steps * self.period


class CommandGate:
    """Which commands of the current tick have arrived (see the module docstring).

    :param n: number of command topics.
    """

    def __init__(self, n: int = names.NUM_JOINTS) -> None:
        self._n = int(n)
        self._delivered = [False] * self._n
        self._missing = self._n
        #: Newest companion stamp seen [ns] (None before the first).
        self.latest: int | None = None
        #: A companion arrived since :meth:`expect_resync` (it resynchronises the loop).
        self.resync = False

    def delivered(self, i: int) -> None:
        """Command topic ``i`` delivered a value (taken or dropped: it has spoken for the
        tick)."""
        if not self._delivered[i]:
            self._delivered[i] = True
            self._missing -= 1

    def companion(self, stamp_ns: int) -> None:
        """A companion stamp [ns] arrived."""
        if self.latest is None or stamp_ns > self.latest:
            self.latest = stamp_ns
        self.resync = True

    @property
    def missing(self) -> int:
        """Command topics that have not delivered since the last complete set."""
        return self._missing

    def complete(self, t_ns: int) -> bool:
        """The commands of the tick at ``t_ns`` are all in."""
        return self._missing == 0 and self.latest is not None and self.latest >= t_ns

    def clear(self) -> None:
        """Start collecting the next set."""
        self._delivered = [False] * self._n
        self._missing = self._n

    def expect_resync(self) -> None:
        """Only a companion arriving from now on resynchronises."""
        self.resync = False



class SimLoop:
    """A simulation stepped in real time (or faster) and, in lockstep, with its commands.

    :param sim: the simulation (its control period is the step).
    :param start: the start pose it resets to when it diverges (:meth:`StartPose.recover`).
    :param clock: the wall clock [s, monotonic], e.g. ``time.monotonic``.
    :param clock_every: control steps per tick (``/clock`` message, command period), >= 1.
    :param real_time_factor: sim seconds per wall second, >= 0 (0: as fast as the commands
        come, while synced).
    :param lockstep: wait for each tick's commands (see the module docstring).
    :param stall_timeout: longest wait for a tick's commands [s of wall time], > 0.
    :param window: wall seconds of step periods kept for :meth:`timing`.
    :param after_step: called with the step count after each step (publish the state; the
        count is a multiple of ``clock_every`` at a tick).
    :param after_reset: called with the reason after a step that diverged and was reset to the
        start pose (:meth:`StartPose.recover`); ``after_step`` follows.
    :param after_stall: called with the tick's time [ns] when a wait timed out.
    :param after_sync: called with the tick's time [ns] when the loop synchronised.
    """

    def __init__(
        self,
        sim: Simulation,
        start: StartPose,
        clock: Callable[[], float],
        clock_every: int,
        real_time_factor: float = REAL_TIME_FACTOR,
        lockstep: bool = LOCKSTEP,
        stall_timeout: float = STALL_TIMEOUT,
        window: float = LOOP_WINDOW,
        *,
        after_step: Callable[[int], None] = lambda steps: None,
        after_reset: Callable[[str], None] = lambda reason: None,
        after_stall: Callable[[int], None] = lambda t_ns: None,
        after_sync: Callable[[int], None] = lambda t_ns: None,
    ) -> None:
        if int(clock_every) < 1:
            raise ValueError(f'clock_every must be >= 1 control step, got {clock_every}')
        self.sim = sim
        self.start = start
        self.clock = clock
        self.clock_every = int(clock_every)
        self.time = StepClock(1.0 / sim.hm.control_period)
        self.steps = 0
        self.resets = 0
        self.stalls = 0
        self.synced = False
        self.gate = CommandGate()
        self.lockstep = bool(lockstep)
        self.stall_timeout = _positive(stall_timeout, 'stall_timeout')
        self.real_time_factor = _factor(real_time_factor, self.lockstep)
        self._after_step, self._after_reset = after_step, after_reset
        self._after_stall, self._after_sync = after_stall, after_sync
        self._pending = sim.targets
        self._dirty = False
        self._released = -1  # the tick (step count) whose commands were taken
        self._wait_start: float | None = None
        now = clock()
        self.pacer = Pacer(sim.hm.control_period, self._pace_factor())
        self.pacer.anchor(now, 0.0)
        self.periods = PeriodRing(round(window / sim.hm.control_period))
        self.waits = PeriodRing(round(window / (sim.hm.control_period * self.clock_every)))
        self.meter = RealTimeFactorMeter(now, 0.0)

    # ------------------------------------------------------------------ inputs
    @property
    def time_ns(self) -> int:
        """Sim time now [ns]."""
        return self.time.ns(self.steps)

    @property
    def unpaced(self) -> bool:
        """Steps run as soon as their commands are in (``real_time_factor`` 0, synced)."""
        return self.real_time_factor == 0.0 and self.synced

    def command(self, i: int, value: float | None) -> None:
        """Joint ``i``'s command [rad] arrived (``None``: it arrived and was dropped); the
        target is applied before the next step."""
        if value is not None:
            self._pending[i] = value
            self._dirty = True
        self.gate.delivered(i)

    def companion(self, stamp_ns: int) -> bool:
        """A companion stamp arrived [ns]; False (and ignored) if it lies in the sim's future:
        no pipeline answers a tick that has not been published."""
        if stamp_ns > self.time_ns:
            return False
        self.gate.companion(stamp_ns)
        return True

    def set_real_time_factor(self, real_time_factor: float) -> None:
        """Pace at a new factor (>= 0; 0 only in lockstep) from now on; the timing figures
        start again (they were for the old factor)."""
        self.real_time_factor = _factor(real_time_factor, self.lockstep)
        self._repace()
        self.periods.clear()
        self.waits.clear()

    def set_lockstep(self, lockstep: bool) -> None:
        """Switch lockstep on (it syncs at the next companion) or off (free-running now)."""
        if not lockstep:
            _factor(self.real_time_factor, False)
        self.lockstep = bool(lockstep)
        self.synced = False
        self._wait_start = None
        self.gate.expect_resync()
        self._repace()

    # ------------------------------------------------------------------ the loop
    def advance(self) -> float:
        """Run the steps that are due and allowed now (at most one tick's worth, so the caller
        handles its events in between); returns the wall seconds until the next call is needed
        (a step due, or a lockstep wait timing out). Call it again at once after any event."""
        for _ in range(self.clock_every):
            now = self.clock()
            if self.steps % self.clock_every == 0:
                wait = self._tick(now)
                if wait is not None:
                    return wait
            if not self.unpaced:
                sim_time = self.time.seconds(self.steps)
                if self.pacer.behind(now, sim_time):
                    self.pacer.restart(now, sim_time)  # do not make up the lost time
                wait = self.pacer.wait(now, sim_time)
                if wait > 0.0:
                    return wait
            self._step(now)
        return 0.0

    def _tick(self, now: float) -> float | None:
        """At a tick: None if the step may run, else how long to wait for the commands."""
        if not self.lockstep or self._released == self.steps:
            return None
        if not self.synced:
            if not (self.gate.resync and self.gate.missing == 0):
                # Free-running until a companion has come and every command topic has
                # delivered since the start or the last stall: the 19 topics match one by one,
                # and a tick synchronised on while one is still unmatched never completes.
                return None
            self.synced = True
            self.gate.expect_resync()
            if self.gate.latest is None or self.gate.latest < self.time_ns:
                self.gate.clear()  # what came was for earlier ticks: only this tick's counts
            # else this tick's answer is already in (one process: the pipeline ran between)
            self._after_sync(self.time_ns)
        if self.gate.complete(self.time_ns):
            self.waits.record(0.0 if self._wait_start is None else now - self._wait_start)
            self._wait_start = None
            self._released = self.steps
            self.gate.clear()
            return None
        if self._wait_start is None:
            self._wait_start = now
        left = self._wait_start + self.stall_timeout - now
        if left > 0.0:
            return left
        self.stalls += 1
        self.synced = False
        self._wait_start = None
        self.gate.expect_resync()
        self.gate.clear()  # a restarted publisher's topics must each deliver again
        self._repace()
        self._after_stall(self.time_ns)
        return None

    def _step(self, now: float) -> None:
        if self._dirty:
            self.sim.set_targets(self._pending)
            self._dirty = False
        self.periods.mark(now)
        end = self.time.seconds(self.steps + 1)  # where the step ends, also if it breaks
        self.sim.control_step()
        self.steps += 1
        reason = self.start.recover(self.sim, end)
        if reason is not None:
            self.resets += 1
            self._pending = self.sim.targets  # the start pose, held until new commands
            self.pacer.anchor(self.clock(), self.time.seconds(self.steps))
            self._after_reset(reason)
        self._after_step(self.steps)

    def _pace_factor(self) -> float:
        return self.real_time_factor if self.real_time_factor > 0.0 else FREE_RUN_FACTOR

    def _repace(self) -> None:
        """Pace from now (a new factor, or leaving the unpaced mode)."""
        self.pacer.set_real_time_factor(self._pace_factor(), self.clock(),
                                        self.time.seconds(self.steps))
        self.periods.restart()

    # ------------------------------------------------------------------ figures
    def timing(self) -> dict[str, float]:
        """The loop's figures: achieved real-time factor since the last call; the target wall
        period per step; p50 / p99 / max of the recorded step periods, of their deviation from
        the target (jitter) and of the lockstep waits for commands [ms], with their counts;
        stalls; whether the loop is synced (1) or free-running (0)."""
        target = self.pacer.wall_period
        p50, p99, worst, samples = self.periods.stats_ms()
        j50, j99, jmax, _ = self.periods.jitter_ms(target)
        w50, w99, wmax, waits = self.waits.stats_ms()
        return {
            'achieved_real_time_factor': self.meter.update(self.clock(),
                                                           self.time.seconds(self.steps)),
            'loop_period_target_ms': 0.0 if self.unpaced else target * 1e3,
            'loop_period_p50_ms': p50,
            'loop_period_p99_ms': p99,
            'loop_period_max_ms': worst,
            'loop_period_samples': samples,
            'loop_jitter_p50_ms': j50,
            'loop_jitter_p99_ms': j99,
            'loop_jitter_max_ms': jmax,
            'command_wait_p50_ms': w50,
            'command_wait_p99_ms': w99,
            'command_wait_max_ms': wmax,
            'command_wait_samples': waits,
            'stalls': self.stalls,
            'synced': int(self.synced),
        }


def _positive(value: float, what: str) -> float:
    if not value > 0:
        raise ValueError(f'{what} must be > 0 [s], got {value}')
    return float(value)


def _factor(real_time_factor: float, lockstep: bool) -> float:
    """The factor, checked: >= 0, and 0 only with lockstep."""
    rtf = float(real_time_factor)
    if not rtf >= 0.0:
        raise ValueError(f'real_time_factor must be >= 0, got {real_time_factor}')
    if rtf == 0.0 and not lockstep:
        raise ValueError('real_time_factor 0 (as fast as the commands come) needs lockstep')
    return rtf
