"""Steady-state conformance against the MFeval 4.3.1 reference tables (spec §6).

Every table in test/data/mfeval (6 tyres x 4 sets x 3 modes), every one of the 30 columns,
1e-9 relative with a 1e-6 absolute floor; excluded only: Mz and Mzr in turn-slip modes
(spec §3.9) and reference values that are NaN or Inf.  Each sweep is one call (instKya).
Both backends (plain floats for small N, numpy for large N) are checked.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.model import steady_state
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import COLUMNS, evaluate

DATA = Path(__file__).resolve().parents[1] / 'data'
TABLES = sorted((DATA / 'mfeval').glob('*.csv'))
REL, ABS = 1e-9, 1e-6


def _load(path: Path) -> dict[str, np.ndarray]:
    header = path.read_text().split('\n', 1)[0].split(',')
    data = np.genfromtxt(path, delimiter=',', skip_header=1)
    return {h: data[:, i] for i, h in enumerate(header)}


def _case(path: Path) -> tuple[str, str, int]:
    tire, sset, mode = path.stem.split('__')
    return tire, sset, int(mode.removeprefix('mode'))


@pytest.fixture(scope='module')
def tires():
    logging.disable(logging.WARNING)
    yield {}
    logging.disable(logging.NOTSET)


def test_all_tables_present():
    assert len(TABLES) == 72


@pytest.mark.parametrize('backend', ['numpy', 'python'])
@pytest.mark.parametrize('path', TABLES, ids=lambda p: '-'.join(map(str, _case(p))))
def test_mfeval_table(path, backend, tires, monkeypatch):
    tire, sset, mode = _case(path)
    if tire not in tires:
        tires[tire] = read_tir(DATA / 'tir' / f'{tire}.tir')
    params = tires[tire]
    # SMALL_N decides the backend: 0 -> numpy for every sweep, huge -> plain floats
    monkeypatch.setattr(steady_state, 'SMALL_N', 0 if backend == 'numpy' else 10 ** 9)
    ref = _load(path)
    sweeps = ref['sweep']
    got = np.vstack([
        evaluate(params, ref['in_Fz'][m], ref['in_kappa'][m], ref['in_alpha'][m],
                 ref['in_gamma'][m], ref['in_phit'][m], ref['in_Vx'][m], mode=mode).as_array()
        for m in (sweeps == s for s in np.unique(sweeps))])
    failures = []
    for j, col in enumerate(COLUMNS):
        if mode % 10 == 2 and col in ('Mz', 'Mzr'):
            continue                                  # spec §3.9: no usable reference
        r, g = ref[col], got[:, j]
        bad = np.isfinite(r) & ~(np.abs(g - r) <= np.maximum(REL * np.abs(r), ABS))
        for i in np.flatnonzero(bad)[:3]:
            failures.append(f'{tire} {sset} mode {mode} column {col} row {i}: '
                            f'MFeval {r[i]!r} ours {g[i]!r}')
    assert not failures, '\n'.join(failures)
    assert np.all(np.isfinite(got)), f'{tire} {sset} mode {mode}: non-finite output'
