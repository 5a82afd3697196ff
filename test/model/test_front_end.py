"""The array front end of ``evaluate`` / ``mfeval`` (issue 9): the lean compiled path keeps
every guarantee of the pure-Python one.

Both paths: identical outputs (1e-12 relative) at small N and in the parallel batch, with
scalars mixed into arrays, a mirrored side, omega and pressure given or not; bad input
raises naming the argument; no NaN/Inf leaves; the one-pass post-processing
(``front._post_out``, compiled in the front module) equals the numpy steps it replaces;
every kind of input (numbers, lists, N-D, strided, read only) gives the pure-Python result;
``Outputs`` keeps the tuple-like API.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import front, kernels, steady_state
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate, mfeval

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
needs_numba = pytest.mark.skipif(kernels._numba() is None, reason='numba not installed (fast)')


@needs_numba
@pytest.mark.backend('python')
@pytest.mark.parametrize('side', [None, 'left', 'right'])
@pytest.mark.parametrize('code', [111, 121, 211, 222])
@pytest.mark.parametrize('tire', ['pac2002_235_60R16', 'HMMWV_Pac02Tire'])
def test_small_n_identical(model_backend, tire, code, side, identity):
    logging.disable(logging.WARNING)
    p = read_tir(TIR / f'{tire}.tir')
    for n in (1, 2, 4, 9):
        rows = identity.rows(p, n)
        om = np.random.default_rng(4).uniform(-150, 150, n)
        calls = {
            'arrays': dict(rows),
            'scalars mixed': dict(rows, gamma=0.02, phit=0.0, Vx=15.0),
            'omega and P': dict(rows, omega=om, P=np.full(n, 2.1e5)),
            'lists, P summing to 0': dict({k: list(v) for k, v in rows.items()},
                                          P=[0.0] * n),
        }
        for name, kw in calls.items():
            for preset in ('mfeval', 'pac2002'):
                ref, got = identity.both(lambda kw=kw, preset=preset: evaluate(
                    p, mode=code, preset=preset, side=side, **kw).as_array())
                identity.close(ref, got, f'{tire} {code} {preset} side={side} N={n} {name}',
                               finite=True)


@needs_numba
@pytest.mark.backend('python')
def test_batch_and_mfeval_identical(model_backend, identity):
    logging.disable(logging.WARNING)
    p = read_tir(TIR / 'pac2002_235_60R16.tir')
    for n in (5, steady_state.CHUNK + 7):            # small; chunked copy, parallel loop
        assert n < kernels.PARALLEL_N or n > steady_state.CHUNK
        rows = identity.rows(p, n, seed=8)
        rows['alpha'][2:4] = 0.1                     # equal consecutive alphas (E122 fallback)
        X = np.column_stack([rows[k] for k in ('Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx')])
        om = np.random.default_rng(6).uniform(-150, 150, (n, 1))
        for cols in (X, np.hstack((X, np.full((n, 1), 2.0e5))),
                     np.hstack((X, np.zeros((n, 1)), om)), np.hstack((X, np.zeros((n, 2))))):
            ref, got = identity.both(lambda cols=cols: mfeval(p, cols, 111))
            identity.close(ref, got, f'mfeval {cols.shape}', finite=True)
            kw = dict(rows, **({'P': cols[:, 6]} if cols.shape[1] > 6 else {}),
                      **({'omega': cols[:, 7]} if cols.shape[1] > 7 else {}))
            identity.close(evaluate(p, mode=111, **kw).as_array(), got,
                           f'evaluate = mfeval {cols.shape}', finite=True)


@pytest.mark.parametrize('n', [4, 5000])
@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize('name', ['Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx', 'P',
                                  'omega'])
def test_non_finite_input_names_the_argument(params, name, bad, n):
    kw = dict(Fz=np.full(n, params.FNOMIN), kappa=np.zeros(n), alpha=np.full(n, 0.05),
              gamma=0.0, phit=0.0, Vx=10.0, P=np.full(n, params.INFLPRES),
              omega=np.full(n, 30.0))
    kw[name] = np.array(kw[name], dtype=float) * np.ones(n)
    kw[name][n // 2] = bad
    with pytest.raises(ModelInputError, match=f'input {name} contains NaN or Inf'):
        evaluate(params, mode=111, **kw)
    X = np.column_stack([np.broadcast_to(kw[k], n) for k in ('Fz', 'kappa', 'alpha', 'gamma',
                                                              'phit', 'Vx', 'P', 'omega')])
    with pytest.raises(ModelInputError, match=f'input {name} contains NaN or Inf'):
        mfeval(params, X, 111)


def test_bad_shapes_and_settings_raise(params):
    with pytest.raises(ModelInputError, match='broadcast'):
        evaluate(params, np.ones(3) * params.FNOMIN, np.zeros(2), 0.0)
    with pytest.raises(ModelInputError, match='broadcast'):
        evaluate(params, params.FNOMIN, 'x', 0.0)
    with pytest.raises(ModelInputError, match='side'):
        evaluate(params, params.FNOMIN, 0.0, 0.0, side='middle')
    with pytest.raises(ModelInputError, match='useMode'):
        evaluate(params, params.FNOMIN, 0.0, 0.0, mode=999)
    with pytest.raises(ModelInputError, match='shape'):
        mfeval(params, np.ones((3, 5)), 111)


def test_absurd_inputs_give_finite_outputs(params):
    out = evaluate(params, np.array([1e308, params.FNOMIN, -1e308]), [1e300, 0.0, -1e300],
                   [1e300, 1e-300, -1e300], Vx=[1e300, 0.0, -1e300], mode=111).as_array()
    assert np.isfinite(out).all()


def test_plan_follows_the_parameter_object(params):
    """The cached plan is per TireParams object: a changed tyre is evaluated as changed."""
    dry = evaluate(params, params.FNOMIN, 0.0, 0.1, Vx=20.0).Fy[0]
    wet = dataclasses.replace(params, LMUY=0.5)
    assert evaluate(wet, params.FNOMIN, 0.0, 0.1, Vx=20.0).Fy[0] != pytest.approx(dry)
    assert evaluate(params, params.FNOMIN, 0.0, 0.1, Vx=20.0).Fy[0] == dry


def _post_reference(out, limits, finite):
    """The numpy steps of steady_state._finish on the (34, N) outputs (the reference)."""
    full = out.copy()
    S = steady_state._S
    if limits and full[S['muy']].min() < 0.0:
        full[S['muy']] = np.abs(full[S['muy']])
    full[S['instKya']] = steady_state._inst_kya(full[S['Fy']], full[S['alpha_p']],
                                                full[S['Kya']])
    if finite:
        full[:30] = steady_state._sanitize(full[:30])
    return full


def _front_module(params):
    plan = steady_state._plan(params, 111, 'mfeval', None, None)
    return plan.load_front(False)


@pytest.mark.parametrize('n', [1, 2, 5, 40])
def test_post_out_equals_the_numpy_steps(model_backend, params, n):
    """front._post_out (compiled in the front module) against the numpy steps it replaces."""
    rng = np.random.default_rng(n)
    post = _front_module(params)._post_out if model_backend == 'compiled' else front._post_out
    S = steady_state._S
    for trial in range(12):
        out = rng.uniform(-1e4, 1e4, (steady_state._NCOL, n))
        if trial % 3 == 0:
            out[S['muy']] = np.abs(out[S['muy']])                    # no negative muy
        if trial % 4 == 1:
            out[rng.integers(30), rng.integers(n)] = [math.nan, math.inf, -math.inf][trial % 3]
        if trial % 4 == 2:
            out[S['muy'], rng.integers(n)] = math.nan                # NaN muy: no abs
        if trial == 11:
            out[30 + rng.integers(4), rng.integers(n)] = math.nan    # an internal: no change
        if n > 2 and trial % 2:
            out[S['alpha_p'], 1] = out[S['alpha_p'], 0]              # E122 fallback
        for limits in (False, True):
            for finite in (False, True):
                want = _post_reference(out, limits, finite)
                got = out.copy()
                z = 0.0 if np.isfinite(out).all() else math.nan
                with np.errstate(all='ignore'):      # uncompiled: numpy scalars warn
                    post(got, limits, finite, z)
                np.testing.assert_array_equal(got[:30], want[:30])


def test_front_check(model_backend, params):
    """front._front_check: 0 only for n > 0 rows and inputs of n or 1 values (None: absent);
    the values are tested in the row loop (test_non_finite_input_names_the_argument)."""
    check = (_front_module(params)._front_check if model_backend == 'compiled'
             else front._front_check)
    a4, a1 = np.linspace(0.1, 0.4, 4), np.array([0.3])
    ok = [(4, a4, a4, a1, None, None, None, None, None), (4, a4, a1, a1, a4, a4, a4, a4, a4),
          (1, a1, a1, a1, a1, None, a1, None, a1), (40, *(np.ones(40),) * 8)]
    for args in ok:
        assert check(*args) == 0
        for k in range(1, 9):
            for bad in (np.ones(0), np.ones(args[0] + 1), np.ones(2 if args[0] != 2 else 3)):
                rows = list(args)
                rows[k] = bad
                assert check(*rows) == 1
    assert check(0, *(np.ones(0),) * 3, None, None, None, None, None) == 1


A4 = np.linspace(0.1, 0.4, 4)
CALLS = [    # (Fz, kappa, alpha, gamma, phit, Vx, P, omega), with A4 the 4 rows
    (A4 * 1e4, A4, A4, A4, A4, A4, None, None),
    (A4 * 1e4, 0.1, A4, 0, 0.0, None, np.zeros(4), None),           # P summing to 0
    (A4 * 1e4, 0.1, A4, 0, 0.0, None, 0.0, None),                   # P = 0: default
    (A4 * 1e4, A4, A4, 0.0, 0.0, 10.0, 2e5, A4 * 100),              # omega given
    (A4 * 1e4, A4, A4, 0.0, 0.0, 10.0, None, np.zeros(4)),          # omega summing to 0
    (A4 * 1e4, A4, A4, 0.0, 0.0, 10.0, None, 0.0),                  # omega = 0: estimated
    (A4 * 1e4, A4, A4, 0.0, 0.0, 10.0, None, 30.0),                 # one omega for all rows
    (A4 * 1e4, A4, A4, 0.0, 0.0, 10.0, None, [10.0, 20.0, 30.0, 40.0]),     # omega a list
    (A4 * 1e4, A4, A4, 0.0, 0.0, 10.0, None, [10.0, -10.0, 0.0, 0.0]),     # ... summing to 0
    (A4 * 1e4, A4, A4, 0.0, 0.0, 0.0, None, None),                  # Vx = 0 (not LONGVL)
    (A4 * 1e4, A4, A4, -0.0, -0.0, -0.0, -0.0, -0.0),               # signed zeros kept
    (A4 * 1e4, A4, A4, 0.0, 0.0, np.zeros(4), None, None),
    (A4 * 1e4, np.array([0.3]), A4.reshape(1, 4), 0.0, 0.0, None, None, None),  # broadcast
    (4000.0, 0.1, 0.2, 0.0, 0.0, None, None, None),                 # one row of numbers
    (4000, True, 0.2, np.float64(0.01), 0, 12, 210000, 40),         # ints, bool, numpy
    (np.float64(4000.0), 0.1, np.float64(0.2), 0.0, 0.0, None, None, None),
    (A4 * 1e4, [0.1, 0.2, 0.3, 0.4], A4, 0.0, 0.0, None, None, None),  # a list
    (A4 * 1e4, A4.reshape(4, 1), A4, 0.0, 0.0, None, None, None),   # (4, 1)
    ([4000.0], 0.0, 0.0, 0.0, 0.0, None, None, None),
    (np.array(4000.0), A4, A4, 0.0, 0.0, None, None, None),         # 0-d Fz, rows elsewhere
    (4000.0, A4, A4, 0.0, 0.0, None, None, None),                   # N from kappa
    (A4[:1] * 1e4, A4, A4, 0.0, 0.0, None, None, None),
    ((A4 * 1e4).astype(int), A4, A4, 0.0, 0.0, None, None, None),   # int array
    (A4 * 1e4, A4.astype(np.float32), A4, 0.0, 0.0, None, None, None),
    (np.broadcast_to(4000.0, (4,)), A4, A4, 0.0, 0.0, None, None, None),    # read only
    (A4 * 1e4, np.ma.array(A4), A4.astype('>f8'), A4.astype(object), A4.reshape(1, 4), None,
     None, None),                                   # masked, big-endian, object, (1, N)
    (np.linspace(1e3, 8e3, 8)[::2], A4, np.ones((4, 3))[:, 1] * 0.1, 0.0, 0.0, None, None,
     None),                                                           # strided
]


@needs_numba
@pytest.mark.backend('python')
def test_every_input_kind_identical(model_backend, params, identity):
    """Numbers, lists, ints, N-D, strided and read-only rows: the compiled path (the front or
    its general fallback) = the pure-Python path, same row count and values."""
    for i, args in enumerate(CALLS):
        for side in (None, 'right'):
            ref, got = identity.both(lambda args=args, side=side: evaluate(
                params, *args, mode=111, side=side).as_array())
            identity.close(ref, got, f'call {i} side={side}', finite=True)
            np.testing.assert_array_equal(np.signbit(got), np.signbit(ref))


@pytest.mark.parametrize('args', [
    (A4 * 1e4, np.ones(3), A4, 0.0, 0.0, None, None, None),
    (A4 * 1e4, A4, A4, 0.0, 0.0, np.ones(5), None, None),
    (A4 * 1e4, A4, A4, 0.0, 0.0, None, None, np.ones(2)),
    (A4 * 1e4, 'x', A4, 0.0, 0.0, None, None, None),
    (np.array([]), 0.0, 0.0, 0.0, 0.0, None, None, None),
])
def test_bad_rows_raise(params, args):
    with pytest.raises(ModelInputError, match='broadcast'):
        evaluate(params, *args, mode=111)


@pytest.mark.backend('compiled')
def test_front_alarm_without_a_culprit_still_raises(model_backend, params, monkeypatch):
    """If the front rejects the inputs but the exact check names nothing, evaluate raises
    anyway (never returns unfinished outputs)."""
    monkeypatch.setattr(steady_state, '_check_finite', lambda X: None)
    with pytest.raises(ModelInputError, match='rejected by the compiled front'):
        evaluate(params, np.array([params.FNOMIN, np.nan, params.FNOMIN]), 0.0,
                 np.array([0.0, 0.1, 0.2]), mode=111)


def test_outputs_is_tuple_like(params):
    """Outputs keeps the NamedTuple API: fields, len, index, iteration, _asdict, _replace,
    _make, construction, equality, pickling, np.asarray / column_stack."""
    import pickle

    out = evaluate(params, np.full(3, params.FNOMIN), [0.0, 0.05, 0.1], 0.02, mode=111)
    arr = out.as_array()
    assert arr.shape == (3, 30)
    assert arr.flags.c_contiguous
    assert len(out) == 30
    assert out._fields == steady_state.OUTPUT_FIELDS
    assert len(out._fields) == len(steady_state.COLUMNS)
    for k, name in enumerate(out._fields):
        field = getattr(out, name)
        assert field.shape == (3,)
        assert field.dtype == np.float64
        assert field.flags.c_contiguous
        np.testing.assert_array_equal(field, arr[:, k])
        np.testing.assert_array_equal(out[k], field)
    np.testing.assert_array_equal(out[-1], out.Kxk)
    assert isinstance(out[1:3], tuple)
    assert len(out[1:3]) == 2
    _Fx, Fy, *rest = out
    np.testing.assert_array_equal(Fy, out.Fy)
    assert len(rest) == 28
    np.testing.assert_array_equal(np.column_stack(out), arr)
    np.testing.assert_array_equal(np.asarray(out), arr.T)
    assert list(out._asdict()) == list(out._fields)
    new = out._replace(Fy=np.full(3, math.nan))
    assert np.isnan(new.Fy).all()
    assert not np.isnan(out.Fy).any()
    np.testing.assert_array_equal(new.Fx, out.Fx)
    with pytest.raises(ValueError, match='unexpected field'):
        out._replace(nope=1.0)
    same = steady_state.Outputs(*out)
    assert same == out
    assert same is not out
    assert new != out
    assert steady_state.Outputs._make(list(out)) == out
    assert steady_state.Outputs(**out._asdict()) == out
    with pytest.raises(TypeError):
        steady_state.Outputs(*list(out)[:29])
    assert pickle.loads(pickle.dumps(out)) == out
    with pytest.raises(AttributeError):
        out.Fx = out.Fy
    assert 'Fx=array(' in repr(out)


def test_threads_share_plans_safely(params):
    """Threads evaluating new tyre objects at once (plans and front modules created under
    the race) get the single-threaded results."""
    import threading

    sizes = (1, 3, 4, 9)
    tyres = [dataclasses.replace(params, LMUY=0.8 + 0.01 * k) for k in range(8)]
    rng = np.random.default_rng(3)
    rows = {n: dict(Fz=rng.uniform(0.2, 2.0, n) * params.FNOMIN, kappa=rng.uniform(-0.3, 0.3, n),
                    alpha=rng.uniform(-0.3, 0.3, n), Vx=rng.uniform(5, 30, n)) for n in sizes}
    calls = [(t, n, side) for t in range(len(tyres)) for n in sizes for side in (None, 'right')]
    want = {c: evaluate(dataclasses.replace(tyres[c[0]]), mode=111, side=c[2],
                        **rows[c[1]]).as_array() for c in calls}
    got: dict = {}
    errors: list = []
    start = threading.Barrier(4)

    def work(k: int) -> None:
        try:
            start.wait(timeout=30)
            for c in calls[k::2] + calls[::-1]:
                got.setdefault(c, []).append(evaluate(tyres[c[0]], mode=111, side=c[2],
                                                      **rows[c[1]]).as_array())
        except Exception as err:      # reported below
            errors.append(err)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not errors
    for c, results in got.items():
        for r in results:
            np.testing.assert_array_equal(r, want[c])


@needs_numba
@pytest.mark.backend('python')
def test_parallel_batch_mirrored_and_broadcast(model_backend, identity):
    """front_par (long batches): mirrored, numbers broadcast, omega and P given = Python."""
    p = read_tir(TIR / 'pac2002_235_60R16.tir')
    n = kernels.PARALLEL_N + 3
    rows = identity.rows(p, n, seed=11)
    om = np.random.default_rng(12).uniform(-150, 150, n)
    for kw in (dict(rows, side='right'), dict(rows, gamma=0.03, phit=0.0, Vx=12.0, P=2.0e5),
               dict(rows, omega=om, side='right'), dict(rows, mode=121, use_mode=-4)):
        ref, got = identity.both(lambda kw=kw: evaluate(p, **{'mode': 111, **kw}).as_array())
        identity.close(ref, got, f'parallel {sorted(kw)}', finite=True)


@pytest.mark.backend('python')
def test_front_generator_refuses_what_it_cannot_build(model_backend, params):
    """front.generate: only the whole solver (no pick, no phi); templates plain functions."""
    from pac2002_ros.model.modes import Mode
    from pac2002_ros.model.specialize import SpecializeError

    M = Mode.from_code(111)
    for spec in (kernels.solve_spec(params, M, True, False, steady_state._FORCE_IDX),
                 kernels.solve_spec(params, M, True, True)):
        with pytest.raises(SpecializeError, match='front: unsupported'):
            front.generate(front.FrontSpec(spec))
    with pytest.raises(SpecializeError, match='not a plain function'):
        front._template(pytest.fixture(lambda: None))
    src = front.generate(front.FrontSpec(kernels.solve_spec(params, M, False, False)))
    assert 'def front(' in src
    assert 'def front_par(' in src
    assert 'prange(n)' in src
    assert '_row_range(' not in src
