"""``main()`` for every node: init, spin, and a clean shutdown on Ctrl-C or SIGTERM."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def run(make_node: Callable[[], Node], args: Sequence[str] | None = None) -> None:
    """Create the node after ``rclpy.init``, spin it, and always tear down.

    The environment (ROS_DOMAIN_ID, discovery range) is the caller's: nodes started one by one
    with ``ros2 run`` must share a domain, so only scripts and tests choose one.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A callback that was already running when SIGTERM shut the context down may fail to
        # publish; that is the end of a normal shutdown, not an error.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            close = getattr(node, 'close', None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
