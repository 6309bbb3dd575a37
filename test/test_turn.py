"""Turning in place, 90 degrees in the expected time, in the headless sim.

Run with ``config/stiff_gains.yaml`` (kp 400, ki 50, kd 3): with the paper's kp 50 the joints
trail their commands by ~20 ms and a 3 s turn from standing reaches only ~83 % of the commanded
rate (75 deg of 90, measured; README "Measured figures" explains the same shortfall for walking).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_ros import names
from hexapod_ros.harness import Probe, config_path, running_stack, tilt_deg

pytestmark = [pytest.mark.ros, pytest.mark.sim, pytest.mark.slow]


@pytest.fixture(scope='module')
def stack(tmp_path_factory):
    with running_stack(('odom', 'clock'), params_files=[config_path('stiff_gains.yaml')],
                       log_dir=tmp_path_factory.mktemp('logs')) as sp:
        yield sp


def _set(probe: Probe, node: str, name: str, value) -> None:
    probe.set_or_raise(node, name, value)


def _stop(probe: Probe) -> None:
    _set(probe, names.TELEOP_NODE, 'motion', 'idle')
    probe.wait_sim(2.0)


def _upright(samples, what: str) -> None:
    low = min(s.xyz[2] for s in samples)
    tilt = max(tilt_deg(s) for s in samples)
    assert low > 0.05 and tilt < 30.0, (
        f'{what}: expected no fall (base > 0.05 m, tilt < 30 deg), got {low:.3f} m, '
        f'{tilt:.1f} deg')


def _max_twist(probe: Probe) -> np.ndarray:
    from geometry_msgs.msg import Twist

    from hexapod_ros.nodes.qos import LATCHED

    got = []
    sub = probe.create_subscription(
        Twist, names.MAX_VELOCITY_TOPIC,
        lambda m: got.append(np.array([m.linear.x, m.linear.y, m.angular.z])), LATCHED)
    probe.wait_for(lambda: bool(got), 10.0, names.MAX_VELOCITY_TOPIC)
    probe.destroy_subscription(sub)
    return got[-1]


def test_turns_in_place_90_degrees(stack):
    _, probe = stack
    wz = _max_twist(probe)[2]
    assert wz > 0, f'the gait should offer a turning rate, got {wz}'
    expected = (math.pi / 2) / wz
    start = probe.latest_odom()
    _set(probe, names.TELEOP_NODE, 'motion', 'turn_left')
    t0 = probe.wait_sim(0.0)
    probe.wait_sim(expected)
    _stop(probe)
    samples = probe.odom_since(t0)
    end = samples[-1]
    turned = math.degrees(math.remainder(end.yaw_world - start.yaw_world, 2 * math.pi))
    assert abs(turned - 90.0) <= 15.0, (
        f'turn_left for the expected {expected:.2f} s should turn 90 +- 15 deg, turned '
        f'{turned:.1f} deg')
    moved = np.linalg.norm(end.xyz[:2] - start.xyz[:2])
    assert moved < 0.05, f'turning in place should not travel, moved {moved:.3f} m'
    _upright(samples, 'turning')
