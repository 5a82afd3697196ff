"""``pac2002 fit``: identify PAC2002 coefficients from measurements (issue 5, seed §3.2).

``pac2002 fit --data MEAS.csv --template START.tir --output FITTED.tir [--start
template|generic] [--program reduced|full] [--report report.png] [--loss linear|soft_l1|huber]``

The text report (stages, coefficients, RMS error per channel and per sweep) goes to stdout
(or ``--summary FILE``), progress to stderr. Ctrl-C stops the fit, keeps the best result so
far, still writes the .tir and the report, and exits with 130. Needs scipy
(``pip install 'pac2002_ros[fit]'``); ``--report`` also needs matplotlib.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys

from pac2002_ros.commands import DEG_HELP

logger = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``fit`` options."""
    parser.add_argument('--data', required=True, metavar='CSV',
                        help='measurements: Fz,kappa,alpha,gamma,Vx + any of Fx,Fy,Mz,Mx,My '
                        '(SI units, ISO-W signs; optional sweep label column)')
    parser.add_argument('--template', required=True, metavar='TIR',
                        help='start .tir (a path or a packaged tire name): supplies everything '
                        'not fitted (dimensions, FNOMIN, vertical, ranges) and, with --start '
                        'template, the start values')
    parser.add_argument('--output', required=True, metavar='TIR', help='fitted .tir to write')
    parser.add_argument('--start', choices=('template', 'generic'), default='template',
                        help="start coefficients: the template's or generic car/truck values "
                        '(default template)')
    parser.add_argument('--generic', choices=('auto', 'car', 'truck'), default='auto',
                        help='generic set for --start generic (auto: truck if FNOMIN >= 8000 N)')
    parser.add_argument('--program', choices=('reduced', 'full'), default='reduced',
                        help='measurement program the data follow (seed Table 2 / Table 1); '
                        'missing conditions are reported')
    parser.add_argument('--report', metavar='FIG', default=None,
                        help='also draw data vs fit into this image (needs matplotlib)')
    parser.add_argument('--summary', metavar='FILE', default=None,
                        help='write the text report here instead of stdout')
    parser.add_argument('--loss', choices=('linear', 'soft_l1', 'huber'), default='linear',
                        help='least-squares loss of the final pass (robust: soft_l1, huber)')
    parser.add_argument('--max-nfev', type=int, default=200,
                        help='iteration limit of each least-squares pass (default 200)')
    parser.add_argument('--max-rows', type=int, default=4000,
                        help='fit a stage with more rows on an even subsample of about this '
                        'many (RMS still on all rows; default 4000)')
    parser.add_argument('--stages', default=None,
                        help='comma-separated subset of longitudinal,lateral,aligning,'
                        'combined,refine,overturning,rolling (default all)')
    parser.add_argument('--deg', action='store_true', help=DEG_HELP)


def _progress(line: str) -> None:
    print(f'pac2002 fit: {line}', file=sys.stderr, flush=True)


def main(args: argparse.Namespace) -> int:
    """Run ``pac2002 fit``; return the exit code (0, 130 after Ctrl-C, 1 figure missing)."""
    from pac2002_ros.errors import FitError
    from pac2002_ros.fit import fit, format_report, read_measurements
    from pac2002_ros.fit.stages import STAGE_BY_NAME
    from pac2002_ros.model.params import read_tir, write_tir

    stages = None
    if args.stages:
        stages = tuple(s.strip() for s in args.stages.split(',') if s.strip())
        bad = [s for s in stages if s not in STAGE_BY_NAME]
        if bad:
            raise FitError(f'unknown stage(s) {", ".join(bad)}; known: '
                           f'{", ".join(STAGE_BY_NAME)}')
    from pac2002_ros.resources import resolve_tir

    template = read_tir(resolve_tir(args.template))
    data = read_measurements(args.data, degrees=args.deg)
    result = fit(data, template, start=args.start, generic=args.generic, program=args.program,
                 loss=args.loss, stages=stages, max_nfev=args.max_nfev, max_rows=args.max_rows,
                 progress=None if args.quiet else _progress)
    write_tir(result.params, args.output)
    _check_read_back(result.params, args.output)
    text = format_report(result, data, template=args.template, output=args.output)
    if args.summary:
        with open(args.summary, 'w', encoding='utf-8') as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    if not args.quiet:
        _progress(f'wrote {args.output}')
    code = 130 if result.interrupted else 0
    if args.report:
        try:
            from pac2002_ros.plot import plot_fit

            plot_fit(data, result.params, args.report, start=result.start)
        except ImportError as err:
            print(f'pac2002 fit: error: --report: {err}; {args.output} was written',
                  file=sys.stderr)
            return code or 1
        if not args.quiet:
            _progress(f'wrote {args.report}')
    return code


def _check_read_back(params: object, path: str) -> None:
    """Read the written file back; warn about any numeric field that did not round-trip."""
    from pac2002_ros.model.params import read_tir

    back = read_tir(path)
    diff = [f.name for f in dataclasses.fields(params)
            if isinstance(getattr(params, f.name), float)
            and getattr(params, f.name) != getattr(back, f.name)]
    if diff:
        logger.warning('%s: %d value(s) differ after reading the file back: %s', path,
                       len(diff), ', '.join(diff[:10]))
