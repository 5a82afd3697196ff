"""Lexer/parser (spec §2.1), the six shared .tir files, the writer round trip, file errors."""

import dataclasses
from pathlib import Path

import pytest

from pac2002_ros.errors import TirError
from pac2002_ros.model import parse_tir, read_tir, write_tir
from pac2002_ros.model.tir import parse_number, parse_text

DATA = Path(__file__).resolve().parents[1] / 'data' / 'tir'
SIX = ('pac2002_235_60R16', 'HMMWV_Pac02Tire', 'mf_185_80R14', '335_65R22_5_G275MSA_60psi',
       'MagicFormula52_Parameters', 'suv_Pac02Tire')

# A minimal valid file; tests edit copies of it.
MINI = """[MDI_HEADER]
FILE_TYPE = 'tir'
[UNITS]
LENGTH = 'meter'
FORCE = 'newton'
ANGLE = 'radian'
MASS = 'kg'
TIME = 'second'
[MODEL]
PROPERTY_FILE_FORMAT = 'PAC2002'
USE_MODE = 4
[DIMENSION]
UNLOADED_RADIUS = 0.3
[VERTICAL]
FNOMIN = 4000
[LATERAL_COEFFICIENTS]
PKY1 = -15.5
"""


def _data_fields(p) -> dict:
    """All fields except the metadata that may legitimately differ after a round trip."""
    skip = {'source', 'warnings'}
    return {f.name: getattr(p, f.name) for f in dataclasses.fields(p) if f.name not in skip}


# ------------------------------------------------------------------ the six shared files

@pytest.mark.parametrize('name', SIX)
def test_shared_file_parses(name):
    p = read_tir(DATA / f'{name}.tir')
    assert p.FNOMIN > 0.0
    assert p.UNLOADED_RADIUS > 0.0
    assert p.FITTYP in (5, 6)
    assert p.source.endswith(f'{name}.tir')


# (file, key, value as written in the file)
SPOT = [
    ('pac2002_235_60R16', 'FNOMIN', 4850.0),
    ('pac2002_235_60R16', 'PKY1', -21.92),
    ('pac2002_235_60R16', 'VERTICAL_STIFFNESS', 2.1e5),
    ('pac2002_235_60R16', 'PEX4', -3.7604e-005),
    ('pac2002_235_60R16', 'QTZ1', 0.2),
    ('pac2002_235_60R16', 'MBELT', 5.4),
    ('pac2002_235_60R16', 'LONGVL', 16.6),
    ('pac2002_235_60R16', 'USE_MODE', 14),
    ('pac2002_235_60R16', 'TYRESIDE', 'LEFT'),
    ('pac2002_235_60R16', 'PROPERTY_FILE_FORMAT', 'PAC2002'),
    ('pac2002_235_60R16', 'FITTYP', 6),
    ('HMMWV_Pac02Tire', 'LFZO', 0.580904846),
    ('HMMWV_Pac02Tire', 'IP', 800000.0),
    ('HMMWV_Pac02Tire', 'IP_NOM', 800000.0),
    ('HMMWV_Pac02Tire', 'LCZ', 0.4419),
    ('HMMWV_Pac02Tire', 'PTX4', 0.1),
    ('HMMWV_Pac02Tire', 'FREFF', -0.005),
    ('HMMWV_Pac02Tire', 'VERTICAL_STIFFNESS', 1e6),
    ('HMMWV_Pac02Tire', 'FITTYP', 6),
    ('mf_185_80R14', 'FNOMIN', 3800.0),
    ('mf_185_80R14', 'PKY3', -0.93342),
    ('mf_185_80R14', 'LONGVL', 16.7),              # absent: §2.6 default
    ('mf_185_80R14', 'MBELT', 3.5),
    ('335_65R22_5_G275MSA_60psi', 'FITTYP', 5),
    ('335_65R22_5_G275MSA_60psi', 'PDY1', -7.3151e-001),
    ('335_65R22_5_G275MSA_60psi', 'PKY1', -1.2265e+001),
    ('335_65R22_5_G275MSA_60psi', 'MFSAFE1', -7128.0),
    ('335_65R22_5_G275MSA_60psi', 'KPUMAX', 0.0),
    ('335_65R22_5_G275MSA_60psi', 'TYRESIDE', 'UNKNOWN'),
    ('335_65R22_5_G275MSA_60psi', 'INFLATION_PRESSURE', 4.14),
    ('335_65R22_5_G275MSA_60psi', 'QSY3', 0.0),     # absent: spec decision
    ('335_65R22_5_G275MSA_60psi', 'QSY4', 0.0),
    ('335_65R22_5_G275MSA_60psi', 'PDX3', 0.0),
    ('335_65R22_5_G275MSA_60psi', 'LGAX', 1.0),
    ('MagicFormula52_Parameters', 'FITTYP', 6),
    ('MagicFormula52_Parameters', 'PHX1', 8.731e-5),
    ('MagicFormula52_Parameters', 'PTX2', -6.148e-4),
    ('MagicFormula52_Parameters', 'QSX1', -0.003093),
    ('MagicFormula52_Parameters', 'PROPERTY_FILE_FORMAT', 'USER'),
    ('MagicFormula52_Parameters', 'USER_SUB_ID', 815.0),
    ('MagicFormula52_Parameters', 'TYRESIDE', 'LEFT'),   # absent: default
    ('suv_Pac02Tire', 'LFZO', 1.760869565),
    ('suv_Pac02Tire', 'REX1', 1.644),
    ('suv_Pac02Tire', 'REX2', -0.0064359),
    ('suv_Pac02Tire', 'VERTICAL_STIFFNESS', 248315.625),
]


