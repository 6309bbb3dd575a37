"""The keyboard teleop in a real pseudo-terminal: keys set /teleop parameters, and the terminal
is restored on exit."""

from __future__ import annotations

import os
import subprocess
import sys
import termios

import pytest

from hexapod_ros import names
from hexapod_ros.tools.harness import Probe, Stack, init_ros

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture(scope='module')
def teleop(tmp_path_factory):
    init_ros()
    s = Stack(nodes=[names.TELEOP_NODE], use_sim_time=False,
              log_dir=tmp_path_factory.mktemp('logs'))
    s.start()
    probe = Probe(topics=())
    try:
        probe.wait_for_nodes([names.TELEOP_NODE])
        yield s, probe
    finally:
        probe.destroy_node()
        s.stop()


def _until(probe: Probe, name: str, value, what: str, timeout: float = 30.0) -> None:
    probe.wait_for(lambda: probe.get_param(names.TELEOP_NODE, name) == value, timeout, what)


def test_keys_set_parameters_and_terminal_is_restored(teleop):
    s, probe = teleop
    master, slave = os.openpty()
    before = termios.tcgetattr(slave)
    assert before[3] & termios.ECHO, 'a fresh pty should echo'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'hexapod_ros.nodes.keyboard_teleop'], stdin=slave,
        stdout=slave, stderr=slave, env=s.env, start_new_session=True)
    output = bytearray()

    def help_shown() -> bool:
        output.extend(_read(master))
        return b'quit' in output

    try:
        # The bootstrapper may re-exec the interpreter: wait for the help text, not a pid.
        probe.wait_for(help_shown, 60.0, 'the keyboard teleop help text')
        probe.wait_for(lambda: not termios.tcgetattr(slave)[3] & termios.ECHO, 30.0,
                       'the terminal in cbreak mode (no echo)')
        # Until the teleop's parameter service is discovered a key is answered with "not
        # available yet": press again every second, for at most a minute.
        deadline_ok = False
        for _ in range(60):
            os.write(master, b'w')
            try:
                _until(probe, 'motion', 'forward', "key 'w' to set motion forward", 1.0)
                deadline_ok = True
                break
            except TimeoutError:
                continue
        assert deadline_ok, ("key 'w' should set /teleop motion to forward within a minute:\n"
                             + output.decode(errors='replace')[-2000:])
        os.write(master, b'6')
        _until(probe, 'posture', 'pitch_down', "key '6' to set posture pitch_down")
        os.write(master, b'i')
        _until(probe, 'motion', 'idle', "key 'i' to set motion idle")
        os.write(master, b'\x1b')
        assert proc.wait(timeout=30) == 0, 'Esc should end the keyboard teleop cleanly'
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    after = termios.tcgetattr(slave)
    os.close(master)
    os.close(slave)
    assert after[3] & termios.ECHO, 'the terminal must echo again after the teleop exits'
    assert after[3] & termios.ICANON, 'the terminal must be line-buffered again after exit'
    assert not s.dead(), f'the teleop node died: {s.log(names.TELEOP_NODE)[-2000:]}'


def _read(fd: int) -> bytes:
    import select

    out = b''
    while select.select([fd], [], [], 0.0)[0]:
        try:
            chunk = os.read(fd, 4096)
        except OSError:
            break
        if not chunk:
            break
        out += chunk
    return out
