"""Diagnostics status logic (ROS-free): levels and states as wheels go missing/stale/live."""

import math

import pytest

from pac2002_ros.diagnostics import (
    ERROR,
    OK,
    WARN,
    NodeSample,
    StatusBook,
    WheelSample,
    percentile,
)


def sample(**kw):
    base = dict(received=True, live=True, lifted=False, rejected=0, errors=0, Fz=3000.0,
                kappa=0.01, alpha=-0.02, tir_file='a.tir', side='left', model='contact_mass',
                input='hub')
    base.update(kw)
    return WheelSample(**base)


def state(status):
    return dict(status.values)['state']


def test_wheel_sequence_missing_live_rejected_lifted_stale_error():
    book = StatusBook('tire_node', ['fl'])
    seq = [
        (sample(received=False, live=False), WARN, 'missing'),
        (sample(), OK, 'live'),
        (sample(rejected=3), WARN, 'rejected'),     # 3 new this period
        (sample(rejected=3), OK, 'live'),           # none new: live again
        (sample(rejected=3, lifted=True, Fz=0.0), WARN, 'lifted'),
        (sample(rejected=3, live=False), WARN, 'stale'),
        (sample(rejected=3, live=False, errors=1), ERROR, 'error'),   # error wins
        (sample(rejected=3, errors=1), OK, 'live'),
    ]
    for s, level, st in seq:
        out = book.wheel_status(0, s)
        assert (out.level, state(out)) == (level, st), (s, out)
        assert out.name == 'tire_node: fl'
    values = dict(out.values)
    assert values['Fz'] == '3000'
    assert values['rejected'] == '3'
    assert values['tire file'] == 'a.tir'
    assert values['side'] == 'left'
    assert values['model'] == 'contact_mass'
    assert {'kappa', 'alpha', 'input'} <= set(values)


def test_non_finite_values_are_shown_as_nan():
    out = StatusBook('n', ['w']).wheel_status(0, sample(kappa=math.inf))
    assert dict(out.values)['kappa'] == 'nan'


def test_node_status_rate_clamps_and_p99():
    book = StatusBook('tire_node', ['fl'])
    first = book.node_status(NodeSample(10.0, 0, 0, 0, [], 1000.0))
    assert first.level == OK
    s = book.node_status(NodeSample(12.0, 1900, 3, 0, [1e-4] * 99 + [5e-3], 1000.0))
    v = dict(s.values)
    assert v['achieved step rate [Hz]'] == '950.0'      # 1900 steps in 2 s
    assert v['late ticks'] == '3'
    assert v['step time p99 [ms]'] == '0.100'          # 99th of 100 values: 0.1 ms
    assert s.level == OK
    s = book.node_status(NodeSample(13.0, 2900, 3, 2, [], 1000.0))
    assert s.level == WARN
    assert dict(s.values)['catch-up clamps'] == '2'
    s = book.node_status(NodeSample(14.0, 2900, 3, 2, [], 1000.0))
    assert s.level == OK
    assert 'no steps' in s.message


@pytest.mark.parametrize(('values', 'q', 'expected'), [
    ([], 99, math.nan), ([5.0], 99, 5.0), (list(range(1, 101)), 99, 99),
    (list(range(1, 101)), 100, 100), ([3, 1, 2], 50, 2)])
def test_percentile_nearest_rank(values, q, expected):
    got = percentile(values, q)
    assert (math.isnan(got) and math.isnan(expected)) or got == expected
