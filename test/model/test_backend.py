"""Both backends run the same formulas: numpy and plain-float results agree (STYLE §3.4)."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.model import backend, steady_state
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = ('pac2002_235_60R16', 'HMMWV_Pac02Tire', 'MagicFormula52_Parameters',
         '335_65R22_5_G275MSA_60psi')


def _rows(p):
    rng = np.random.default_rng(11)
    n = 60
    X = np.vstack([rng.uniform(0, 2.5, n) * p.FNOMIN, rng.uniform(-2, 2, n),
                   rng.uniform(-1.5, 1.5, n), rng.uniform(-0.3, 0.3, n),
                   rng.uniform(-1, 1, n), rng.uniform(-50, 50, n),
                   np.full(n, p.INFLPRES), rng.uniform(-200, 200, n)])
    edges = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [p.FNOMIN, 0.1, math.pi / 2, 0.0, 0.0, 0.0],
             [p.FNOMIN, -1.0, -math.pi / 2, 0.1, 0.5, -10.0],
             [3 * p.FNOMIN, 10.0, 0.2, 0, 0, 1e-9],
             [1.0, 0.0, 0.0, 0.0, 0.0, p.VXLOW], [p.FNOMIN, -10.0, 0.0, -0.3, -1.0, -p.VXLOW]]
    E = np.array([[*e, p.INFLPRES, 0.0] for e in edges]).T
    return np.hstack([X, E])


@pytest.mark.parametrize('turn', [False, True])
@pytest.mark.parametrize('code', [111, 121, 211, 222])
@pytest.mark.parametrize('preset', ['mfeval', 'pac2002'])
@pytest.mark.parametrize('tire', TIRES)
def test_numpy_and_python_backends_agree(tire, preset, code, turn):
    logging.disable(logging.WARNING)
    p = read_tir(TIR / f'{tire}.tir')
    M = Mode.from_code(code + (1 if turn and code % 10 == 1 else 0), preset)
    X = _rows(p)
    om = np.where(X[7] != 0.0, X[7], 1e-3)
    with np.errstate(all='ignore'):
        vec = steady_state._solve(backend.NP, p, M, *X[:7], om, vector=True)
    for i in range(X.shape[1]):
        row = steady_state._solve(backend.PY, p, M, *X[:7, i].tolist(), float(om[i]))
        for j, (v, r) in enumerate(zip(vec, row, strict=True)):
            v = np.broadcast_to(v, X.shape[1:])[i]
            if not (np.isfinite(v) and np.isfinite(r)):
                assert (np.isnan(v) and np.isnan(r)) or v == r, (tire, i, j, v, r)
                continue
            assert abs(v - r) <= 1e-12 * max(1.0, abs(r)), (tire, code, i, j, v, r)


def test_python_div_is_ieee():
    assert backend.PY.div(1.0, 0.0) == math.inf
    assert backend.PY.div(-1.0, 0.0) == -math.inf
    assert math.isnan(backend.PY.div(0.0, 0.0))
    assert backend.PY.sgn(0.0) == 0.0
    assert backend.PY.sgnp(0.0) == 1.0
    assert math.isnan(backend.PY.sqrt(-1.0))
    assert math.isnan(backend.PY.acos(1.5))
    assert backend.PY.fmax(math.nan, 0.0) == 0.0


def test_both_backends_expose_the_same_names():
    assert set(vars(backend.PY)) - {'name'} == set(vars(backend.NP)) - {'name'}


@pytest.mark.parametrize(('y', 'x'), [(1.0, 0.0), (-1.0, 0.0), (0.0, 0.0), (1.0, -1.0),
                                      (-2.0, -1.0), (0.3, 4.0), (math.inf, 1.0)])
def test_atan2_is_four_quadrant_on_both_backends(y, x):
    want = math.atan2(y, x)                 # the C library's quadrant rules, ±π/2 on the axis
    assert backend.PY.atan2(y, x) == want
    assert float(backend.NP.atan2(np.float64(y), np.float64(x))) == pytest.approx(want,
                                                                                   rel=1e-15)
