"""Benchmark of the identification: time of a full reduced-program fit (issue 5).

Generates the reduced measurement program (seed Table 2) of each tire with 1 % Gaussian noise
(sigma = 1 % of each channel's peak), fits it starting from the generic coefficients on a
dimensions-only template, and prints per tire: wall time, evaluations, RMS per channel in
units of the noise sigma, and the worst full-program (Table 1) prediction error in % of the
channel peak. Target: <= 60 s per fit on the project machine. Not collected by pytest.
Run: ``python bench/bench_fit.py [--tire NAME ...] [--seed N]``.
"""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path
import time

import numpy as np

from pac2002_ros.fit import fit, generate
from pac2002_ros.fit.generic import dimensions_template
from pac2002_ros.fit.residuals import widen_ranges
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate

TIR = Path(__file__).resolve().parents[1] / 'test' / 'data' / 'tir'
TARGET_S = 60.0
CHANNELS = ('Fx', 'Fy', 'Mz')


def run(name: str, seed: int) -> float:
    """Fit one tire and print one line; return the wall time [s]."""
    truth = read_tir(TIR / f'{name}.tir')
    noisy = generate(truth, 'reduced', CHANNELS, noise=0.01, seed=seed)
    clean = generate(truth, 'reduced', CHANNELS)
    t0 = time.perf_counter()
    r = fit(noisy, dimensions_template(truth), start='generic')
    wall = time.perf_counter() - t0
    nfev = sum(s.nfev for s in r.stages)
    out = evaluate(r.params, noisy.Fz, noisy.kappa, noisy.alpha, noisy.gamma, 0.0, noisy.Vx)
    full = generate(truth, 'full', CHANNELS)
    pred = evaluate(widen_ranges(r.params, full)[0], full.Fz, full.kappa, full.alpha,
                    full.gamma, 0.0, full.Vx)
    cells = [f'{name:28s} {wall:6.1f} s {nfev:6d} evals  {len(noisy)} rows']
    for c in CHANNELS:
        sigma = 0.01 * np.max(np.abs(clean.channels[c]))
        rms = math.sqrt(np.mean((getattr(out, c) - noisy.channels[c]) ** 2))
        rel = np.abs(getattr(pred, c) - full.channels[c]) / np.max(np.abs(full.channels[c]))
        cell = f'{c} rms {rms / sigma:4.2f} sigma, full {100 * rel.max():5.1f} %'
        if c == 'Mz':      # rows with gamma != 0 under kappa: SSZ3/SSZ4, not identifiable
            keep = ~((full.gamma != 0.0) & (full.kappa != 0.0))
            cell += f' ({100 * rel[keep].max():.1f} % without camber x kappa rows)'
        cells.append(cell)
    print(' | '.join(cells), flush=True)
    return wall


def main() -> None:
    """Parse the options and run the benchmark."""
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--tire', action='append', default=None,
                   help='tire name in test/data/tir (default: the car and the truck)')
    p.add_argument('--seed', type=int, default=1)
    args = p.parse_args()
    logging.disable(logging.WARNING)
    names = args.tire or ['pac2002_235_60R16', 'HMMWV_Pac02Tire']
    times = [run(n, args.seed) for n in names]
    worst = max(times)
    print(f'worst fit time {worst:.1f} s (target <= {TARGET_S:.0f} s): '
          f'{"OK" if worst <= TARGET_S else "SLOW"}')


if __name__ == '__main__':
    main()
