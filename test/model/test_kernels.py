"""Compiled kernels (numba) against the pure-Python formula code, and the generator's guards."""

from __future__ import annotations

import ast
import dataclasses
import linecache
import logging
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pac2002_ros.model import kernels, specialize, steady_state
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = sorted(p.stem for p in TIR.glob('*.tir'))
CODES = (111, 121, 211, 112, 222)
needs_numba = pytest.mark.skipif(kernels._numba() is None, reason='numba not installed (fast)')


def _params(tire):
    logging.disable(logging.WARNING)
    return read_tir(TIR / f'{tire}.tir')


@needs_numba
@pytest.mark.backend('python')
@pytest.mark.parametrize('omega', [False, True], ids=('omega-est', 'omega-given'))
@pytest.mark.parametrize('preset', ['mfeval', 'pac2002'])
@pytest.mark.parametrize('code', CODES)
@pytest.mark.parametrize('tire', TIRES)
def test_evaluate_identical(model_backend, tire, code, preset, omega, identity):
    # batch (numpy on the Python path) and small N (plain floats): both equal the kernel
    p = _params(tire)
    for n in (5, 300):
        rows = identity.rows(p, n)
        rows['Fz'][0] = 0.0
        rows['Vx'][1] = 0.0
        om = np.random.default_rng(1).uniform(-150, 150, n) if omega else None
        ref, got = identity.both(lambda rows=rows, om=om, n=n: steady_state.mfeval(
            p, np.column_stack([rows[k] for k in ('Fz', 'kappa', 'alpha', 'gamma', 'phit',
                                                  'Vx')] + ([np.full(n, p.INFLPRES), om]
                                                            if om is not None else [])),
            code, preset))
        identity.close(ref, got, f'{tire}-{code}-{preset} N={n}')


@needs_numba
@pytest.mark.backend('python')
@pytest.mark.parametrize('turn_slip', [False, True], ids=('plain', 'turn-slip'))
@pytest.mark.parametrize('tire', TIRES)
def test_forces_identical(model_backend, tire, turn_slip, identity):
    p = _params(tire)
    M = Mode.transient(turn_slip)
    rows = identity.rows(p, 40, seed=9)
    om = np.random.default_rng(2).uniform(-150, 150, 40)
    phi = np.random.default_rng(3).uniform(-0.5, 0.5, 40) if turn_slip else [None] * 40

    def per_row():
        solve = steady_state.forces_solver(p, M)
        return [solve(*(float(rows[k][i]) for k in ('Fz', 'kappa', 'alpha', 'gamma', 'phit',
                                                    'Vx')), float(om[i]), phi[i])
                for i in range(40)]
    ref, got = identity.both(per_row)
    identity.close(ref, got, f'{tire} forces_solver')
    ref, got = identity.both(lambda: steady_state.forces(
        p, omega=om, mode=M, phi=None if not turn_slip else phi, **rows))
    identity.close(ref, got, f'{tire} forces')


@pytest.mark.backend('compiled')
def test_scaling_is_data_not_code(model_backend):
    p = _params('pac2002_235_60R16')
    M = Mode.from_code(111)
    mod = kernels.steady_kernel(p, M, False)
    wet = dataclasses.replace(p, LMUY=0.5, LMUX=0.4)
    other = dataclasses.replace(p, PDY1=0.9 * p.PDY1, FNOMIN=1.1 * p.FNOMIN)
    assert kernels.steady_kernel(wet, M, False) is mod          # no new kernel ...
    assert kernels.steady_kernel(other, M, False) is mod        # ... for any tyre value
    dry = steady_state.evaluate(p, p.FNOMIN, 0.0, 0.2, Vx=20.0).Fy[0]
    wet_fy = steady_state.evaluate(wet, p.FNOMIN, 0.0, 0.2, Vx=20.0).Fy[0]
    assert abs(wet_fy) < 0.6 * abs(dry)
    prev = kernels.set_enabled(False)
    try:
        ref = steady_state.evaluate(wet, p.FNOMIN, 0.0, 0.2, Vx=20.0).Fy[0]
    finally:
        kernels.set_enabled(prev)
    assert wet_fy == pytest.approx(ref, rel=1e-12)


