"""`TirFile` -> `TireParams` (frozen, SI): units, defaults, FITTYP policy, validation.

Policy lives here, once (STYLE §4 "parsing mixed with policy"):

* units: spec §1.4; a file without [UNITS] is read as SI with a warning, and so is each
  missing [UNITS] entry (PRESSURE missing means FORCE/LENGTH², no warning);
* defaults: spec §2.6 with its two exceptions (keys.py); one warning per file lists the
  non-neutral (bold) defaults used;
* FITTYP (spec §2.4): 6 and 21 are MF5.2; absent with PROPERTY_FILE_FORMAT 'PAC2002' or
  'MF_05' becomes 6 (warning); 5 (Goodyear MF-Tyre 5.0 export) is evaluated as MF5.2 and kept
  as 5 (warning); 61/62 and anything else are errors;
* required: sections [MODEL], [DIMENSION], [VERTICAL]; keys FNOMIN > 0, UNLOADED_RADIUS > 0;
  LONGVL > 0; every known numeric key finite; scale factors >= 0.

Warnings are logged through `logging.getLogger(__name__)` once per file and process (a re-read
of the same file logs nothing) and kept (without the path) in `TireParams.warnings`.
"""

import dataclasses
import logging
import math
import os
from typing import Any

from pac2002_ros.errors import ParamError, TirError
from pac2002_ros.model.keys import (
    KEY_BY_NAME,
    KEYS,
    SCALING_NAMES,
    SECTION_ORDER,
    TABLES,
    UNIT_KEYS,
)
from pac2002_ros.model.tir import HEADER_STRINGS, TirFile, parse_text, write_text
from pac2002_ros.model.units import SI_UNITS, UnitSpec, dimension_factors

logger = logging.getLogger(__name__)

REQUIRED_SECTIONS = ('MODEL', 'DIMENSION', 'VERTICAL')
REQUIRED_KEYS = ('FNOMIN', 'UNLOADED_RADIUS')
POSITIVE_KEYS = ('FNOMIN', 'UNLOADED_RADIUS', 'LONGVL')
UNTRACKED = ('FILE_VERSION',)   # informative; write_tir always writes it
MF52_FITTYP = (6, 21)          # spec §2.4: evaluate with §3
_SCALING = frozenset(SCALING_NAMES)

_TYPES = {'float': float, 'int': int, 'str': str}
_FIELDS: list[tuple[str, Any, Any]] = [
    (k.name, _TYPES[k.kind], dataclasses.field(default=k.default)) for k in KEYS
]
_FIELDS += [(name, tuple, dataclasses.field(default=())) for name in TABLES]
_FIELDS += [
    ('source', str, dataclasses.field(default='')),
    ('defaults_used', tuple, dataclasses.field(default=())),
    ('warnings', tuple, dataclasses.field(default=())),
    ('extra', tuple, dataclasses.field(default=())),
]

TireParams = dataclasses.make_dataclass(
    'TireParams', _FIELDS, frozen=True, slots=True,
    namespace={'__doc__': """Tire parameters of one PAC2002 / MF5.2 tire, all SI.

    One field per key of `keys.KEYS` with its verbatim upper-case .tir name (`p.PCX1`,
    `p.FNOMIN`, `p.MASS` = tyre mass [kg]); tables SHAPE, DEFLECTION_LOAD_CURVE and
    BOTTOMING_CURVE as tuples of (a, b) pairs ((pen [m], Fz [N]) for the curves, () when
    absent); metadata `source` (path), `defaults_used` (key-table names absent from the
    file), `warnings` (texts logged at read time) and `extra` ((section, key, value) of the
    unknown keys, kept for the writer). Derive variants with `dataclasses.replace`.
    """})
TireParams.__module__ = __name__


def check_scaling(name: str, value: object) -> float:
    """Validate a scale factor and return it as float.

    Parameters
    ----------
    name : str
        Scale-factor name, one of `SCALING_NAMES` (e.g. 'LMUY').
    value : object
        Proposed value; int or float (not bool).

    Returns
    -------
    float
        The value as float.

    Raises
    ------
    ParamError
        Unknown name, non-numeric, non-finite or negative value.
    """
    if name not in _SCALING:
        raise ParamError(name, value, 'not a scale factor (known: ' + ', '.join(SCALING_NAMES)
                         + ')')
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParamError(name, value, 'must be a number')
    v = float(value)
    if not math.isfinite(v):
        raise ParamError(name, value, 'must be finite')
    if v < 0.0:
        raise ParamError(name, value, 'must be >= 0')
    return v


