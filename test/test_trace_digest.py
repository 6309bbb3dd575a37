"""scripts/trace_digest.py: the same code gives the same digests, and a changed run fails the
check (real core and MuJoCo, one short scenario instead of the seven)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.slow]

SCRIPT = Path(__file__).resolve().parents[1] / 'scripts' / 'trace_digest.py'


@pytest.fixture
def trace_digest(monkeypatch):
    spec = importlib.util.spec_from_file_location('trace_digest', SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, 'SCENARIOS', ({'gait': 'tripod', 'motion': 'forward',
                                               'seconds': 2.5, 'stand_seconds': 0.2},))
    return module


def test_the_same_code_checks_identical_and_another_run_differs(trace_digest, tmp_path,
                                                                capsys) -> None:
    saved = tmp_path / 'digests.json'
    assert trace_digest.main(['--save', str(saved)]) == 0
    assert trace_digest.main(['--check', str(saved)]) == 0, (
        'the same code should give the same digests: ' + capsys.readouterr().out)
    (key,) = json.loads(saved.read_text())
    other = trace_digest.digest({**json.loads(key), 'command_delay': 0})
    saved.write_text(json.dumps({key: other}))
    assert trace_digest.main(['--check', str(saved)]) == 1, (
        'a run that moved the robot (command_delay 0 instead of 1) should fail the check')
    assert 'DIFFERENT in 1 of 1' in capsys.readouterr().out