@pytest.mark.backend('compiled')
def test_kernels_are_cached_on_disk_and_refuse_late_compiles(model_backend):
    p = _params('pac2002_235_60R16')
    mod = kernels.steady_kernel(p, Mode.from_code(111), True)
    path = Path(mod.__file__)
    assert path.parent == kernels.cache_dir()
    assert path.read_text().startswith('"""Generated')
    assert any(path.parent.joinpath('__pycache__').glob(f'{path.stem}.kernel-*.nbi'))
    mod.kernel(kernels.pack(p), 1, 2, 3, 4, 5, 6, 7, 8)      # ints are converted ...
    assert len(mod.kernel.signatures) == 1                   # ... not compiled for
    with pytest.raises(TypeError):       # other argument types: no compilation on the caller
        mod.kernel(kernels.pack(p).reshape(1, -1), 1., 2., 3., 4., 5., 6., 7., 8.)


# --- the generator's guards (both backends: no numba needed) -----------------------------------

@pytest.mark.backend('python')
def test_unsupported_construct_fails_loudly(model_backend):
    src = 'def f(xp, P, x):\n    while x > 0:\n        x = x - 1\n    return x\n'
    with pytest.raises(specialize.SpecializeError, match='While'):
        specialize.check_subset(ast.parse(src).body[0], 'test')
    src = 'def f(xp, P, x):\n    return [x]\n'
    with pytest.raises(specialize.SpecializeError, match='List'):
        specialize.check_subset(ast.parse(src).body[0], 'test')
    gen = ast.parse('def kernel(P, x):\n    return (x, y)\n').body[0]
    with pytest.raises(specialize.SpecializeError, match="free name 'y'"):
        specialize.check_subset(gen, 'test', generated=True)


@pytest.mark.backend('python')
def test_name_collision_in_merged_namespace(model_backend):
    a = SimpleNamespace(TINY=1e-12, EPS=1e-6)
    b = SimpleNamespace(TINY=1e-9, EPS=1e-6)
    _, ambiguous = specialize._namespace({'a': a, 'b': b})
    assert ambiguous == {'TINY'}
    _, ambiguous = specialize._namespace(specialize._functions()[0])
    assert not ambiguous & {'EPS', 'TINY', 'EPS_M', 'MZPHI_INF_MIN'}


@pytest.mark.backend('python')
def test_param_only_helper_may_not_read_scaling(model_backend, monkeypatch):
    from pac2002_ros.model import extras

    def q_a(P):
        return P.Q_A1 * P.LMUY, P.Q_A2

    monkeypatch.setattr(extras, 'q_a', q_a)
    with pytest.raises(specialize.SpecializeError, match='LMUY'):
        specialize._check_param_only()


@pytest.mark.backend('python')
def test_generated_source_is_registered(model_backend):
    p = _params('pac2002_235_60R16')
    fn = specialize._build(p, Mode.transient(False), root='common.rolling_radius')
    lines = linecache.getlines(fn.__code__.co_filename)
    assert lines
    assert lines[fn.__code__.co_firstlineno - 1].lstrip().startswith('def ')


@pytest.mark.backend('compiled')
def test_prefetch_fills_the_disk_cache_in_a_child(model_backend, tmp_path, monkeypatch, identity):
    # the node's way to compile off its process: afterwards, building a model only loads
    monkeypatch.setenv(kernels.ENV_CACHE, str(tmp_path))
    # Q_V1 != 0 (structural: the E23 iteration is compiled in) makes the spec new here
    p = dataclasses.replace(_params('pac2002_235_60R16'), Q_V1=2e-3)
    M = Mode.from_code(111)
    spec = kernels.solve_spec(p, M, False, False, steady_state._FORCE_IDX)
    assert not kernels.ready([spec])
    kernels.prefetch([spec])
    assert not kernels.ready([spec])           # compiled on disk, not yet loaded here
    kernels.load(spec)
    assert kernels.ready([spec])
    stem = next(tmp_path.glob('k_*.py')).stem
    assert any((tmp_path / '__pycache__').glob(f'{stem}.kernel-*.nbi'))
    row = (p.FNOMIN, 0.1, 0.05, 0.01, 0.0, 20.0, None)      # omega estimated by E23
    ref, got = identity.both(lambda: steady_state.forces_row(p, M, *row))
    identity.close(ref, got, 'Q_V1 != 0')


@needs_numba
@pytest.mark.backend('python')
def test_parallel_batch_identical(model_backend, identity):
    # the prange row loop (N >= PARALLEL_N) against the numpy batch of the Python path
    p = _params('pac2002_235_60R16')
    rows = identity.rows(p, kernels.PARALLEL_N + 17, seed=11)
    ref, got = identity.both(lambda: steady_state.evaluate(p, mode=111, **rows).as_array())
    identity.close(ref, got, 'parallel batch')
    ref, got = identity.both(lambda: steady_state.forces(p, omega=np.full(rows['Vx'].size, 40.0),
                                                 mode=Mode.transient(False), **rows))
    identity.close(ref, got, 'parallel forces')
