"""Steady-state benchmark: batch throughput and small-N call latency (issue 2).

Prints evaluations per second for 1e5 and 1e6 random rows (modes 111 and 112; median of
repeated calls after one untimed warm-up call, since the first touch of a few hundred MB of
fresh memory costs up to 2x on this VM) and the median time of one ``evaluate`` call for
N = 1, 4, 8 rows.  Not collected by pytest.
Run: ``python bench/bench_steady.py [--tir FILE]``.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate
from pac2002_ros.resources import default_tir_path


def random_rows(params, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Random operating points within typical ranges of the tyre."""
    F0 = params.FNOMIN
    return dict(Fz=rng.uniform(0.2 * F0, 2.0 * F0, n), kappa=rng.uniform(-0.5, 0.5, n),
                alpha=rng.uniform(-0.3, 0.3, n), gamma=rng.uniform(-0.1, 0.1, n),
                phit=rng.uniform(-0.2, 0.2, n), Vx=rng.uniform(1.0, 40.0, n))


def bench_batch(params, n: int, mode: int, repeat: int) -> float:
    """Median evaluations per second over ``repeat`` calls of ``n`` rows."""
    rows = random_rows(params, n, np.random.default_rng(1))
    evaluate(params, mode=mode, **rows)  # warm-up: first touch of fresh memory is slow in VMs
    rates = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        evaluate(params, mode=mode, **rows)
        rates.append(n / (time.perf_counter() - t0))
    return float(np.median(rates))


def bench_call(params, n: int, calls: int) -> float:
    """Median time [us] of one evaluate() call with ``n`` rows (mode 111)."""
    rows = random_rows(params, n, np.random.default_rng(2))
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        evaluate(params, mode=111, **rows)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) * 1e6


def main() -> None:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--tir', default=str(default_tir_path()))
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    logging.disable(logging.WARNING)
    params = read_tir(args.tir)
    print(f'tyre: {args.tir}')
    for n in (10 ** 5, 10 ** 6):
        for mode in (111, 112):
            rate = bench_batch(params, n, mode, args.repeat if n < 10 ** 6 else 3)
            print(f'batch  N={n:>8d} mode {mode}: {rate / 1e6:6.2f} M evaluations/s')
    for n in (1, 4, 8):
        print(f'call   N={n}: median {bench_call(params, n, 3000):7.1f} us')


if __name__ == '__main__':
    main()
