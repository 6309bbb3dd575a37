"""The benchmark's messaging yardstick (hexapod_ros.tools.bench_messaging): two real processes
over Fast DDS, 18 Float64 topics at 100 Hz; their CPU is measured, and both stop cleanly."""

from __future__ import annotations

import math

import pytest

from hexapod_ros.tools import bench_messaging as bm

pytestmark = [pytest.mark.ros]


def test_yardstick_measures_both_sides_while_messages_flow() -> None:
    send, receive = bm.measure(window=2.0)
    for side, cpu in (('sender', send), ('receiver', receive)):
        # Measured 4.6-6.0 % of a core each on two cores; 0 would mean nothing was measured,
        # most of a core a busy loop.
        assert math.isfinite(cpu) and 0.5 < cpu < 60.0, (
            f'the yardstick {side} should cost a few % of a core while 1800 messages a second '
            f'flow, measured {cpu:.2f} %')
