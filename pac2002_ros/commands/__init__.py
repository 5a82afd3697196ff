"""Subcommands of the ``pac2002`` command line; each has ``add_arguments`` and ``main``."""
