"""The ``pac2002`` command line (also ``python -m pac2002_ros``).

Each subcommand lives in ``pac2002_ros/commands/<name>.py`` with ``add_arguments(parser)`` and
``main(args) -> int`` (the ros2cli verb pattern).  Modules are imported only when their
command runs, so a missing optional dependency (scipy, matplotlib) affects only that command.
``main`` maps the project's errors to one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from pac2002_ros import __version__
from pac2002_ros.errors import Pac2002Error

COMMANDS = {
    'eval': 'evaluate the steady-state model on a CSV of operating points',
    'info': 'show what was read from a .tir file',
    'simulate': 'run a transient TMPT scenario (parking, spin_up, ...)',
    'plot': 'plot tyre characteristics of one or more .tir files',
    'fit': 'identify PAC2002 coefficients from measurements',
}


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with one subparser per command."""
    parser = argparse.ArgumentParser(prog='pac2002', description='PAC2002 Magic Formula tyre '
                                     'model: evaluate, inspect, simulate, plot and fit.')
    parser.add_argument('--version', action='version', version=f'pac2002 {__version__}')
    parser.add_argument('-v', '--verbose', action='count', default=0,
                        help='more log output (-v info, -vv debug)')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_command=name)
        module = _module(name)
        if module is not None:
            module.add_arguments(p)
    return parser


def _module(name: str):
    """Import ``pac2002_ros.commands.<name>``; None if that command is not installed."""
    try:
        return importlib.import_module(f'pac2002_ros.commands.{name}')
    except ModuleNotFoundError as err:
        if err.name == f'pac2002_ros.commands.{name}':
            return None
        raise


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)]
    logging.basicConfig(level=level, format='pac2002: %(levelname)s: %(message)s')
    if not getattr(args, '_command', None):
        parser.print_help()
        return 2
    module = _module(args._command)
    if module is None:
        print(f'pac2002: error: command {args._command!r} is not available', file=sys.stderr)
        return 2
    try:
        return int(module.main(args) or 0)
    except (Pac2002Error, OSError) as err:
        print(f'pac2002: error: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('pac2002: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
