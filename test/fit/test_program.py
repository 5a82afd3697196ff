"""The measurement programs are seed Tables 1 and 2, and `generate` follows its noise rule."""

import math

import numpy as np
import pytest

from pac2002_ros.fit.program import PROGRAMS, coverage, generate, kappa_grid, program_inputs

# Seed §3.2 Tables 1 and 2, typed from the paper: (condition, loads x Fz0, slip angles deg
# (range or fixed), inclinations deg, longitudinal slip % (range) or None = free rolling).
SEED_TABLES = {
    'full': [
        ('pure lateral', (0.5, 1.0, 1.5), (-12, 12), None, (-5, 0, 5), None),
        ('pure longitudinal', (0.5, 1.0, 1.5), None, (0,), (-5, 0, 5), (-100, 100)),
        ('combined', (0.5, 1.0, 1.5), None, (-2, 2, 5, 8), (-5, 0, 5), (-100, 100)),
    ],
    'reduced': [
        ('pure lateral', (0.5, 1.0, 1.5), (-12, 12), None, (-5, 0, 5), None),
        ('pure longitudinal', (0.5, 1.0, 1.5), None, (0,), (0,), (-100, 0)),
        ('combined', (0.5, 1.0, 1.5), None, (-2, 2, 5, 8), (0,), (-100, 0)),
    ],
}


@pytest.mark.parametrize('name', ['full', 'reduced'])
def test_programs_are_the_seed_tables(name):
    got = [(c.name, c.loads, c.alpha_range_deg, c.alpha_deg or None, c.gamma_deg,
            None if c.kappa_range is None else tuple(100 * k for k in c.kappa_range))
           for c in PROGRAMS[name]]
    want = [(n, loads, a_rng, a_fix, g, k) for n, loads, a_rng, a_fix, g, k in SEED_TABLES[name]]
    assert got == want


@pytest.mark.parametrize('name', ['full', 'reduced'])
def test_program_inputs_cover_the_tables(name):
    inp = program_inputs(name, 4000.0)
    assert set(np.round(inp.Fz / 4000.0, 12)) == {0.5, 1.0, 1.5}
    lat = np.array([s.startswith('pure lateral') for s in inp.sweep])
    assert math.degrees(inp.alpha[lat].min()) == pytest.approx(-12.0)
    assert math.degrees(inp.alpha[lat].max()) == pytest.approx(12.0)
    k = inp.kappa[~lat]
    assert k.min() == pytest.approx(-1.0)
    assert k.max() == pytest.approx(1.0 if name == 'full' else 0.0)
    cambers = {round(math.degrees(g), 9) for g in inp.gamma[~lat]}
    assert cambers == ({-5.0, 0.0, 5.0} if name == 'full' else {0.0})
    assert len(inp.sweep) == inp.Fz.size


def test_kappa_grid_is_dense_near_zero():
    g = kappa_grid(-1.0, 0.0)
    assert g[0] == pytest.approx(-1.0)
    assert g[-1] == 0.0
    assert np.all(np.diff(g) > 0)
    assert np.max(np.diff(g[g >= -0.2])) == pytest.approx(0.01)


def test_noise_is_one_percent_of_channel_peak(load_tire):
    p = load_tire('pac2002_235_60R16')
    clean = generate(p, 'reduced', ('Fx', 'Fy', 'Mz'))
    noisy = generate(p, 'reduced', ('Fx', 'Fy', 'Mz'), noise=0.01, seed=5)
    for c in ('Fx', 'Fy', 'Mz'):
        d = noisy.channels[c] - clean.channels[c]
        sigma = 0.01 * np.max(np.abs(clean.channels[c]))
        n = d.size                                    # ~1000 samples: std within ~ +-7 %
        assert abs(np.std(d) / sigma - 1.0) < 4.0 / math.sqrt(2 * n), c
        assert abs(np.mean(d)) < 4.0 * sigma / math.sqrt(n), c


def test_coverage_lists_what_is_missing(load_tire):
    p = load_tire('pac2002_235_60R16')
    reduced = generate(p, 'reduced', ('Fx', 'Fy'))
    assert coverage('reduced', reduced, p.FNOMIN) == []
    msgs = coverage('full', reduced, p.FNOMIN)
    assert any('pure longitudinal: no rows at gamma = +5 deg' in m for m in msgs)
    assert any('combined: kappa covers' in m for m in msgs)