@pytest.mark.parametrize(('name', 'key', 'value'), SPOT, ids=[f'{n}-{k}' for n, k, _ in SPOT])
def test_spot_values(name, key, value):
    got = getattr(read_tir(DATA / f'{name}.tir'), key)
    assert got == value
    assert type(got) is type(value)


def test_tables_of_the_goodyear_file():
    p = read_tir(DATA / '335_65R22_5_G275MSA_60psi.tir')
    assert len(p.SHAPE) == 10                         # [SHAPE] without a {header} line
    assert p.SHAPE[0] == (1.0, 0.0)
    assert p.SHAPE[-1] == (0.9, 1.0)
    assert p.BOTTOMING_CURVE == ((0.0, 0.0), (0.10546, 0.0), (0.30546, 563080.0))
    # [DEFLECTION_LOAD_CURVE] twice: the last block (tab separated, line 261) wins
    assert p.DEFLECTION_LOAD_CURVE == ((0.0, 0.0), (0.032998745, 17963.35219),
                                       (0.051331381, 30150.51178))
    assert any('DEFLECTION_LOAD_CURVE' in w and 'twice' in w for w in p.warnings)
    assert ('GOODYEAR', 'CONSTRUCTION', '0L5001') in p.extra
    assert ('GOODYEAR', 'TEST_NUMBER', '') in p.extra
    assert ('MODEL', 'FE_METHOD', 'YES') in p.extra


def test_shape_table_with_header():
    p = read_tir(DATA / 'pac2002_235_60R16.tir')
    assert p.SHAPE == ((1.0, 0.0), (1.0, 0.4), (1.0, 0.9), (0.9, 1.0))
    assert p.DEFLECTION_LOAD_CURVE == ()
    assert p.BOTTOMING_CURVE == ()
    assert ('ALIGNING_COEFFICIENTS', 'CONTACT_MODEL', '3D_ENVELOPING') in p.extra


def test_hmmwv_string_extras_and_adams_names_separate():
    p = read_tir(DATA / 'HMMWV_Pac02Tire.tir')
    assert ('MODEL', 'BELT_DYNAMICS', 'NO') in p.extra
    assert ('MODEL', 'CONTACT_MODEL', 'DEFAULT') in p.extra
    assert p.INFLPRES == 220000.0
    assert p.NOMPRES == 220000.0
    assert 'INFLPRES' in p.defaults_used


