"""Shared helpers of the model tests, and both backends for every model test (issue 9).

Tyres: the tyre files, each shared tyre as a fixture.

Backends: every model test runs on both paths, pure Python and the compiled kernels.  The
``compiled`` leg exists when numba is installed (extra ``fast``) and PAC2002_NO_NUMBA is
unset; kernels compile once per machine (disk cache, ``kernels.cache_dir()``), so a second
session only loads them.  ``@pytest.mark.backend('python')`` runs a test on one path only
(e.g. one that compares both paths itself).
"""

import functools
import logging
from pathlib import Path

import pytest

from pac2002_ros.model import kernels
from pac2002_ros.model.params import read_tir

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = ('pac2002_235_60R16', 'HMMWV_Pac02Tire')
BACKENDS = ['python', 'compiled'] if kernels.available() else ['python']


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


def pytest_configure(config):
    config.addinivalue_line('markers', 'backend(name): run a model test on one backend only')


def pytest_generate_tests(metafunc):
    if 'model_backend' in metafunc.fixturenames:
        mark = metafunc.definition.get_closest_marker('backend')
        names = [n for n in BACKENDS if mark is None or n in mark.args]
        off = pytest.mark.skip(reason='compiled path off (no numba, or PAC2002_NO_NUMBA)')
        metafunc.parametrize('model_backend', names or [pytest.param(mark.args[0], marks=off)],
                             indirect=True)


@pytest.fixture(autouse=True)
def model_backend(request):
    """Run the test with the compiled kernels on or off; yields the backend's name."""
    prev = kernels.set_enabled(request.param == 'compiled')
    yield request.param
    kernels.set_enabled(prev)


class Identity:
    """Compare the pure-Python and the compiled path (issue 9: identical to 1e-12)."""

    @staticmethod
    def both(fn):
        """Return ``fn()`` on the pure-Python path and on the compiled path."""
        prev = kernels.set_enabled(False)
        try:
            ref = fn()
            kernels.set_enabled(True)
            got = fn()
        finally:
            kernels.set_enabled(prev)
        return ref, got

    @staticmethod
    def rows(p, n: int, seed: int = 5) -> dict:
        """Random operating points over the whole range (inputs of ``evaluate``)."""
        import numpy as np

        rng = np.random.default_rng(seed)
        return dict(Fz=rng.uniform(0.0, 2.5, n) * p.FNOMIN, kappa=rng.uniform(-1.2, 1.2, n),
                    alpha=rng.uniform(-1.2, 1.2, n), gamma=rng.uniform(-0.3, 0.3, n),
                    phit=rng.uniform(-1, 1, n), Vx=rng.uniform(-40, 40, n))

    @staticmethod
    def close(ref, got, what, finite: bool = False):
        """Fail unless ``got`` equals ``ref`` to 1e-12 (relative, absolute below 1)."""
        import numpy as np

        ref, got = np.asarray(ref), np.asarray(got)
        assert ref.shape == got.shape, what
        if finite:
            assert np.isfinite(got).all(), what
        bad = np.abs(got - ref) > 1e-12 * np.maximum(1.0, np.abs(ref))
        if bad.any():
            idx = tuple(np.argwhere(bad)[0])
            pytest.fail(f'{what}: at {idx} python {ref[idx]!r} compiled {got[idx]!r}')


@pytest.fixture
def identity():
    """The compiled-vs-Python comparison helpers (:class:`Identity`)."""
    return Identity

