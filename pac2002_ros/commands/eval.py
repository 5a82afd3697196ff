"""``pac2002 eval``: steady-state evaluation of a CSV of operating points (issue 2).

Input CSV: a header with ``Fz,kappa,alpha,gamma,phit,Vx`` (optional ``P,omega``), SI units,
ISO-W.  Output CSV: the 30 columns of ``COLUMNS`` (MFeval names and order), rows in input
order.  Other input columns are ignored.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
import sys

import numpy as np

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.modes import PRESETS
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import COLUMNS, evaluate

REQUIRED = ('Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx')
OPTIONAL = ('P', 'omega')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``eval`` options."""
    parser.add_argument('--tir', required=True, help='tyre property file (.tir)')
    parser.add_argument('--input', required=True, help='input CSV (Fz,kappa,alpha,gamma,phit,'
                        'Vx[,P,omega]; SI units)')
    parser.add_argument('--output', default='-', help='output CSV (default: stdout)')
    parser.add_argument('--mode', type=int, default=111,
                        help='MFeval useMode HTU: limits/alpha_star/turn slip (default 111)')
    parser.add_argument('--preset', choices=PRESETS, default='mfeval')
    parser.add_argument('--use-mode', type=int, default=None,
                        help='file USE_MODE channel selection 0..4 (default: all, combined)')


def read_inputs(path: str) -> dict[str, np.ndarray]:
    """Read the input CSV into float arrays; errors name the file, line and column."""
    with open(path, newline='', encoding='utf-8-sig') as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise ModelInputError(f'{path}: empty file') from None
        missing = [c for c in REQUIRED if c not in header]
        if missing:
            raise ModelInputError(f'{path}:1: missing column(s) {", ".join(missing)} '
                                  f'(need {",".join(REQUIRED)}, optional {",".join(OPTIONAL)})')
        idx = {c: header.index(c) for c in REQUIRED + OPTIONAL if c in header}
        cols: dict[str, list[float]] = {c: [] for c in idx}
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not x.strip() for x in row):
                continue
            for c, i in idx.items():
                try:
                    cols[c].append(float(row[i]))
                except (IndexError, ValueError):
                    value = row[i] if i < len(row) else ''
                    raise ModelInputError(f'{path}:{lineno}: column {c}: not a number: '
                                          f'{value!r}') from None
    if not cols['Fz']:
        raise ModelInputError(f'{path}: no data rows')
    return {c: np.asarray(v) for c, v in cols.items()}


def write_outputs(path: str, out) -> None:
    """Write the 30 output columns (17 significant digits)."""
    fh = sys.stdout if path == '-' else open(path, 'w', newline='', encoding='utf-8')
    try:
        w = csv.writer(fh, lineterminator='\n')
        w.writerow(COLUMNS)
        for row in out.as_array():
            w.writerow([repr(float(x)) for x in row])
    finally:
        if fh is not sys.stdout:
            fh.close()


def main(args: argparse.Namespace) -> int:
    """Run ``pac2002 eval``."""
    params = read_tir(args.tir)
    x = read_inputs(args.input)
    out = evaluate(params, x['Fz'], x['kappa'], x['alpha'], x['gamma'], x['phit'], x['Vx'],
                   x.get('P'), x.get('omega'), mode=args.mode, preset=args.preset,
                   use_mode=args.use_mode)
    write_outputs(args.output, out)
    if args.output != '-':
        print(f'wrote {len(out.Fx)} rows to {Path(args.output)}', file=sys.stderr)
    return 0
