"""The array front end of ``evaluate`` / ``mfeval`` (issue 9): the lean compiled path keeps
every guarantee of the pure-Python one.

Both paths: identical outputs (1e-12 relative) at small N and in the parallel batch, with
scalars mixed into arrays, a mirrored side, omega and pressure given or not; bad input
raises naming the argument; no NaN/Inf leaves; the one-pass post-processing
(``_post_rows``, compiled on the compiled path) equals the numpy steps it replaces.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import kernels, steady_state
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


def _post_reference(X, out, limits, finite):
    """The numpy steps of steady_state._finish on the (N, 34) rows (the reference)."""
    if not np.isfinite(X).all():
        return 1, out
    out = out.copy()
    full = out.T
    S = steady_state._S
    if limits and full[S['muy']].min() < 0.0:
        full[S['muy']] = np.abs(full[S['muy']])
    full[S['instKya']] = steady_state._inst_kya(full[S['Fy']], full[S['alpha_p']],
                                                full[S['Kya']])
    if finite:
        full[:30] = steady_state._sanitize(full[:30])
    return 0, out


@pytest.mark.parametrize('n', [1, 2, 5, 40])
def test_post_rows_equals_the_numpy_steps(model_backend, n):
    """_post_rows (compiled on the compiled path) against the numpy steps it replaces."""
    rng = np.random.default_rng(n)
    post = steady_state._post() if model_backend == 'compiled' else steady_state._post_rows
    S = steady_state._S
    for trial in range(12):
        X = rng.uniform(-1, 1, (7, n))
        out = rng.uniform(-1e4, 1e4, (n, steady_state._NCOL))
        if trial % 3 == 0:
            out[:, S['muy']] = np.abs(out[:, S['muy']])          # no negative muy
        if trial % 4 == 1:
            out[rng.integers(n), rng.integers(30)] = [math.nan, math.inf, -math.inf][trial % 3]
        if trial % 4 == 2:
            out[rng.integers(n), S['muy']] = math.nan                # NaN muy: no abs
        if trial == 11:
            X[rng.integers(7), rng.integers(n)] = math.nan
        if n > 2 and trial % 2:
            out[1, S['alpha_p']] = out[0, S['alpha_p']]              # E122 fallback
        for limits in (False, True):
            for finite in (False, True):
                want_rc, want = _post_reference(X, out, limits, finite)
                got = out.copy()
                with np.errstate(all='ignore'):      # uncompiled: numpy scalars warn
                    rc = post(X, got, limits, finite)
                assert rc == want_rc
                if rc == 0:
                    np.testing.assert_array_equal(got[:, :30], want[:, :30])


def test_columns_fast_path_equals_inputs(params):
    """_columns (the compiled path's column builder) = _inputs wherever it does not decline."""
    plan = steady_state._plan(params, 111, 'mfeval', None, None)
    a4, a1 = np.linspace(0.1, 0.4, 4), np.array([0.3])
    cases = [
        (a4 * 1e4, a4, a4, a4, a4, a4, None, None),
        (a4 * 1e4, 0.1, a4, 0, 0.0, None, np.zeros(4), None),          # P summing to 0
        (a4 * 1e4, a4, a4, 0.0, 0.0, 10.0, 2e5, a4 * 100),               # omega given
        (a4 * 1e4, a4, a4, 0.0, 0.0, 10.0, None, np.zeros(4)),           # omega summing to 0
        (a4 * 1e4, a1, a4.reshape(1, 4), 0.0, 0.0, None, None, None),    # broadcastable
        (4000.0, 0.1, 0.2, 0.0, 0.0, None, None, None),                  # one row of floats
        (4000, True, 0.2, 0.0, 0.0, None, None, None),
        (a4 * 1e4, [0.1, 0.2, 0.3, 0.4], a4, 0.0, 0.0, None, None, None),
        (a4 * 1e4, a4.reshape(4, 1), a4, 0.0, 0.0, None, None, None),    # declined
        (a4 * 1e4, np.ones(3), a4, 0.0, 0.0, None, None, None),          # declined
        (a1 * 1e4, a4, a4, 0.0, 0.0, None, None, None),                  # declined (N from Fz)
        (np.array([]), 0.0, 0.0, 0.0, 0.0, None, None, None),            # declined
        ([4000.0], 0.0, 0.0, 0.0, 0.0, None, None, None),                # declined
        (a4 * 1e4, 'x', a4, 0.0, 0.0, None, None, None),                 # declined
    ]
    declined = 0
    for args in cases:
        fast = steady_state._columns(plan, *args)
        if fast is None:
            declined += 1
            continue
        X, omega_given = fast
        try:
            ref, ref_given = steady_state._inputs(*args, params, check=False)
        except ModelInputError:
            pytest.fail(f'_columns accepted what _inputs refuses: {args}')
        assert omega_given == ref_given
        np.testing.assert_array_equal(X, ref[:X.shape[0]])
        assert X.shape[0] == (8 if args[7] is not None else 7)
    assert declined == 6


@pytest.mark.backend('compiled')
def test_unconfirmed_input_alarm_still_finishes_the_outputs(model_backend, params, monkeypatch):
    """If the compiled pass flags the inputs but the exact check finds nothing, the outputs
    are still finished (instKya, clamp): defensive path of _finish_compiled."""
    monkeypatch.setattr(steady_state, '_check_finite', lambda X: None)
    out = evaluate(params, np.array([params.FNOMIN, np.nan, params.FNOMIN]), 0.0,
                   np.array([0.0, 0.1, 0.2]), mode=111)
    assert np.isfinite(out.as_array()).all()
    assert out.instKya[2] == out.instKya[1]
