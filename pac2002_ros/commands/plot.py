"""``pac2002 plot``: characteristic curves of one or more .tir files (issue 5).

``pac2002 plot --tir A.tir [--tir B.tir ...] --output fig.png [--data MEAS.csv]`` draws
Fy-alpha and Mz-alpha at several loads and inclinations, Fx-kappa at several loads, the
friction ellipse and |Kya|, Kxk against Fz (see `pac2002_ros.plot`); several files are
overlaid (line style per file), a measurement CSV (format of `pac2002_ros.fit.data`) adds
its points. Needs matplotlib (``pip install 'pac2002_ros[plot]'``).
"""

from __future__ import annotations

import argparse
import sys

from pac2002_ros.commands import DEG_HELP, TIR_HELP
from pac2002_ros.errors import UsageError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``plot`` options."""
    parser.add_argument('--tir', action='append', required=True, metavar='FILE',
                        help=TIR_HELP + '; repeat to overlay several')
    parser.add_argument('--output', required=True, metavar='FIG',
                        help='image file (.png, .pdf, .svg, ...)')
    parser.add_argument('--data', metavar='CSV', default=None,
                        help='measurements to overlay (Fz,kappa,alpha,gamma,Vx + any of '
                        'Fx,Fy,Mz,Mx,My; SI, ISO-W)')
    parser.add_argument('--label', action='append', default=None, metavar='NAME',
                        help='legend name per --tir (default: file names)')
    parser.add_argument('--mode', type=int, default=111,
                        help='MFeval useMode used for the curves (default 111)')
    parser.add_argument('--title', default=None, help='figure title')
    parser.add_argument('--deg', action='store_true', help=DEG_HELP + ' (--data)')


def main(args: argparse.Namespace) -> int:
    """Run ``pac2002 plot``; return the exit code."""
    from pac2002_ros.model.params import read_tir
    from pac2002_ros.resources import resolve_tir

    try:
        import matplotlib  # noqa: F401
    except ImportError:
        from pac2002_ros.plot import INSTALL_HINT

        raise UsageError(INSTALL_HINT) from None
    from pac2002_ros.fit.data import read_measurements
    from pac2002_ros.plot import plot_tires

    if args.label and len(args.label) != len(args.tir):
        raise UsageError(f'{len(args.label)} --label for {len(args.tir)} --tir')
    params = [read_tir(resolve_tir(path)) for path in args.tir]
    data = read_measurements(args.data, degrees=args.deg) if args.data else None
    plot_tires(params, args.output, labels=args.label, data=data, mode=args.mode,
               title=args.title)
    print(f'pac2002 plot: wrote {args.output}', file=sys.stderr)
    return 0
