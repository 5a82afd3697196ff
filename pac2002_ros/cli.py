"""The ``pac2002`` command line (also ``python -m pac2002_ros``).

Each subcommand lives in ``pac2002_ros/commands/<name>.py`` with ``add_arguments(parser)`` and
``main(args) -> int`` (the ros2cli verb pattern).  Modules are imported only when their
command runs, so a missing optional dependency (scipy, matplotlib) affects only that command.
``main`` maps usage errors (argparse's) and the project's errors to one line on stderr,
``pac2002 <command>: error: <message>``, and exit code 2. ``-q`` (before or after the command)
silences warnings such as a .tir file's, ``-v``/``-vv`` shows info/debug messages.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from typing import NoReturn

from pac2002_ros import __version__
from pac2002_ros.errors import Pac2002Error

COMMANDS = {
    'eval': 'evaluate the steady-state model on a CSV of operating points',
    'info': 'show what was read from a .tir file',
    'simulate': 'run a transient TMPT scenario (parking, spin_up, ...)',
    'plot': 'plot tyre characteristics of one or more .tir files',
    'fit': 'identify PAC2002 coefficients from measurements',
}


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: ``PROG: error: MESSAGE``."""

    def error(self, message: str) -> NoReturn:
        """Print the one-line error (with a --help hint) and exit with code 2."""
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def _add_common(parser: argparse.ArgumentParser, top: bool) -> None:
    """``-q`` and ``-v``, accepted before and after the command name."""
    sub = {} if top else {'default': argparse.SUPPRESS}   # keep the value given before
    parser.add_argument('-q', '--quiet', action='store_true', **sub,
                        help="no warnings (e.g. a .tir file's) and no progress output")
    parser.add_argument('-v', '--verbose', action='count', **(sub or {'default': 0}),
                        help='more log output (-v info, -vv debug)')


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with one subparser per command."""
    parser = Parser(prog='pac2002', description='PAC2002 Magic Formula tyre '
                    'model: evaluate, inspect, simulate, plot and fit.')
    parser.add_argument('--version', action='version', version=f'pac2002 {__version__}')
    _add_common(parser, top=True)
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    parser.set_defaults(_parsers={})
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        parser.get_default('_parsers')[name] = p
        p.set_defaults(_command=name)
        _add_common(p, top=False)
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


def _message(err: BaseException) -> str:
    """One line for an error: OSError as 'FILE: reason', others as their text."""
    if isinstance(err, OSError) and err.filename is not None:
        return f'{err.filename}: {err.strerror or err}'
    return str(err).splitlines()[0] if str(err) else type(err).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:           # reported by the command's parser: 'pac2002 CMD: error: ...'
            own = args._parsers.get(getattr(args, '_command', None), parser)
            own.error(f'unrecognized arguments: {" ".join(extra)}')
    except SystemExit as done:      # --help, --version, or a usage error (already printed)
        return done.code if isinstance(done.code, int) else 2
    level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)]
    logging.basicConfig(level=logging.ERROR if args.quiet else level,
                        format='pac2002: %(levelname)s: %(message)s')
    logging.getLogger('pac2002_ros').setLevel(logging.ERROR if args.quiet else level)
    if not getattr(args, '_command', None):
        parser.print_help()
        return 2
    prog = f'pac2002 {args._command}'
    module = _module(args._command)
    if module is None:
        print(f'{prog}: error: command {args._command!r} is not available', file=sys.stderr)
        return 2
    try:
        return int(module.main(args) or 0)
    except (Pac2002Error, OSError) as err:
        print(f'{prog}: error: {_message(err)}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'{prog}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
