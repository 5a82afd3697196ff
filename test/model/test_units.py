"""Unit conversion (spec §1.4): factors, [UNITS] parsing, hand-converted files."""

import dataclasses
import math
from pathlib import Path

import pytest

from pac2002_ros.errors import TirError
from pac2002_ros.model import parse_tir, read_tir
from pac2002_ros.model.keys import KEYS
from pac2002_ros.model.units import UNIT_TABLES, UnitSpec, dimension_factors, unit_factor

DATA = Path(__file__).resolve().parents[1] / 'data' / 'tir'

# Independent definitions (SI brochure / NIST SP 811), not copied from units.py.
G_N = 9.80665
LBM = 0.45359237
LBF = LBM * G_N
INCH = 0.0254
FOOT = 12 * INCH

FACTORS = [
    ('LENGTH', 'meter', 1.0), ('LENGTH', 'm', 1.0), ('LENGTH', 'MM', 1e-3),
    ('LENGTH', 'millimeter', 1e-3), ('LENGTH', 'cm', 1e-2), ('LENGTH', 'km', 1e3),
    ('LENGTH', 'inch', INCH), ('LENGTH', 'in', INCH), ('LENGTH', 'ft', FOOT),
    ('LENGTH', 'foot', FOOT), ('LENGTH', 'mile', 5280 * FOOT), ('LENGTH', 'meters', 1.0),
    ('FORCE', 'newton', 1.0), ('FORCE', 'N', 1.0), ('FORCE', 'kN', 1e3),
    ('FORCE', 'knewton', 1e3), ('FORCE', 'millinewton', 1e-3), ('FORCE', 'dyne', 1e-5),
    ('FORCE', 'pound_force', LBF), ('FORCE', 'lbf', LBF), ('FORCE', 'kpound_force', 1e3 * LBF),
    ('FORCE', 'klbf', 1e3 * LBF), ('FORCE', 'kg_force', G_N), ('FORCE', 'kgf', G_N),
    ('FORCE', 'ounce_force', LBF / 16), ('FORCE', 'Newtons', 1.0),
    ('MASS', 'kg', 1.0), ('MASS', 'gram', 1e-3), ('MASS', 'g', 1e-3), ('MASS', 'tonne', 1e3),
    ('MASS', 'megagram', 1e3), ('MASS', 'pound_mass', LBM), ('MASS', 'lbm', LBM),
    ('MASS', 'kpound_mass', 1e3 * LBM), ('MASS', 'slug', LBF / FOOT),
    ('MASS', 'ounce_mass', LBM / 16), ('MASS', 'grams', 1e-3),
    ('TIME', 'second', 1.0), ('TIME', 's', 1.0), ('TIME', 'ms', 1e-3),
    ('TIME', 'millisecond', 1e-3), ('TIME', 'minute', 60.0), ('TIME', 'min', 60.0),
    ('TIME', 'hour', 3600.0), ('TIME', 'h', 3600.0), ('TIME', 'seconds', 1.0),
    ('ANGLE', 'radian', 1.0), ('ANGLE', 'radians', 1.0), ('ANGLE', 'RAD', 1.0),
    ('ANGLE', 'degree', math.pi / 180), ('ANGLE', 'degrees', math.pi / 180),
    ('ANGLE', 'deg', math.pi / 180),
    ('PRESSURE', 'pascal', 1.0), ('PRESSURE', 'Pa', 1.0), ('PRESSURE', 'kPa', 1e3),
    ('PRESSURE', 'kpascal', 1e3), ('PRESSURE', 'MPa', 1e6), ('PRESSURE', 'bar', 1e5),
    ('PRESSURE', 'psi', LBF / INCH**2), ('PRESSURE', 'ksi', 1e3 * LBF / INCH**2),
    ('LENGTH', 'metre', 1.0), ('LENGTH', 'millimetre', 1e-3), ('LENGTH', 'centimeter', 1e-2),
    ('LENGTH', 'centimetre', 1e-2), ('LENGTH', 'kilometer', 1e3), ('LENGTH', 'kilometre', 1e3),
    ('LENGTH', 'inches', INCH), ('LENGTH', 'feet', FOOT), ('FORCE', 'kilonewton', 1e3),
    ('MASS', 'kilogram', 1.0), ('TIME', 'sec', 1.0), ('PRESSURE', 'kilopascal', 1e3),
    ('PRESSURE', 'megapascal', 1e6),
]


