"""Stage tables: order, names, bounds, and which coefficients the data can identify."""

import dataclasses
import math

import pytest

from pac2002_ros.fit.generic import generic_start
from pac2002_ros.fit.program import generate
from pac2002_ros.fit.stages import REFINED, STAGES, features, select
from pac2002_ros.model.params import TireParams


def test_seed_order():
    names = [s.name for s in STAGES]
    # seed §3.2: pure longitudinal and lateral first, then aligning moment, then combined
    assert names[:4] == ['longitudinal', 'lateral', 'aligning', 'combined']
    assert names[4] == 'refine'                  # aligning and combined again (coupled)
    assert set(names[5:]) == {'overturning', 'rolling'}


def test_every_coefficient_is_a_float_field_with_sane_bounds():
    fields = {f.name: f.type for f in dataclasses.fields(TireParams)}
    seen = set()
    for s in STAGES:
        for c in s.coefs:
            assert c.name in fields, c.name
            assert c.name not in seen or c.name in REFINED, f'{c.name} in two stages'
            seen.add(c.name)
            assert c.lo < c.hi
        for alt in s.starts:
            for n, v in alt:
                c = next(x for x in s.coefs if x.name == n)
                assert c.lo < v < c.hi


def test_physical_sign_bounds():
    b = {c.name: (c.lo, c.hi) for s in STAGES for c in s.coefs}
    assert b['PCX1'][0] >= 1.0
    assert b['PCY1'][0] >= 1.0
    assert b['PDX1'][0] > 0.0
    assert b['PDY1'][0] > 0.0
    assert b['PKX1'][0] > 0.0
    assert b['PKY1'][1] < 0.0                              # ISO-W
    for e in ('PEX1', 'PEY1', 'QEZ1', 'REX1', 'REY1'):
        assert b[e][1] <= 1.0


@pytest.mark.parametrize('kind', ['car', 'truck'])
def test_generic_start_inside_bounds(load_tire, kind):
    g = generic_start(load_tire('pac2002_235_60R16'), kind)
    for s in STAGES:
        for c in s.coefs:
            v = getattr(g, c.name)
            assert c.lo <= v <= c.hi, (kind, c.name, v)


def _fitted(stage_name, data):
    stage = next(s for s in STAGES if s.name == stage_name)
    coefs, kept = select(stage, features(stage, data))
    return {c.name for c in coefs}, {k.split()[0] for k in kept}


def test_reduced_program_identifiability(load_tire):
    data = generate(load_tire('pac2002_235_60R16'), 'reduced', ('Fx', 'Fy', 'Mz'))
    fit, kept = _fitted('longitudinal', data)
    assert {'PCX1', 'PDX1', 'PDX2', 'PEX3', 'PKX3', 'PHX2'} <= fit
    assert kept == {'PDX3', 'PEX4', 'PVX1', 'PVX2'}       # no camber, braking only
    fit, kept = _fitted('lateral', data)
    assert kept == set()                                   # Table 2 has full lateral sweeps
    fit, kept = _fitted('combined', data)
    assert kept == {'RBX3', 'RBY4', 'RVY3', 'SSZ3', 'SSZ4', 'RHY2'}


def test_full_program_identifies_camber_and_driving_terms(load_tire):
    data = generate(load_tire('pac2002_235_60R16'), 'full', ('Fx', 'Fy', 'Mz'))
    for name in ('longitudinal', 'lateral', 'aligning', 'combined'):
        assert _fitted(name, data)[1] == set(), name


def test_single_load_single_camber_sweep(load_tire):
    p = load_tire('pac2002_235_60R16')
    data = generate(p, 'reduced', ('Fy',))
    one = data.subset((abs(data.Fz - p.FNOMIN) < 1.0) & (data.gamma == 0.0))
    fit, kept = _fitted('lateral', one)
    assert fit == {'PCY1', 'PDY1', 'PEY1', 'PEY3', 'PKY1', 'PHY1', 'PVY1'}
    assert 'PKY2' in kept
    assert 'PDY3' in kept


def test_linear_range_only_fits_stiffness_not_peak(load_tire):
    p = load_tire('pac2002_235_60R16')
    data = generate(p, 'reduced', ('Fy',))
    small = data.subset(abs(data.alpha) <= math.radians(3.0))
    fit, kept = _fitted('lateral', small)
    assert 'PDY1' in kept
    assert 'PCY1' in kept
    assert 'PKY1' in fit
