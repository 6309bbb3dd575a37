"""The joint publisher's safe start: ramp from where the joints are to the live targets.

The robot must never jump to its first commanded pose (the original ramped from zero over 50
frames at 50 Hz). :class:`StartupRamp` turns the stream of 18 targets into the command stream:

1. **waiting**: on the first targets it waits up to ``state_wait`` [s] (from the first targets)
   for a measured pose (``/joint_states``), sending nothing;
2. **ramping**: from the measured pose (the zero pose if none came in time) to the live targets
   over ``ramp_time`` [s] with a smoothstep (zero speed at both ends): ``command = start +
   s(elapsed / ramp_time) * (target - start)``;
3. **following**: the command is the target. When the targets jump by more than
   ``jump_threshold`` [rad] on any joint from the last command (a restarted gait or IK node
   begins from its own start pose), a new ramp starts from the last command.

Times are passed in (seconds on the node's clock, i.e. sim time on a stack that runs on it); no
clock is read here. Angles are (18,) [rad] in ``names.JOINT_NAMES`` order.

Pure numpy; no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros import names

#: Default length of a ramp [s].
RAMP_TIME = 1.0
#: Default jump [rad] (any joint, from the last command) that starts a new ramp.
JUMP_THRESHOLD = 0.15
#: Default wait for a measured pose before ramping from the zero pose [s].
STATE_WAIT = 2.0


def smoothstep(x: float) -> float:
    """0 at x <= 0, 1 at x >= 1, 3x^2 - 2x^3 between (zero slope at both ends)."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class RampStep:
    """What :meth:`StartupRamp.step` decided for one set of targets.

    :param command: (18,) the angles to send [rad]; None while waiting for a measured pose.
    :param started_from: ``'measured pose'`` or ``'zero pose'`` when the start-up ramp began now.
    :param jump: the largest change [rad] when a jump started a ramp now.
    :param finished: True when a ramp reached the targets now.
    """

    command: np.ndarray | None
    started_from: str | None = None
    jump: float | None = None
    finished: bool = False


class StartupRamp:
    """The ramp state machine of this module's docstring.

    :param ramp_time: ramp length [s], >= 0 (0: no ramp, the targets at once).
    :param jump_threshold: jump that starts a new ramp [rad], > 0.
    :param state_wait: how long to wait for a measured pose [s], >= 0.
    """

    def __init__(self, ramp_time: float = RAMP_TIME, jump_threshold: float = JUMP_THRESHOLD,
                 state_wait: float = STATE_WAIT) -> None:
        self.ramp_time = float(ramp_time)
        self.jump_threshold = float(jump_threshold)
        self.state_wait = float(state_wait)
        self._measured: np.ndarray | None = None
        self._first_target_t: float | None = None
        self._ramp_from: np.ndarray | None = None
        self._ramp_start: float | None = None
        self._last_command: np.ndarray | None = None
        self._started = False
        self._finished_once = False
        self.jumps = 0

    @property
    def ramping(self) -> bool:
        """True until the start-up ramp began and while any ramp runs."""
        return not self._started or self._ramp_from is not None

    @property
    def wants_measurements(self) -> bool:
        """True until the first ramp finished (the measured pose is needed only to start it)."""
        return not self._finished_once

    def measure(self, q: ArrayLike) -> None:
        """The measured joint angles (18,) [rad]; not finite ones are ignored."""
        q = np.asarray(q, float)
        if q.shape == (names.NUM_JOINTS,) and np.all(np.isfinite(q)):
            self._measured = q.copy()

    def step(self, target: ArrayLike, t: float) -> RampStep:
        """The command for ``target`` (18,) [rad] arriving at time ``t`` [s]."""
        target = np.asarray(target, float)
        started_from = None
        jump = None
        if not self._started:
            if self._first_target_t is None:
                self._first_target_t = t
            if self._measured is None and t - self._first_target_t < self.state_wait:
                return RampStep(None)  # wait for the measured pose to ramp from
            started_from = 'measured pose' if self._measured is not None else 'zero pose'
            self._ramp_from = (self._measured if self._measured is not None
                               else np.zeros(names.NUM_JOINTS))
            self._ramp_start = t
            self._started = True
        elif self._ramp_from is None and self._last_command is not None:
            # the array method: np.max adds a Python wrapper (the same value)
            biggest = float(np.abs(target - self._last_command).max())
            if biggest > self.jump_threshold:
                self.jumps += 1
                jump = biggest
                self._ramp_from = self._last_command
                self._ramp_start = t
        command = target
        finished = False
        if self._ramp_from is not None:
            s = 1.0 if self.ramp_time <= 0 else smoothstep((t - self._ramp_start) / self.ramp_time)
            command = self._ramp_from + s * (target - self._ramp_from)
            if s >= 1.0:
                self._ramp_from = None
                self._finished_once = True
                finished = True
        self._last_command = command
        return RampStep(command.copy(), started_from, jump, finished)
