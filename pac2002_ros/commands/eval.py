"""``pac2002 eval``: steady-state evaluation of a CSV of operating points (issue 2).

Input CSV: a header with ``Fz,kappa,alpha,gamma,phit,Vx`` (optional ``P,omega``; names
case-insensitive; ``,`` ``;`` or tab separated), SI units (``--deg``: alpha, gamma in degrees),
ISO-W.  Output CSV: the 30 columns of ``COLUMNS`` (MFeval names and order), rows in input
order.  Other input columns are ignored.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
import sys

import numpy as np

from pac2002_ros.commands import DEG_HELP, TIR_HELP
from pac2002_ros.csv_input import check_angles, read_csv
from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.modes import PRESETS
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import COLUMNS, evaluate
from pac2002_ros.resources import resolve_tir

REQUIRED = ('Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx')
OPTIONAL = ('P', 'omega')
ANGLES = ('alpha', 'gamma')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``eval`` options."""
    parser.add_argument('--tir', required=True, help=TIR_HELP)
    parser.add_argument('--input', required=True, help='input CSV (Fz,kappa,alpha,gamma,phit,'
                        'Vx[,P,omega]; SI units, names case-insensitive, , ; or tab separated)')
    parser.add_argument('--deg', action='store_true', help=DEG_HELP)
    parser.add_argument('--output', default='-', help='output CSV (default: stdout)')
    parser.add_argument('--mode', type=int, default=111,
                        help='MFeval useMode HTU: limits/alpha_star/turn slip (default 111)')
    parser.add_argument('--preset', choices=PRESETS, default='mfeval')
    parser.add_argument('--use-mode', type=int, default=None,
                        help='file USE_MODE channel selection 0..4 (default: all, combined)')


def read_inputs(path: str, degrees: bool = False) -> dict[str, np.ndarray]:
    """Read the input CSV into float arrays (`pac2002_ros.csv_input` rules).

    Column names are case-insensitive, the delimiter is ``,`` ``;`` or tab; `degrees`
    converts alpha and gamma from degrees. Errors name the file, line and column.
    """
    table = read_csv(path, ModelInputError, 'input file')
    idx = table.index(REQUIRED + OPTIONAL)
    missing = [c for c in REQUIRED if idx[c] is None]
    if missing:
        raise ModelInputError(f'{path}:{table.header_line}: missing column(s) '
                              f'{", ".join(missing)} '
                              f'(need {",".join(REQUIRED)}, optional {",".join(OPTIONAL)}; '
                              f'have {",".join(table.header)})')
    if not table.rows:
        raise ModelInputError(f'{path}: no data rows')
    cols = {c: np.asarray(table.column(c, j, ModelInputError)) for c, j in idx.items()
            if j is not None}
    check_angles(cols, ANGLES, degrees, path)
    return cols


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
    params = read_tir(resolve_tir(args.tir))
    x = read_inputs(args.input, args.deg)
    out = evaluate(params, x['Fz'], x['kappa'], x['alpha'], x['gamma'], x['phit'], x['Vx'],
                   x.get('P'), x.get('omega'), mode=args.mode, preset=args.preset,
                   use_mode=args.use_mode)
    write_outputs(args.output, out)
    if args.output != '-':
        print(f'wrote {len(out.Fx)} rows to {Path(args.output)}', file=sys.stderr)
    return 0
