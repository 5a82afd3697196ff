"""TeimOrbit (.tir) text <-> `TirFile` (sections, keys, tables, line numbers); no physics.

Lexical rules: spec §2.1. Line ends LF, CRLF or CR; a UTF-8 BOM is dropped; tabs are
blanks. Lines starting with `$` or `!` are comments; on a data line everything from the
first `$` outside quotes is a trailing comment. Sections and keys are case-insensitive and
stored upper case. Values are quoted strings or Fortran numbers (leading sign, leading `.`,
exponent `E`/`e`/`D`/`d`); any other value text is kept as a raw string, and `params.py`
rejects it where a number is required.

Table sections ([SHAPE], [DEFLECTION_LOAD_CURVE], [BOTTOMING_CURVE]) take an optional
`{header}` line and rows of two whitespace-separated numbers, up to the next section.
A table section given twice (the Goodyear 335/65R22.5 file has two different
[DEFLECTION_LOAD_CURVE] blocks) follows the flat rule of §2.1 item 7: **the last one wins**,
with a warning. A key given twice likewise: the last occurrence wins, with a warning.

Look-up is flat by key name (last occurrence wins) over every section except [UNITS], whose
entries are units; so `MASS` resolves by section (§2.1 item 7): [UNITS] MASS is the mass
unit, any other MASS is the tyre mass.
"""

from collections.abc import Iterable
from dataclasses import dataclass, field
import math
import re
from typing import NamedTuple

from pac2002_ros.errors import ParamError, TirError
from pac2002_ros.model.keys import KEYS, SECTION_ORDER, TABLES, UNIT_KEYS
from pac2002_ros.model.units import SI_UNITS

_NUMBER = re.compile(r'[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?')
_NAME = re.compile(r'[A-Za-z_][A-Za-z0-9_]*')
_SECTION = re.compile(r'\[\s*([A-Za-z0-9_]+)\s*\]\s*(?:[$!].*)?')
_LINE_END = re.compile(r'\r\n|\r|\n')

#: [MDI_HEADER] string keys that are informative only; write_tir always writes them
HEADER_STRINGS = ('FILE_TYPE', 'FILE_FORMAT')


class Entry(NamedTuple):
    """One `KEY = VALUE` line."""

    section: str           # upper case
    key: str               # upper case
    value: float | str     # float for a number, str for a quoted string or raw text
    quoted: bool           # True for a quoted string
    text: str              # value text as written (without quotes and trailing comment)
    line: int              # 1-based


class Table(NamedTuple):
    """One table section."""

    section: str
    header: tuple[str, ...]          # column names of the {header} line, () if none
    rows: tuple[tuple[float, ...], ...]
    row_lines: tuple[int, ...]
    line: int                        # line of the [SECTION] header


@dataclass(frozen=True)
class TirFile:
    """A parsed .tir file: entries in file order, tables, sections; no interpretation."""

    path: str
    entries: tuple[Entry, ...]
    tables: dict[str, Table]
    sections: tuple[tuple[str, int], ...]    # (name, line) in file order, repeats kept
    warnings: tuple[str, ...] = ()
    _flat: dict[str, Entry] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        for e in self.entries:
            if e.section != 'UNITS':
                self._flat[e.key] = e            # last occurrence wins (§2.1 item 7)

    def has_section(self, name: str) -> bool:
        """Return True if section `name` (upper case) occurs in the file."""
        return any(s == name for s, _ in self.sections)

    def section_line(self, name: str) -> int | None:
        """Return the line of the first header of section `name`, or None."""
        return next((n for s, n in self.sections if s == name), None)

    def in_section(self, name: str) -> tuple[Entry, ...]:
        """Return the entries of section `name` (all its occurrences), in file order."""
        return tuple(e for e in self.entries if e.section == name)

    def lookup(self, key: str) -> Entry | None:
        """Return the last entry of `key` outside [UNITS], or None."""
        return self._flat.get(key)


