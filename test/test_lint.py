"""Lint like ament_flake8 / ament_pep257: the package, tests and launch files stay clean."""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.linter
def test_flake8():
    """flake8 with the ament settings in setup.cfg (99 columns, single quotes, import order)."""
    result = subprocess.run(
        [sys.executable, '-m', 'flake8', 'bumpers_ros', 'test', 'launch', 'setup.py', 'tools'],
        cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, f'flake8 found problems:\n{result.stdout}{result.stderr}'
