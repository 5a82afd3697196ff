"""Steady-state benchmark: small-N call latency and batch throughput, as ratios (issue 9).

Every number is printed as a ratio to a unit timed in the same run, so it means the same on
a fast and a slow (or shared) machine:

* scalar unit: one ``math`` Magic Formula block ``y = D·sin(C·atan(B·x − E·(B·x − atan(B·x))))``
  on Python floats; one ``evaluate`` of 4 rows is quoted in these blocks
  (issue 9 target <= 40);
* numpy unit: the same block as one numpy expression over the rows, per row; the batch
  (mode 111, 2·10^5 rows, ``evaluate`` and ``mfeval``) is quoted in these blocks per row
  (target <= 25, all cores; ``mfeval`` must cost no more than ``evaluate``).

Unit and subject are timed alternately, ``--rounds`` times each; the headline ratio is the
median over the rounds of subject/unit timed back to back, the ratio of the minima (the least
disturbed run of each) follows in brackets.  The batch is also timed on one thread (its CPU
cost per row), which a loaded machine does not distort as it does the all-cores figure, and
on one thread ``mfeval`` is also timed against ``evaluate`` directly (paired ratio).

Both backends are measured: ``python`` (pure-Python/numpy formula code) and ``compiled``
(numba kernels, extra ``fast``).  Also the first-start and cached-start time of the compiled
kernels: a fresh process evaluating one row with an empty kernel cache, then again with the
cache filled.  Not collected by pytest.
Run: ``python bench/bench_steady.py [--tir FILE] [--rows N]``.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from pac2002_ros.model import kernels
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate, mfeval
from pac2002_ros.resources import default_tir_path

TARGETS = {'evaluate4_blocks': 40.0, 'batch_blocks_per_row': 25.0}


def random_rows(params, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Random operating points within typical ranges of the tyre."""
    F0 = params.FNOMIN
    return dict(Fz=rng.uniform(0.2 * F0, 2.0 * F0, n), kappa=rng.uniform(-0.5, 0.5, n),
                alpha=rng.uniform(-0.3, 0.3, n), gamma=rng.uniform(-0.1, 0.1, n),
                phit=rng.uniform(-0.2, 0.2, n), Vx=rng.uniform(1.0, 40.0, n))


def _time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def interleaved(unit, unit_ops: int, subject, subject_ops: int, rounds: int
                ) -> tuple[float, float, float, float]:
    """Time ``unit`` and ``subject`` alternately ``rounds`` times (one warm-up round first).

    Returns (unit [s/op], subject [s/op], ratio, ratio of minima): the times are the minima
    over the rounds; ``ratio`` is the median over the rounds of subject/unit timed
    back to back (paired: both see the same machine state), the headline figure; the ratio
    of the minima (the least disturbed run of each) is the optimistic one.
    """
    unit()
    subject()
    tu, ts = [], []
    for _ in range(rounds):
        tu.append(_time(unit) / unit_ops)
        ts.append(_time(subject) / subject_ops)
    u, t = min(tu), min(ts)
    return u, t, float(np.median(np.array(ts) / np.array(tu))), t / u


def scalar_blocks(calls: int = 20_000):
    """Return a function running ``calls`` scalar ``math`` Magic Formula blocks."""
    sin, atan = math.sin, math.atan
    D, C, B, E = 4000.0, 1.3, 10.0, 0.5

    def run() -> None:
        x = 0.0
        for _ in range(calls // 10):
            for _ in range(10):
                Bx = B * x
                _ = D * sin(C * atan(Bx - E * (Bx - atan(Bx))))
                x += 1e-6
    return run


def scalar_block_s(calls: int = 200_000, repeats: int = 5) -> float:
    """Median time [s] of one scalar block of :func:`scalar_blocks` (other benches' unit)."""
    run = scalar_blocks(calls)
    run()
    return float(np.median([_time(run) for _ in range(repeats)])) / calls


def numpy_block(n: int):
    """Return a function evaluating the block as one numpy expression over ``n`` rows."""
    x = np.random.default_rng(0).uniform(-0.5, 0.5, n)
    D, C, B, E = 4000.0, 1.3, 10.0, 0.5

    def run() -> None:
        Bx = B * x
        _ = D * np.sin(C * np.arctan(Bx - E * (Bx - np.arctan(Bx))))
    return run


def _backend(name: str) -> None:
    kernels.set_enabled(name == 'compiled')


def calls(params, n: int, count: int):
    """Return a function making ``count`` evaluate() calls with ``n`` rows (mode 111)."""
    rows = random_rows(params, n, np.random.default_rng(2))

    def run() -> None:
        for _ in range(count):
            evaluate(params, mode=111, **rows)
    return run


def batch(params, n: int, shaped: bool):
    """Return one ``evaluate`` (or ``mfeval``) call over ``n`` rows, mode 111."""
    rows = random_rows(params, n, np.random.default_rng(1))
    X = np.column_stack([rows[k] for k in ('Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx')])
    if shaped:
        return lambda: mfeval(params, X, 111)
    return lambda: evaluate(params, mode=111, **rows)


def start_times(tir: str) -> tuple[float, float]:
    """Wall time [s] of a fresh process evaluating one row: empty caches, then filled."""
    code = ('import logging, time; t0 = time.perf_counter(); logging.disable(logging.WARNING)\n'
            'from pac2002_ros.model import read_tir, evaluate\n'
            f'p = read_tir({tir!r}); evaluate(p, p.FNOMIN, 0.0, 0.1, mode=111)\n'
            'print(time.perf_counter() - t0)')
    out = []
    with tempfile.TemporaryDirectory() as d:
        # both caches empty: the kernels' and numba's (the front end's compiled pass)
        env = dict(os.environ, PAC2002_CACHE_DIR=d, NUMBA_CACHE_DIR=os.path.join(d, 'numba'))
        env.pop(kernels.ENV_DISABLE, None)
        for _ in range(2):
            r = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                               text=True, check=True, timeout=600)
            out.append(float(r.stdout.split()[-1]))
    return out[0], out[1]