# ------------------------------------------------------------------ round trip

@pytest.mark.parametrize('name', SIX)
def test_round_trip(name, tmp_path):
    p = read_tir(DATA / f'{name}.tir')
    out = tmp_path / 'out.tir'
    text = write_tir(p, out)
    assert out.read_text(encoding='utf-8') == text
    q = read_tir(out)
    # FITTYP is always written, so it is no longer a default after the round trip
    assert q.defaults_used == tuple(n for n in p.defaults_used if n != 'FITTYP')
    assert _data_fields(q) == _data_fields(dataclasses.replace(p, defaults_used=q.defaults_used))
    # the written text is a fixed point: write(read(write(p))) == write(p) up to the source
    assert write_tir(dataclasses.replace(q, source=p.source)) == text


def test_round_trip_of_a_derived_tire_keeps_changed_defaults():
    p = read_tir(DATA / 'suv_Pac02Tire.tir')
    assert 'QDZ10' in p.defaults_used
    d = dataclasses.replace(p, LMUY=0.5, QDZ10=0.25, FNOMIN=4100.0)
    q = parse_tir(write_tir(d))
    assert (q.LMUY, q.QDZ10, q.FNOMIN) == (0.5, 0.25, 4100.0)
    assert 'QDZ10' not in q.defaults_used


def test_writer_is_si_and_canonical():
    text = write_tir(read_tir(DATA / 'pac2002_235_60R16.tir'))
    assert "LENGTH                    = 'meter'" in text
    sections = [ln for ln in text.splitlines() if ln.startswith('[')]
    assert sections[:3] == ['[MDI_HEADER]', '[UNITS]', '[MODEL]']
    assert sections.index('[SCALING_COEFFICIENTS]') < sections.index('[ALIGNING_COEFFICIENTS]')
    assert 'FITTYP                    = 6' in text   # always written: states its formula set
    assert not any('FITTYP' in w for w in parse_tir(text).warnings)   # no FITTYP warning


def test_writer_uses_17_significant_digits():
    p = dataclasses.replace(parse_tir(MINI), PKY1=-0.1 - 0.2, FNOMIN=4000.000000000001)
    q = parse_tir(write_tir(p))
    assert q.PKY1 == -0.1 - 0.2            # -0.30000000000000004, not -0.3
    assert q.FNOMIN == 4000.000000000001


# ------------------------------------------------------------------ lexical rules

def test_line_ends_crlf_cr_lf_and_bom_parse_identically():
    lf = parse_tir(MINI)
    for text in (MINI.replace('\n', '\r\n'), MINI.replace('\n', '\r'), '\ufeff' + MINI):
        assert _data_fields(parse_tir(text)) == _data_fields(lf)


def test_line_numbers_count_cr_only_lines():
    text = MINI.replace('FNOMIN = 4000', 'FNOMIN = abc').replace('\n', '\r')
    with pytest.raises(TirError) as err:
        parse_tir(text, 'cr.tir')
    assert err.value.line == 15
    assert str(err.value).startswith('cr.tir:15: FNOMIN:')


@pytest.mark.parametrize(('text', 'value'), [
    ('1.5D+03', 1500.0), ('1.5d3', 1500.0), ('-.100000E+01', -1.0), ('.5', 0.5),
    ('+2.', 2.0), ('2.1e+005', 210000.0), ('7', 7.0), ('-0.0000e+000', 0.0),
])
def test_fortran_numbers(text, value):
    assert parse_number(text) == value


@pytest.mark.parametrize('text', ['', '1.2.3', 'e5', '1e', 'nan', 'inf', '0x10', '1,5', '- 1'])
def test_not_numbers(text):
    assert parse_number(text) is None


def test_d_exponent_in_a_file():
    p = parse_tir(MINI.replace('PKY1 = -15.5', 'PKY1 = -1.55D+01'))
    assert p.PKY1 == -15.5


