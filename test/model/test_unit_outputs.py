"""A .tir written in other [UNITS] gives the same outputs as its SI original (issue 2)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import COLUMNS, evaluate

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
PAIRS = [('pac2002_235_60R16.tir', 'pac2002_235_60R16_mm_kN_deg_g.tir'),
         ('HMMWV_Pac02Tire.tir', 'HMMWV_Pac02Tire_in_lbf_deg_lbm.tir')]


@pytest.mark.parametrize(('si', 'other'), PAIRS, ids=[p[1] for p in PAIRS])
@pytest.mark.parametrize('mode', [111, 121, 211, 112])
def test_converted_file_gives_same_outputs(si, other, mode):
    logging.disable(logging.WARNING)
    a, b = read_tir(TIR / si), read_tir(TIR / other)
    rng = np.random.default_rng(3)
    n = 200
    x = dict(Fz=rng.uniform(0.2, 2.0, n) * a.FNOMIN, kappa=rng.uniform(-0.5, 0.5, n),
             alpha=rng.uniform(-0.3, 0.3, n), gamma=rng.uniform(-0.1, 0.1, n),
             phit=rng.uniform(-0.2, 0.2, n), Vx=rng.uniform(0.5, 30.0, n))
    oa, ob = evaluate(a, mode=mode, **x), evaluate(b, mode=mode, **x)
    for name, ca, cb in zip(COLUMNS, oa, ob, strict=True):
        np.testing.assert_allclose(cb, ca, rtol=1e-9, atol=1e-9, err_msg=f'{other} {name}')