def parse_number(text: str) -> float | None:
    """Return the value of a Fortran-style number (`-.1D+01`, `2.1e+005`), else None."""
    t = text.strip()
    if not _NUMBER.fullmatch(t):
        return None
    return float(t.replace('D', 'E').replace('d', 'e'))


def _strip_comment(s: str) -> str:
    """Cut `s` at the first `$` outside single or double quotes."""
    quote = ''
    for i, ch in enumerate(s):
        if quote:
            if ch == quote:
                quote = ''
        elif ch in '\'"':
            quote = ch
        elif ch == '$':
            return s[:i].rstrip()
    return s


def _parse_value(val: str, path: str, n: int, key: str) -> tuple[float | str, bool, str]:
    """Return (value, quoted, text) for the text right of `=`."""
    if val[:1] in ('"', "'"):
        q = val[0]
        end = val.find(q, 1)
        if end < 0:
            raise TirError(path, n, key, f'unterminated string {val!r}')
        rest = val[end + 1:].strip()
        if rest:
            raise TirError(path, n, key, f'unexpected text {rest!r} after the string')
        return val[1:end], True, val[1:end]
    num = parse_number(val)
    return (val if num is None else num), False, val


def _split_lines(text: str) -> list[str]:
    """Split on LF, CRLF or CR (not on the other Unicode breaks), dropping a BOM."""
    if text.startswith('\ufeff'):
        text = text[1:]
    return _LINE_END.split(text)


def parse_text(text: str, path: str = '<string>') -> TirFile:
    """Lex and parse .tir text into a `TirFile` (spec §2.1).

    Parameters
    ----------
    text : str
        File contents.
    path : str
        Name used in error messages.

    Returns
    -------
    TirFile
        Entries, tables and sections with line numbers.

    Raises
    ------
    TirError
        Malformed line, section header, string or table row (with file, line and key).
    """
    entries: list[Entry] = []
    sections: list[tuple[str, int]] = []
    tables: dict[str, Table] = {}
    warnings: list[str] = []
    seen: dict[tuple[str, str], int] = {}
    section = ''
    table: dict | None = None

    def close_table() -> None:
        if table is None:
            return
        old = tables.get(table['section'])
        if old is not None:
            warnings.append(f"[{table['section']}] given twice: the table of line "
                            f"{table['line']} replaces the one of line {old.line}")
        tables[table['section']] = Table(table['section'], table['header'],
                                         tuple(table['rows']), tuple(table['row_lines']),
                                         table['line'])

    for n, raw in enumerate(_split_lines(text), start=1):
        s = raw.replace('\t', ' ').strip()
        if not s or s[0] in '$!':
            continue
        if s[0] == '[':
            m = _SECTION.fullmatch(s)
            if not m:
                raise TirError(path, n, None, f'malformed section header {s!r}')
            close_table()
            section = m.group(1).upper()
            sections.append((section, n))
            table = ({'section': section, 'header': (), 'rows': [], 'row_lines': [],
                      'line': n} if section in TABLES else None)
            continue
        body = _strip_comment(s)
        if not body:
            continue
        if table is not None:
            _table_line(table, body, path, n)
            continue
        key, eq, val = body.partition('=')
        key = key.strip().upper()
        if not eq:
            raise TirError(path, n, f'[{section}]' if section else None,
                           f"malformed line {s!r} (expected 'KEY = VALUE')")
        if not _NAME.fullmatch(key):
            raise TirError(path, n, key or None, f'malformed key in line {s!r}')
        if not section:
            raise TirError(path, n, key, 'data line before the first [SECTION]')
        value, quoted, vtext = _parse_value(val.strip(), path, n, key)
        where = (section, key)
        if where in seen:
            warnings.append(f'[{section}] {key} given twice: line {n} overrides line '
                            f'{seen[where]}')
        seen[where] = n
        entries.append(Entry(section, key, value, quoted, vtext, n))
    close_table()
    return TirFile(path, tuple(entries), tables, tuple(sections), tuple(warnings))