def test_tabs_case_and_comments():
    text = MINI.replace('[LATERAL_COEFFICIENTS]\nPKY1 = -15.5',
                        '[lateral_coefficients]  $ trailing comment\n'
                        '\tpky1\t=\t-15.5\t$ PKY1 = 99\n'
                        '  $ an indented comment\n'
                        '! PKY2 = 5\n'
                        'pky2=3.25$no blank before the comment\n')
    p = parse_tir(text)
    assert p.PKY1 == -15.5
    assert p.PKY2 == 3.25


def test_quoted_string_with_dollar_and_bang():
    text = MINI + "[GOODYEAR]\nCONSTRUCTION = 'A$B ! c'   $ real comment\n"
    p = parse_tir(text)
    assert ('GOODYEAR', 'CONSTRUCTION', 'A$B ! c') in p.extra
    assert ('GOODYEAR', 'CONSTRUCTION', 'A$B ! c') in parse_tir(write_tir(p)).extra


def test_mass_resolved_by_section():
    text = MINI.replace("MASS = 'kg'", "MASS = 'gram'") + '[INERTIA]\nMASS = 9500\n'
    p = parse_tir(text)
    assert p.MASS == pytest.approx(9.5, rel=1e-15)    # 9500 gram, the tyre mass
    p2 = parse_tir(MINI)
    assert p2.MASS == 9.3
    assert 'MASS' in p2.defaults_used


def test_duplicate_key_last_wins_with_warning():
    p = parse_tir(MINI + '[LATERAL_COEFFICIENTS]\nPKY1 = -11\n')
    assert p.PKY1 == -11.0
    assert any('PKY1 given twice' in w for w in p.warnings)


def test_table_comment_lines_and_trailing_comments():
    text = MINI + ('[DEFLECTION_LOAD_CURVE]\n{pen fz}\n$ comment\n! comment\n'
                   '0.0 0.0\n0.01  3000 $ trailing\n0.02\t6500\n')
    p = parse_tir(text)
    assert p.DEFLECTION_LOAD_CURVE == ((0.0, 0.0), (0.01, 3000.0), (0.02, 6500.0))


def test_parse_text_keeps_sections_and_lines():
    tf = parse_text(MINI, 'm.tir')
    assert tf.section_line('VERTICAL') == 14
    assert tf.lookup('FNOMIN').line == 15
    assert tf.lookup('MASS') is None          # [UNITS] MASS is a unit, not the tyre mass
    assert [e.key for e in tf.in_section('UNITS')][:2] == ['LENGTH', 'FORCE']


# ------------------------------------------------------------------ malformed files