def main() -> None:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--tir', default=str(default_tir_path()))
    parser.add_argument('--rows', type=int, default=200_000, help='batch rows')
    parser.add_argument('--repeat', type=int, default=7, help='batch rounds')
    parser.add_argument('--rounds', type=int, default=15, help='small-N rounds')
    parser.add_argument('--no-start', action='store_true', help='skip the start-time runs')
    args = parser.parse_args()
    logging.disable(logging.WARNING)
    params = read_tir(args.tir)
    have_numba = kernels._numba() is not None
    backends = ['python', 'compiled'] if have_numba else ['python']
    print(f'tyre: {args.tir}; backends: {", ".join(backends)}; cores: {os.cpu_count()} '
          '(numbers are ratios to units timed in this run; a shared machine adds noise)')
    if have_numba:      # load (or compile) the kernels before timing
        _backend('compiled')
        evaluate(params, mode=111, **random_rows(params, 5, np.random.default_rng(0)))
        evaluate(params, mode=111, **random_rows(params, 5000, np.random.default_rng(0)))
    blocks, nblock = scalar_blocks(), numpy_block(args.rows)
    for name in backends:
        _backend(name)
        for n in (4, 1, 8):
            u, t, r, r_min = interleaved(blocks, 20_000, calls(params, n, 200), 200,
                                         args.rounds)
            target = f' (target <= {TARGETS["evaluate4_blocks"]:g})' if n == 4 else ''
            print(f'[{name:8s}] evaluate, {n} rows: {t * 1e6:7.1f} us = {r:6.1f} scalar blocks'
                  f' ({r_min:.1f} from the minima) of {u * 1e9:.0f} ns{target}')
        (ue, te, re, re_min), (um, tm, rm, rm_min) = (
            interleaved(nblock, args.rows, batch(params, args.rows, shaped), args.rows,
                        args.repeat) for shaped in (False, True))
        print(f'[{name:8s}] batch mode 111, {args.rows} rows: evaluate {re:6.1f} '
              f'({re_min:.1f}), mfeval {rm:6.1f} ({rm_min:.1f}) numpy blocks per row of '
              f'{min(ue, um) * 1e9:.1f} ns (target <= {TARGETS["batch_blocks_per_row"]:g}); '
              f'{1e-6 / te:.2f} / {1e-6 / tm:.2f} M rows/s; mfeval/evaluate = {rm / re:.2f}')
    if have_numba:      # the CPU cost per row: one thread (a loaded machine gives no 2nd core)
        import numba

        _backend('compiled')
        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            _, _, r, r_min = interleaved(nblock, args.rows, batch(params, args.rows, False),
                                         args.rows, args.repeat)
            # mfeval against evaluate directly, back to back (the issue: no more than it)
            _, _, rme, rme_min = interleaved(batch(params, args.rows, False), args.rows,
                                             batch(params, args.rows, True), args.rows,
                                             args.repeat)
        finally:
            numba.set_num_threads(threads)
        print(f'[compiled] batch mode 111, {args.rows} rows, one thread: evaluate {r:6.1f} '
              f'({r_min:.1f}) numpy blocks per row (all cores: at best this / {threads}); '
              f'mfeval/evaluate timed back to back = {rme:.3f} ({rme_min:.3f})')
    kernels.set_enabled(None)
    if have_numba and not args.no_start:
        first, cached = start_times(args.tir)
        print(f'compiled start (fresh process, one evaluate, mode 111): first {first:.1f} s '
              f'(empty kernel cache), cached {cached:.1f} s')


if __name__ == '__main__':
    main()
