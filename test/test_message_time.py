"""hexapod_ros.nodes.message_time on the real gait, IK and joint publisher nodes over Fast DDS:
on sim time the command chain has one ``/clock`` reader (the gait's own, not rclpy's time
source's), and each node's clock is the sim time of the message that last drove it."""

from __future__ import annotations

import time

import pytest
import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from inprocess import InProcess
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from hexapod_ros import names
from hexapod_ros.nodes.gait_node import GaitNode
from hexapod_ros.nodes.ik_node import IKNode
from hexapod_ros.nodes.joint_publisher_node import JointPublisherNode
from hexapod_ros.nodes.message_time import time_source_subscriptions
from hexapod_ros.nodes.qos import STREAM

pytestmark = pytest.mark.ros

SIM_TIME = [Parameter('use_sim_time', value=True)]


class Chain(InProcess):
    """The gait, IK and joint publisher on sim time in this process, a driver node that
    publishes /clock, and what the chain sends back."""

    def __init__(self) -> None:
        super().__init__()
        kw = {'context': self.context, 'parameter_overrides': SIM_TIME}
        self.gait, self.ik, self.jp = (self.add(cls(**kw))
                                       for cls in (GaitNode, IKNode, JointPublisherNode))
        self.driver = self.add(rclpy.create_node('message_time_driver', context=self.context))
        self.clock_pub = self.driver.create_publisher(ClockMsg, names.CLOCK_TOPIC, STREAM)
        self.targets: list[JointState] = []
        self.driver.create_subscription(JointState, names.JOINT_TARGETS_TOPIC,
                                        self.targets.append, STREAM)

    def tick(self, t_ns: int) -> None:
        """Publish /clock at ``t_ns`` until the IK's joint targets for it come back, then spin
        until the joint publisher has them too (it answers only after its start-up ramp's
        ``state_wait``: its clock, not its commands, tells that it got them)."""
        stamp = TimeMsg(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        msg = ClockMsg(clock=stamp)
        end = time.monotonic() + 20.0
        while not any(m.header.stamp == stamp for m in self.targets):
            assert time.monotonic() < end, f'no joint targets stamped {t_ns} ns came in 20 s'
            self.clock_pub.publish(msg)  # again until discovery is done and the chain answers
            for _ in range(5):
                self.executor.spin_once(timeout_sec=0.02)
        self.spin_until(lambda: self.jp.get_clock().now().nanoseconds == t_ns,
                        f'the joint publisher at {t_ns} ns (it reads '
                        f'{self.jp.get_clock().now().nanoseconds} ns)')


@pytest.fixture
def chain():
    c = Chain()
    try:
        yield c
    finally:
        c.close()


def clock_readers(node) -> list[str]:
    return [s.topic_name for s in node.subscriptions if s.topic_name == names.ROOT_CLOCK_TOPIC]


def test_the_chain_reads_clock_once_and_each_clock_is_the_last_stamp(chain: Chain) -> None:
    readers = {n.get_name(): clock_readers(n) for n in (chain.gait, chain.ik, chain.jp)}
    assert readers == {'gait': ['/clock'], 'ik': [], 'joint_publisher': []}, (
        f'on sim time only the gait should read /clock (its own subscription), got {readers}')
    for n in (chain.gait, chain.ik, chain.jp):
        assert time_source_subscriptions(n) == [], f"{n.get_name()} kept rclpy's /clock reader"
        assert n.get_clock().ros_time_is_active, f'{n.get_name()} should be on sim time'
    for t_ns in (1_250_000_000, 1_260_000_000, 7_000_000_000):
        chain.tick(t_ns)
        clocks = {n.get_name(): n.get_clock().now().nanoseconds
                  for n in (chain.gait, chain.ik, chain.jp)}
        assert clocks == dict.fromkeys(clocks, t_ns), (
            f'after /clock {t_ns} ns every node of the chain should read {t_ns} ns, got {clocks}')
    last = chain.targets[-1].header.stamp
    assert (last.sec, last.nanosec) == (7, 0), f'joint targets stamped {last}, expected 7 s'


def test_switching_use_sim_time_brings_no_clock_reader_back(chain: Chain) -> None:
    for n in (chain.ik, chain.jp, chain.gait):
        before = clock_readers(n)
        for value in (False, True, False, True):
            result = n.set_parameters([Parameter('use_sim_time', value=value)])[0]
            assert result.successful, f'{n.get_name()} refused use_sim_time {value}'
            assert clock_readers(n) == before, (
                f'{n.get_name()}: /clock readers {clock_readers(n)} after use_sim_time {value}, '
                f"expected {before} (rclpy's time source reader destroyed again)")
            assert n.get_clock().ros_time_is_active == value, (
                f'{n.get_name()}: on sim time should be {value} after use_sim_time {value}')
    chain.tick(3_000_000_000)
    assert chain.ik.get_clock().now().nanoseconds == 3_000_000_000, (
        'back on sim time, the IK clock should follow the foot targets again')
