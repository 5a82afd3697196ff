"""Lint as a test (like the per-linter tests of ros2/demos), with the repo's ruff.toml.

ruff is a test dependency (setup.py TEST_REQUIRES), so a missing ruff fails this test instead
of skipping it: CI can never pass unlinted.
"""

import importlib.util
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
TARGETS = ('setup.py', 'pac2002_ros', 'test', 'bench')


def test_ruff_check():
    if importlib.util.find_spec('ruff') is None:
        pytest.fail("ruff is not installed: it is a test dependency, pip install -e '.[test]'")
    targets = [t for t in TARGETS if (ROOT / t).exists()]
    proc = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', '--output-format=concise', *targets],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, f'ruff check {" ".join(targets)}:\n{proc.stdout}{proc.stderr}'


def test_ruff_is_a_declared_test_dependency():
    text = (ROOT / 'setup.py').read_text()
    assert "'ruff>=0.17,<0.18'" in text
    assert "'ruff>=0.17,<0.18'" in (ROOT / '.pre-commit-config.yaml').read_text()
