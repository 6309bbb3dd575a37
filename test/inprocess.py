"""Real rclpy nodes in the test process: one executor on a context of its own, the nodes added
to it, a wait that spins, and a teardown. Import it after conftest ran (``localhost_only``)."""

from __future__ import annotations

import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


class InProcess:
    """An executor on a context of its own, and the nodes added to it."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list[Node] = []

    def add(self, node: Node) -> Node:
        """Spin ``node`` with the others (and destroy it in :meth:`close`)."""
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, predicate, what: str, timeout: float = 20.0) -> None:
        """Spin until ``predicate()`` holds; fails after ``timeout`` wall seconds."""
        end = time.monotonic() + timeout
        while not predicate():
            assert time.monotonic() < end, f'timed out after {timeout:g} s waiting for {what}'
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        for n in self.nodes:
            self.executor.remove_node(n)
            n.destroy_node()
        rclpy.try_shutdown(context=self.context)