@pytest.mark.parametrize(('quantity', 'name', 'factor'), FACTORS,
                         ids=[f'{q}-{n}' for q, n, _ in FACTORS])
def test_unit_factor(quantity, name, factor):
    assert unit_factor(quantity, name) == pytest.approx(factor, rel=1e-15)


def test_every_accepted_name_is_tested():
    tested = {(q, n.lower()) for q, n, _ in FACTORS}
    missing = [(q, n) for q, table in UNIT_TABLES.items() for n in table if (q, n) not in tested]
    assert not missing


@pytest.mark.parametrize(('quantity', 'name'), [('LENGTH', 'furlong'), ('FORCE', 'kg'),
                                                ('ANGLE', 'grad'), ('TIME', ''),
                                                ('MASS', 'pound')])
def test_unknown_unit(quantity, name):
    with pytest.raises(TirError) as err:
        unit_factor(quantity, name, 'f.tir', 7)
    assert (err.value.path, err.value.line, err.value.key) == ('f.tir', 7, quantity)
    assert 'unknown unit' in err.value.reason


def test_pressure_defaults_to_force_per_length_squared():
    f = dimension_factors({'LENGTH': UnitSpec('mm', 1), 'FORCE': UnitSpec('kN', 2)})
    assert f['pressure'] == pytest.approx(1e9, rel=1e-15)
    f = dimension_factors({'LENGTH': UnitSpec('mm', 1), 'PRESSURE': UnitSpec('bar', 2)})
    assert f['pressure'] == 1e5


def test_derived_dimensions():
    f = dimension_factors({'LENGTH': UnitSpec('mm', 1), 'FORCE': UnitSpec('kN', 2),
                           'MASS': UnitSpec('g', 3), 'TIME': UnitSpec('ms', 4),
                           'ANGLE': UnitSpec('deg', 5)})
    expect = {'none': 1.0, 'length': 1e-3, 'speed': 1.0, 'force': 1e3, 'stiffness': 1e6,
              'damping': 1e3, 'rot_stiffness': 1.0 / (math.pi / 180), 'mass': 1e-3,
              'inertia': 1e-9, 'accel': 1e3, 'frequency': 1e3, 'time': 1e-3,
              'pressure': 1e9, 'angle': math.pi / 180}
    assert f.keys() == expect.keys()
    for dim, value in expect.items():
        assert f[dim] == pytest.approx(value, rel=1e-15), dim


# ------------------------------------------------------------------ hand-converted files

def _assert_same_params(a, b):
    assert a.defaults_used == b.defaults_used
    assert a.extra == b.extra
    for f in dataclasses.fields(a):
        if f.name in ('source', 'warnings', 'defaults_used', 'extra'):
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, float):
            assert y == pytest.approx(x, rel=1e-12, abs=0.0), f.name
        elif isinstance(x, tuple):
            assert len(x) == len(y), f.name
            for rx, ry in zip(x, y, strict=True):
                assert ry == pytest.approx(rx, rel=1e-12, abs=0.0), f.name
        else:
            assert x == y, f.name


@pytest.mark.parametrize(('si', 'other'), [
    ('pac2002_235_60R16', 'pac2002_235_60R16_mm_kN_deg_g'),
    ('HMMWV_Pac02Tire', 'HMMWV_Pac02Tire_in_lbf_deg_lbm'),
])
def test_hand_converted_file_equals_si_file(si, other):
    a = read_tir(DATA / f'{si}.tir')
    b = read_tir(DATA / f'{other}.tir')
    _assert_same_params(a, b)


def test_converted_file_really_is_in_other_units():
    text = (DATA / 'pac2002_235_60R16_mm_kN_deg_g.tir').read_text()
    assert "LENGTH                   ='mm'" in text
    assert 'FNOMIN                   = 4.85 ' in text
    assert 'UNLOADED_RADIUS          = 344.0 ' in text
    p = read_tir(DATA / 'pac2002_235_60R16_mm_kN_deg_g.tir')
    assert p.FNOMIN == pytest.approx(4850.0, rel=1e-15)
    assert p.MBELT == pytest.approx(5.4, rel=1e-15)            # 5400 gram
    assert p.ALPMAX == pytest.approx(1.5708, rel=1e-15)
    assert p.PKY1 == -21.92                                    # MF coefficients untouched
    assert p.PHY1 == 0.0026747
    assert p.PKY3 == -0.024778


