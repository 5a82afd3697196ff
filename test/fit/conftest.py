"""Shared fixtures of the fitting tests: tire files and a dimensions-only template."""

import logging
from pathlib import Path

import pytest

from pac2002_ros.fit.generic import dimensions_template
from pac2002_ros.model.params import read_tir

TIR_DIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
_READER = logging.getLogger('pac2002_ros.model.params')


def _tire(name: str):
    _READER.setLevel(logging.ERROR)        # FITTYP / default warnings are not under test here
    try:
        return read_tir(TIR_DIR / f'{name}.tir')
    finally:
        _READER.setLevel(logging.NOTSET)


@pytest.fixture(scope='session')
def load_tire():
    """Function name -> TireParams of test/data/tir/<name>.tir."""
    return _tire


@pytest.fixture(scope='session')
def dims_template():
    """Function TireParams -> a template with only its size, FNOMIN and LONGVL."""
    return dimensions_template