def _units(tf: TirFile, warnings: list[str]) -> dict[str, float]:
    """Return the per-dimension SI factors of the file's [UNITS] section."""
    if not tf.has_section('UNITS'):
        warnings.append('no [UNITS] section: assuming SI (meter, newton, radian, kg, second)')
        return dimension_factors({}, tf.path)
    units = {}
    for e in tf.in_section('UNITS'):
        if e.key in UNIT_KEYS:
            units[e.key] = UnitSpec(str(e.value) if e.quoted else e.text, e.line)
    missing = [q for q in UNIT_KEYS if q != 'PRESSURE' and q not in units]
    if missing:
        si = ', '.join(f'{q} = {SI_UNITS[q]!r}' for q in missing)
        warnings.append(f'[UNITS] lacks {", ".join(missing)}: assuming {si}')
    return dimension_factors(units, tf.path)


def _value(tf: TirFile, name: str, factors: dict[str, float]) -> float | int | str | None:
    """Return the SI value of key `name` from the file, or None when absent."""
    e = tf.lookup(name)
    if e is None:
        return None
    k = KEY_BY_NAME[name]
    if k.kind == 'str':
        v = e.value if e.quoted else e.text
        return v.strip().upper() if name == 'TYRESIDE' else v.strip()
    if not isinstance(e.value, float):
        raise TirError(tf.path, e.line, name, f'expected a number, got {e.text!r}')
    if not math.isfinite(e.value):
        raise TirError(tf.path, e.line, name, f'non-finite value {e.text!r}')
    if k.kind == 'int':
        if e.value != int(e.value):
            raise TirError(tf.path, e.line, name, f'expected an integer, got {e.text!r}')
        return int(e.value)
    v = e.value * factors[k.dimension]
    if not math.isfinite(v):
        raise TirError(tf.path, e.line, name, f'non-finite after unit conversion: {e.text!r}')
    return v


def _fittyp(tf: TirFile, values: dict[str, Any], warnings: list[str]) -> int:
    """Apply the FITTYP policy of spec §2.4; return the FITTYP to store."""
    e = tf.lookup('FITTYP')
    pff = str(values['PROPERTY_FILE_FORMAT']).upper()
    if e is None:
        if pff in ('PAC2002', 'MF_05'):
            warnings.append(f'no FITTYP; {pff} file read as MF5.2 (FITTYP 6)')
            return 6
        raise TirError(tf.path, tf.section_line('MODEL'), 'FITTYP',
                       f'absent, and PROPERTY_FILE_FORMAT {pff!r} is not PAC2002 or MF_05: '
                       'cannot tell the Magic Formula version (give FITTYP = 6)')
    fittyp = values['FITTYP']
    if fittyp in MF52_FITTYP:
        return fittyp
    if fittyp == 5:
        warnings.append('FITTYP = 5 (MF-Tyre 5.0 export): evaluated as MF5.2')
        return fittyp
    if fittyp in (61, 62):
        raise TirError(tf.path, e.line, 'FITTYP', f'{fittyp}: MF 6.x not supported '
                       '(this package evaluates PAC2002 / MF5.2: FITTYP 5, 6 or 21)')
    raise TirError(tf.path, e.line, 'FITTYP', f'unsupported value {fittyp} '
                   '(accepted: 5, 6, 21)')


def _tables(tf: TirFile, factors: dict[str, float]) -> dict[str, tuple]:
    """Return the table fields in SI; rows must be finite."""
    out = {}
    for name, (_, dims) in TABLES.items():
        t = tf.tables.get(name)
        if t is None:
            out[name] = ()
            continue
        fa, fb = factors[dims[0]], factors[dims[1]]
        rows = []
        for (a, b), n in zip(t.rows, t.row_lines, strict=True):
            row = (a * fa, b * fb)
            if not all(math.isfinite(x) for x in row):
                raise TirError(tf.path, n, name, f'non-finite table row {a!r} {b!r}')
            rows.append(row)
        out[name] = tuple(rows)
    return out


def _extra(tf: TirFile) -> tuple[tuple[str, str, float | str], ...]:
    """Return the unknown entries as (section, key, value), in writer order.

    Sections in canonical order, then unknown sections by first appearance; file order within
    a section; the last occurrence of a (section, key) wins.
    """
    out: dict[tuple[str, str], float | str] = {}
    for e in tf.entries:
        if e.section == 'UNITS' and e.key in UNIT_KEYS:
            continue
        if e.section != 'UNITS' and e.key in KEY_BY_NAME:
            continue
        if e.section == 'MDI_HEADER' and e.key in HEADER_STRINGS:
            continue
        keep_text = e.quoted or not isinstance(e.value, float) or not math.isfinite(e.value)
        out[(e.section, e.key)] = e.text if keep_text else e.value
    order = {s: i for i, s in enumerate(SECTION_ORDER)}
    for s, _ in out:
        order.setdefault(s, len(order))
    items = sorted(out.items(), key=lambda item: order[item[0][0]])   # stable: file order
    return tuple((s, k, v) for (s, k), v in items)


_LOGGED: set[tuple[str, str]] = set()   # (file, warning) pairs already logged by this process