BAD = [
    ('bad-line', MINI + 'THIS IS NOT A KEY\n', 18, '[LATERAL_COEFFICIENTS]', 'malformed line'),
    ('bad-line-no-section', 'NOT A KEY\n' + MINI, 1, None, 'malformed line'),
    ('bad-key', MINI.replace('FNOMIN = 4000', 'FN OMIN = 4000'), 15, 'FN OMIN', 'malformed key'),
    ('empty-key', MINI.replace('FNOMIN = 4000', '= 4000'), 15, None, 'malformed key'),
    ('bad-section', MINI.replace('[VERTICAL]', '[VERTICAL'), 14, None, 'section header'),
    ('unterminated', MINI.replace("'PAC2002'", "'PAC2002"), 10, 'PROPERTY_FILE_FORMAT',
     'unterminated'),
    ('after-string', MINI.replace("'PAC2002'", "'PAC2002' x"), 10, 'PROPERTY_FILE_FORMAT',
     'after the string'),
    ('non-numeric', MINI.replace('PKY1 = -15.5', 'PKY1 = -15,5'), 17, 'PKY1',
     'expected a number'),
    ('string-for-number', MINI.replace('FNOMIN = 4000', "FNOMIN = '4000'"), 15, 'FNOMIN',
     'expected a number'),
    ('non-finite', MINI.replace('PKY1 = -15.5', 'PKY1 = 1e999'), 17, 'PKY1', 'non-finite'),
    ('nan-text', MINI.replace('PKY1 = -15.5', 'PKY1 = NaN'), 17, 'PKY1', 'expected a number'),
    ('empty-value', MINI.replace('PKY1 = -15.5', 'PKY1 ='), 17, 'PKY1', 'expected a number'),
    ('int-key', MINI.replace('USE_MODE = 4', 'USE_MODE = 4.5'), 11, 'USE_MODE', 'integer'),
    ('unknown-unit', MINI.replace("LENGTH = 'meter'", "LENGTH = 'furlong'"), 4, 'LENGTH',
     "unknown unit 'furlong'"),
    ('missing-vertical', MINI.replace('[VERTICAL]\n', ''), None, '[VERTICAL]', 'required'),
    ('missing-model', MINI.replace('[MODEL]\n', '[X]\n'), None, '[MODEL]', 'required'),
    ('missing-fnomin', MINI.replace('FNOMIN = 4000\n', ''), None, 'FNOMIN', 'required'),
    ('missing-r0', MINI.replace('UNLOADED_RADIUS = 0.3\n', ''), None, 'UNLOADED_RADIUS',
     'required'),
    ('fnomin-zero', MINI.replace('FNOMIN = 4000', 'FNOMIN = 0'), 15, 'FNOMIN', '> 0'),
    ('r0-negative', MINI.replace('UNLOADED_RADIUS = 0.3', 'UNLOADED_RADIUS = -0.3'), 13,
     'UNLOADED_RADIUS', '> 0'),
    ('longvl-zero', MINI.replace('USE_MODE = 4', 'LONGVL = 0'), 11, 'LONGVL', '> 0'),
    ('negative-scaling', MINI + '[SCALING_COEFFICIENTS]\nLMUY = -1\n', 19, 'LMUY', '>= 0'),
    ('fittyp-61', MINI.replace('USE_MODE = 4', 'FITTYP = 61'), 11, 'FITTYP', 'MF 6.x'),
    ('fittyp-62', MINI.replace('USE_MODE = 4', 'FITTYP = 62'), 11, 'FITTYP', 'MF 6.x'),
    ('fittyp-7', MINI.replace('USE_MODE = 4', 'FITTYP = 7'), 11, 'FITTYP', 'unsupported'),
    ('fittyp-absent-user', MINI.replace("'PAC2002'", "'USER'"), 9, 'FITTYP', 'absent'),
    ('data-before-section', 'FNOMIN = 1\n' + MINI, 1, 'FNOMIN', 'before the first'),
    ('table-row-text', MINI + '[SHAPE]\n1.0 abc\n', 19, '[SHAPE]', 'malformed table row'),
    ('table-row-3-cols', MINI + '[BOTTOMING_CURVE]\n0 1 2\n', 19, '[BOTTOMING_CURVE]',
     '3 columns'),
    ('table-key-line', MINI + '[SHAPE]\nFOO = 1\n', 19, '[SHAPE]', 'malformed table row'),
    ('table-header-late', MINI + '[SHAPE]\n1 0\n{radial width}\n', 20, '[SHAPE]', 'header'),
]


@pytest.mark.parametrize(('text', 'line', 'key', 'reason'), [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_malformed(text, line, key, reason):
    with pytest.raises(TirError) as err:
        parse_tir(text, 'bad.tir')
    e = err.value
    assert (e.path, e.line, e.key) == ('bad.tir', line, key)
    assert reason in e.reason
    assert str(e).startswith('bad.tir')


def test_unreadable_file_is_a_located_tir_error(tmp_path):
    with pytest.raises(TirError) as err:
        read_tir(tmp_path / 'missing.tir')
    assert err.value.path.endswith('missing.tir')
    assert 'cannot read' in err.value.reason


def test_tir_error_is_a_value_error():
    with pytest.raises(ValueError, match='FNOMIN'):
        parse_tir(MINI.replace('FNOMIN = 4000', 'FNOMIN = -1'))
