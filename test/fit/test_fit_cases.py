"""Fit behaviour on incomplete, wrong or interrupted input; robust loss; Mx and My stages."""

import dataclasses
import math
import re
import sys

import numpy as np
import pytest

from pac2002_ros.errors import FitError
from pac2002_ros.fit import fit, generate, make_measurements
from pac2002_ros.fit import residuals as residuals_module
from pac2002_ros.fit.data import masks
from pac2002_ros.fit.report import model_outputs


@pytest.fixture(scope='module')
def car(load_tire):
    return load_tire('pac2002_235_60R16')


@pytest.fixture(scope='module')
def lateral_only(car):
    d = generate(car, 'reduced', ('Fx', 'Fy', 'Mz'), noise=0.01, seed=3)
    return d.subset(masks(d)['lateral'] & (d.gamma == 0.0))


def _status(result):
    return {s.name: (s.status, s.message) for s in result.stages}


def test_missing_stages_are_skipped_not_fabricated(car, lateral_only, dims_template):
    r = fit(lateral_only, dims_template(car), start='generic')
    st = _status(r)
    assert st['lateral'][0] == 'fitted'
    assert st['aligning'][0] == 'fitted'
    assert st['longitudinal'][0] == 'skipped'
    assert 'no pure longitudinal slip rows' in st['longitudinal'][1]
    assert st['combined'][0] == 'skipped'
    assert 'no combined-slip rows' in st['combined'][1]
    assert 'kept from the start' in st['combined'][1]
    assert st['overturning'] == ('skipped', 'no Mx column in the data')
    for name in ('PCX1', 'PKX1', 'RBX1', 'RBY1', 'RVY1', 'SSZ1'):
        assert getattr(r.params, name) == getattr(r.start, name), name
    assert any('program reduced: pure longitudinal: no rows' in m for m in r.messages)


def test_missing_channel_skips_its_stages(car, lateral_only, dims_template):
    only_fy = dataclasses.replace(lateral_only, channels={'Fy': lateral_only.channels['Fy']})
    st = _status(fit(only_fy, dims_template(car), start='generic', stages=('lateral',
                                                                          'aligning')))
    assert st['lateral'][0] == 'fitted'
    assert st['aligning'] == ('skipped', 'no Mz column in the data')
    assert st['combined'] == ('skipped', 'not requested')


def test_nothing_identifiable(car):
    d = make_measurements([4000.0] * 5, 0.0, 0.0, 0.0, 16.0, {'Fx': [1.0, 2, 3, 4, 5]},
                          source='flat.csv')
    with pytest.raises(FitError, match=r'flat\.csv: no stage could be fitted') as exc:
        fit(d, car)
    assert 'longitudinal: no pure longitudinal slip rows' in str(exc.value)
    assert 'lateral: no Fy column in the data' in str(exc.value)


@pytest.mark.parametrize(('column', 'factor', 'needle'), [
    ('alpha', 180 / math.pi, '|alpha| reaches'), ('kappa', 100.0, 'percent given?'),
    ('gamma', 180 / math.pi, '|gamma| reaches')])
def test_degrees_or_percent_refused(car, column, factor, needle):
    d = generate(car, 'full', ('Fy',))
    wrong = dataclasses.replace(d, **{column: getattr(d, column) * factor})
    with pytest.raises(FitError, match=re.escape(needle)):
        fit(wrong, car)


def test_large_stage_is_subsampled(car, lateral_only, dims_template):
    r = fit(lateral_only, dims_template(car), start='generic', stages=('lateral',),
            max_rows=60)
    lat = next(s for s in r.stages if s.name == 'lateral')
    assert lat.status == 'fitted'
    assert lat.message.startswith(f'fitted on 1 in 3 of {lat.rows} rows')
    assert lat.rms_end['Fy'] < 0.03 * np.max(np.abs(lateral_only.channels['Fy']))


def test_sae_data_refused(car, lateral_only):
    sae = dataclasses.replace(lateral_only, channels={'Fy': -lateral_only.channels['Fy']})
    with pytest.raises(FitError, match='not in ISO-W'):
        fit(sae, car)


