"""Shared fixtures of the fitting tests: tire files and a dimensions-only template."""

import logging
from pathlib import Path

import pytest

from pac2002_ros.model.params import parse_tir, read_tir

TIR_DIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
_READER = logging.getLogger('pac2002_ros.model.params')


def _tire(name: str):
    _READER.setLevel(logging.ERROR)        # FITTYP / default warnings are not under test here
    try:
        return read_tir(TIR_DIR / f'{name}.tir')
    finally:
        _READER.setLevel(logging.NOTSET)


def _dimensions_template(p):
    """A template holding only what one knows of a tire before measuring it.

    Size, nominal load and measurement speed; every coefficient is a reader default, so a fit
    from it with start='generic' uses nothing of the tire that made the data.
    """
    text = f"""[MODEL]
PROPERTY_FILE_FORMAT = 'PAC2002'
FITTYP = 6
LONGVL = {p.LONGVL!r}
[DIMENSION]
UNLOADED_RADIUS = {p.UNLOADED_RADIUS!r}
WIDTH = {p.WIDTH!r}
[VERTICAL]
FNOMIN = {p.FNOMIN!r}
"""
    _READER.setLevel(logging.ERROR)
    try:
        return parse_tir(text, '<dimensions template>')
    finally:
        _READER.setLevel(logging.NOTSET)


@pytest.fixture(scope='session')
def load_tire():
    """Function name -> TireParams of test/data/tir/<name>.tir."""
    return _tire


@pytest.fixture(scope='session')
def dims_template():
    """Function TireParams -> a template with only its size, FNOMIN and LONGVL."""
    return _dimensions_template
