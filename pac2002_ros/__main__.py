"""``python -m pac2002_ros``: the ``pac2002`` command line (:func:`pac2002_ros.cli.main`)."""

import sys

from pac2002_ros.cli import main

if __name__ == '__main__':
    sys.exit(main())