def test_inch_file_pressure_in_psi():
    p = read_tir(DATA / 'HMMWV_Pac02Tire_in_lbf_deg_lbm.tir')
    assert p.IP == pytest.approx(800000.0, rel=1e-12)
    assert p.UNLOADED_RADIUS == pytest.approx(0.4699, rel=1e-15)   # 18.5 inch
    assert p.LFZO == 0.580904846


SI_TEXT = """[UNITS]
LENGTH = 'meter'
FORCE = 'newton'
ANGLE = 'radian'
MASS = 'kg'
TIME = 'second'
[MODEL]
FITTYP = 6
LONGVL = 16.7
HMAX_LOCAL = 2.5e-4
[DIMENSION]
UNLOADED_RADIUS = 0.3
[OPERATING_CONDITIONS]
INFLPRES = 220000
[INERTIA]
MASS = 9.3
IXX = 0.391
BELT_IYY = 0.6
GRAVITY = -9.81
[VERTICAL]
FNOMIN = 4000
VERTICAL_DAMPING = 500
BOTTOM_STIFF = 2e6
[STRUCTURAL]
YAW_STIFFNESS = 5000
FREQ_LONG = 80
DAMP_LONG = 0.04
[LATERAL_COEFFICIENTS]
PKY3 = -0.5
PHY1 = 0.01
[LONG_SLIP_RANGE]
KPUMIN = -0.8
[DEFLECTION_LOAD_CURVE]
{pen fz}
0.0 0.0
0.01 3000
[SHAPE]
1.0 0.5
"""

# the same values written by hand in mm, kN, gram, ms, deg (PRESSURE absent: kN/mm²)
OTHER_TEXT = """[UNITS]
LENGTH = 'mm'
FORCE = 'kN'
ANGLE = 'deg'
MASS = 'gram'
TIME = 'ms'
[MODEL]
FITTYP = 6
LONGVL = 16.7
HMAX_LOCAL = 0.25
[DIMENSION]
UNLOADED_RADIUS = 300
[OPERATING_CONDITIONS]
INFLPRES = 2.2e-4
[INERTIA]
MASS = 9300
IXX = 3.91e8
BELT_IYY = 6e8
GRAVITY = -0.00981
[VERTICAL]
FNOMIN = 4
VERTICAL_DAMPING = 0.5
BOTTOM_STIFF = 2
[STRUCTURAL]
YAW_STIFFNESS = 87.26646259971648
FREQ_LONG = 0.08
DAMP_LONG = 0.04
[LATERAL_COEFFICIENTS]
PKY3 = -0.5
PHY1 = 0.01
[LONG_SLIP_RANGE]
KPUMIN = -0.8
[DEFLECTION_LOAD_CURVE]
{pen fz}
0.0 0.0
10 3
[SHAPE]
1.0 0.5
"""


def test_every_dimension_by_hand():
    a = parse_tir(SI_TEXT)
    b = parse_tir(OTHER_TEXT)
    _assert_same_params(a, b)
    dims = {k.dimension for k in KEYS if k.name in SI_TEXT.split()}
    assert dims >= {'length', 'speed', 'force', 'damping', 'stiffness', 'rot_stiffness',
                    'mass', 'inertia', 'accel', 'frequency', 'time', 'pressure', 'none'}
    assert b.DEFLECTION_LOAD_CURVE[1] == pytest.approx((0.01, 3000.0), rel=1e-15)
    assert b.SHAPE == ((1.0, 0.5),)                       # ratios: never converted


def test_missing_units_section_is_si_with_warning():
    text = SI_TEXT[SI_TEXT.index('[MODEL]'):]
    p = parse_tir(text)
    assert p.FNOMIN == 4000.0
    assert p.UNLOADED_RADIUS == 0.3
    assert any('no [UNITS]' in w for w in p.warnings)


def test_missing_unit_entry_is_si_with_warning():
    p = parse_tir(SI_TEXT.replace("LENGTH = 'meter'\n", ''))
    assert p.UNLOADED_RADIUS == 0.3
    assert any('lacks LENGTH' in w for w in p.warnings)


def test_unknown_unit_in_file_names_file_line_key():
    with pytest.raises(TirError) as err:
        parse_tir(SI_TEXT.replace("TIME = 'second'", "TIME = 'fortnight'"), 'u.tir')
    assert str(err.value).startswith("u.tir:6: TIME: unknown unit 'fortnight'")
