"""Measurement CSV reading: format, validation, NaN policy, sweep classification."""

import logging
import math

import numpy as np
import pytest

from pac2002_ros.errors import FitError
from pac2002_ros.fit.data import (
    levels,
    make_measurements,
    masks,
    read_measurements,
    sweep_labels,
    write_measurements,
)

HEADER = 'Fz,kappa,alpha,gamma,Vx,Fx,Fy'


def _write(path, lines):
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_round_trip(tmp_path):
    m = make_measurements([4000.0, 4100.0], [0.0, -0.05], [0.02, 0.0], 0.0, 16.0,
                          {'Fx': [1.0, -2000.5], 'Fy': [-1500.25, np.nan]},
                          sweep=('a', 'b'), source='mem')
    write_measurements(m, tmp_path / 'm.csv')
    back = read_measurements(tmp_path / 'm.csv')
    for name in ('Fz', 'kappa', 'alpha', 'gamma', 'Vx'):
        np.testing.assert_array_equal(getattr(back, name), getattr(m, name))
    np.testing.assert_array_equal(back.channels['Fx'], m.channels['Fx'])
    assert np.isnan(back.channels['Fy'][1])
    assert back.sweep == ('a', 'b')


def test_header_is_case_insensitive_comments_and_extra_columns_ignored(tmp_path):
    p = _write(tmp_path / 'm.csv', ['# a comment', 'FZ,Kappa,ALPHA,gamma,vx,phit,fy,Re',
                                    '4000,0,0.01,0,16,0,-700,0.3'])
    m = read_measurements(p)
    assert list(m.channels) == ['Fy']
    assert m.channels['Fy'][0] == -700.0


@pytest.mark.parametrize(('lines', 'needle'), [
    (['Fz,kappa,alpha,Vx,Fy', '4000,0,0,16,0'], 'missing required column(s) gamma'),
    (['Fz,alpha,gamma,Vx,Fy', '4000,0,0,16,0'], 'missing required column(s) kappa'),
    (['Fz,kappa,alpha,gamma,Vx', '4000,0,0,0,16'], 'no measured channel column'),
    ([HEADER, '4000,0,0,0,16,1,abc'], ':2: column Fy: not a number'),
    ([HEADER], 'no data rows'),
    ([], 'empty measurement file'),
])
def test_bad_files_are_refused_with_located_messages(tmp_path, lines, needle):
    p = _write(tmp_path / 'm.csv', lines)
    with pytest.raises(FitError) as exc:
        read_measurements(p)
    assert needle in str(exc.value)
    assert str(p) in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(FitError, match='no such measurement file'):
        read_measurements(tmp_path / 'nope.csv')


def test_nan_policy(tmp_path, caplog):
    """Rows with a non-finite input or Fz <= 0 are dropped (one warning); a NaN channel cell
    removes only that channel of that row."""
    p = _write(tmp_path / 'm.csv', [
        HEADER,
        '4000,0,0.01,0,16,10,-700',
        '4000,nan,0.02,0,16,20,-1400',       # input NaN -> row dropped
        '0,0,0.02,0,16,20,-1400',            # Fz = 0 -> dropped
        '4000,0,0.03,0,16,,-2100',           # empty Fx -> row kept, Fx NaN
        '4000,0,0.04,0,16,nan,nan',          # no channel left -> dropped
        '4000,0,inf,0,16,1,1',               # non-finite input -> dropped
    ])
    with caplog.at_level(logging.WARNING, logger='pac2002_ros.fit.data'):
        m = read_measurements(p)
    assert len(m) == 2
    np.testing.assert_array_equal(m.alpha, [0.01, 0.03])
    assert np.isnan(m.channels['Fx'][1])
    assert m.channels['Fy'][1] == -2100.0
    text = caplog.text
    assert 'dropped 4 of 6 rows' in text
    assert '2 with a missing/non-finite input, 1 with Fz <= 0, 1 without any finite channel' \
        in text


def test_all_rows_invalid(tmp_path):
    p = _write(tmp_path / 'm.csv', [HEADER, 'nan,0,0,0,16,1,1'])
    with pytest.raises(FitError, match='no valid row'):
        read_measurements(p)


def test_unknown_channel_in_memory():
    with pytest.raises(FitError, match="unknown channel 'Fq'"):
        make_measurements([1.0], [0.0], [0.0], [0.0], [1.0], {'Fq': [1.0]})


def test_levels():
    c, i = levels(np.array([1.0, 1.05, 3.0, 2.98, 5.0]), 0.5)
    np.testing.assert_allclose(c, [1.025, 2.99, 5.0])
    np.testing.assert_array_equal(i, [0, 0, 1, 1, 2])


def test_masks_and_derived_sweep_labels():
    a = math.radians(5.0)
    m = make_measurements(
        [2000, 2000, 2000, 4000, 4000, 4000], [0, 0, -0.1, -0.1, -0.2, 0.0],
        [a, 0, 0, a, a, -a], [0, 0, 0, 0, 0, math.radians(5)], 16.0,
        {'Fx': [0, 0, -1, -1, -2, 0]})
    mk = masks(m)
    np.testing.assert_array_equal(mk['lateral'], [1, 1, 0, 0, 0, 1])
    np.testing.assert_array_equal(mk['longitudinal'], [0, 1, 1, 0, 0, 0])
    np.testing.assert_array_equal(mk['combined'], [0, 0, 0, 1, 1, 0])
    lab = sweep_labels(m)
    assert lab[0] == lab[1] == 'lateral Fz=2000 N, gamma=+0.0 deg'
    assert lab[2] == 'longitudinal Fz=2000 N, gamma=+0.0 deg'
    assert lab[3] == lab[4] == 'combined alpha=+5.0 deg, Fz=4000 N, gamma=+0.0 deg'
    assert lab[5] == 'lateral Fz=4000 N, gamma=+5.0 deg'
