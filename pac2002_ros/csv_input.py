"""Reading the CSV inputs of the command line (``pac2002 eval``, ``fit``, ``plot --data``).

One reader for every CSV the package takes, so every command accepts the same files:

* ``#`` comment lines and blank lines are skipped; a UTF-8 BOM is allowed;
* the delimiter is found from the header line: ``,`` ``;`` or tab (the one that splits the
  header into the most fields); a header that none of them splits gets a message that says
  so (a space-separated file, say);
* with ``;`` or tab as delimiter a decimal comma (``0,05``) is read as a decimal point;
* column names match case-insensitively (``fz``, ``FZ`` and ``Fz`` are all ``Fz``);
* angles are in radians; ``degrees=True`` (``--deg``) converts the named angle columns,
  and without it a column whose |value| exceeds pi/2 in many rows draws one warning (degrees
  typed by mistake would otherwise be saturated to the file's slip-angle range silently).

Errors are raised as the caller's error class (a `Pac2002Error`) with ``file:line:`` and the
column; an unreadable file gives one line, not a raw ``[Errno 2]``.
"""

from collections.abc import Sequence
import csv
from dataclasses import dataclass
import logging
import math
import os

import numpy as np

from pac2002_ros.errors import Pac2002Error

logger = logging.getLogger(__name__)

DELIMITERS = (',', ';', '\t')
NAMES = {',': 'comma', ';': 'semicolon', '\t': 'tab'}
NA = ('', 'nan', 'na', 'n/a', 'none', 'null')
DEGREE_FRACTION = 0.1     # warn when more than this share of an angle column has |x| > pi/2


@dataclass(frozen=True)
class CsvTable:
    """The text of a CSV file: header, data rows with their line numbers, delimiter.

    Attributes
    ----------
    path : str
        File name (used in messages).
    header : list of str
        Column names as written (stripped).
    rows : list of (int, list of str)
        Line number (1-based) and cells of each data row.
    delimiter : str
        The delimiter found.
    header_line : int
        Line number of the header (after comment lines).
    """

    path: str
    header: list[str]
    rows: list[tuple[int, list[str]]]
    delimiter: str
    header_line: int = 1

    def index(self, names: Sequence[str]) -> dict[str, int | None]:
        """Return the column index of each name (case-insensitive), None when absent."""
        lower: dict[str, int] = {}
        for i, h in enumerate(self.header):
            lower.setdefault(h.lower(), i)
        return {n: lower.get(n.lower()) for n in names}

    def column(self, name: str, j: int, error: type[Pac2002Error],
               na: bool = False) -> list[float]:
        """Return column `j` as floats; `na` turns empty/'nan'/'NA' cells into NaN.

        Raises
        ------
        Pac2002Error
            (`error`) for a cell that is not a number, naming file, line and column.
        """
        out = []
        for lineno, row in self.rows:
            cell = row[j].strip() if j < len(row) else ''
            out.append(self._number(cell, lineno, name, error, na))
        return out

    def _number(self, cell: str, lineno: int, name: str, error: type[Pac2002Error],
                na: bool) -> float:
        if na and cell.lower() in NA:
            return math.nan
        try:
            return float(cell)
        except ValueError:
            pass
        if self.delimiter != ',' and cell.count(',') == 1 and '.' not in cell:
            try:
                return float(cell.replace(',', '.'))
            except ValueError:
                pass
        raise error(f'{self.path}:{lineno}: column {name}: not a number: {cell!r}') from None


def read_csv(path: str | os.PathLike, error: type[Pac2002Error], what: str = 'CSV') -> CsvTable:
    """Read a CSV file's text (format in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    error : type
        Exception class to raise (e.g. `ModelInputError`, `FitError`).
    what : str
        What the file is, for messages ('input file', 'measurement file').

    Returns
    -------
    CsvTable
        Header and data rows (possibly none).

    Raises
    ------
    Pac2002Error
        (`error`) unreadable or empty file, or a header no delimiter splits.
    """
    name = os.fspath(path)
    try:
        with open(name, newline='', encoding='utf-8-sig') as fh:
            lines = [(i + 1, ln) for i, ln in enumerate(fh)
                     if ln.strip() and not ln.lstrip().startswith('#')]
    except FileNotFoundError:
        raise error(f'{name}: no such {what}') from None
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, 'strerror', None) or str(err)
        raise error(f'{name}: cannot read {what}: {reason}') from None
    if not lines:
        raise error(f'{name}: empty {what} (no header line)')
    head = lines[0][1]
    counts = {d: len(next(csv.reader([head], delimiter=d))) for d in DELIMITERS}
    delimiter = max(DELIMITERS, key=lambda d: counts[d])    # ties: the first, ','
    if counts[delimiter] < 2:
        raise error(f'{name}:{lines[0][0]}: cannot tell the column delimiter: the header '
                    f'{head.strip()[:60]!r} is one column; separate the columns with a comma, '
                    'a semicolon or a tab')
    rows = list(csv.reader([ln for _, ln in lines], delimiter=delimiter))
    header = [h.strip() for h in rows[0]]
    data = [(n, r) for (n, _), r in zip(lines[1:], rows[1:], strict=True)
            if any(c.strip() for c in r)]
    return CsvTable(name, header, data, delimiter, lines[0][0])


def check_angles(cols: dict[str, np.ndarray], names: Sequence[str], degrees: bool,
                 source: str) -> None:
    """Convert degree columns to radians in place, or warn when they look like degrees.

    Parameters
    ----------
    cols : dict of str to ndarray
        Columns by name; those in `names` that are present are checked.
    names : sequence of str
        The angle columns (e.g. ``alpha``, ``gamma``).
    degrees : bool
        The columns are in degrees (``--deg``): convert them.
    source : str
        File name for the warning.
    """
    for n in names:
        a = cols.get(n)
        if a is None:
            continue
        if degrees:
            cols[n] = np.radians(a)
            continue
        big = int(np.count_nonzero(np.abs(a) > 0.5 * math.pi))
        if big and big > DEGREE_FRACTION * a.size:
            logger.warning('%s: column %s: %d of %d values exceed pi/2 rad; degrees? '
                           '(angles are radians; --deg reads degrees)', source, n, big, a.size)
