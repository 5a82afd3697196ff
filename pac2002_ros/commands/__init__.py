"""Subcommands of the ``pac2002`` command line; each has ``add_arguments`` and ``main``."""

TIR_HELP = ('tyre property file (.tir), or the name of a packaged tire '
            '(pac2002 info --list)')
DEG_HELP = 'the angle columns alpha, gamma of the CSV are in degrees (default: radians)'