def _log_once(path: str, warnings: list[str]) -> None:
    """Log each warning of a file once per process (the node and CLI re-read files).

    Silence them with ``logging.getLogger('pac2002_ros').setLevel(logging.ERROR)`` (the CLI's
    ``-q``); they stay in `TireParams.warnings` either way.
    """
    if not logger.isEnabledFor(logging.WARNING):
        return                            # silenced: log them when asked again, unsilenced
    name = os.path.basename(path) or path
    for w in warnings:
        if (path, w) not in _LOGGED:
            _LOGGED.add((path, w))
            logger.warning('%s: %s', name, w)


def build_params(tf: TirFile) -> TireParams:
    """Interpret a parsed file: SI conversion, defaults, FITTYP policy and validation.

    Parameters
    ----------
    tf : TirFile
        Output of `tir.parse_text`.

    Returns
    -------
    TireParams
        All values SI; warnings logged once at this call.

    Raises
    ------
    TirError
        Missing required section or key, non-numeric, non-finite or out-of-range value,
        unknown unit, unsupported FITTYP.
    """
    path = tf.path
    warnings = list(tf.warnings)
    for sec in REQUIRED_SECTIONS:
        if not tf.has_section(sec):
            raise TirError(path, None, f'[{sec}]', 'required section missing')
    factors = _units(tf, warnings)
    values: dict[str, Any] = {}
    defaults_used = []
    for k in KEYS:
        v = _value(tf, k.name, factors)
        if v is None:
            if k.name in REQUIRED_KEYS:
                raise TirError(path, None, k.name, f'required key missing (section [{k.section}])')
            if k.name not in UNTRACKED:
                defaults_used.append(k.name)
            v = k.default
        values[k.name] = v
    for name in POSITIVE_KEYS:
        if not values[name] > 0.0:
            e = tf.lookup(name)
            raise TirError(path, e.line if e else None, name,
                           f'must be > 0, got {values[name]!r}')
    for name in SCALING_NAMES:
        if values[name] < 0.0:
            raise TirError(path, tf.lookup(name).line, name,
                           f'scale factor must be >= 0, got {values[name]!r}')
    values['FITTYP'] = _fittyp(tf, values, warnings)
    if values['TYRESIDE'] not in ('LEFT', 'RIGHT', 'UNKNOWN'):
        warnings.append(f"TYRESIDE {values['TYRESIDE']!r} is not LEFT, RIGHT or UNKNOWN")
    non_neutral = [n for n in defaults_used if KEY_BY_NAME[n].non_neutral]
    if non_neutral:
        warnings.append(f'{len(non_neutral)} absent keys take non-neutral defaults (spec §2.6, '
                        f'values in pac2002 info): {" ".join(non_neutral)}')
    _log_once(path, warnings)
    return TireParams(**values, **_tables(tf, factors), source=path,
                      defaults_used=tuple(defaults_used), warnings=tuple(warnings),
                      extra=_extra(tf))


def parse_tir(text: str, path: str = '<string>') -> TireParams:
    """Parse .tir text into `TireParams` (SI).

    Parameters
    ----------
    text : str
        File contents.
    path : str
        Name used in messages and stored as `source`.

    Returns
    -------
    TireParams
        The parameter set.
    """
    return build_params(parse_text(text, path))


def read_tir(path: str | bytes | os.PathLike) -> TireParams:
    """Read a .tir file into `TireParams` (SI).

    Parameters
    ----------
    path : str, bytes or os.PathLike
        File to read; UTF-8 (BOM allowed), Latin-1 accepted as fallback.

    Returns
    -------
    TireParams
        The parameter set.

    Raises
    ------
    TirError
        The file cannot be read or is invalid.
    """
    name = os.fsdecode(path)
    try:
        with open(name, 'rb') as fh:
            data = fh.read()
    except OSError as err:
        raise TirError(name, None, None, f'cannot read file: {err.strerror or err}') from err
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError:
        text = data.decode('latin-1')
    return parse_tir(text, name)


def write_tir(params: TireParams, path: str | os.PathLike | None = None) -> str:
    """Write `params` as TeimOrbit text in SI units; optionally save it to `path`.

    Written: FITTYP (always, so the file states its formula set), every key read from the file
    (not in `defaults_used`) and every key whose value differs from its default, the tables,
    and the unknown keys (`extra`), in canonical section order with repr floats (17
    significant digits), so read -> write -> read gives equal values: the parameter sets
    differ only in `source`, `warnings` and (FITTYP no longer absent) `defaults_used`.

    Parameters
    ----------
    params : TireParams
        The parameter set.
    path : str or os.PathLike or None
        If given, the text is also written to this file (LF line ends).

    Returns
    -------
    str
        The file text.
    """
    absent = set(params.defaults_used)
    names = []
    for k in KEYS:
        value = getattr(params, k.name)
        if k.name == 'FITTYP' or k.name not in absent or value != k.default:
            names.append(k.name)
    text = write_text(params, names)
    if path is not None:
        with open(os.fspath(path), 'w', encoding='utf-8', newline='\n') as fh:
            fh.write(text)
    return text
