"""Shared helpers of the model tests: the tyre files, each shared tyre as a fixture."""

import functools
import logging
from pathlib import Path

import pytest

from pac2002_ros.model.params import read_tir

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = ('pac2002_235_60R16', 'HMMWV_Pac02Tire')


@functools.cache
def tire(name: str):
    logging.getLogger('pac2002_ros').setLevel(logging.ERROR)
    return read_tir(TIR / f'{name}.tir')


@pytest.fixture(params=TIRES)
def params(request):
    """Each shared tyre in turn."""
    return tire(request.param)


@pytest.fixture
def load_tire():
    """Function name -> TireParams (cached)."""
    return tire