def _table_line(table: dict, body: str, path: str, n: int) -> None:
    """Add a `{header}` or a numeric row to the open table section."""
    name = f"[{table['section']}]"
    if body.startswith('{'):
        if not body.endswith('}'):
            raise TirError(path, n, name, f'malformed table header {body!r}')
        if table['rows']:
            raise TirError(path, n, name, 'table header after the first row')
        table['header'] = tuple(c.lower() for c in body[1:-1].split())
        return
    cells = body.split()
    values = [parse_number(c) for c in cells]
    if '=' in body or any(v is None for v in values):
        raise TirError(path, n, name, f'malformed table row {body!r} (expected 2 numbers)')
    if len(values) != 2:
        raise TirError(path, n, name, f'table row has {len(values)} columns, expected 2')
    table['rows'].append(tuple(values))
    table['row_lines'].append(n)


# --------------------------------------------------------------------------- writer

def _fmt(value: float | int | str, key: str = 'value') -> str:
    """Format a value for the writer: repr floats (shortest exact, <= 17 digits), 'strings'."""
    if isinstance(value, str):
        if "'" in value or '\n' in value or '\r' in value:
            raise ParamError(key, value, 'a .tir string cannot contain a quote or line break')
        return f"'{value}'"
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    if not isinstance(value, float) or not math.isfinite(value):
        raise ParamError(key, value, 'cannot be written: not a finite float')
    return repr(value)


def _line(key: str, value: float | int | str, comment: str = '') -> str:
    """Return one `KEY = VALUE  $comment` line."""
    text = f'{key:<26}= {_fmt(value, key)}'
    if comment:
        text = f'{text:<50} ${comment}'
    return text


def write_text(params: object, keys_to_write: Iterable[str]) -> str:
    """Render `params` (a TireParams) as SI TeimOrbit text; see `params.write_tir`.

    Parameters
    ----------
    params : TireParams
        The parameter set (SI).
    keys_to_write : iterable of str
        Names of the key-table fields to write (the others are left to the defaults).

    Returns
    -------
    str
        The file text, LF line ends, sections in canonical order, SI [UNITS].
    """
    wanted = set(keys_to_write)
    by_section: dict[str, list[str]] = {s: [] for s in SECTION_ORDER}
    extra_sections: list[str] = []
    for k in KEYS:
        if k.name in wanted and k.name != 'FILE_VERSION':
            by_section[k.section].append(_line(k.name, getattr(params, k.name),
                                               k.description))
    for sec, key, value in params.extra:
        if sec not in by_section:
            by_section[sec] = []
            extra_sections.append(sec)
        by_section[sec].append(_line(key, value))
    version = _line('FILE_VERSION', float(params.FILE_VERSION))
    by_section['MDI_HEADER'] = [_line('FILE_TYPE', 'tir'), version, _line('FILE_FORMAT', 'ASCII'),
                                *by_section['MDI_HEADER']]
    by_section['UNITS'] = [_line(q, SI_UNITS[q]) for q in UNIT_KEYS] + by_section['UNITS']
    source = ' '.join(str(params.source or '<params>').split())
    out = [f'$ written by pac2002_ros.write_tir (SI units) from {source}']
    for sec in (*SECTION_ORDER, *extra_sections):
        if sec in TABLES:
            rows = getattr(params, sec)
            if not rows:
                continue
            out += [f'${"-" * 70}{sec.lower()}', f'[{sec}]', TABLES[sec][0]]
            out += [f' {_fmt(float(a), sec)}  {_fmt(float(b), sec)}' for a, b in rows]
        elif by_section[sec]:
            out += [f'${"-" * 70}{sec.lower()}', f'[{sec}]', *by_section[sec]]
    return '\n'.join(out) + '\n'
