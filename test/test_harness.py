"""hexapod_ros.tools.harness.stop_processes: the stop signal, one grace period, then SIGKILL.

Real child processes (Python interpreters), stopped by their PID.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from hexapod_ros.tools.harness import stop_processes

#: A child that prints 'ready' once its SIGTERM handling is in place, then sleeps.
_OBEYS = 'import time; print("ready", flush=True); time.sleep(60)'
_IGNORES = ('import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); '
            'print("ready", flush=True); time.sleep(60)')


def _start(code: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE)
    assert proc.stdout.readline().strip() == b'ready', 'the child did not start'
    return proc


def test_a_child_that_obeys_ends_on_the_signal_within_the_grace():
    procs = [_start(_OBEYS), _start(_OBEYS)]
    t0 = time.monotonic()
    codes = stop_processes(procs, signal.SIGTERM, grace=20.0)
    took = time.monotonic() - t0
    for p in procs:
        p.stdout.close()
    assert codes == [-signal.SIGTERM, -signal.SIGTERM], f'expected both ended by SIGTERM: {codes}'
    assert took < 10.0, f'SIGTERM should end them at once, took {took:.1f} s'


def test_a_child_that_ignores_the_signal_is_killed_after_the_grace():
    proc = _start(_IGNORES)
    t0 = time.monotonic()
    codes = stop_processes([proc], signal.SIGTERM, grace=1.0)
    took = time.monotonic() - t0
    proc.stdout.close()
    assert codes == [-signal.SIGKILL], f'expected SIGKILL after the grace, got {codes}'
    assert 1.0 <= took < 10.0, f'expected the kill after the 1 s grace, took {took:.1f} s'


def test_a_child_that_has_exited_is_not_signalled():
    proc = subprocess.Popen([sys.executable, '-c', 'raise SystemExit(3)'])
    proc.wait(timeout=30)
    assert stop_processes([proc]) == [3], 'an exited child keeps its own exit code'
