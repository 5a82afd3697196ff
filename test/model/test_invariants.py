"""Physical invariants of the steady-state model (issue 2): zero load, symmetry, finiteness."""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from pac2002_ros.model import steady_state
from pac2002_ros.model.modes import PRESETS
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = ('335_65R22_5_G275MSA_60psi', 'HMMWV_Pac02Tire', 'MagicFormula52_Parameters',
         'mf_185_80R14', 'pac2002_235_60R16', 'suv_Pac02Tire')
MODES = (111, 121, 211, 221, 112, 122, 212, 222)

# coefficients that make the tyre asymmetric (spec §1.5 list, plus the longitudinal ones)
ODD_LATERAL = ('RHX1', 'PHY1', 'PHY2', 'PVY1', 'PVY2', 'PEY3', 'RBY3', 'RVY1', 'RVY2', 'QSX1',
               'QBZ4', 'QDZ3', 'QDZ6', 'QDZ7', 'QEZ4', 'QHZ1', 'QHZ2', 'SSZ1')
ODD_LONGITUDINAL = ('PHX1', 'PHX2', 'PVX1', 'PVX2', 'PEX4', 'RHY1', 'RHY2')


@pytest.fixture(scope='module')
def params():
    logging.disable(logging.WARNING)
    yield {name: read_tir(TIR / f'{name}.tir') for name in TIRES}
    logging.disable(logging.NOTSET)


def _grid(p, n=41):
    rng = np.random.default_rng(7)
    return dict(Fz=rng.uniform(0.3, 2.0, n) * p.FNOMIN, kappa=rng.uniform(-0.6, 0.6, n),
                alpha=rng.uniform(-0.4, 0.4, n), gamma=rng.uniform(-0.08, 0.08, n),
                Vx=rng.uniform(2.0, 40.0, n))


@pytest.mark.parametrize('preset', PRESETS)
@pytest.mark.parametrize('mode', MODES)
@pytest.mark.parametrize('tire', TIRES)
def test_zero_load_gives_zero_forces(params, tire, mode, preset):
    p = params[tire]
    g = _grid(p)
    g['Fz'] = np.zeros_like(g['Fz'])
    for phit in (0.0, 0.3):
        out = evaluate(p, phit=phit, mode=mode, preset=preset, **g)
        for ch in ('Fx', 'Fy', 'Mx', 'My', 'Mz'):
            np.testing.assert_array_equal(getattr(out, ch), 0.0, err_msg=f'{tire} {ch}')


def _symmetric(p):
    zeros = {k: 0.0 for k in ODD_LATERAL + ODD_LONGITUDINAL}
    return dataclasses.replace(p, **zeros)


def _close(a, b, what):
    scale = max(1.0, float(np.max(np.abs(a))))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * scale, err_msg=what)


@pytest.mark.parametrize('preset', PRESETS)
@pytest.mark.parametrize('mode', [211, 221])
@pytest.mark.parametrize('tire', TIRES)
def test_symmetric_tyre_is_odd_in_alpha_and_kappa(params, tire, mode, preset):
    p = _symmetric(params[tire])
    g = _grid(p)
    g['gamma'] = np.zeros_like(g['gamma'])
    base = evaluate(p, mode=mode, preset=preset, **g)
    neg_a = evaluate(p, mode=mode, preset=preset, **{**g, 'alpha': -g['alpha']})
    neg_k = evaluate(p, mode=mode, preset=preset, **{**g, 'kappa': -g['kappa']})
    for ch in ('Fy', 'Mx'):
        _close(getattr(neg_a, ch), -getattr(base, ch), f'{tire} {ch}(-alpha)')
    _close(neg_a.Fx, base.Fx, f'{tire} Fx(-alpha)')
    _close(neg_k.Fx, -base.Fx, f'{tire} Fx(-kappa)')
    _close(neg_k.Fy, base.Fy, f'{tire} Fy(-kappa)')
    # Mz: odd in alpha at kappa = 0 (s·Fx couples the two otherwise)
    g0 = {**g, 'kappa': np.zeros_like(g['kappa'])}
    m1 = evaluate(p, mode=mode, preset=preset, **g0).Mz
    m2 = evaluate(p, mode=mode, preset=preset, **{**g0, 'alpha': -g['alpha']}).Mz
    _close(m2, -m1, f'{tire} Mz(-alpha)')


@pytest.mark.parametrize('tire', TIRES)
def test_mirroring_equals_flipping_odd_coefficients(params, tire):
    """Spec §1.5: mirrored inputs/outputs (E10-E11) == the odd coefficients negated."""
    p = params[tire]
    flipped = dataclasses.replace(p, **{k: -getattr(p, k) for k in ODD_LATERAL})
    g = _grid(p)
    a = evaluate(flipped, mode=211, **g)
    b = evaluate(p, mode=211, **{**g, 'alpha': -g['alpha'], 'gamma': -g['gamma']})
    _close(a.Fx, b.Fx, f'{tire} Fx')
    for ch in ('Fy', 'Mx', 'Mz'):
        _close(getattr(a, ch), -getattr(b, ch), f'{tire} {ch}')


_PARAMS: dict = {}


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tire=st.sampled_from(TIRES), mode=st.sampled_from(MODES),
       preset=st.sampled_from(PRESETS), backend=st.sampled_from(['numpy', 'python']),
       rows=st.lists(st.tuples(st.floats(0.0, 3.0), st.floats(-10.0, 10.0),
                               st.floats(-math.pi / 2, math.pi / 2), st.floats(-0.5, 0.5),
                               st.floats(-2.0, 2.0),
                               st.one_of(st.just(0.0), st.floats(-60.0, 60.0)),
                               st.one_of(st.just(None), st.floats(-300.0, 300.0))),
                     min_size=1, max_size=6))
def test_outputs_always_finite(tire, mode, preset, backend, rows):
    p = _PARAMS.setdefault(tire, read_tir(TIR / f'{tire}.tir'))
    x = np.array([[r[0] * p.FNOMIN, *r[1:6]] for r in rows])
    omega = None if rows[0][6] is None else np.array([r[6] or 0.0 for r in rows])
    old = steady_state.SMALL_N
    steady_state.SMALL_N = 0 if backend == 'numpy' else 10 ** 9
    try:
        out = evaluate(p, *x.T, omega=omega, mode=mode, preset=preset, _finite=False)
    finally:
        steady_state.SMALL_N = old
    arr = out.as_array()
    bad = [c for c, col in zip(steady_state.COLUMNS, arr.T, strict=True)
           if not np.isfinite(col).all()]
    assert not bad, f'{tire} {mode} {preset}: non-finite columns {bad}'
