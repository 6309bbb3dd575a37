"""What the tests read from the package's own files without installing or importing them."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SETUP_PY = REPO / 'setup.py'
CONFIG_DIR = REPO / 'config'
LAUNCH_DIR = REPO / 'launch'

#: The five node executables of INTERFACES.md and the default node name of each.
NODE_EXECUTABLES = {
    'teleop_node': 'teleop',
    'gait_node': 'gait',
    'ik_node': 'ik',
    'joint_publisher_node': 'joint_publisher',
    'sim_node': 'mujoco_sim',
}


def console_scripts(setup_py: Path = SETUP_PY) -> dict[str, str]:
    """``{script: 'module:function'}`` from the ``console_scripts`` list literal in setup.py."""
    tree = ast.parse(setup_py.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    entries = ast.literal_eval(value)
                    return {
                        name.strip(): target.strip()
                        for name, target in (e.split('=', 1) for e in entries)
                    }
    raise AssertionError(f'no console_scripts entry points found in {setup_py}')
