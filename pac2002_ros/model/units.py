"""[UNITS] section -> SI factors per dimension (spec §1.4, Tables 1.4a and 1.4b).

MFeval converts nothing; we convert every dimensional value on load and compute in SI.
Magic Formula coefficients (dimension 'none') are never converted.
"""

import math
from typing import NamedTuple

from pac2002_ros.errors import TirError

# Table 1.4a: accepted unit names (lower case) -> factor to SI.
_LENGTH = {
    'meter': 1.0, 'metre': 1.0, 'm': 1.0,
    'millimeter': 1e-3, 'millimetre': 1e-3, 'mm': 1e-3,
    'centimeter': 1e-2, 'centimetre': 1e-2, 'cm': 1e-2,
    'kilometer': 1e3, 'kilometre': 1e3, 'km': 1e3,
    'inch': 0.0254, 'inches': 0.0254, 'in': 0.0254,
    'foot': 0.3048, 'feet': 0.3048, 'ft': 0.3048,
    'mile': 1609.344,
}
_FORCE = {
    'newton': 1.0, 'n': 1.0,
    'knewton': 1e3, 'kilonewton': 1e3, 'kn': 1e3,
    'millinewton': 1e-3,
    'dyne': 1e-5,
    'pound_force': 4.4482216152605, 'lbf': 4.4482216152605,
    'kpound_force': 4448.2216152605, 'klbf': 4448.2216152605,
    'kg_force': 9.80665, 'kgf': 9.80665,
    'ounce_force': 0.27801385095378125,
}
_MASS = {
    'kg': 1.0, 'kilogram': 1.0,
    'gram': 1e-3, 'g': 1e-3,
    'megagram': 1e3, 'tonne': 1e3,
    'pound_mass': 0.45359237, 'lbm': 0.45359237,
    'kpound_mass': 453.59237,
    'slug': 14.593902937206364,
    'ounce_mass': 0.028349523125,
}
_TIME = {
    'second': 1.0, 's': 1.0, 'sec': 1.0,
    'millisecond': 1e-3, 'ms': 1e-3,
    'minute': 60.0, 'min': 60.0,
    'hour': 3600.0, 'h': 3600.0,
}
_ANGLE = {
    'radian': 1.0, 'radians': 1.0, 'rad': 1.0,
    'degree': math.pi / 180.0, 'degrees': math.pi / 180.0, 'deg': math.pi / 180.0,
}
_PRESSURE = {
    'pascal': 1.0, 'pa': 1.0,
    'kpascal': 1e3, 'kilopascal': 1e3, 'kpa': 1e3,
    'mpa': 1e6, 'megapascal': 1e6,
    'bar': 1e5,
    'psi': 6894.757293168361,
    'ksi': 6894757.293168361,
}

#: [UNITS] key -> accepted names; SI name first in each table
UNIT_TABLES: dict[str, dict[str, float]] = {
    'LENGTH': _LENGTH, 'FORCE': _FORCE, 'MASS': _MASS, 'TIME': _TIME, 'ANGLE': _ANGLE,
    'PRESSURE': _PRESSURE,
}

#: the SI unit names that `write_tir` puts in [UNITS]
SI_UNITS: dict[str, str] = {
    'LENGTH': 'meter', 'FORCE': 'newton', 'ANGLE': 'radian', 'MASS': 'kg', 'TIME': 'second',
    'PRESSURE': 'pascal',
}


class UnitSpec(NamedTuple):
    """One [UNITS] entry as read from the file: value text and its line (None if absent)."""

    value: str
    line: int | None


def unit_factor(quantity: str, name: str, path: str = '<string>',
                line: int | None = None) -> float:
    """Return the SI factor of unit `name` for `quantity` ('LENGTH', 'FORCE', ...).

    Parameters
    ----------
    quantity : str
        [UNITS] key, upper case.
    name : str
        Unit name as written; case-insensitive, blanks ignored, a plural 's' accepted.
    path : str
        File name for the error message.
    line : int or None
        Line of the [UNITS] entry for the error message.

    Returns
    -------
    float
        Multiply a value in `name` by this to get SI.

    Raises
    ------
    TirError
        Unknown unit name (the message lists the accepted ones).
    """
    table = UNIT_TABLES[quantity]
    norm = name.strip().lower().replace(' ', '_')
    if norm in table:
        return table[norm]
    if len(norm) > 3 and norm.endswith('s') and norm[:-1] in table:
        return table[norm[:-1]]
    accepted = ', '.join(table)
    raise TirError(path, line, quantity, f'unknown unit {name!r} (accepted: {accepted})')


def dimension_factors(units: dict[str, UnitSpec], path: str = '<string>') -> dict[str, float]:
    """Return SI factors per dimension of keys.py from the [UNITS] entries (Table 1.4b).

    Parameters
    ----------
    units : dict of str to UnitSpec
        [UNITS] key -> entry. Missing keys mean SI; PRESSURE missing means FORCE/LENGTH².
    path : str
        File name for error messages.

    Returns
    -------
    dict of str to float
        Dimension name ('length', 'stiffness', ...) -> factor to SI.
    """
    f = {}
    for q in ('LENGTH', 'FORCE', 'MASS', 'TIME', 'ANGLE'):
        spec = units.get(q)
        f[q] = 1.0 if spec is None else unit_factor(q, spec.value, path, spec.line)
    L, F, M, T, A = f['LENGTH'], f['FORCE'], f['MASS'], f['TIME'], f['ANGLE']
    spec = units.get('PRESSURE')
    P = F / L**2 if spec is None else unit_factor('PRESSURE', spec.value, path, spec.line)
    return {
        'none': 1.0, 'length': L, 'speed': L / T, 'force': F, 'stiffness': F / L,
        'damping': F * T / L, 'rot_stiffness': F * L / A, 'mass': M, 'inertia': M * L**2,
        'accel': L / T**2, 'frequency': 1.0 / T, 'time': T, 'pressure': P, 'angle': A,
    }
