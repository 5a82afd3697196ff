"""Closed-loop vehicle tests: skipped without MuJoCo (pip install 'pac2002_ros[sim]')."""

import pytest

pytest.importorskip('mujoco')
pytest.importorskip('yaml')
