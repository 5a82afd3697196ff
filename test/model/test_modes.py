"""useMode parsing, file USE_MODE channels, presets and mirroring (spec §2.5, §3.1, §4, §1.5)."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate, forces, mirrored

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'


@pytest.fixture(scope='module')
def p():
    logging.disable(logging.WARNING)
    return read_tir(TIR / 'MagicFormula52_Parameters.tir')


def _grid(p, n=30):
    rng = np.random.default_rng(5)
    return dict(Fz=rng.uniform(0.5, 1.5, n) * p.FNOMIN, kappa=rng.uniform(-0.3, 0.3, n),
                alpha=rng.uniform(-0.2, 0.2, n), gamma=rng.uniform(-0.05, 0.05, n),
                Vx=rng.uniform(5, 30, n))


@pytest.mark.parametrize('code', [0, 11, 1111, 131, 311, 113, 110, '111', 111.0, True])
def test_bad_usemode_rejected(code):
    with pytest.raises(ModelInputError, match='useMode'):
        Mode.from_code(code)


def test_usemode_digits():
    m = Mode.from_code(221)
    assert not m.limits
    assert m.alpha_star
    assert not m.turn_slip
    assert not m.clamp_E
    m = Mode.from_code(112)
    assert m.limits
    assert not m.alpha_star
    assert m.turn_slip
    assert m.clamp_E
    with pytest.raises(ModelInputError, match='preset'):
        Mode.from_code(111, 'adams')


def test_use_mode_0_gives_no_forces(p):
    out = evaluate(p, mode=211, use_mode=0, **_grid(p))
    for ch in ('Fx', 'Fy', 'Mx', 'My', 'Mz'):
        assert np.all(getattr(out, ch) == 0.0)


def test_use_mode_1_and_2_select_channels(p):
    g = _grid(p)
    full = evaluate(p, mode=211, use_mode=3, **g)
    one = evaluate(p, mode=211, use_mode=1, **g)
    two = evaluate(p, mode=211, use_mode=2, **g)
    np.testing.assert_array_equal(one.Fx, full.Fx)
    np.testing.assert_array_equal(one.My, full.My)
    assert np.all(one.Fy == 0)
    assert np.all(one.Mz == 0)
    assert np.all(one.Mx == 0)
    np.testing.assert_array_equal(two.Fy, full.Fy)
    np.testing.assert_array_equal(two.Mz, full.Mz)
    assert np.all(two.Fx == 0)
    assert np.all(two.My == 0)


def test_use_mode_3_is_uncombined(p):
    """Fx = Fx0(kappa) whatever alpha; Fy = Fy0(alpha) whatever kappa (spec §2.5)."""
    g = _grid(p)
    unc = evaluate(p, mode=211, use_mode=3, **g)
    fx0 = evaluate(p, mode=211, use_mode=4, **{**g, 'alpha': 0.0 * g['alpha']})
    fy0 = evaluate(p, mode=211, use_mode=4, **{**g, 'kappa': 0.0 * g['kappa']})
    np.testing.assert_allclose(unc.Fx, fx0.Fx, rtol=1e-12)
    np.testing.assert_allclose(unc.Fy, fy0.Fy, rtol=1e-12)
    comb = evaluate(p, mode=211, use_mode=4, **g)
    assert np.max(np.abs(comb.Fx - unc.Fx)) > 10.0     # combined slip really reduces Fx


def test_pac2002_preset_uses_camber_scale_factors(p):
    g = _grid(p)
    no_camber = dataclasses.replace(p, LGAX=0.0, LGAY=0.0, LGAZ=0.0)
    flat = {**g, 'gamma': 0.0 * g['gamma']}
    a = evaluate(no_camber, mode=211, preset='pac2002', **g)
    b = evaluate(no_camber, mode=211, preset='pac2002', **flat)
    np.testing.assert_allclose(a.Fy, b.Fy, rtol=1e-12)
    np.testing.assert_allclose(a.Fx, b.Fx, rtol=1e-12)
    c = evaluate(no_camber, mode=211, preset='mfeval', **g)    # MFeval ignores LGA*
    d = evaluate(no_camber, mode=211, preset='mfeval', **flat)
    assert np.max(np.abs(c.Fy - d.Fy)) > 1.0


def test_pac2002_preset_turn_slip_shifts_fy(p):
    """SHyphi (seed 66-70) makes Fy odd in phit in pac2002; MFeval's 5.2 Fy is even."""
    g = {**_grid(p), 'gamma': 0.0}
    for preset, odd in (('mfeval', False), ('pac2002', True)):
        pos = evaluate(p, phit=0.2, mode=212, preset=preset, **g).Fy
        neg = evaluate(p, phit=-0.2, mode=212, preset=preset, **g).Fy
        if odd:
            assert np.max(np.abs(pos - neg)) > 10.0
        else:
            np.testing.assert_allclose(pos, neg, rtol=1e-12, atol=1e-9)


def test_mirroring_flips_lateral_outputs(p):
    g = _grid(p)
    assert not mirrored(p, None)
    assert mirrored(p, None, use_mode=-4)
    side = 'right' if p.TYRESIDE != 'RIGHT' else 'left'
    assert mirrored(p, side)
    m = evaluate(p, mode=211, side=side, **g)
    r = evaluate(p, mode=211, **{**g, 'alpha': -g['alpha'], 'gamma': -g['gamma']})
    np.testing.assert_allclose(m.Fx, r.Fx, rtol=1e-12)
    for ch in ('Fy', 'Mx', 'Mz'):
        np.testing.assert_allclose(getattr(m, ch), -getattr(r, ch), rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(m.alpha, g['alpha'])           # echo is the user's input
    f = forces(p, g['Fz'], g['kappa'], g['alpha'], g['gamma'], 0.0, g['Vx'], mirror=True,
               mode=Mode.from_code(211))
    np.testing.assert_allclose(f.Fy, m.Fy, rtol=1e-12)
    with pytest.raises(ModelInputError):
        mirrored(p, 'middle')
