"""Keep DDS discovery on this machine: the environment every script and test starts ROS 2 with.

Import-free of rclpy on purpose: call :func:`localhost_only` before ``rclpy.init()``.
"""

from __future__ import annotations

import os


def localhost_only(environ: dict[str, str] | None = None) -> dict[str, str]:
    """Set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` unless already set.

    The domain id defaults to a value derived from the process id (20..89), so two test runs on
    one machine do not see each other.  Returns the (modified) environment mapping.
    """
    env = os.environ if environ is None else environ
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(20 + os.getpid() % 70))
    return env