@pytest.mark.parametrize(('kw', 'needle'), [
    ({'start': 'random'}, 'start must be one of'), ({'loss': 'cauchy'}, 'loss must be one of'),
    ({'program': 'tiny'}, 'program must be one of')])
def test_bad_options(car, lateral_only, kw, needle):
    with pytest.raises(FitError, match=needle):
        fit(lateral_only, car, **kw)


def test_without_scipy_a_clear_message(car, lateral_only, monkeypatch):
    monkeypatch.setitem(sys.modules, 'scipy.optimize', None)
    with pytest.raises(FitError, match=r"pip install 'pac2002_ros\[fit\]'"):
        fit(lateral_only, car)


def test_ctrl_c_keeps_best_so_far(car, lateral_only, dims_template, monkeypatch):
    original = residuals_module.Residuals.__call__
    calls = {'n': 0}

    def interrupting(self, x):
        calls['n'] += 1
        if calls['n'] == 150:
            raise KeyboardInterrupt
        return original(self, x)

    monkeypatch.setattr(residuals_module.Residuals, '__call__', interrupting)
    r = fit(lateral_only, dims_template(car), start='generic')
    assert r.interrupted
    st = _status(r)
    assert st['lateral'][0] == 'interrupted'
    assert st['aligning'] == ('skipped', 'fit interrupted')
    lat = next(s for s in r.stages if s.name == 'lateral')
    assert lat.rms_end['Fy'] < lat.rms_start['Fy']            # the best point was kept
    assert all(math.isfinite(getattr(r.params, n)) for n in lat.fitted)


def test_robust_loss_resists_outliers(car, lateral_only, dims_template):
    """1 in 12 points shifted by 30 % of the peak: soft_l1 stays near the clean curve."""
    rng = np.random.default_rng(8)
    fy = lateral_only.channels['Fy'].copy()
    bad = rng.choice(fy.size, size=fy.size // 12, replace=False)
    fy[bad] += rng.choice([-1.0, 1.0], bad.size) * 0.3 * np.max(np.abs(fy))
    dirty = dataclasses.replace(lateral_only, channels={'Fy': fy})
    ref = generate(car, 'reduced', ('Fy',))
    ref = ref.subset(masks(ref)['lateral'] & (ref.gamma == 0.0))
    errs = {}
    for loss in ('linear', 'soft_l1'):
        r = fit(dirty, dims_template(car), start='generic', loss=loss, stages=('lateral',))
        errs[loss] = np.sqrt(np.mean((model_outputs(r.params, ref).Fy - ref.channels['Fy'])
                                     ** 2)) / np.max(np.abs(ref.channels['Fy']))
    assert errs['soft_l1'] < 0.5 * errs['linear']
    assert errs['soft_l1'] < 0.01


def test_overturning_and_rolling_stages(load_tire):
    truth = load_tire('MagicFormula52_Parameters')            # QSX1..3 != 0
    truth = dataclasses.replace(truth, QSY2=0.005)            # a measurable Fx term in My
    data = generate(truth, 'reduced', ('Fy', 'Fx', 'Mx', 'My'), noise=0.01, seed=4)
    start = dataclasses.replace(truth, QSX1=0.0, QSX2=0.0, QSX3=0.0, QSY1=0.02, QSY2=0.0)
    r = fit(data, start, stages=('overturning', 'rolling'))
    st = _status(r)
    assert st['overturning'][0] == st['rolling'][0] == 'fitted'
    rolling = next(s for s in r.stages if s.name == 'rolling')
    assert 'QSY3 (needs at least 2 speed levels)' in rolling.kept
    for n, tol in (('QSX1', 2e-3), ('QSX2', 0.05), ('QSX3', 2e-3), ('QSY1', 5e-4),
                   ('QSY2', 1e-3)):
        assert getattr(r.params, n) == pytest.approx(getattr(truth, n), abs=tol), n
